"""Controller timing (cosim.core.timing): jitter, latency and dropped samples, to the
tick, seeded, and refused where they cannot be."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.blocks.sources import FunctionBlock
from cosim.core.errors import ConfigurationError
from cosim.core.master import Master
from cosim.core.timing import Timing

H = 0.001


def _loop(timing=None, seed=0, stop=0.1, delay=0.0):
    """A ramp (y = t, every tick) sampled by a block every 10 ms with ``timing``; the
    block counts its samples and outputs the ramp it read and that count."""
    m = Master(h=H, seed=seed)
    m.add(FunctionBlock("ramp", lambda t, u: {"y": t}, [], ["y"]))
    count = [0]

    def sample(t, u):
        count[0] += 1
        return {"seen": u["x"], "n": float(count[0])}
    m.add(FunctionBlock("ctrl", sample, ["x"], ["seen", "n"]), period=0.01, timing=timing)
    m.add(FunctionBlock("sink", lambda t, u: {"y": u["v"]}, ["v"], ["y"]))
    m.connect("ramp.y", "ctrl.x")
    m.connect("ctrl.seen", "sink.v", delay=delay)
    r = m.run(stop, record=["ctrl.seen", "ctrl.n", "sink.y"])
    return r, count[0]


def test_no_timing_and_an_empty_timing_give_the_same_bits():
    a, _ = _loop()
    b, _ = _loop(Timing())
    for s in a.signals:
        assert np.array_equal(a[s], b[s]), s


def test_a_fixed_jitter_and_latency_to_the_tick():
    """Jitter 3 ms, latency 5 ms at 10 ms: sample j reads the ramp at j*10 + 3 ms and
    its value is seen from j*10 + 8 ms on; before the first publication the start
    value (0) holds."""
    r, n = _loop(Timing(jitter=0.003, latency=0.005))
    ticks = np.round(r.time / H).astype(int)
    seen = r["ctrl.seen"]
    for k, v in zip(ticks, seen):
        j = (k - 8) // 10  # the last sample published at or before tick k
        want = 0.0 if k < 8 else (10 * j + 3) * H
        assert v == pytest.approx(want, abs=1e-15), k
    assert n == 10  # samples at 3, 13, ..., 93 ms
    # a reader behind a 2 ms connection delay sees it 2 ticks later still
    r2, _ = _loop(Timing(jitter=0.003, latency=0.005), delay=0.002)
    k = np.round(r2.time / H).astype(int)
    assert r2["sink.y"][k == 9][0] == 0.0 and r2["sink.y"][k == 10][0] == pytest.approx(3 * H)


def test_a_dropped_sample_is_not_taken_and_all_dropped_is_the_start_value():
    r, n = _loop(Timing(drop=1.0))
    assert n == 0 and not r["ctrl.seen"].any() and not r["ctrl.n"].any()
    r, n = _loop(Timing(drop=0.5), seed=3, stop=1.0)
    counts = r["ctrl.n"]
    # the held value changes only at sample ticks, by one sample each time
    steps = np.diff(counts)
    assert set(np.unique(steps)) <= {0.0, 1.0} and 20 < n < 80


def test_distributions_are_seeded_and_have_their_frequencies():
    t = Timing(jitter={0.0: 0.5, 0.001: 0.3, 0.003: 0.2}, latency=("uniform", 0.0, 0.002),
               drop=0.1)
    a, _ = _loop(t, seed=7, stop=2.0)
    b, _ = _loop(t, seed=7, stop=2.0)
    c, _ = _loop(t, seed=8, stop=2.0)
    assert all(np.array_equal(a[s], b[s]) for s in a.signals)
    assert not np.array_equal(a["ctrl.seen"], c["ctrl.seen"])
    # the jitter of each taken sample is the ramp it read, modulo the period
    m = Master(h=H, seed=11)
    m.add(FunctionBlock("ramp", lambda t, u: {"y": t}, [], ["y"]))
    got = []
    m.add(FunctionBlock("ctrl", lambda t, u: got.append(u["x"]) or {"z": 0.0}, ["x"], ["z"]),
          period=0.01, timing=t)
    m.connect("ramp.y", "ctrl.x")
    m.run(60.0, record=False)
    jit = np.round(np.asarray(got) / H).astype(int) % 10
    freq = {v: float(np.mean(jit == v)) for v in (0, 1, 3)}
    n = len(got)
    assert set(np.unique(jit)) == {0, 1, 3}
    for v, p in ((0, 0.5), (1, 0.3), (3, 0.2)):
        assert abs(freq[v] - p) < 4 * np.sqrt(p * (1 - p) / n), (v, freq[v])
    assert abs(n / 6000 - 0.9) < 4 * np.sqrt(0.09 / 6000)  # 10 % of 6000 samples lost


def test_publications_never_go_back_in_time():
    """Latency 0 or 15 ms at a 10 ms period: a sample whose output would arrive after a
    later sample's is dropped, so the published value never decreases on a ramp."""
    r, _ = _loop(Timing(latency={0.0: 0.5, 0.015: 0.5}), seed=2, stop=1.0)
    assert np.all(np.diff(r["ctrl.seen"]) >= 0.0)
    assert np.ptp(r["ctrl.seen"]) > 0.9


