"""Couplings as objects: chosen by name or given as an instance, a new one as a class,
and a run's state kept off the system."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.blocks.sources import FunctionBlock
from cosim.core.coupling import COUPLINGS, Coupling, Feedthrough, Jacobi
from cosim.core.errors import ConfigurationError
from cosim.core.master import Master
from cosim.core.protocols import Manipulator, Observer
from cosim.core.observers import Recorder
from cosim.core.manipulation import Schedule


def _chain(coupling="feedthrough"):
    """A ramp through two feedthrough gains into an integrator (a plant): the
    feedthrough coupling passes the ramp within the tick, jacobi a step later per
    component."""
    m = Master(h=0.001, coupling=coupling)
    m.add(FunctionBlock("ramp", lambda t, u: {"y": t}, [], ["y"]))
    m.add(FunctionBlock("g1", lambda t, u: {"y": 2.0 * u["u"]}, ["u"], ["y"]))
    m.add(FunctionBlock("g2", lambda t, u: {"y": 3.0 * u["u"]}, ["u"], ["y"]))
    m.connect("ramp.y", "g1.u")
    m.connect("g1.y", "g2.u")
    return m


def test_a_coupling_by_name_or_object_gives_the_same_bits():
    for name, cls in COUPLINGS.items():
        a = _chain(name).run(0.05)
        b = _chain(cls()).run(0.05)
        assert _chain(name).coupling.name == name
        for s in a.signals:
            assert np.array_equal(a[s], b[s]), (name, s)


def test_feedthrough_passes_within_the_tick_and_jacobi_one_step_later_per_component():
    ft = _chain("feedthrough").run(0.01)
    jc = _chain("jacobi").run(0.01)
    t = ft.time
    assert np.allclose(ft["g2.y"], 6.0 * t, rtol=0, atol=1e-15)
    # jacobi: g1 sees the ramp of the step before, g2 g1's of the step before
    assert np.allclose(jc["g1.y"][1:], 2.0 * t[:-1], rtol=0, atol=1e-15)
    assert np.allclose(jc["g2.y"][2:], 6.0 * t[:-2], rtol=0, atol=1e-15)


def test_a_new_coupling_is_a_new_class():
    class Reversed(Feedthrough):
        """Steps the feedthrough components in the reverse of their order: a value
        then passes a tick later per component (a coupling of one's own)."""
        name = "reversed"

        def order(self, components, connections):
            return list(reversed(super().order(components, connections)))

    r = _chain(Reversed()).run(0.01)
    t = r.time
    assert isinstance(_chain(Reversed()).coupling, Coupling)
    # the ramp is stepped last: g1 reads its value of the tick before, g2 g1's
    assert np.allclose(r["g1.y"][1:], 2.0 * t[:-1], rtol=0, atol=1e-15)
    assert np.allclose(r["g2.y"][2:], 6.0 * t[:-2], rtol=0, atol=1e-15)
    assert r["g2.y"][1] == 0.0


def test_an_unknown_coupling_is_refused_by_name():
    with pytest.raises(ConfigurationError, match=r"component 'master', variable 'coupling': coupling 'gauss-seidel' is "
                       r"unknown.*'feedthrough' or 'jacobi' or 'implicit' or 'strong' or a Coupling"):
        Master(coupling="gauss-seidel")
    with pytest.raises(TypeError):
        Coupling()  # the protocol is abstract


def test_the_system_holds_no_run_state():
    m = _chain()
    before = set(vars(m))
    seen = []

    class Spy:
        def start(self, run, n_end):
            seen.append(run)

        def observe(self, tick):
            pass

        def finish(self, tick):
            pass

    m.observe(Spy())
    m.run(0.01)
    m.run(0.02, start_time=0.01)
    assert set(vars(m)) == before
    assert seen[0] is not seen[1] and seen[0].system is m
    assert seen[0].tick == 10 and seen[1].tick == 10 and seen[1].t0 == 0.01
    assert isinstance(Spy(), Observer) and isinstance(Recorder(["ramp.y"]), Observer)
    assert isinstance(Schedule([], m), Manipulator)


def test_jacobi_restores_the_declared_flags_after_a_run():
    m = _chain(Jacobi())
    flags = {n: c.feedthrough for n, c in m.components.items()}
    m.run(0.01)
    assert {n: c.feedthrough for n, c in m.components.items()} == flags
    assert all(flags.values())


def test_jacobi_reckons_time_in_integer_nanoseconds_as_libcosim():
    from cosim.core.ticks import NanosecondClock
    c = NanosecondClock(1e-4)
    assert (c.h_ns, c.t0_ns) == (100000, 0)
    t, dt = c(3, 1)
    assert t == 300000 / 1e9 and dt == 400000 / 1e9 - 300000 / 1e9
    # not the float arithmetic of the feedthrough coupling: they part at some tick
    ks = range(1, 20001)
    assert any(c(k, 1)[0] != k * 1e-4 for k in ks)
    assert any(c(k, 1)[1] != 1e-4 for k in ks)
    s = NanosecondClock(1e-3, t0=0.5)
    assert s(0, 2) == (0.5, 0.502 - 0.5)
    # the run gives its components the coupling's clock and takes it back after
    seen = []
    m = _chain("jacobi")
    m.components["g1"].do_step = lambda tick, n, c=m.components["g1"]: seen.append(c.clock)
    m.run(0.002)
    assert isinstance(seen[0], NanosecondClock) and m.components["g1"].clock is None
    seen.clear()
    m.coupling = "feedthrough"
    m.run(0.002)
    assert seen[0] is None
