"""Ker's force-driven plate with the ball rolling r above it (models/ker_full.py).

Checked against an independent derivation (tests/derivations.py: the plate by Lagrange
with virtual-work forces, the ball by Newton-Euler) at random states, and against the
multibody plant ``exudyn-ker`` -- the same physics -- when both replay the actuator
forces recorded in a closed-loop run of Ker's test 1 (§VI.1).
"""

from __future__ import annotations


import numpy as np
import pytest

from cosim.plants.analytic import ModelPlant
from cosim.models import Ball, KerFull
from cosim.models.ker import KER_BALL, KerParams


def test_rhs_matches_the_lagrangian_derivation():
    import derivations as D
    p, b = KerParams(), KER_BALL
    J_pz = 0.02                       # not J_py, so that the plate's third axis counts
    derived = D.ker_full_rhs(b.m, b.r, b.J, p.J_px, p.J_py, J_pz, p.a1, p.b1, p.a2, p.b2,
                             9.81)
    model = KerFull(J_pz=J_pz)
    rng = np.random.default_rng(7)
    scale = np.array([0.15, 0.5, 0.1, 1.0, 0.15, 0.5, 0.1, 1.0, 20.0])
    for _ in range(20):
        X = list(rng.uniform(-1, 1, 9) * scale)
        F = list(rng.uniform(-3, 3, 2))
        got, want = np.array(model.rhs(X, F)), np.array(derived(X, F))
        assert np.allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())


def test_small_ball_reduces_to_kers_coupled_model():
    """With r -> 0 (and the spin at rest) the radius terms vanish: the accelerations are
    those of Ker's eq 7-9 up to the ball's own rotation, which Ker adds to the plate's
    inertia (J_b in Jx, Jy) and this model keeps as the ball's."""
    from cosim.models import KerCoupled
    ball = Ball(m=0.085, r=1e-6, hollow=False)
    full, ker = KerFull(ball=ball), KerCoupled(ball=ball)
    X = [0.1, 0.2, 0.03, -0.4, -0.05, 0.1, -0.02, 0.3]
    a = np.array(full.rhs(X + [0.0], [2.0, -1.0])[:8])
    b = np.array(ker.rhs(X, [2.0, -1.0]))
    # what is left is second order in the angles (Ker linearises the gimbal)
    assert np.allclose(a, b, rtol=0, atol=5e-3 * np.abs(b).max())


@pytest.fixture(scope="module")
def replay():
    """F1, F2 of a closed-loop ker-test1 run on the multibody plant (1 s), replayed open
    loop into a fresh multibody plant and into ModelPlant(KerFull), with 1 and 2 solver
    steps per tick for the multibody plant."""
    pytest.importorskip("exudyn")
    from cosim.plants import registry
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build
    scn = SCENARIOS["ker-test1"]
    m, rec = build(scn, "exudyn-ker")
    m.run(1.0)
    F = np.column_stack([rec.column("F1"), rec.column("F2")])
    settings = {**scn.ball, **scn.initial}

    def run(plant):
        plant.setup(1e-3)
        u, v = [plant.get("u")], [plant.get("v")]
        for k in range(len(F) - 1):
            plant.set_inputs(list(F[k]))
            plant.do_step(k, 1)
            u.append(plant.get("u"))
            v.append(plant.get("v"))
        return np.array(u), np.array(v)

    ball = Ball(m=scn.ball["ball.m"], r=scn.ball["ball.r"], hollow=False)
    ref = run(ModelPlant(KerFull(ball=ball), initial=scn.initial))
    out = {}
    for sub in (1, 2):
        plant = registry.plant("exudyn-ker", {**settings, "solver.substeps": sub})
        u, v = run(plant)
        out[sub] = np.hypot(u - ref[0], v - ref[1])
    changes = int(np.count_nonzero(np.any(np.diff(F[:-1], axis=0) != 0, axis=1)))  # replayed
    return out, rec, changes, plant


def test_multibody_plant_follows_ker_full_on_replayed_forces(replay):
    """The same forces, held over each 10 ms controller period (they jump 100 times a
    second): the two plants of the same physics agree to 1e-6 m for the first 0.5 s
    (measured 9e-7 m; Ker's eq 7-9 model is 0.2 m off by then, the ball leaving the
    plate). The open-loop plate falls over under the ball, so any difference e-folds in
    about 0.2 s: 9e-6 m after 1 s, the ball leaves the plate after 3 s."""
    dev, rec, changes, plant = replay
    assert changes >= 90                          # the controller really acts
    assert plant.force_jumps == changes + 1       # + the first forces at t = 0
    assert np.abs(rec.column("F1")).max() > 0.5   # N
    assert dev[1][:501].max() <= 1e-6


def test_replay_difference_is_the_integrators_second_order_error(replay):
    """At every time the difference shrinks fourfold when the multibody plant's solver
    step is halved: it is generalized-alpha's O(h^2), amplified by the open-loop
    instability, not a difference of the physics."""
    dev = replay[0]
    for k in (100, 500, 1000):
        assert 3.5 < dev[1][k] / dev[2][k] < 4.5
