"""The compiled rows (models/exudyn/rows.c, with the ker-full FMU's model.c) against
their Python twins, bit for bit: each function on random states (hypothesis), and whole
runs of the Exudyn plants with and without them.

The compiled functions are the Python expressions term for term, so any difference, even
in the last bit or the sign of a zero, is a bug in the C (or a compiler that fuses
operations): these compare the bit patterns, not the values.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cosim.models import Ball
from cosim.models.contact import contact_forces_ker_full
from cosim.models.compiled import twin_parameters
from cosim.models.exudyn import compiled
from cosim.models.exudyn.builder import (body_parameters, predicted, predicted_centre,
                                         schur_accelerations)
from cosim.models.exudyn.kinematics import (ball_rows, cross, mat_t_vec, omega_local,
                                            plate_velocity_terms, rot_xyz)
from cosim.models.ker import KerParams
from cosim.models.ker_full import KerFull
from cosim.models.motion import extrapolate

fast = compiled.rows()
pytestmark = pytest.mark.skipif(fast is None, reason="the compiled rows could not be built")

SET = settings(max_examples=150, deadline=None, derandomize=True)
angle = st.floats(-0.6, 0.6)
small = st.floats(-0.3, 0.3)
rate = st.floats(-5.0, 5.0)


def bits(x):
    """The bit patterns of every float in a nested structure (tuples and lists alike)."""
    if isinstance(x, (tuple, list)):
        return tuple(bits(y) for y in x)
    return struct.pack("<d", x)


def state(n, elements):
    return st.lists(elements, min_size=n, max_size=n)


@SET
@given(w=state(6, st.floats(-3.0, 3.0)), tau=st.sampled_from([0.0, 2.5e-4, 1e-3]),
       q=state(12, small), v=state(12, rate), a=state(6, st.floats(-50.0, 50.0)),
       i=st.sampled_from([0, 6]))
def test_the_contact_plants_geometry_is_the_python_geometry(w, tau, q, v, a, i):
    """ExudynContactPlate's _pose, _relative and the rows of _set_phase_terms."""
    x = (w[0] + w[1] * tau + 0.5 * w[2] * tau * tau, w[1] + w[2] * tau, w[2],
         w[3] + w[4] * tau + 0.5 * w[5] * tau * tau, w[4] + w[5] * tau, w[5])
    A = rot_xyz(x[0], x[3], 0.0)
    W = omega_local(x[0], x[3], 0.0, x[1], x[4], 0.0)
    assert bits(fast.inputs_pose(w, tau)) == bits((x, A, W))
    r = 0.02
    rho = mat_t_vec(A, q[i:i + 3])
    vl = mat_t_vec(A, v[i:i + 3])
    wr = cross(W, rho)
    wl = mat_t_vec(A, v[i + 3:i + 6])
    wp = cross(W, (rho[0], rho[1], rho[2] - r))
    dv = (vl[0] - r * wl[1] - wp[0], vl[1] + r * wl[0] - wp[1], vl[2] - wp[2])
    assert bits(fast.contact_relative(A, W, q, v, i, r)) == bits(
        (rho, (vl[0] - wr[0], vl[1] - wr[1], vl[2] - wr[2]), wl, dv))
    c = predicted_centre(q, v, a, tau)
    slip, n = ball_rows(A, r)
    off = plate_velocity_terms(A, W, c, (0.0, 0.0, 0.0), r)[0]
    assert bits(fast.pose_rows(A, W, q, v, a, tau, r)) == bits(((n,), slip, off))


@SET
@given(q=state(12, small), v=state(12, rate), a=state(12, st.floats(-50.0, 50.0)),
       hs=st.sampled_from([1e-3, 5e-4, 0.0]), predict=st.booleans())
def test_body_rows_are_the_python_rows(q, v, a, hs, predict):
    # a plate angle of exactly zero, and -0.0, are where signs of zeros differ first
    q[5] = 0.0
    ours = fast.body_rows(q, v, a, hs, 0.02, predict)
    qs = predicted(q, v, a, hs) if predict else q
    assert bits(ours) == bits(body_parameters(qs, 0.02))


@SET
@given(w=state(6, st.floats(-3.0, 3.0)), tau=st.sampled_from([0.0, 2.5e-4, 1e-3]),
       q=state(6, small), v=state(6, rate), a=state(6, st.floats(-50.0, 50.0)),
       predict=st.booleans())
def test_plate_rows_are_the_python_rows(w, tau, q, v, a, predict):
    pose, nrow, rows, off = fast.plate_rows(w, tau, q, v, a, 1e-3, 0.02, predict)
    al, ald, _, be, bed, _ = extrapolate(w, ((0, 1, 2), (3, 4, 5)), tau)
    A = rot_xyz(al, be, 0.0)
    W = omega_local(al, be, 0.0, ald, bed, 0.0)
    c = predicted_centre(q, v, a, 1e-3) if predict else (q[0], q[1], q[2])
    slip, n = ball_rows(A, 0.02)
    assert bits(pose) == bits((al, be, ald, bed, A, W))
    assert bits((nrow, rows)) == bits(((n,), slip))
    assert bits(off) == bits(plate_velocity_terms(A, W, c, (0.0, 0.0, 0.0), 0.02)[0])


