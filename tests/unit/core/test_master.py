"""Sample-time semantics of the master, to the millisecond, and its refusals."""

import math

import numpy as np
import pytest

from cosim.core.component import Component
from cosim.blocks.sources import Constant
from cosim.plants.analytic import ModelPlant
from cosim.core.connection import GaussianNoise, Quantize
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.core.master import Master
from cosim.models import Ball, RentschFull
from cosim.core.observers import Recorder


class Counter(Component):
    """A discrete controller whose output is the number of samples it has taken and
    which remembers what it saw at each sample."""

    feedthrough = True
    inputs = ("seen",)
    outputs = ("count",)

    def __init__(self, name="ctrl"):
        self.name = name
        self.count = 0
        self.samples = []  # (tick, input seen)
        self.w = [0.0]

    def setup(self, h):  # the protocol: every run starts afresh
        self.h = h
        self.count = 0
        self.samples = []

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        self.count += 1
        self.samples.append((tick, self.w[0]))

    def get_outputs(self):
        return [float(self.count)]


class Clock(Component):
    """A plant whose output is its own time (the time at the end of its last step) and
    which logs the input it was given at every step."""

    feedthrough = False
    inputs = ("cmd",)
    outputs = ("time",)

    def __init__(self, name="plant"):
        self.name = name
        self.t = 0.0
        self.log = []
        self.w = [0.0]

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        self.log.append((tick, self.w[0]))
        self.t = (tick + n) * self.h

    def get_outputs(self):
        return [self.t]


def _loop(period=0.2, delay=0.07, stop=1.0):
    m = Master(h=1e-3)
    ctrl = m.add(Counter(), period=period)
    plant = m.add(Clock())
    m.connect("plant.time", "ctrl.seen")
    m.connect("ctrl.count", "plant.cmd", delay=delay)
    m.run(stop)
    return ctrl, plant


def test_delayed_output_reaches_plant_exactly_at_sample_plus_delay():
    ctrl, plant = _loop(0.2, 0.07, 1.0)
    changes = [tick for (tick, v), (_, prev) in zip(plant.log[1:], plant.log[:-1]) if v != prev]
    assert changes == [200 * k + 70 for k in range(5)]
    # the value that arrives at k*0.2 + 0.07 is the one computed at k*0.2
    arrived = {tick: v for tick, v in plant.log}
    for k in range(5):
        assert arrived[200 * k + 70] == k + 1
        assert arrived[200 * k + 69] == k


def test_controller_sees_plant_state_at_its_sample_time():
    ctrl, _ = _loop(0.25, 0.0, 1.0)
    assert [t for t, _ in ctrl.samples] == [0, 250, 500, 750, 1000]
    assert [seen for _, seen in ctrl.samples] == [0.0, 0.25, 0.5, 0.75, 1.0]


def test_zero_delay_output_applies_from_the_sample_tick():
    _, plant = _loop(0.01, 0.0, 0.05)
    changes = [tick for (tick, v), (_, prev) in zip(plant.log[1:], plant.log[:-1]) if v != prev]
    assert changes == [10, 20, 30, 40]
    assert plant.log[0] == (0, 1.0)


def test_time_is_ticks_times_h_without_accumulation():
    m = Master(h=1e-3)
    m.add(Clock())
    rec = Recorder(["plant.time"])
    m.observe(rec)
    m.run(10.0)
    assert rec.rows == 10001
    assert rec.time[-1] == 10.0
    assert np.array_equal(rec.column("plant.time"), rec.ticks[: rec.rows] * 1e-3)


def test_period_not_multiple_of_base_step_is_refused():
    m = Master(h=1e-3)
    with pytest.raises(ConfigurationError,
                       match=r"component 'ctrl', variable 'period': period 0.0105 s is not a "
                             r"multiple of the base step \(expected a positive integer "
                             r"multiple of 0.001 s\)"):
        m.add(Counter(), period=0.0105)


def test_negative_delay_is_refused():
    m = Master(h=1e-3)
    m.add(Counter(), period=0.2)
    m.add(Clock())
    with pytest.raises(ConfigurationError,
                       match=r"component 'plant', variable 'delay of plant.cmd': delay of "
                             r"plant.cmd -0.01 s is refused"):
        m.connect("ctrl.count", "plant.cmd", delay=-0.01)


