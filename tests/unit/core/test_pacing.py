"""Real-time pacing (Master.run(real_time=...)): the ticks follow the wall clock at the
factor asked, the loop sleeps rather than spins, a late tick is counted and never
skipped. Short runs only; the 60 s figure belongs to the benchmarks."""

from __future__ import annotations

import time

import numpy as np
import pytest

import cosim
from cosim.blocks.sources import FunctionBlock


def _system(stall_at=None):
    m = cosim.Master(h=1e-3)

    def f(t, x):
        if stall_at is not None and abs(t - stall_at) < 5e-4:
            time.sleep(0.02)  # one slow step: 20 ticks' worth of wall time
        return {"y": t}
    m.add(FunctionBlock("clock", f, [], ["y"]))
    return m


@pytest.mark.parametrize("factor", [1.0, 4.0])
def test_the_ticks_follow_the_wall_clock_and_sleep(factor):
    m = _system()
    w0, c0 = time.perf_counter(), time.process_time()
    r = m.run(0.2, real_time=factor)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    rt = r.metrics["real_time"]
    assert wall >= 0.2 / factor  # never ahead of the clock
    assert rt["factor"] == factor
    # every tick waits for its wall time: the run is never faster than asked (how much
    # slower a loaded machine makes it is no property of the pacing)
    assert rt["achieved_factor"] <= factor * (1.0 + 1e-9)
    assert cpu < 0.5 * wall  # it slept between ticks
    assert len(r) == 201 and np.array_equal(r["clock.y"], r.time)


def test_a_late_tick_is_counted_not_skipped():
    r = _system(stall_at=0.05).run(0.2, real_time=1.0)
    rt = r.metrics["real_time"]
    assert rt["late_ticks"] >= 1 and rt["max_lateness_s"] >= 0.015
    assert len(r) == 201  # every tick ran
    assert rt["achieved_factor"] == pytest.approx(1.0, rel=0.05)  # caught up


def test_a_paced_run_gives_the_same_bits():
    a = cosim.run_scenario("lqr-step", plant="linear", stop_time=0.3)
    b = cosim.run_scenario("lqr-step", plant="linear", stop_time=0.3, real_time=3.0)
    for s in a.signals:
        assert np.array_equal(a[s], b[s]), s
    assert "real_time" in b.metrics and "real_time" not in a.metrics


def test_a_bad_factor_is_refused():
    with pytest.raises(cosim.ConfigurationError, match=r"variable 'real_time'.*real-time "
                       r"factor -1.0 is refused \(expected a positive factor\)"):
        _system().run(0.01, real_time=-1)
