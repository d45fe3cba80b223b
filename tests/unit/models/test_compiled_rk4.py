"""The analytic plants' compiled RK4 (models/compiled.c on the FMU models' model.c)
against the Python loop of ModelPlant, bit for bit: each model's C equations against its
Python ones on random states (hypothesis), and stepped plants with and without it.

The C equations are the Python ones term for term and the loop is do_step's, so any
difference, even in the last bit, is a bug (or a compiler that fuses operations): these
compare bit patterns, not values.
"""

from __future__ import annotations

import functools
import math
import struct

import pytest
from hypothesis import given, settings, strategies as st

from cosim.models import Ball
from cosim.models.beam import BeamLinear, BeamNonlinear
from cosim.models.ker import KerCoupled, KerDecoupled, KerParams
from cosim.models.ker_full import KerFull
from cosim.models.linear import RentschDoubleIntegrator, RentschLinear
from cosim.models.rentsch_full import RentschFull
from cosim.models.rentsch_reduced import RentschReduced
from cosim.models import compiled
from cosim.plants.analytic import ModelPlant

SOLID, HOLLOW = Ball(m=0.1, r=0.02, hollow=False), Ball(m=0.05, r=0.03, hollow=True)
MODELS = [RentschFull(HOLLOW, d=0.01), RentschReduced(SOLID, d=0.02), RentschLinear(HOLLOW),
          RentschDoubleIntegrator(SOLID), KerCoupled(), KerDecoupled(),
          KerFull(J_pz=0.05), KerFull(ball=HOLLOW, plate=KerParams(), g=9.7),
          BeamNonlinear(HOLLOW, d=0.01), BeamLinear(SOLID)]
IDS = [f"{type(m).__name__}-{i}" for i, m in enumerate(MODELS)]
SET = settings(max_examples=120, deadline=None, derandomize=True)

pytestmark = pytest.mark.skipif(compiled.stepper(MODELS[0]) is None,
                                reason="the compiled RK4 could not be built")


def bits(xs):
    return [struct.pack("<d", x) for x in xs]


@pytest.mark.parametrize("model", MODELS, ids=IDS)
@SET
@given(data=st.data())
def test_the_c_equations_are_the_python_ones(model, data):
    num = st.floats(-2.0, 2.0)
    x = data.draw(st.lists(num, min_size=len(model.states), max_size=len(model.states)))
    w = data.draw(st.lists(num, min_size=len(model.inputs), max_size=len(model.inputs)))
    c = compiled.stepper(model)
    assert bits(c.derivatives(x, w)) == bits(model.rhs(x, w))


def _drive(model, substeps, n, ticks=300):
    """Outputs of a ModelPlant stepped n ticks at a time under inputs that move (sines,
    with their rates and accelerations where the inputs are kinematic)."""
    p = ModelPlant(model, substeps=substeps)
    p.setup(1e-3)
    rows = []
    for k in range(0, ticks, n):
        t = k * 1e-3
        if model.input_kind == "force":
            w = [0.05 * math.sin(3 * t), 0.05 * math.cos(2 * t)]
        else:
            w = []
            for j in range(len(model.inputs) // 3):
                a, om = 0.1 * (j + 1), 2.0 + j
                w += [a * math.sin(om * t), a * om * math.cos(om * t),
                      -a * om * om * math.sin(om * t)]
        p.set_inputs(w)
        p.do_step(k, n)
        rows.append(list(p.get_outputs()) + list(p.x))
    return rows, p._rk4 is not None


@pytest.mark.parametrize("model", MODELS, ids=IDS)
@pytest.mark.parametrize("substeps, n", [(1, 1), (3, 1), (1, 5), (2, 3)])
def test_a_stepped_plant_is_the_same_bits_as_the_python_loop(monkeypatch, model, substeps, n):
    ours, used = _drive(model, substeps, n)
    monkeypatch.setenv("COSIM_COMPILED_RK4", "0")
    theirs, used0 = _drive(model, substeps, n)
    assert used and not used0
    assert [bits(r) for r in ours] == [bits(r) for r in theirs]


def test_a_model_of_a_class_of_its_own_keeps_the_python_loop():
    class Stiffer(RentschFull):
        def rhs(self, x, w, forces=False):
            return [2.0 * d for d in super().rhs(x, w)]
    assert compiled.stepper(Stiffer()) is None
    assert compiled.stepper(RentschFull()) is not None


def test_a_set_up_plant_pickles_and_steps_on(tmp_path):
    """A Stepper pickles as its model: a plant taken to another process goes on alike."""
    import pickle
    import subprocess
    import sys
    p = ModelPlant(RentschFull(HOLLOW))
    p.setup(1e-3)
    p.set_inputs([0.1, 0.2, 0.3, -0.1, 0.0, 0.5])
    (tmp_path / "p.pkl").write_bytes(pickle.dumps(p))
    p.do_step(0, 3)
    code = ("import pickle, sys; p = pickle.load(open(sys.argv[1], 'rb'));"
            "assert p._rk4 is not None; p.do_step(0, 3); print(repr(p.get_outputs()))")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "p.pkl")],
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == repr(p.get_outputs())


def test_the_stepper_refuses_what_is_not_its_model():
    c = compiled.stepper(RentschFull())
    with pytest.raises(ValueError, match="x: expected 5 floats"):
        c.step([0.0] * 4, [0.0] * 6, [], 1, 1e-3)
    with pytest.raises(ValueError, match="triples: input indices"):
        c.step([0.0] * 5, [0.0] * 6, [(0, 1, 9)], 1, 1e-3)


@SET
@given(state=st.lists(st.floats(-2.0, 2.0), min_size=5, max_size=5),
       w=st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
       ball=st.sampled_from([SOLID, HOLLOW]), d=st.sampled_from([0.0, 0.02]))
def test_the_kinematic_reaction_is_the_python_one(state, w, ball, d):
    from cosim.models.rentsch_full import kinematic_reaction
    ours = compiled.kinematic_reaction(ball, 9.81, d)
    assert isinstance(ours, functools.partial)    # the compiled one
    assert bits(ours(state, w)) == bits(kinematic_reaction(ball, 9.81, d)(state, w))