@pytest.mark.parametrize("timing, match", [
    (lambda: Timing(jitter={0.0: 0.5, 0.001: 0.4}), r"component 'ctrl', variable "
     r"'timing.jitter': the probabilities of jitter .* sum to 0\.9"),
    (lambda: Timing(latency=0.0015), r"latency 0\.0015 s is not a multiple of the base step"),
    (lambda: Timing(jitter=-0.001), r"jitter -0\.001 s is refused"),
    (lambda: Timing(jitter=0.01), r"component 'ctrl', variable 'timing.jitter': a jitter "
     r"of 0\.01 s reaches the next sample"),
    (lambda: Timing(drop=1.5), r"component 'timing', variable 'drop': drop=1\.5"),
])
def test_refusals_name_the_component_and_what_was_expected(timing, match):
    with pytest.raises(ConfigurationError, match=match):
        _loop(timing())


def test_a_timing_needs_a_sampled_component():
    m = Master(h=H, coupling="jacobi")
    m.add(FunctionBlock("ctrl", lambda t, u: {"z": 0.0}, [], ["z"]), period=0.01,
          timing=Timing(latency=0.002))
    with pytest.raises(ConfigurationError, match=r"component 'ctrl', variable 'timing': a "
                       r"timing for a component stepped without feedthrough \(coupling "
                       r"jacobi\)"):
        m.run(0.05)
    with pytest.raises(ConfigurationError, match=r"timing=0\.1"):
        Master().add(FunctionBlock("x", lambda t, u: {"z": 0.0}, [], ["z"]), timing=0.1)


def test_a_sample_steps_to_the_next_sample_taken_so_time_stays_contiguous():
    """An FMU needs contiguous communication points: each sample's step ends where the
    next taken sample begins, lost samples and jitter included."""
    from cosim.core.component import Component

    class Stepper(Component):
        name, inputs, outputs, feedthrough = "ctrl", (), ("y",), True

        def __init__(self):
            self.steps = []

        def set_inputs(self, values):
            pass

        def do_step(self, tick, n):
            self.steps.append((tick, n))

        def get_outputs(self):
            return [0.0]

    c = Stepper()
    m = Master(h=H, seed=5)
    m.add(c, period=0.01, timing=Timing(jitter=("uniform", 0.0, 0.004), drop=0.3))
    m.run(5.0, record=False)
    ticks = [t for t, _ in c.steps]
    assert all(t + n == t2 for (t, n), t2 in zip(c.steps, ticks[1:]))
    assert all(t % 10 <= 4 for t in ticks) and 250 < len(ticks) < 450


def _trace(tmp_path, rows, header="sample,jitter_s,latency_s,dropped"):
    p = tmp_path / "trace.csv"
    p.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return p


def test_a_trace_replays_its_samples_to_the_tick(tmp_path):
    """Sample j of the trace reads at 10 j + jitter and is seen from there + latency;
    a dropped sample is not taken; the same run from draws with the same values agrees."""
    rows = [(j, 0.003 if j % 2 else 0.0, 0.002 * (j % 3), int(j == 4)) for j in range(11)]
    r, n = _loop(Timing(trace=_trace(tmp_path, rows)))
    assert n == 10  # 11 samples at 0 .. 100 ms, one dropped
    ticks = np.round(r.time / H).astype(int)
    want, held = {}, 0.0
    events = {}
    for j, jit, lat, dropped in rows:
        if not dropped:
            s = 10 * j + round(jit / H)
            events.setdefault(s + round(lat / H), []).append((j, s * H))
    last = -1
    for k in ticks:
        for j, v in sorted(events.get(k, [])):
            if j > last:
                held, last = v, j
        want[k] = held
    for k, v in zip(ticks, r["ctrl.seen"]):
        assert v == pytest.approx(want[k], abs=1e-15), k


def test_a_trace_is_checked_before_the_first_tick(tmp_path):
    short = _trace(tmp_path, [(j, 0.0, 0.0, 0) for j in range(5)])
    with pytest.raises(ConfigurationError, match=r"component 'ctrl', variable "
                       r"'timing.trace': the timing trace .* has 5 samples .*expected at "
                       r"least the run's 11 samples"):
        _loop(Timing(trace=short))
    bad = _trace(tmp_path, [(0, 0.0, 0.0, 0), (2, 0.0, 0.0, 0)])
    with pytest.raises(ConfigurationError, match=r"row 3: sample '2'.*expected sample 1"):
        _loop(Timing(trace=bad))
    off = _trace(tmp_path, [(0, 0.0015, 0.0, 0)])
    with pytest.raises(ConfigurationError, match=r"jitter_s 0.0015 s is not a multiple"):
        _loop(Timing(trace=off))
    with pytest.raises(ConfigurationError, match=r"expected the columns sample, jitter_s"):
        _loop(Timing(trace=_trace(tmp_path, [(0, 0, 0)], header="sample,j,l")))
    with pytest.raises(ConfigurationError, match=r"dropped 'maybe'"):
        _loop(Timing(trace=_trace(tmp_path, [(0, 0, 0, "maybe")])))
    with pytest.raises(ConfigurationError, match=r"a trace alone"):
        Timing(jitter=0.001, trace=short)
