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
