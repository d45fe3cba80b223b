"""Rentsch §4.6 identification of the plant gain from closed-loop data."""

import pytest

from cosim.core.errors import ConfigurationError
from cosim.studies.identify import identify


@pytest.mark.parametrize("axis,sign", [("u", 1.0), ("v", -1.0)])
def test_zoh_double_integrator_gives_the_gain_exactly(tmp_path, axis, sign):
    """On the plant eq 4.35 describes exactly (ZOH input, double integrator) the
    regression must return -c g (v) or +c g (u) to rounding."""
    s = identify(plant="linear-di", servo=False, axis=axis, out_dir=str(tmp_path))
    assert s["theory"] == pytest.approx(sign * 5 / 7 * 9.81, rel=1e-12)
    assert s["gain"] == pytest.approx(s["theory"], rel=1e-10)


def test_full_model_through_the_servo_is_close(tmp_path):
    s = identify(plant="full", axis="v", out_dir=str(tmp_path))
    assert abs(s["rel_error"]) < 0.03
    assert abs(s["gain"] - s["theory"]) < 3 * s["gain_std"] + 0.05
    assert (tmp_path / "identify.png").exists()


def test_identify_refuses_a_force_driven_scenario():
    with pytest.raises(ConfigurationError, match="scenario 'ker-test1'"):
        identify("ker-test1")
