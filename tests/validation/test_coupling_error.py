"""The coupling's own error (compare-models' ``coupling_uncertainty_m``): the 1 ms
co-simulation of lqr-step on the analytic full model converges in the base step h at
the order the report assumes (COUPLING_ORDER = 1: the servo's output held over a tick)
from 2 ms down, and the Richardson estimate from h and 2h is the error of the 1 ms run
against the limit extrapolated from h/4 and h/8."""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.studies import deviation as D

pytestmark = pytest.mark.validation


def test_the_coupling_converges_at_first_order_and_its_estimate_is_its_error():
    raw, runs = {}, {}
    for f in (0.5, 1, 2, 4, 8):  # h / f: 2 ms down to 0.125 ms
        raw[f] = cosim.run_scenario("lqr-step", plant="full", h=1e-3 / f).as_dict()
        step = round(2 * f)  # read at the 2 ms ticks
        runs[f] = {k: np.asarray(v)[::step] for k, v in raw[f].items()}
    assert np.array_equal(runs[8]["time"], runs[0.5]["time"])
    d = {f: float(D.distance(runs[f], runs[2 * f]).max()) for f in (0.5, 1, 2, 4)}
    orders = [np.log2(d[f] / d[2 * f]) for f in (0.5, 1, 2)]
    assert orders == pytest.approx([D.COUPLING_ORDER] * 3, abs=0.03)
    est = D.coupling_uncertainty(raw[1], raw[0.5], [0.0, 5.0])
    # the error of the 1 ms run against the limit: h/8 run plus its own first-order error
    limit = {k: 2 * runs[8][k] - runs[4][k] for k in ("u", "v")}
    err = float(D.distance(runs[1], {**runs[8], **limit}).max())
    assert est == pytest.approx(err, rel=0.03)
    assert 0.0 < est < 1e-3


def test_compare_models_reports_it_for_lqr_step_and_ker_test1_and_uses_it():
    c = cosim.compare_models(["lqr-step", "ker-test1"], models=None, physical=False)
    for s, twin in (("lqr-step", "full"), ("ker-test1", "ker-full")):
        b = c.scenarios[s]
        assert b["coupling_twin"] == twin
        assert 0.0 < b["coupling_uncertainty_m"] < 1e-3, s
        for m, r in b["models"].items():
            if r["resolved"] is None:
                continue
            bar = D.RESOLUTION * ((r["reference_uncertainty_m"] or 0.0)
                                  + r["coupling_uncertainty_m"])
            assert r["resolved"] == (r["max_dev_m"] >= bar), (s, m)
    # lqr-step's full model is within the coupling's own error of the reference
    full = c.scenarios["lqr-step"]["models"]["full"]
    assert full["max_dev_m"] < full["coupling_uncertainty_m"] and not full["resolved"]
