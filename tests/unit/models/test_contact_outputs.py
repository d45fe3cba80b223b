"""The contact outputs F_n, F_t of every plant (issue "contact demand from every plant").

Closed forms and independent references:

* a ball at rest on a level plate at rest: F_n = m g, F_t = 0, every plant;
* on a plate tilted by theta and at rest: F_n = m g cos(theta) (the plate does not move,
  so the normal force holds no acceleration) and F_t = m |g sin(theta) - a| with the
  model's own rolling acceleration a: c g sin(theta) for the full, reduced, beam,
  Ker-type and multibody plants (F_t = m g sin(theta) J / (J + m r^2)), c g theta for
  the linearised ones;
* the analytic plants' outputs against the sympy derivation (tests/derivations.py:
  ``full_contact_rhs`` for the full model, ``contact_general_rhs`` -- Newton's law with
  the model's own accelerations -- for the others) on their state at every tick, on
  smooth and on servo-driven (piecewise-constant acceleration) plate motion;
* the FMUs' C forms against the Python models' forms on the FMU's own state, to
  round-off;
* the multibody plants against the analytic plant of the same physics run beside them
  (exudyn, exudyn-contact: the full model; exudyn-ker, exudyn-contact-ker: ker-full), to
  1 % of the ball's weight at every tick, and without ringing: the tick-to-tick changes
  of the force are those of the reference (the constraint multipliers fail that check).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.blocks.servo import PlateServo
from cosim.core.errors import ConfigurationError
from cosim.models.motion import extrapolate
import derivations as D
from cosim.models.ball import G, Ball
from cosim.models.ker import KerParams
from cosim.plants import registry
from cosim.plants.fmu_plants import BUILT, PREFIXES

H = 1e-3
BALL = Ball(m=0.05, r=0.02, hollow=False)
KER_BALL = Ball(m=0.085, r=0.025, hollow=False)
KIN = ("full", "reduced", "linear", "linear-di")
BEAM = ("beam", "beam-linear")
FORCE = ("ker", "ker-decoupled", "ker-full")
FMUS = tuple(f"{p}:{m}" for p in PREFIXES for m in BUILT)
EXUDYN = ("exudyn", "exudyn-ker", "exudyn-contact", "exudyn-contact-ker")
ALL = KIN + BEAM + FORCE + FMUS + EXUDYN
#: rolling acceleration linearised in the angle (sin(theta) -> theta)
LINEARISED = ("linear", "linear-di", "beam-linear")


def is_force(kind):
    return "ker" in kind


def ball_of(kind):
    return KER_BALL if is_force(kind) else BALL


def make(kind, settings=None, initial_inputs=None):
    if kind.startswith("exudyn"):
        pytest.importorskip("exudyn")
    b = ball_of(kind)
    s = {"ball.m": b.m, "ball.r": b.r, "ball.hollow": "false", **(settings or {})}
    if is_force(kind):      # the ball may roll off Ker's small plate in a long run
        s.update({"plate.half_u": "inf", "plate.half_v": "inf"})
    return registry.plant(kind, s, initial_inputs=initial_inputs)


def idx(p):
    return p.outputs.index("F_n"), p.outputs.index("F_t")


# --- closed forms at rest ---------------------------------------------------------------

@pytest.mark.parametrize("kind", ALL)
def test_ball_at_rest_on_a_level_plate(kind):
    p = make(kind)
    assert p.outputs[-1] == "F_t" and "F_n" in p.outputs
    p.setup(H)
    i_n, i_t = idx(p)
    mg = ball_of(kind).m * G
    rows = [list(p.get_outputs())]
    for k in range(20):
        p.set_inputs([0.0] * len(p.inputs))
        p.do_step(k, 1)
        rows.append(list(p.get_outputs()))
    p.terminate()
    for y in rows:
        assert abs(y[i_n] - mg) <= 1e-12 * mg and abs(y[i_t]) <= 1e-12 * mg, (y[i_n], y[i_t])


def _rolling_tangential(kind, theta):
    b = ball_of(kind)
    acc = b.c * G * (theta if any(kind.endswith(x) for x in LINEARISED) else math.sin(theta))
    return b.m * abs(G * math.sin(theta) - acc)


@pytest.mark.parametrize("kind", ALL)
def test_tilted_plate_at_rest(kind):
    """theta = 0.2 rad, the ball released at rest. Kinematic plants: at every tick of
    0.2 s while it rolls down. Force-driven plants (the plate is then turned by the
    ball's weight): at t = 0, the ball at the pivot where it puts no torque on the plate."""
    theta, n = 0.2, 200
    mg = ball_of(kind).m * G
    if is_force(kind):
        p = make(kind, {"theta_x0": theta})
        n = 0
        w = [0.0, 0.0]
    elif kind.endswith(BEAM):
        p = make(kind, initial_inputs={"alpha": theta})
        w = [theta, 0.0, 0.0]
    else:
        p = make(kind, initial_inputs={"beta": theta})
        w = [0.0, 0.0, 0.0, theta, 0.0, 0.0]
    p.setup(H)
    i_n, i_t = idx(p)
    rows = [list(p.get_outputs())]
    for k in range(n):
        p.set_inputs(w)
        p.do_step(k, 1)
        rows.append(list(p.get_outputs()))
    p.terminate()
    F_n, F_t = mg * math.cos(theta), _rolling_tangential(kind, theta)
    assert F_t > 1e-3 * mg
    for y in rows:
        assert abs(y[i_n] - F_n) <= 1e-12 * mg and abs(y[i_t] - F_t) <= 1e-12 * mg, \
            (y[i_n] - F_n, y[i_t] - F_t)
    if n:
        assert abs(rows[-1][0]) + abs(rows[-1][1]) > 1e-3      # the ball did roll


# --- plate motion -------------------------------------------------------------------------

A, WA, WB = 0.05, 2 * math.pi * 0.5, 2 * math.pi * 0.65


def smooth(t):
    """Two-axis sines, sampled with their exact rates and accelerations."""
    return [A * math.sin(WA * t), A * WA * math.cos(WA * t), -A * WA * WA * math.sin(WA * t),
            A * math.sin(WB * t), A * WB * math.cos(WB * t), -A * WB * WB * math.sin(WB * t)]


def servo_motion(n):
    """The plate servo (piecewise-constant acceleration, jumps every tick and at every
    command step) following a +-0.03 rad / +-0.025 rad square wave switching every 0.1 s
    and 0.13 s (mild enough that the ball keeps its contact): the rows of its six
    outputs, one per tick."""
    s = PlateServo()
    s.setup(H)
    rows = []
    for k in range(n):
        t = k * H
        s.set_inputs([0.03 if int(t / 0.1) % 2 else -0.03,
                      0.025 if int(t / 0.13) % 2 else -0.025])
        s.do_step(k, 1)
        rows.append(list(s.get_outputs()))
    return rows


MOTIONS = {"smooth": lambda n: [smooth(k * H) for k in range(n)], "servo": servo_motion}
_TRIPLES = [(0, 1, 2), (3, 4, 5)]


def _reference_force(kind, model, x, w_end):
    """(F_n, F_u, F_v) from the sympy derivation on the model's state x at the tick's end."""
    b = model.ball
    if kind == "full":
        return D.full_contact_rhs(b.m, b.r, b.J, model.g, model.d)(x, w_end)
    f = D.contact_general_rhs(b.m, b.r, model.g, model.d)
    dx = model.rhs(x, w_end)
    if kind in BEAM:         # the beam is the plate's v axis at beta = 0 (eq 3.52)
        return f((0.0, x[0], 0.0, x[1]), (0.0, dx[1]), list(w_end) + [0.0, 0.0, 0.0])
    return f(x[:4], dx[2:4], w_end)


@pytest.mark.parametrize("motion", ["smooth", "servo"])
@pytest.mark.parametrize("kind", KIN + BEAM)
def test_kinematic_models_against_the_derivation(kind, motion):
    n = 1000
    mg = BALL.m * G
    W = MOTIONS[motion](n)
    if kind in BEAM:
        W = [w[:3] for w in W]
    p = make(kind, {"u0": 0.03} if kind in BEAM else {"u0": 0.03, "v0": -0.04},
             initial_inputs=dict(zip(registry.plant(kind).inputs, W[0])))
    p.setup(H)
    i_n, i_t = idx(p)
    tr = _TRIPLES if kind not in BEAM else _TRIPLES[:1]
    worst, F_n = 0.0, []
    for k in range(n):
        p.set_inputs(W[k])
        p.do_step(k, 1)
        y = p.get_outputs()
        F = _reference_force(kind, p.model, list(p.x), extrapolate(W[k], tr, H))
        worst = max(worst, abs(y[i_n] - F[0]), abs(y[i_t] - math.hypot(F[1], F[2])))
        F_n.append(y[i_n])
    assert worst <= 1e-12 * mg, worst
    # the force does change: the check is not one of constants
    assert max(F_n) - min(F_n) > 1e-3 * mg


def _ker_force_loop(kind, n, hold):
    """A PD law on 0.02 rad plate-angle sines (as tests/unit/exudyn/test_exudyn.py), its forces held
    over ``hold`` ticks (10: piecewise-constant forces, the plate's acceleration jumps).
    Returns the plant (terminated), its output rows, the force rows and (analytic
    plants) the state rows."""
    P = KerParams()
    b = KER_BALL
    Jx, Jy, wn, z = P.J_px + b.J, P.J_py + b.J, 60.0, 0.7
    c = b.c
    p = make(kind, {"u0": -0.03, "v0": 0.02, "u_dot0": c * G * 0.02 / (2 * math.pi * 0.5),
                    "v_dot0": c * G * 0.02 / (2 * math.pi * 0.35)})
    p.setup(H)
    o = {nm: i for i, nm in enumerate(p.outputs)}
    y = list(p.get_outputs())
    rows, forces, states, F = [], [], [], [0.0, 0.0]
    for k in range(n):
        if k % hold == 0:
            rx, ry = 0.02 * math.sin(math.pi * k * H), 0.02 * math.sin(0.7 * math.pi * k * H)
            F = [Jx * (wn * wn * (rx - y[o["theta_x"]]) - 2 * z * wn * y[o["theta_x_dot"]]) / P.a1,
                 Jy * (wn * wn * (ry - y[o["theta_y"]]) - 2 * z * wn * y[o["theta_y_dot"]]) / P.b2]
        p.set_inputs(F)
        p.do_step(k, 1)
        y = list(p.get_outputs())
        rows.append(y)
        forces.append(list(F))
        # an analytic plant's state, the Python form's from an FMU, none of a multibody
        states.append(list(p.x) if hasattr(p, "x") else
                      _python_state(kind, p, y) if ":" in kind else [])
    p.terminate()
    return p, rows, forces, states


@pytest.mark.parametrize("hold", [1, 10], ids=["smooth", "held"])
@pytest.mark.parametrize("kind", FORCE)
def test_force_driven_models_against_the_derivation(kind, hold):
    """Ker's models: Newton's law with their own accelerations, the centre in the plate
    plane (eq 5) for ker and ker-decoupled, r above it for ker-full."""
    p, rows, forces, states = _ker_force_loop(kind, 1000, hold)
    model, b = p.model, KER_BALL
    height = b.r if kind == "ker-full" else 0.0
    f = D.contact_general_rhs(b.m, height, model.g, 0.0)
    i_n, i_t = idx(p)
    worst = 0.0
    for y, F, X in zip(rows, forces, states):
        d = model.rhs(X, F)
        w = (X[6], X[7], d[7], -X[2], -X[3], -d[3])      # alpha = th_y, beta = -th_x
        Fr = f((X[0], X[4], X[1], X[5]), (d[1], d[5]), w)
        worst = max(worst, abs(y[i_n] - Fr[0]), abs(y[i_t] - math.hypot(Fr[1], Fr[2])))
    assert worst <= 1e-12 * b.m * G, worst
    assert max(abs(y[i_n] - rows[0][i_n]) for y in rows) > 1e-4 * b.m * G


def _python_state(kind, p, y):
    """The Python model's state from an FMU's outputs (its states are outputs; ker-full's
    spin is a local variable, read from the FMU)."""
    o = dict(zip(p.outputs, y))
    model = kind.split(":")[1]
    if is_force(kind):
        x = [o[n] for n in ("u", "u_dot", "theta_x", "theta_x_dot", "v", "v_dot", "theta_y",
                            "theta_y_dot")]
        return x + (list(p.read(["omega_w"])) if model == "ker-full" else [])
    if model in BEAM:
        return [o["u"], o["u_dot"]]
    return [o["u"], o["v"], o["u_dot"], o["v_dot"]] + ([o["omega_w"]] if model == "full" else [])


@pytest.mark.parametrize("motion", ["smooth", "servo"])
@pytest.mark.parametrize("kind", FMUS)
def test_fmu_forms_equal_the_python_forms(kind, motion):
    """The FMU's F_n, F_t (C, models/fmu/common/model.h) against the Python model's
    output on the FMU's own state and the plate motion at the tick's end: to round-off."""
    model_name = kind.split(":")[1]
    py = registry.plant(model_name, {"ball.m": ball_of(kind).m, "ball.r": ball_of(kind).r,
                                     "ball.hollow": False}).model
    mg = ball_of(kind).m * G
    n = 500
    if is_force(kind):
        p, rows, forces, states = _ker_force_loop(kind, n, 1 if motion == "smooth" else 10)
        ends = forces
    else:
        W = MOTIONS[motion](n)
        beam = model_name in BEAM
        if beam:
            W = [w[:3] for w in W]
        p = make(kind, {"u0": 0.03} if beam else {"u0": 0.03, "v0": -0.04},
                 initial_inputs=dict(zip(py.inputs, W[0])))
        p.setup(H)
        rows, states = [], []
        for k in range(n):
            p.set_inputs(W[k])
            p.do_step(k, 1)
            rows.append(list(p.get_outputs()))
            states.append(_python_state(kind, p, rows[-1]))
        p.terminate()
        ends = [extrapolate(w, _TRIPLES[:1] if beam else _TRIPLES, H) for w in W]
    i_n, i_t = idx(p)
    worst = 0.0
    for y, x, w in zip(rows, states, ends):
        ref = py.output(x, list(w))
        worst = max(worst, abs(y[i_n] - ref[-2]), abs(y[i_t] - ref[-1]))
    assert worst <= 1e-12 * mg, worst
    assert max(abs(y[i_n] - rows[0][i_n]) for y in rows) > 1e-4 * mg


# --- the multibody plants: no ringing --------------------------------------------------

def _side_by_side_kinematic(kind, W, multipliers=False):
    prm = {"u0": 0.03, "v0": -0.04}
    names = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
    ref = make("full", prm, initial_inputs=dict(zip(names, W[0])))
    exu = make(kind, prm, initial_inputs=dict(zip(names, W[0])))
    out = {"ref": [], "exu": [], "mult": []}
    for p in (ref, exu):
        p.setup(H)
    for k, w in enumerate(W):
        for key, p in (("ref", ref), ("exu", exu)):
            p.set_inputs(w)
            p.do_step(k, 1)
            y = p.get_outputs()
            out[key].append((y[p.outputs.index("F_n")], y[p.outputs.index("F_t")]))
        if multipliers:
            F = exu.constraint_forces()
            out["mult"].append((F[0], math.hypot(F[1], F[2])))
    exu.terminate()
    return exu, {k: np.array(v) for k, v in out.items() if v}


def _ringing(a, b):
    """Largest difference of the tick-to-tick changes of two force records."""
    return float(np.abs(np.diff(a, axis=0) - np.diff(b, axis=0)).max())


@pytest.mark.parametrize("motion", ["smooth", "servo"])
@pytest.mark.parametrize("kind", ["exudyn", "exudyn-contact"])
def test_kinematic_multibody_plants_against_the_full_model(kind, motion):
    pytest.importorskip("exudyn")
    mg = BALL.m * G
    W = MOTIONS[motion](2000)
    exu, r = _side_by_side_kinematic(kind, W, multipliers=(kind == "exudyn"))
    if kind == "exudyn-contact":
        assert exu.phase == "roll" and len(exu.events) == 1     # it rolled throughout
    err = float(np.abs(r["exu"] - r["ref"]).max())
    ring = _ringing(r["exu"], r["ref"])
    assert r["ref"][:, 0].min() > 0.5 * mg                  # in contact throughout
    assert err <= 0.01 * mg and ring <= 0.01 * mg, (err, ring)
    if motion == "servo":
        # the force does jump from tick to tick (the servo's acceleration does) ...
        assert float(np.abs(np.diff(r["ref"], axis=0)).max()) > 0.01 * mg
        if "mult" in r:
            # ... and the solver's multipliers, the former outputs, ring far more
            assert _ringing(r["mult"], r["ref"]) > 0.1 * mg


@pytest.mark.parametrize("hold", [1, 10], ids=["smooth", "held"])
@pytest.mark.parametrize("kind", ["exudyn-ker", "exudyn-contact-ker"])
def test_force_driven_multibody_plants_against_ker_full(kind, hold):
    pytest.importorskip("exudyn")
    mg = KER_BALL.m * G
    n = 2000
    exu, a, _, _ = _ker_force_loop(kind, n, hold)
    ref, b, _, _ = _ker_force_loop("ker-full", n, hold)
    ia, ib = idx(exu), idx(ref)
    fa = np.array([[y[ia[0]], y[ia[1]]] for y in a])
    fb = np.array([[y[ib[0]], y[ib[1]]] for y in b])
    if kind == "exudyn-contact-ker":
        assert exu.phase == "roll" and len(exu.events) == 1
    err = float(np.abs(fa - fb).max())
    ring = _ringing(fa, fb)
    assert fb[:, 0].min() > 0.5 * mg                        # in contact throughout
    assert err <= 0.01 * mg and ring <= 0.01 * mg, (err, ring)


def test_exudyn_tangential_components_make_F_t():
    """exudyn keeps F_u, F_v: the plane components of the same implied force."""
    pytest.importorskip("exudyn")
    W = servo_motion(300)
    p = make("exudyn", {"u0": 0.03, "v0": -0.04},
             initial_inputs=dict(zip(registry.plant("full").inputs, W[0])))
    p.setup(H)
    o = {nm: i for i, nm in enumerate(p.outputs)}
    for k, w in enumerate(W):
        p.set_inputs(w)
        p.do_step(k, 1)
        y = p.get_outputs()
        assert y[o["F_t"]] == math.hypot(y[o["F_u"]], y[o["F_v"]])
    p.terminate()


# --- contact.mu -----------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ALL)
def test_every_plant_takes_contact_mu(kind):
    assert make(kind).contact_mu == 0.4
    assert make(kind, {"contact.mu": "0.25"}).contact_mu == 0.25
    assert make(kind, {"contact.mu": "inf"}).contact_mu == math.inf
    for bad in ("-0.1", "x"):
        with pytest.raises(ConfigurationError) as exc:
            make(kind, {"contact.mu": bad})
        assert exc.value.variable == "contact.mu"


def test_exudyn_contact_lands_where_a_jumping_plate_closes_the_gap():
    """In flight the ball is not carried over an input jump; a jump that lifts the plate
    into it (sampled inputs: alpha jumps to 2e-3 rad at t = h) lands it at that tick."""
    pytest.importorskip("exudyn")
    from cosim.models.exudyn.contact import FLY, make_exudyn_contact_plant
    p = make_exudyn_contact_plant({"v0": 0.1, "gap0": 1e-4})
    p.setup(H)
    p.set_inputs([0.0] * 6)
    p.do_step(0, 1)
    assert p.phase == FLY and p.get_outputs()[p.outputs.index("gap")] > 0.0
    p.set_inputs([2e-3, 0.0, 0.0, 0.0, 0.0, 0.0])   # the surface at v = 0.1 m rises 0.2 mm
    p.do_step(1, 1)
    impacts = [t for t, a, b in p.events if b == "impact"]
    assert impacts and impacts[0] == pytest.approx(H, abs=1e-15), p.events
    assert p.get_outputs()[p.outputs.index("gap")] >= 0.0
    assert p.jumps == 1