def test_fractional_delay_is_refused():
    m = Master(h=1e-3)
    m.add(Counter(), period=0.2)
    m.add(Clock())
    with pytest.raises(ConfigurationError, match=r"0.0705 s is not a multiple of the base step"):
        m.connect("ctrl.count", "plant.cmd", delay=0.0705)


def test_unknown_signal_is_refused_with_the_names_that_exist():
    m = Master(h=1e-3)
    m.add(Counter(), period=0.2)
    m.add(Clock())
    with pytest.raises(ConfigurationError,
                       match=r"component 'plant', variable 'cmdd': no such input "
                             r"\(expected one of: cmd\)"):
        m.connect("ctrl.count", "plant.cmdd")
    with pytest.raises(ConfigurationError, match=r"unknown signal 'servo.alpha'"):
        m.connect("servo.alpha", "plant.cmd")


def test_algebraic_loop_is_refused():
    m = Master()
    m.add(Counter("a"))
    m.add(Counter("b"))
    m.connect("a.count", "b.seen")
    m.connect("b.count", "a.seen")
    with pytest.raises(ConfigurationError, match="algebraic loop"):
        m.run(0.01)


class NaNPlant(Clock):
    def do_step(self, tick, n):
        super().do_step(tick, n)
        if tick == 41:
            self.t = math.nan


def test_nan_output_fails_the_run_and_keeps_the_record():
    m = Master()
    m.add(NaNPlant())
    rec = Recorder(["plant.time"])
    m.observe(rec)
    with pytest.raises(SimulationError,
                       match=r"component 'plant', variable 'time', t=0.042 s: output is not "
                             r"finite \(expected a finite value\)"):
        m.run(1.0)
    assert rec.rows == 42 and rec.time[-1] == 0.041


def _noisy_run(seed):
    m = Master(seed=seed)
    m.add(Constant("src", {"x": 0.25}))
    m.add(Clock())
    m.connect("src.x", "plant.cmd", modifiers=[GaussianNoise(0.002), Quantize(1e-4)])
    rec = Recorder(["plant.cmd"])
    m.observe(rec)
    m.run(0.5)
    return rec.column("plant.cmd").copy()


def test_seeded_noise_is_bit_identical_and_seed_dependent():
    a, b, c = _noisy_run(3), _noisy_run(3), _noisy_run(4)
    assert a.tobytes() == b.tobytes()
    assert not np.array_equal(a, c)
    assert abs(np.std(a) - 0.002) < 0.0003          # 501 samples of sigma 2 mm
    assert np.allclose(np.round(a / 1e-4) * 1e-4, a, atol=1e-15, rtol=0)


def test_ball_at_rest_on_level_plate_stays_at_rest_in_the_master():
    m = Master()
    m.add(Constant("plate", {n: 0.0 for n in RentschFull.inputs}))
    p = m.add(ModelPlant(RentschFull(Ball())))
    for n in p.inputs:
        m.connect(f"plate.{n}", f"plant.{n}")
    m.run(2.0)
    assert p.x == [0.0] * 5


# --- the library's run contract: fresh runs, default record, publication timing ------

class SlowPlant(Component):
    """No feedthrough, stepped every p ticks: its output after the step from t_k is the
    tick it computed for, k + n (so a reader sees exactly when it was published)."""

    feedthrough = False
    inputs = ()
    outputs = ("done_at",)

    def __init__(self, name="slow"):
        self.name = name

    def setup(self, h):
        self.h = h
        self._y = [0.0]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        self._y = [float(tick + n)]

    def get_outputs(self):
        return self._y