@SET
@given(q=state(12, small), v=state(12, rate), i=st.sampled_from([0, 6]))
def test_relative_and_body_pose_are_the_python_geometry(q, v, i):
    A, W = fast.body_pose(q, v)
    assert bits((A, W)) == bits((rot_xyz(q[3], q[4], q[5]),
                                 omega_local(q[3], q[4], q[5], v[3], v[4], v[5])))
    xp, vp = (q[0], q[1], q[2]), (v[0], v[1], v[2])
    rho = mat_t_vec(A, (q[i] - xp[0], q[i + 1] - xp[1], q[i + 2] - xp[2]))
    vrel = mat_t_vec(A, (v[i] - vp[0], v[i + 1] - vp[1], v[i + 2] - vp[2]))
    wxr = cross(W, rho)
    wb = mat_t_vec(A, (v[i + 3], v[i + 4], v[i + 5]))
    assert bits(fast.relative(A, W, xp, vp, q, v, i)) == bits(
        (*rho, vrel[0] - wxr[0], vrel[1] - wxr[1], *wb))


@SET
@given(p=state(2, angle), q=state(12, small), seed=st.integers(0, 2 ** 32 - 1))
def test_accelerations_are_the_python_schur_solve(p, q, seed):
    rng = np.random.default_rng(seed)
    M = np.diag(rng.uniform(0.01, 1.0, 12))
    M[3, 4] = M[4, 3] = 0.1 * math.sin(p[0]) * min(M[3, 3], M[4, 4])   # the plate's block
    f = rng.normal(size=12)
    rows = body_parameters(q, 0.02)[5]
    ours = fast.accelerations(M, f, rows)
    assert bits(ours) == bits(schur_accelerations(M, f, rows))


def test_a_parameter_vector_is_read_from_a_float64_array_or_refused():
    import array
    model = KerFull(J_pz=0.07)
    p = twin_parameters(model)[1]
    X, F = (0.01, 0.1, 0.02, -0.1, 0.03, 0.2, -0.01, 0.05, 1.0), (0.3, -0.2)
    assert bits(fast.ker_forces(array.array("d", p), X, F)) == bits(fast.ker_forces(p, X, F))
    with pytest.raises(ValueError, match=f"p: expected {len(p)} floats"):
        fast.ker_forces(array.array("d", p[:-1]), X, F)
    with pytest.raises(ValueError, match=f"p: expected {len(p)} floats"):
        fast.ker_forces(array.array("f", p), X, F)


def test_accelerations_refuse_what_is_not_a_float64_matrix():
    with pytest.raises(ValueError, match="M: expected 144 float64 values"):
        fast.accelerations(np.eye(12, dtype=np.float32), np.zeros(12), [0.0] * 24)
    with pytest.raises(ValueError, match="rows: expected 24 floats"):
        fast.accelerations(np.eye(12), np.zeros(12), [0.0] * 23)


@SET
@given(X=st.tuples(small, rate, angle, rate, small, rate, angle, rate, st.floats(-50, 50)),
       F=st.tuples(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0)), hollow=st.booleans())
def test_ker_forces_are_contact_forces_ker_full(X, F, hollow):
    model = KerFull(ball=Ball(m=0.085, r=0.025, hollow=hollow), plate=KerParams(),
                    half_sizes=None, J_pz=0.07)
    ours = fast.ker_forces(twin_parameters(model)[1], X, F)
    assert bits(ours) == bits(contact_forces_ker_full(model, X, F))


def _drive(make, inputs, n):
    """Outputs and phase changes of a plant stepped n ticks with inputs(t)."""
    p = make()
    p.setup(1e-3)
    rows = []
    for k in range(n):
        p.set_inputs(inputs(k * 1e-3))
        p.do_step(k, 1)
        rows.append(list(p.get_outputs()))
    p.terminate()
    return rows, list(p.events)


def _bouncing_on_a_rocking_plate():
    from cosim.models.exudyn.contact import make_exudyn_contact_plant
    W = 2 * math.pi
    return (lambda: make_exudyn_contact_plant({"gap0": 0.01, "contact.mu": 0.1}),
            lambda t: (0.3 * math.sin(W * t), 0.3 * W * math.cos(W * t),
                       -0.3 * W * W * math.sin(W * t), 0.0, 0.0, 0.0), 1500)


def _dropped_on_the_force_driven_plate():
    from cosim.models.exudyn.contact_ker import make_exudyn_contact_ker_plant
    return (lambda: make_exudyn_contact_ker_plant({"gap0": 0.02, "u0": 0.05, "v0": 0.025,
                                                  "contact.mu": 0.05}),
            lambda t: (0.05 * math.sin(5 * t), 0.0), 500)   # it slides from 0.30 s


@pytest.mark.parametrize("case", [_bouncing_on_a_rocking_plate,
                                  _dropped_on_the_force_driven_plate])
def test_the_contact_plants_are_the_same_bits_without_them(monkeypatch, case):
    """Flight, impacts, rolling and sliding (each phase's own rows and forces)."""
    make, inputs, n = case()
    runs = []
    for flag in ("1", "0"):
        monkeypatch.setenv("COSIM_COMPILED_ROWS", flag)
        runs.append(_drive(make, inputs, n))
    (rows, events), (rows0, events0) = runs
    assert {b for _, _, b in events} >= {"impact", "roll", "slide"}, events
    assert events == events0
    assert bits(rows) == bits(rows0)


@pytest.mark.parametrize("scenario, plant", [("ker-test1", "exudyn-ker"),
                                             ("plate-wave", "exudyn")])
def test_a_run_is_the_same_bits_without_them(monkeypatch, scenario, plant):
    import cosim
    runs = []
    for flag in ("1", "0"):
        monkeypatch.setenv("COSIM_COMPILED_ROWS", flag)
        runs.append(cosim.run_scenario(scenario, plant=plant, stop_time=0.3))
    monkeypatch.setenv("COSIM_COMPILED_ROWS", "0")
    assert compiled.rows() is None
    assert runs[0].status == runs[1].status and runs[0].error == runs[1].error
    assert runs[0].signals == runs[1].signals and "F_n" in runs[0].signals
    for name in runs[0].signals:
        assert np.array_equal(runs[0][name], runs[1][name]), name
