"""cosim.core.lazy: a module imported where it is first used."""

from __future__ import annotations

import subprocess
import sys

import pytest

from cosim.core.lazy import lazy


def _fresh(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_the_module_loads_at_its_first_attribute_read():
    out = _fresh("import sys; from cosim.core.lazy import lazy\n"
                 "m = lazy('fractions'); before = type(m).__name__\n"
                 "import fractions; ok = m.Fraction(1, 3) * 3 == 1\n"
                 "print(before, fractions is m, ok, type(m).__name__)")
    assert out == "_LazyModule True True module"


def test_the_planning_of_compare_models_does_not_import_python_control():
    """python-control takes seconds to import (it pulls in scipy.signal and
    matplotlib.pyplot); the process that plans a comparison designs nothing."""
    out = _fresh("import sys, cosim\nfrom cosim.studies.compare import _plan\n"
                 "_plan(None, None, None, None, True)\n"
                 "print('control.statesp' in sys.modules, 'matplotlib.pyplot' in sys.modules)")
    assert out == "False False"


def test_a_design_still_reaches_python_control():
    """The LQR of the double integrator x'' = b u with weights q x^2 + r u^2 has the
    closed form |K| = (sqrt(q / r), sqrt(2 sqrt(q / r) / |b|))."""
    import math
    from cosim.controllers import lqr_axis, plate_axis_plant
    from cosim.models.ball import Ball
    ball = Ball(m=0.1, r=0.027, hollow=False)
    d = lqr_axis(ball, q=10.0, r=1.0)
    assert "control.statesp" in sys.modules
    b = abs(float(plate_axis_plant(ball).B[1, 0]))
    assert abs(d.K[0]) == pytest.approx(math.sqrt(10.0), rel=1e-12)
    assert abs(d.K[1]) == pytest.approx(math.sqrt(2 * math.sqrt(10.0) / b), rel=1e-12)


def test_an_unknown_module_is_refused_at_once():
    with pytest.raises(ModuleNotFoundError, match="no_such_module_here"):
        lazy("no_such_module_here")
