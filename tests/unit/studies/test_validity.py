"""validity-map: the deviations scale with the tilt amplitude as the physics says."""

import csv
import json
import math

import pytest

from cosim.core.errors import ConfigurationError
from cosim.studies.validity import validity_map


def test_deviation_orders_in_the_amplitude(tmp_path):
    a = [math.radians(0.25), math.radians(0.5)]
    validity_map(a, [0.5], [0.0, 0.2], models=("reduced", "linear"), horizon=2.0,
                 out_dir=str(tmp_path), progress=False, jobs=2)
    rows = list(csv.DictReader(open(tmp_path / "validity.csv")))
    dev = {(r["model"], float(r["amplitude_rad"]), float(r["distance_m"])): float(r["max_dev_m"])
           for r in rows}
    ratio = {(m, d): dev[(m, a[1], d)] / dev[(m, a[0], d)]
             for m in ("reduced", "linear") for d in (0.0, 0.2)}
    # reduced drops the r*beta'' term, which is linear in the tilt: first order
    assert ratio[("reduced", 0.0)] == pytest.approx(2.0, rel=0.02)
    # the linearised full model keeps every first-order term; off the pivot the
    # centrifugal term u0*beta'^2 is the leading difference (second order) ...
    assert ratio[("linear", 0.2)] == pytest.approx(4.0, rel=0.05)
    # ... at the pivot u itself is first order, so u*beta'^2 and sin(b) - b are third order
    assert ratio[("linear", 0.0)] == pytest.approx(8.0, rel=0.05)
    assert json.loads((tmp_path / "summary.json").read_text())["points"] == 4
    assert (tmp_path / "linear.png").stat().st_size > 5000


def test_force_driven_model_is_refused():
    with pytest.raises(ConfigurationError, match="model 'ker' cannot be tilted by angles"):
        validity_map([0.01], [0.5], [0.0], models=("ker",), progress=False)


def test_the_contact_boundary_is_where_the_plate_accelerates_away_faster_than_g(tmp_path):
    """A sine tilt beta = A sin(w t) with the ball at the pivot (u = 0): the surface under
    the ball does not move, the normal force is m g cos(beta) - m u beta'' ... > 0, the
    contact holds; at u0 = 0.3 m and 4 Hz the plate's acceleration under the ball,
    u0 A w^2, passes g cos(A) for A above about 3 deg: the contact is lost there (or
    the ball slides before)."""
    amps = [math.radians(0.5), math.radians(4.0)]
    s = validity_map(amps, [4.0], [0.0, 0.3], models=("linear",), horizon=0.5,
                     out_dir=str(tmp_path), progress=False)
    rows = {(round(math.degrees(float(r["amplitude_rad"])), 3), float(r["distance_m"])): r
            for r in csv.DictReader(open(tmp_path / "validity.csv"))}
    w = 2 * math.pi * 4.0
    for (deg, d), r in rows.items():
        away = d * math.radians(deg) * w * w > 9.81 * math.cos(math.radians(deg))
        assert (r["contact_holds"] == "False") == away, (deg, d, r)
    # (it slides first: the friction the rolling ball needs passes mu = 0.4 before the
    # normal force reaches zero)
    assert rows[(4.0, 0.3)]["slip_at_s"] != "" or rows[(4.0, 0.3)]["contact_lost_at_s"] != ""
    assert 0.0 < s["fraction_contact_holds"] < 1.0
