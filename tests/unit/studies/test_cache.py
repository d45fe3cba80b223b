"""compare-models' cache of runs (cosim.studies.cache): the same numbers from the cache
as from the runs, a key that moves with everything a run depends on, failures never
kept, the command line's default and --no-cache."""

from __future__ import annotations

import dataclasses
import json

import pytest

from cosim.cli.main import main
from cosim.studies import cache as C
from cosim.studies.cases import RunJob
from cosim.studies.compare import compare_models

ARGS = dict(scenarios=["lqr-step"], models=["full", "linear"], physical=False)


def test_a_second_comparison_reuses_every_run_and_gives_the_same_numbers(tmp_path):
    first = compare_models(**ARGS, cache=str(tmp_path))
    assert first.cache["reused"] == 0 and first.cache["runs"] >= 3
    again = compare_models(**ARGS, cache=str(tmp_path))
    assert again.cache == {"dir": str(tmp_path), "runs": first.cache["runs"],
                           "reused": first.cache["runs"], "files": 0, "files_reused": 0}
    fresh = compare_models(**ARGS)
    assert fresh.cache is None
    assert json.dumps(again.scenarios) == json.dumps(first.scenarios) \
        == json.dumps(fresh.scenarios)


def test_the_key_moves_with_what_a_run_depends_on(monkeypatch):
    job = RunJob("lqr-step", "full", {"u0": 0.1}, 0)
    key = C.job_key(job)
    assert C.job_key(RunJob("lqr-step", "full", {"u0": 0.1}, 0)) == key
    for other in (RunJob("lqr-step", "full", {"u0": 0.2}, 0),
                  RunJob("lqr-step", "full", {"u0": 0.1}, 1),
                  RunJob("lqr-step", "reduced", {"u0": 0.1}, 0),
                  RunJob("lqr-step", "full", {"u0": 0.1}, 0, h=2e-3),
                  RunJob("lqr-step", "full", {"u0": 0.1}, 0, loops="newton")):
        assert C.job_key(other) != key
    monkeypatch.setattr(C, "code_digest", lambda: "another commit")
    assert C.job_key(job) != key


def test_a_run_s_own_failure_is_kept_refused_input_and_machine_failures_are_not(tmp_path):
    job = C.Cached.of(RunJob("lqr-step", "full", {"u0": 0.95}, 0), str(tmp_path))
    case = job.run()  # from 0.95 m the loop's first move takes the ball off the 1 m plate
    assert "ball left the plate" in case.error and case.exit_code == 1 and not case.cached
    assert job.run().cached and job.run().error == case.error
    refused = C.Cached.of(RunJob("lqr-step", "full", {"ball.m": -1.0}, 0), str(tmp_path / "r"))
    assert refused.run().exit_code == 2 and not (tmp_path / "r").exists()
    died = dataclasses.replace(case, error="the FMU process died with signal SIGSEGV")
    assert not C.kept(died) and C.kept(case)


def test_the_command_caches_by_default_and_no_cache_refuses_it(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE_DIR", str(tmp_path / "cache"))
    args = ["compare-models", "--scenario", "lqr-step", "--models", "full,linear",
            "--no-physical", "--jobs", "1", "--no-progress"]
    for i, extra in enumerate(([], [], ["--no-cache"])):
        out = tmp_path / f"o{i}"
        assert main(args + extra + ["--out", str(out)]) == 0
        s = json.loads((out / "summary.json").read_text())
        if i == 0:
            assert s["cache"]["reused"] == 0 and s["cache"]["dir"] == str(tmp_path / "cache")
            assert s["cache"]["files"] == 1 and s["cache"]["files_reused"] == 0
        elif i == 1:
            assert s["cache"]["reused"] == s["cache"]["runs"]
            assert s["cache"]["files_reused"] == s["cache"]["files"] == 1
        else:
            assert s["cache"] is None
    assert any((tmp_path / "cache").iterdir())
    # the scenario's files copied from the cache are the bytes drawn without it
    for name in ("trajectories/lqr-step.csv", "lqr-step.png"):
        made, copied, fresh = ((tmp_path / f"o{i}" / name).read_bytes() for i in range(3))
        assert made == copied == fresh, name


@pytest.mark.parametrize("env, want", [({"COSIM_CACHE_DIR": "/x/y"}, "/x/y"),
                                       ({"XDG_CACHE_HOME": "/c"}, "/c/ballplate-cosim/runs")])
def test_where_the_cache_lives(monkeypatch, env, want):
    monkeypatch.delenv("COSIM_CACHE_DIR", raising=False)
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    assert C.default_dir() == want
