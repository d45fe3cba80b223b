"""The execution engine: serial and local-worker runs agree, errors travel back as
themselves, and a call that kills its process is retried once in a fresh child.

(The tests against a real scheduler and its workers are in test_sweep.py, which starts
them once.)"""

import os
import signal

import pytest

from cosim.core.errors import ConfigurationError, SimulationError
from cosim.studies.engine import Engine, Isolator, PlantCrash, resolve_jobs
from cosim.studies.parallel import run_jobs


def _square_or_refuse(x):
    if x == 3:
        raise ConfigurationError("job", "three is refused", variable="x", expected="not 3")
    return x * x


def test_jobs_are_resolved_and_bad_ones_refused():
    assert resolve_jobs(3) == 3
    assert resolve_jobs(0) >= 1           # every core this process may use
    with pytest.raises(ConfigurationError, match="variable 'jobs': jobs=-1"):
        resolve_jobs(-1)
    with pytest.raises(ConfigurationError, match="jobs=1.5"):
        Engine(jobs=1.5)


def test_serial_map_keeps_order_and_raises_the_jobs_error():
    assert run_jobs(_square_or_refuse, [2, -1, 4], progress=False) == [4, 1, 16]
    with pytest.raises(ConfigurationError, match="three is refused"):
        run_jobs(_square_or_refuse, [1, 3], progress=False)
    with Engine() as e:
        assert e.info() == {"kind": "local", "workers": 1, "in_process": True,
                            "threads_per_worker": 1}
        got = {i: (v, err) for i, v, err in e.imap(_square_or_refuse, [1, 3, 5], progress=False)}
    assert got[0] == (1, None) and got[2] == (25, None)
    assert got[1][0] is None and isinstance(got[1][1], ConfigurationError)


def test_local_workers_give_the_serial_results_and_the_errors_as_they_were():
    items = list(range(-7, 3))            # no 3: every job answers
    with Engine(jobs=2) as e:
        assert e.info() == {"kind": "local", "workers": 2, "in_process": False,
                            "threads_per_worker": 1}
        # chunks of three jobs: the order of the results is still that of the jobs
        assert e.map(_square_or_refuse, items, chunksize=3, progress=False) == \
            [x * x for x in items]
        out = sorted(e.imap(_square_or_refuse, [2, 3, 4], chunksize=2, progress=False),
                     key=lambda r: r[0])
    assert [(i, v) for i, v, err in out if err is None] == [(0, 4), (2, 16)]
    err = out[1][2]
    # a CosimError does not survive pickle by itself; it is rebuilt with its fields
    assert type(err) is ConfigurationError
    assert (err.component, err.variable, err.expected) == ("job", "x", "not 3")
    assert str(err) == "component 'job', variable 'x': three is refused (expected not 3)"


def test_close_later_stops_the_workers_behind_the_caller_and_join_waits_for_it():
    import psutil
    with Engine(jobs=2, close_later=True) as e:
        pids = list(e.client.run(os.getpid).values())
        assert e.map(abs, [-1, 2], progress=False) == [1, 2]
    # the block is left at once; the close runs on and join() ends it
    assert e._closing is not None
    e.join()
    assert e.client is None and e.cluster is None
    assert len(pids) == 2 and not any(psutil.pid_exists(p) for p in pids)
    # an error in the block closes before it propagates, as without close_later
    with pytest.raises(ValueError, match="inside"):
        with Engine(jobs=2, close_later=True) as e2:
            raise ValueError("inside the block")
    assert e2.client is None and e2._closing is None


def _counting(path, crash_times):
    """Append a line to ``path``; kill this process on the first ``crash_times`` calls."""
    with open(path, "a") as fh:
        fh.write("x\n")
    with open(path) as fh:
        n = len(fh.readlines())
    if n <= crash_times:
        os.kill(os.getpid(), signal.SIGSEGV)
    return os.getpid()


def test_isolated_call_runs_in_a_child_and_returns_its_value(tmp_path):
    iso = Isolator()
    try:
        pid = iso.call(_counting, str(tmp_path / "n"), 0)
        assert pid != os.getpid()
        assert iso.call(_counting, str(tmp_path / "n"), 0) == pid   # the child is kept
        with pytest.raises(ConfigurationError, match="three is refused"):
            iso.call(_square_or_refuse, 3)
        assert iso.call(_square_or_refuse, 5) == 25
    finally:
        iso.close()


def test_a_crash_is_retried_once_in_a_fresh_child(tmp_path):
    iso = Isolator()
    try:
        # crashes once: the retry answers
        first = iso.call(_counting, str(tmp_path / "once"), 1)
        assert (tmp_path / "once").read_text().count("x") == 2
        assert first != os.getpid()
        # crashes every time: two tries, then PlantCrash (a SimulationError: exit status 1)
        with pytest.raises(PlantCrash, match=r"died on 2 tries: killed by SIGSEGV") as info:
            iso.call(_counting, str(tmp_path / "always"), 99)
        assert isinstance(info.value, SimulationError)
        assert (tmp_path / "always").read_text().count("x") == 2
        # and the next call gets a working child again
        assert iso.call(_square_or_refuse, 4) == 16
    finally:
        iso.close()


def test_what_a_plant_prints_does_not_corrupt_the_answer():
    iso = Isolator()
    try:
        # C code writes to file descriptor 1; in the child that is stderr, not the answers
        chatter = b"\x00\x01 plant chatter\n"
        assert iso.call(os.write, 1, chatter) == len(chatter)
        assert iso.call(_square_or_refuse, 6) == 36
    finally:
        iso.close()


def test_a_job_that_kills_its_local_worker_is_an_error_after_one_retry(tmp_path):
    tries = tmp_path / "tries"

    def killing(x):          # sent by value: a local function is pickled whole
        if x == 1:
            with open(tries, "a") as fh:
                fh.write("x")
            os._exit(3)
        return -x

    with Engine(jobs=2) as e:
        out = sorted(e.imap(killing, [0, 1, 2], progress=False), key=lambda r: r[0])
    assert [(i, v) for i, v, err in out if err is None] == [(0, 0), (2, -2)]
    assert out[1][1] is None and "KilledWorker" in type(out[1][2]).__name__
    assert tries.read_text() == "xx"          # the first try and one retry


def _double(x):
    return 2 * x


@pytest.mark.parametrize("jobs", [1, 2])
def test_stream_starts_the_jobs_that_finished_ones_lead_to(jobs):
    """Each finished first job leads to a second one, started once it is there (after
    its parent, in the order of the stream); one worker takes the dearest waiting job
    first."""
    def more(item, value):
        return [value + 100] if item < 100 else []
    with Engine(jobs=jobs) as engine:
        order = list(engine.stream(_double, [1, 2, 3], more, progress=False))
    assert dict(order) == {1: 2, 2: 4, 3: 6, 102: 204, 104: 208, 106: 212}
    items = [item for item, _ in order]
    for parent, child in ((1, 102), (2, 104), (3, 106)):
        assert items.index(parent) < items.index(child)
    with Engine(jobs=1) as engine:   # cost -x: the smallest waiting item first
        order = [item for item, _ in engine.stream(_double, [3, 1, 2], more,
                                                   cost=lambda x: -x, progress=False)]
    assert order == [1, 2, 3, 102, 104, 106]