def test_plant_with_a_long_period_publishes_at_the_end_of_its_step():
    # docs/semantics.md: a component without feedthrough and a period of p ticks
    # publishes what its step from t_k computed at t_{k+p}, not from the next tick on
    m = Master(h=1e-3)
    m.add(SlowPlant(), period=0.01)
    ctrl = m.add(Counter(), period=0.001)
    m.connect("slow.done_at", "ctrl.seen")
    r = m.run(0.05, record=["slow.done_at"])
    seen = dict(ctrl.samples)
    for k in range(0, 51):
        # at tick k the last published step is the one that ended at or before k
        assert seen[k] == 10 * (k // 10), k
        assert r["slow.done_at"][k] == 10 * (k // 10)


def _noisy_loop(seed=3):
    from cosim.blocks.servo import PlateServo
    m = Master(h=1e-3, seed=seed)
    plant = m.add(ModelPlant(RentschFull(Ball()), initial={"u0": 0.05}))
    servo = m.add(PlateServo())
    ctrl = m.add(Counter(), period=0.01)
    m.connect("plant.u", "ctrl.seen", modifiers=[GaussianNoise(1e-3)])
    m.connect("ctrl.count", "servo.beta_cmd")
    for s in plant.inputs:
        m.connect(f"servo.{s}", f"plant.{s}")
    return m


def test_a_second_run_starts_afresh_and_gives_the_same_bits():
    m = _noisy_loop()
    a = m.run(0.3)
    b = m.run(0.3)
    assert a.signals == b.signals and len(a.signals) > 10
    for s in a.signals:
        assert np.array_equal(a[s], b[s]), s
    assert a["plant.u"][0] == 0.05 and b["plant.u"][0] == 0.05
    # and the same system built anew gives them too, while another seed does not
    c = _noisy_loop().run(0.3)
    for s in a.signals:
        assert np.array_equal(a[s], c[s]), s
    d = _noisy_loop(seed=4).run(0.3, record=["ctrl.seen"])
    e = _noisy_loop(seed=3).run(0.3, record=["ctrl.seen"])
    assert not np.array_equal(d["ctrl.seen"], e["ctrl.seen"])


def test_run_records_every_output_by_default_and_narrows_and_decimates():
    m = _noisy_loop()
    r = m.run(0.1)
    expected = [f"{c.name}.{o}" for c in m.components.values() for o in c.outputs]
    assert r.signals == expected
    assert np.array_equal(r.time, np.arange(101) * 1e-3)
    r2 = m.run(0.1, record={"u": "plant.u", "cmd": "servo.beta_cmd"}, every=10)
    assert r2.signals == ["u", "cmd"]
    assert np.array_equal(r2.ticks, np.arange(0, 101, 10))
    assert np.array_equal(r2["u"], r["plant.u"][::10])
    with pytest.raises(ConfigurationError, match="variable 'every'.*positive integer"):
        m.run(0.1, every=0)


def test_errors_at_set_up_carry_the_result():
    class Refuses(SlowPlant):
        def setup(self, h):
            raise ConfigurationError(self.name, "instantiation refused", variable="x")

    class Breaks(SlowPlant):
        def setup(self, h):
            raise OSError("library not found")

    for cls, kind, text in ((Refuses, ConfigurationError, "instantiation refused"),
                            (Breaks, SimulationError, "component 'slow'.*set-up failed.*"
                                                      "library not found")):
        m = Master()
        m.add(cls())
        with pytest.raises(kind, match=text) as info:
            m.run(0.01)
        assert info.value.result.status == "failed" and len(info.value.result) == 0


def test_a_long_record_streams_to_disk_and_reads_back_the_same_bits(tmp_path, monkeypatch):
    """Above Recorder.SPOOL_BYTES the rows go to a file in chunks and come back
    memory-mapped: the same values as an in-memory record, the file gone afterwards."""
    import os
    import tempfile
    from cosim.blocks.sources import Signal
    spool_dir = tmp_path / "spool"
    spool_dir.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(spool_dir))
    m = Master()
    m.add(Signal("s", {"y": lambda t: math.sin(3.0 * t), "z": lambda t: t * t}))
    spooled = Recorder(["s.y", "s.z"], spool=True)
    spooled.CHUNK = 1000                   # several chunks and a partial one
    memory = Recorder(["s.y", "s.z"], spool=False)
    m.observe(spooled)
    m.observe(memory)
    m.run(12.345, record=False)
    assert isinstance(spooled.data, np.memmap) and not isinstance(memory.data, np.memmap)
    assert spooled.rows == memory.rows == 12346
    assert np.array_equal(spooled.ticks, memory.ticks[: memory.rows])
    assert spooled.data.tobytes() == memory.data[: memory.rows].tobytes()
    assert os.listdir(spool_dir) == []     # nothing left behind
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    spooled.result().to_csv(str(a), block=777)
    memory.result().to_csv(str(b))
    assert a.read_bytes() == b.read_bytes()


def test_a_run_from_a_start_time_counts_its_ticks_from_there(tmp_path):
    """start_time: every component's time is t0 + k h (a source samples there), the
    record's times too, written to the microsecond; the run length is what counts for
    the tick grid."""
    from cosim.blocks.sources import Signal
    from cosim.core.errors import ConfigurationError
    from cosim.core.master import Master
    m = Master(h=0.01)
    m.add(Signal("clock", {"t": lambda t: t}))
    r = m.run(2.5, start_time=2.0)
    assert len(r) == 51 and r.time[0] == 2.0 and r.time[-1] == pytest.approx(2.5)
    assert np.array_equal(r["clock.t"], 2.0 + np.arange(51) * 0.01)
    r.to_csv(tmp_path / "r.csv")
    rows = (tmp_path / "r.csv").read_text().splitlines()
    assert rows[1] == "2.000000,2" and rows[-1].startswith("2.500000,2.5")
    with pytest.raises(ConfigurationError, match=r"start time -1\.0 is refused \(expected a "
                       r"non-negative time in s\)"):
        m.run(1.0, start_time=-1.0)
    with pytest.raises(ConfigurationError, match=r"run length .* is not a multiple of the "
                       r"base step"):
        m.run(2.505, start_time=2.0)
    # without a start time the stop time is what is refused, by that name
    with pytest.raises(ConfigurationError, match=r"variable 'stop time': stop time 'abc' "
                       r"is not a number \(expected seconds\)"):
        m.run("abc")


def test_the_record_is_what_the_tables_hold_at_every_tick():
    """The recorder copies each component's published list once a tick and reads an
    input fed by a plain connection from its source: every recorded value is the one the
    master's tables hold at that tick, read value by value (outputs; inputs through a
    plain, a delayed and a modified connection; a component sampled every 10 ticks),
    over several chunks and a partial one."""
    from cosim.blocks.sources import Signal

    class Tables:
        """An observer that reads the recorded signals one by one, every tick."""

        def __init__(self, signals):
            self.signals, self.rows = signals, []

        def start(self, master, n_end):
            self.get = []
            for sig in self.signals:
                c, _, p = sig.partition(".")
                comp = master.components[c]
                self.get.append((master.output_values, c, comp.outputs.index(p))
                                if p in comp.outputs else
                                (master.input_values, c, comp.inputs.index(p)))

        def observe(self, tick):
            self.rows.append([t[c][i] for t, c, i in self.get])

        def finish(self, tick):
            pass

    m = Master(h=1e-3)
    m.add(Signal("s", {"y": lambda t: math.sin(3.0 * t), "z": lambda t: t * t}))
    m.add(Signal("slow", {"y": lambda t: math.cos(t)}), period=10)
    m.add(ModelPlant(RentschFull(Ball()), name="plant", initial={"u0": 0.01}))
    m.connect("s.y", "plant.alpha")                          # plain
    m.connect("s.z", "plant.beta", delay=3e-3)               # delayed by 3 ticks
    m.connect("slow.y", "plant.alpha_ddot", modifiers=[Quantize(0.01)])
    signals = ["plant.u", "plant.F_n", "s.y", "slow.y", "plant.alpha", "plant.beta",
               "plant.alpha_ddot", "plant.v_dot", "s.z"]
    rec, ref = Recorder(signals), Tables(signals)
    rec.CHUNK = 700
    m.observe(rec)
    m.observe(ref)
    m.run(2.345, record=False)
    expected = np.array(ref.rows)
    assert rec.rows == len(expected) == 2346
    assert rec.data[: rec.rows].tobytes() == expected.tobytes()
    # the inputs are the ones delivered: the delayed beta lags z, alpha_ddot is quantised
    z, beta = rec.column("s.z"), rec.column("plant.beta")
    assert np.array_equal(beta[10:], z[7:-3])
    assert np.allclose(rec.column("plant.alpha_ddot") / 0.01,
                       np.round(rec.column("plant.alpha_ddot") / 0.01))


def test_a_plant_names_the_run_s_time_from_a_start_time():
    """From start_time t0 a ball that leaves the plate is named at t0 + k h, the time on
    the run's clock, as the record's rows are (the plants reckon from 0 themselves)."""
    from cosim.models.plate import BallOffPlate
    res = {}
    for t0 in (0.0, 2.0):
        m = Master(h=1e-3)
        m.add(Constant("tilt", {"beta": 0.1}))
        m.add(ModelPlant(RentschFull(Ball(), half_sizes=(0.05, 0.05)), name="plant"))
        m.connect("tilt.beta", "plant.beta")
        with pytest.raises(BallOffPlate) as info:
            m.run(t0 + 2.0, start_time=t0)
        res[t0] = info.value
        assert res[t0].result.time[0] == t0
    assert res[2.0].variable == res[0.0].variable == "u"
    assert res[2.0].time == pytest.approx(2.0 + res[0.0].time, abs=1e-12)
    assert 0.1 < res[0.0].time < 1.0
