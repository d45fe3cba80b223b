"""One writer for every study (cosim.core.artifacts): strict JSON, provenance, outcomes
that write themselves."""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

from cosim.core import artifacts
from cosim.core.artifacts import Artifacts, Outcome


def _strict_load(path):
    def refuse(name):
        raise AssertionError(f"{path} holds {name}, which JSON has not")
    with open(path) as fh:
        return json.load(fh, parse_constant=refuse)


def test_strict_json_has_no_nan_nor_infinity():
    obj = {"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": np.float64(2.5),
           "d": np.array([1.0, np.nan]), "e": 1 + 2j, "f": (1, 2), 3: np.int64(7),
           "g": np.bool_(True), "h": None, "i": "x"}
    text = artifacts.dumps(obj)
    back = json.loads(text, parse_constant=lambda name: pytest.fail(name))
    assert back == {"a": None, "b": [None, None, 1.5], "c": 2.5, "d": [1.0, None],
                    "e": [1.0, 2.0], "f": [1, 2], "3": 7, "g": True, "h": None, "i": "x"}
    with pytest.raises(TypeError):
        artifacts.dumps({"x": object()})  # refused, not written half


def test_a_summary_carries_its_provenance(tmp_path):
    fmu = tmp_path / "m.fmu"
    fmu.write_bytes(b"not really an FMU, but a file with a hash")
    art = Artifacts(tmp_path / "out")
    path = art.summary({"x": math.nan}, seeds=[3], coupling="jacobi", fmus={"p": str(fmu)})
    s = _strict_load(path)
    assert s["x"] is None
    prov = s["provenance"]
    assert prov["seeds"] == [3] and prov["coupling"] == "jacobi"
    assert prov["fmus"]["p"]["sha256"] == hashlib.sha256(fmu.read_bytes()).hexdigest()
    assert prov["versions"]["numpy"] == np.__version__
    assert set(prov) >= {"commit", "dirty", "versions"}
    assert art.written == [path]


def test_an_outcome_is_its_summary_and_writes_its_files(tmp_path):
    rows = [{"a": 1, "b": 2.5}, {"a": 2, "b": math.nan}]
    o = Outcome({"n": 2}, [lambda art: art.table("t.csv", rows)], seeds=[0])
    assert o["n"] == 2 and dict(o) == {"n": 2}
    paths = o.write(tmp_path)
    assert [p.rsplit("/", 1)[1] for p in paths] == ["t.csv", "summary.json"]
    assert (tmp_path / "t.csv").read_text().splitlines() == ["a,b", "1,2.5", "2,nan"]
    assert _strict_load(tmp_path / "summary.json")["provenance"]["seeds"] == [0]


def test_every_study_writes_strict_json_with_provenance(tmp_path):
    from cosim.studies.run import run_named
    s = run_named("lqr-step", None, plant="linear", seed=4, plot=False,
                  stop_time=0.5)
    assert not list(tmp_path.iterdir())  # nothing written until asked
    paths = s.write(tmp_path)
    assert {p.rsplit("/", 1)[1] for p in paths} == {"trajectory.csv", "summary.json"}
    summary = _strict_load(tmp_path / "summary.json")
    assert summary["provenance"]["seeds"] == [4]
    assert summary["provenance"]["coupling"] == "feedthrough"
    assert summary["scenario"] == "lqr-step" and summary["status"] == s["status"]
    assert len(s.data) == 501  # the record: 0 .. 0.5 s every 1 ms
