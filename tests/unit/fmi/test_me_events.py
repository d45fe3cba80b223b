"""Model Exchange events the Reference-FMUs do not show, on a small FMU of our own
(tests/fault_fmus/events.c): a time event between ticks and one exactly at a tick, a
state event, an FMU that chatters, one that ends the run at initialisation."""

import itertools

import pytest

import cosim
from cosim.core.errors import SimulationError
from cosim.fmi.model_exchange import EVENT_TOL
from fault_fmus.builder import compile_events, events_fmu

H = 0.01


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_events(tmp_path_factory.mktemp("events"))


@pytest.fixture
def make(lib, tmp_path):
    count = itertools.count()

    def factory(mode=None):
        return events_fmu(tmp_path / f"events{next(count)}.fmu", lib, mode)
    return factory


def _run(path, stop=0.1):
    m = cosim.Master(h=H)
    m.add(cosim.fmu(path, name="ev", isolate=False))
    return m.run(stop)


@pytest.mark.parametrize("at", [0.0125, 0.05])
def test_a_time_event_is_met_exactly_between_ticks_and_at_a_tick(make, at):
    r = _run(make(f"time {at!r}"))
    assert r.events == [("ev", at, "time")]
    # the counter changes at the event: from the tick at (or after) it on
    k = round(at / H) if abs(at / H - round(at / H)) < 1e-9 else int(at / H) + 1
    assert list(r["ev.count"][:k]) == [0.0] * k
    assert set(r["ev.count"][k:]) == {1.0}
    assert r["ev.x"][-1] == pytest.approx(0.1, abs=1e-12)


def test_a_state_event_is_found_once_past_its_crossing(make):
    r = _run(make("state 0.0333"))
    (comp, t, kind), = r.events
    assert kind == "state" and 0.0333 <= t <= 0.0333 + EVENT_TOL
    assert r["ev.count"][-1] == 1.0


def test_an_fmu_that_chatters_ends_the_run_with_one_line_naming_it(make):
    path = make("chatter 0.02")
    with pytest.raises(SimulationError, match=r"component 'ev', t=0\.020 s: \S*events\d\.fmu: "
                       r"events chatter, state event [0-9.e-]+ s after the last one \(expected "
                       r"events at least 1e-12 s apart\)") as e:
        _run(path)
    assert e.value.exit_code == 1 and "\n" not in str(e.value)
    assert len(e.value.result) == 3      # the rows up to 0.02 s are kept


def test_an_fmu_that_ends_the_run_at_initialisation_has_failed(make):
    with pytest.raises(SimulationError, match=r"the FMU ended the simulation at "
                       r"initialisation") as e:
        _run(make("end_init 0"))
    assert e.value.exit_code == 1


def test_an_isolated_fmus_events_come_back_from_its_process(make):
    m = cosim.Master(h=H)
    m.add(cosim.fmu(make("time 0.0125"), name="ev", isolate=True))
    r = m.run(0.05)
    assert r.events == [("ev", 0.0125, "time")]
    r = m.run(0.05)                      # a second run: afresh, the same events
    assert r.events == [("ev", 0.0125, "time")]
