"""The multibody ball on Rentsch's gimbal plate with unilateral contact and Coulomb friction.

``exudyn-contact``: the plant of ``plant.py`` (kinematic configuration) that no longer
keeps the ball glued to the plate. A hybrid of the constraint model and the phases where
a constraint is off, with event location:

* **roll** -- the normal constraint n.c = r (index 3) and the no-slip constraint
  t_k.s = 0 (velocity level) of ``builder.py``, with the same rows (kinematics.py): while
  the ball rolls this is the ``exudyn`` plant, step for step.
* **slide** -- the normal constraint only; the friction force -mu F_n s/|s| at the
  contact point (and its moment (-r n) x F about the centre) is a generalized force on
  the ball, evaluated at the state predicted for the middle of the solver step
  (second-order in the step). Coulomb's law, Rentsch's rolling condition eq 3.40 dropped.
* **fly** -- both constraints off; gravity alone (the generalized-alpha integrator
  reproduces the parabola exactly: its acceleration is constant).

Switching (every solver step, from plain-Python expressions of the state, not from the
constraint multipliers, which ring after an acceleration jump of the inputs):

* roll -> fly where the normal force F_n = m (a_centre - g_p)_w (models/contact.py)
  crosses zero; roll -> slide where |F_t| crosses mu F_n (F_t from the full model's
  u'', v'', the same Newton law);
* slide -> fly where F_n crosses zero; slide -> roll where the slip velocity crosses
  zero (its component along the slip at the step's start changes sign); a tiny
  tangential impulse then makes the slip exactly zero;
* fly -> contact where the gap n.c - r crosses zero (on the exact parabola and the exact
  plate pose): Newton's impact law with restitution e, the normal impulse
  P_n = -(1 + e) m v_n, the tangential impulse that stops the slip,
  -s / (1/m + r^2/J), limited to mu P_n (Coulomb); a ball that would rebound slower
  than g h (airborne for less than about two solver steps) stays in contact.

An event inside a solver step is located on the cubic Hermite interpolant of the step's
end states (positions and velocities, velocities and accelerations), by regula falsi on
the event function evaluated there; the system is set to the interpolated state, the
phase changes, and the solver is initialised anew at that instant (a re-initialisation
costs about 0.1 ms), then the rest of the step is solved.

Outputs: those of the ``exudyn`` plant up to ``beta_dot``, then ``gap`` (m, height of
the ball's lowest point above the plate, 0 in contact), ``slip_speed`` (m/s, speed of
the ball's lowest point relative to the plate point under it, tangential) and ``F_t`` =
|(F_u, F_v)| (N; last, so that the older columns keep their index). F_n, F_u, F_v:
rolling, the force that the full model's motion implies (models/contact.py); sliding,
F_n from the same expression and the friction force; flying, zero.

Input jumps: where sampled inputs make the plate jump between ticks, the ball is carried
with the plate while in contact, as in ``exudyn`` (``_carry_over_jump``).
"""

from __future__ import annotations

import math

import numpy as np

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.models.plate import BallOffPlate
from cosim.models.base import KINEMATIC_INPUTS
from cosim.models.contact import (MU_DEFAULT, RESTITUTION_DEFAULT, normal_force,
                                  parse_contact_mu)
from cosim.models.compiled import kinematic_reaction

from cosim.core.settings import check_keys, parse_float

from . import KINEMATIC_KEYS, _common, _half_sizes
from .builder import (attach_solver, finalize, predicted, predicted_centre, read_state,
                      set_plate_parameters, set_plate_rows)
from .kinematics import carry_with_plate, cross, mat_t_vec, mat_vec, omega_local, rot_xyz
from .plant import KINEMATIC_OUTPUTS, PlantSpec

# the outputs of ``exudyn`` before F_t was added, then gap and slip_speed, then F_t: the
# recorded column indices of the older outputs stay
CONTACT_OUTPUTS = KINEMATIC_OUTPUTS[:-1] + ("gap", "slip_speed", "F_t")
CONTACT_KEYS = KINEMATIC_KEYS + ("contact.mu", "contact.restitution", "gap0")

ROLL, SLIDE, FLY = "roll", "slide", "fly"

#: slip speed below which a sliding ball's friction takes the direction of the rolling
#: demand instead of -s/|s| (m/s): the direction of a vanishing slip is noise
SLIP_EPS = 1e-9
#: most events (phase changes) in one solver step before the plant gives up (a ball that
#: switches without end is a modelling failure, not physics)
MAX_EVENTS = 20


def _hermite(p0, m0, p1, m1, x):
    """Cubic Hermite basis combination, tangents already scaled by the interval."""
    x2, x3 = x * x, x * x * x
    h00, h10 = 2 * x3 - 3 * x2 + 1, x3 - 2 * x2 + x
    h01, h11 = -2 * x3 + 3 * x2, x3 - x2
    return [h00 * a + h10 * b + h01 * c + h11 * e for a, b, c, e in zip(p0, m0, p1, m1)]


def _root(f, ta, fa, tb, fb, tol=1e-14, it=60):
    """Zero of f on [ta, tb] with fa >= 0 > fb (Illinois regula falsi)."""
    side = 0
    for _ in range(it):
        if tb - ta <= tol:
            break
        tc = tb - fb * (tb - ta) / (fb - fa) if fb != fa else 0.5 * (ta + tb)
        if not ta < tc < tb:
            tc = 0.5 * (ta + tb)
        fc = f(tc)
        if fc >= 0.0:
            ta, fa = tc, fc
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            tb, fb = tc, fc
            if side == -1:
                fa *= 0.5
            side = -1
        if fc == 0.0:
            return tc
    return tb if abs(fb) < abs(fa) else ta


class _System:
    """What a built plant holds of its Exudyn system (attributes set by the builder)."""

    fast = None   # the compiled rows, once attach_solver has run


class ExudynContactPlate(Component):
    """Rigid ball on Rentsch's kinematically driven gimbal plate, unilateral contact with
    Coulomb friction and restitution (see the module doc for the formulation).

    Inputs: alpha, alpha_dot, alpha_ddot, beta, beta_dot, beta_ddot (as ``exudyn``).
    Outputs: ``CONTACT_OUTPUTS``. Attributes after a run: ``phase`` (roll/slide/fly),
    ``events`` (list of (t, from, to): phase changes, and (t, "fly", "impact") for every
    landing, also one whose rebound is absorbed), ``reinits`` (solver initialisations).
    """

    feedthrough = False
    inputs = KINEMATIC_INPUTS
    outputs = CONTACT_OUTPUTS
    #: index of the ball's first coordinate among Exudyn's ODE2 coordinates
    _bi = 0
    #: the plate's initial pose is the input at t = 0: rebuild if the first inputs differ
    _rebuild_on_inputs = True
    #: the plate's motion is the inputs' (False: a body of the system, see contact_ker.py)
    _prescribed = True
    #: the PlantSpec mode this plant builds
    _mode = "kinematic"

    def __init__(self, spec: PlantSpec, mu: float = MU_DEFAULT,
                 restitution: float = RESTITUTION_DEFAULT, gap0: float = 0.0,
                 name: str = "plant", initial_inputs: dict | None = None):
        self.name = name
        self.spec = spec
        spec.solver.check(name)
        if spec.mode != self._mode:
            raise ConfigurationError(name, f"mode {spec.mode!r}", variable="mode",
                                     expected=self._mode)
        self.mu, self.e, self.gap0 = float(mu), float(restitution), float(gap0)
        # what rolling needs: Rentsch's full model's contact force at the ball's state
        self._reaction = kinematic_reaction(spec.ball, spec.g, spec.d)
        w0 = [0.0] * len(self.inputs)
        for k, val in (initial_inputs or {}).items():
            w0[self.input_index(k)] = float(val)
        self.w = w0
        self._built_with = None
        self._sys = None
        self._y = None
        self.h = None
        self.phase = None
        self.events = []
        self.reinits = 0
        self.steps = 0
        self.jumps = 0          # ticks whose inputs moved the plate (see _carry_over_jump)
        self._end_pose = None

    @property
    def contact_mu(self) -> float:
        """The Coulomb coefficient (setting ``contact.mu``), as every plant exposes it."""
        return self.mu

    # --- protocol ----------------------------------------------------------------------
    def setup(self, h: float) -> None:
        self.h = float(h)
        self._build(list(self.w))

    def set_inputs(self, values) -> None:
        self.w = list(values)

    def get_outputs(self):
        return self._y

    def terminate(self) -> None:
        finalize(self._sys)

    def do_step(self, tick: int, n: int) -> None:
        if tick == 0 and self._rebuild_on_inputs and self.w != self._built_with:
            self._build(list(self.w))      # the plate's initial pose is the input at t = 0
        s = self._sys
        hs = s.hs
        self._t0 = tick * self.h
        self._tau = 0.0          # the state is at t0: step-relative time, kept here (not
        #                          Exudyn's currentTime, a running sum of step sizes)
        self._carry_over_jump()
        for j in range(1, n * s.sub + 1):
            self._solve_to(j * hs)
        self.steps += n * s.sub
        if self._prescribed:
            self._end_pose = self._pose_key(n * self.h)
        self._y = y = self._compute_outputs(n * self.h)
        hu, hv = self.spec.half_sizes
        if not (math.isfinite(sum(y)) and abs(y[0]) <= hu and abs(y[1]) <= hv):
            self._refuse(y, self.t0 + (tick + n) * self.h)

    def _refuse(self, y, t_end):
        for nm, val in zip(self.outputs, y):
            if not math.isfinite(val):
                raise SimulationError(self.name, "output is not finite", variable=nm,
                                      time=t_end, expected="a finite value")
        for var, val, half in (("u", y[0], self.spec.half_sizes[0]),
                               ("v", y[1], self.spec.half_sizes[1])):
            if not abs(val) <= half:
                raise BallOffPlate(self.name, f"ball left the plate at {var}={val:.4f} m "
                                   f"(u={y[0]:.4f} m, v={y[1]:.4f} m)", variable=var,
                                   time=t_end, expected=f"|{var}| <= {half} m")

    def _pose_key(self, tau):
        """(alpha, beta, alpha', beta') of the prescribed plate at tau after the step's
        start: what decides whether the next step's inputs continue the motion."""
        w = self._inputs_at(tau)
        return (w[0], w[3], w[1], w[4])

    def _carry_over_jump(self) -> None:
        """Where the new inputs do not continue the plate's motion (sampled inputs jump
        between ticks, see ``ExudynBallPlate._carry_over_jump`` in plant.py), do what the
        ``exudyn`` plant does, so that while the contact holds this is the same ball:

        * roll and slide -- the ball is carried rigidly with the plate
          (``kinematics.carry_with_plate``): its position and rate in plate coordinates,
          its angular velocity relative to the plate's (so the slip velocity too) and the
          absolute spin stay; the contact stays closed, and the solver is not
          re-initialised (the generalized-alpha accelerations are kept, as in plant.py);
        * fly -- nothing touches the ball: its inertial state stays. The jump only moves
          the plate under it; where that closes the gap (an O(h^3) step of the surface),
          the ball is put on the jumped surface and lands at the step's start (Newton's
          impact law, as any landing).
        """
        end = self._end_pose
        if end is None or not self._prescribed:
            return
        al, be, ald, bed = end
        a0, a1, _, b0, b1, _ = self.w
        if a0 == al and b0 == be and a1 == ald and b1 == bed:
            return
        self._end_pose = None
        self.jumps += 1
        s = self._sys
        if self.phase == FLY:
            gap = self._gap(s.q, 0.0)
            if gap < 0.0:
                # the jumped surface is above the ball: put the ball on it (the jump is an
                # artefact of sampling, as above) and let it land there
                A = self._plate(s.q, None, 0.0)[0]
                q = list(s.q)
                for k in range(3):
                    q[self._bi + k] -= gap * A[k][2]
                q, v, phase = self._impact(q, list(s.v), 0.0)
                self._restart(q, v, 0.0, phase)
            return
        A0 = rot_xyz(al, be, 0.0)
        W0 = omega_local(al, be, 0.0, ald, bed, 0.0)
        A1 = rot_xyz(a0, b0, 0.0)
        W1 = omega_local(a0, b0, 0.0, a1, b1, 0.0)
        i = self._bi
        qb, vb = carry_with_plate(A0, W0, A1, W1, s.q[i:i + 6], s.v[i:i + 6])
        s.q = s.q[:i] + qb + s.q[i + 6:]
        s.v = s.v[:i] + vb + s.v[i + 6:]
        sd = s.sd
        sd.SetODE2Coordinates(s.q)
        sd.SetODE2Coordinates_t(s.v)

    # --- plate and ball geometry -------------------------------------------------------
    def _inputs_at(self, tau):
        a0, a1, a2, b0, b1, b2 = self.w
        return (a0 + a1 * tau + 0.5 * a2 * tau * tau, a1 + a2 * tau, a2,
                b0 + b1 * tau + 0.5 * b2 * tau * tau, b1 + b2 * tau, b2)

    def _pose(self, tau):
        fast = self._sys.fast
        if fast is not None:   # the same, compiled
            return fast.inputs_pose(self.w, tau)
        w = self._inputs_at(tau)
        A = rot_xyz(w[0], w[3], 0.0)
        W = omega_local(w[0], w[3], 0.0, w[1], w[4], 0.0)
        return w, A, W

    def _plate(self, q, v, tau):
        """(A, Omega in plate axes) of the plate at tau; here prescribed (q, v unused)."""
        _, A, W = self._pose(tau)
        return A, W

    def _relative(self, q, v, tau):
        """Ball relative to the plate at tau: (A, W, rho, rho', omega_loc, dv), with rho
        the centre in plate axes (plate origin at the pivot), rho' its plate-frame rate
        and dv the velocity of the ball's lowest point minus that of the plate point under
        it (plate axes)."""
        A, W = self._plate(q, v, tau)
        r = self.spec.ball.r
        i = self._bi
        fast = self._sys.fast
        if fast is not None:   # the same, compiled
            return (A, W, *fast.contact_relative(A, W, q, v, i, r))
        rho = mat_t_vec(A, q[i:i + 3])
        vl = mat_t_vec(A, v[i:i + 3])
        wr = cross(W, rho)
        rd = (vl[0] - wr[0], vl[1] - wr[1], vl[2] - wr[2])
        wl = mat_t_vec(A, v[i + 3:i + 6])
        P = (rho[0], rho[1], rho[2] - r)
        wp = cross(W, P)
        dv = (vl[0] - r * wl[1] - wp[0], vl[1] + r * wl[0] - wp[1], vl[2] - wp[2])
        return A, W, rho, rd, wl, dv

    def _minimal(self, rho, rd, wl):
        return (rho[0], rho[1] - self.spec.d, rd[0], rd[1], wl[2])

    def _roll_forces(self, q, v, tau):
        """(F_n, F_u, F_v) that rolling needs at (q, v, tau): the full model's own force."""
        A, W, rho, rd, wl, dv = self._relative(q, v, tau)
        return self._reaction(self._minimal(rho, rd, wl), self._inputs_at(tau))

    def _slide_normal(self, q, v, tau):
        """F_n of a sliding ball at (q, v, tau) (no u'', v'' in it)."""
        A, W, rho, rd, wl, dv = self._relative(q, v, tau)
        sp = self.spec
        return normal_force(sp.ball, sp.g, sp.d, self._minimal(rho, rd, wl),
                            self._inputs_at(tau))

    def _gap(self, q, tau):
        A, _ = self._plate(q, None, tau)
        i = self._bi
        return mat_t_vec(A, q[i:i + 3])[2] - self.spec.ball.r

    # --- building ----------------------------------------------------------------------
    def _new_system(self, w0):
        """A fresh Exudyn system and the bookkeeping of a run from t = 0:
        (exudyn, the plant's system holder, its multibody system)."""
        import exudyn as exu

        self.terminate()
        opts = self.spec.solver
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        s = self._sys = _System()
        s.SC, s.mbs, s.exu = SC, mbs, exu
        s.sub = opts.substeps
        s.hs = self.h / opts.substeps
        s.initialised = False
        self._built_with = list(w0)
        self._t0 = 0.0
        self.phase = None
        self.events = []
        self.reinits = 0
        self.steps = 0
        return exu, s, mbs

    def _build(self, w0) -> None:
        from exudyn import itemInterface as ii

        exu, s, mbs = self._new_system(w0)
        sp = self.spec
        ball, r = sp.ball, sp.ball.r
        m, J = ball.m, ball.J
        ic = sp.initial
        opts = sp.solver
        self.w = list(w0)
        self.jumps = 0
        self._end_pose = None

        # initial state as builder.py, lifted by gap0 along the plate normal
        _, A, Om = self._pose(0.0)
        u0, v0 = ic.get("u0", 0.0), ic.get("v0", 0.0)
        ud0, vd0 = ic.get("u_dot0", 0.0), ic.get("v_dot0", 0.0)
        rho = (u0, v0 + sp.d, r + self.gap0)
        wr = cross(Om, rho)
        c0 = mat_vec(A, rho)
        vc0 = mat_vec(A, (ud0 + wr[0], vd0 + wr[1], wr[2]))
        w0l = (Om[0] - vd0 / r, Om[1] + ud0 / r, Om[2] + ic.get("omega_w0", 0.0))
        wg0 = mat_vec(A, w0l)

        gnd = mbs.AddNode(ii.NodePointGround())
        mgv = mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=gnd))
        nc = mbs.AddNode(ii.NodePoint(referenceCoordinates=[0.0] * 3, initialCoordinates=list(c0),
                                      initialVelocities=list(vc0)))
        nw = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=3,
                                            referenceCoordinates=[0.0] * 3,
                                            initialCoordinates=[0.0] * 3,
                                            initialCoordinates_t=list(wg0)))
        # the friction force and its moment enter as the object's generalized force
        ob = mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[nc, nw],
                                                massMatrix=np.diag([m, m, m, J, J, J]),
                                                forceVector=[0.0] * 6))
        mz = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nc, coordinate=2))
        mbs.AddLoad(ii.LoadCoordinate(markerNumber=mz, load=-m * sp.g))
        mb = mbs.AddMarker(ii.MarkerObjectODE2Coordinates(objectNumber=ob))
        s.ball_object = ob
        s.normal = mbs.AddObject(ii.ObjectConnectorCoordinateVector(
            markerNumbers=[mgv, mb], scalingMarker0=np.zeros((1, 0)),
            scalingMarker1=np.zeros((1, 6)), offset=[r]))
        s.slip = mbs.AddObject(ii.ObjectConnectorCoordinateVector(
            markerNumbers=[mgv, mb], scalingMarker0=np.zeros((2, 0)),
            scalingMarker1=np.zeros((2, 6)), offset=[0.0, 0.0], velocityLevel=True))
        mbs.Assemble()
        if mbs.GetNodeODE2Index(nc) != 0:
            raise RuntimeError("unexpected coordinate order in the Exudyn system")

        attach_solver(s, exu, opts)

        q = list(c0) + [0.0] * 3
        v = list(vc0) + list(wg0)
        s.q, s.v, s.a = q, v, [0.0] * 6
        # initial phase: airborne if lifted, else what the contact demands at t = 0
        if self.gap0 > 0.0:
            phase = FLY
        else:
            phase = self._contact_phase(q, v, 0.0)
        self._tau = 0.0
        self._restart(q, v, 0.0, phase)
        self._y = self._compute_outputs(0.0)

    def set_ball_state(self, centre, velocity, omega) -> None:
        """Put the ball (centre, its velocity and the angular velocity, all global) at the
        current instant, after ``setup``; the phase follows: fly above the plate, else
        what the contact demands (slide if it slips). For studies and tests of states the
        initial conditions cannot give (a ball that slips). Give the inputs at t = 0 as
        ``initial_inputs``: otherwise the first step rebuilds the system from the settings
        and this state is lost."""
        s = self._sys
        i = self._bi
        q, v = list(s.q), list(s.v)
        q[i:i + 3] = [float(x) for x in centre]
        v[i:i + 6] = [float(x) for x in velocity] + [float(x) for x in omega]
        tau = self._tau
        phase = FLY if self._gap(q, tau) > 0.0 else self._contact_phase(q, v, tau)
        self._restart(q, v, tau, phase)
        self._y = self._compute_outputs(tau)

    # --- phases ------------------------------------------------------------------------
    def _contact_phase(self, q, v, tau):
        """Phase of a ball touching the plate with zero normal rate: fly if the plate would
        have to pull, slide if rolling would need more than mu F_n, else roll (slide also
        if it slips)."""
        dv = self._relative(q, v, tau)[5]
        if math.hypot(dv[0], dv[1]) > SLIP_EPS:
            return FLY if self._slide_normal(q, v, tau) < 0.0 else SLIDE
        F_n, F_u, F_v = self._roll_forces(q, v, tau)
        if F_n < 0.0:
            return FLY
        if math.hypot(F_u, F_v) > self.mu * F_n:
            return SLIDE
        return ROLL

    def _restart(self, q, v, tau, phase):
        """Set the state (q, v) at tau in the phase and initialise the solver there."""
        s = self._sys
        exu, mbs, sd = s.exu, s.mbs, s.sd
        if phase != self.phase:
            self.events.append((self.t0 + self._t0 + tau, self.phase, phase))
        self.phase = phase
        self._F_end = None
        if phase != SLIDE:
            self._clear_friction()
        mbs.SetObjectParameter(s.normal, "activeConnector", phase != FLY)
        mbs.SetObjectParameter(s.slip, "activeConnector", phase == ROLL)
        CT = exu.ConfigurationType
        sd.SetODE2Coordinates(list(q), configuration=CT.Initial)
        sd.SetODE2Coordinates_t(list(v), configuration=CT.Initial)
        sd.SetODE2Coordinates(list(q), configuration=CT.Current)
        sd.SetODE2Coordinates_t(list(v), configuration=CT.Current)
        s.q, s.v = list(q), list(v)
        s.a = [0.0] * len(q)
        # constraint rows and friction at the restart instant (initial accelerations)
        self._set_phase_terms(tau, 0.0)
        ti = s.settings.timeIntegration
        # the solver's step size is set by its initialisation (end - start): always the
        # full solver step; a shorter first step is the solver stopping at it.endTime
        ti.startTime = self._t0 + tau
        ti.endTime = self._t0 + tau + s.hs
        if not s.solver.InitializeSolver(mbs, s.settings):
            raise SimulationError(self.name, "Exudyn solver did not initialise: "
                                  + s.solver.GetErrorString().strip(),
                                  time=self.t0 + self._t0 + tau)
        s.initialised = True
        self.reinits += 1
        read_state(s)

    def _set_phase_terms(self, tau, dt):
        """Before a solver step from tau - dt to tau (dt = 0: at the restart instant):
        roll and slide, the contact rows with the plate pose at tau and the ball position
        predicted there; slide, the friction force at the state predicted for the step's
        end (the solver satisfies the equations of motion there: second order, checked
        against an independent integration in the tests)."""
        s = self._sys
        mbs = s.mbs
        q, v, a = s.q, s.v, s.a
        phase = self.phase
        if phase == FLY:
            return
        _, A, W = self._pose(tau)
        r = self.spec.ball.r
        if s.fast is not None:   # the same, compiled
            nrow, rows, off = s.fast.pose_rows(A, W, q, v, a, dt, r)
            set_plate_parameters(s, nrow, rows, off if phase == ROLL else None)
        else:
            set_plate_rows(s, A, W, predicted_centre(q, v, a, dt), r, slip=phase == ROLL)
        if phase == ROLL:
            return
        # slide: Coulomb friction at the state predicted for the step's end (the
        # generalized-alpha solver satisfies the equations of motion at the step's end)
        tm, hm = tau, dt
        qm = predicted(q, v, a, hm)
        vm = [v[i] + hm * a[i] for i in range(len(q))]
        s_now = self._relative(q, v, tau - dt)[5] if dt > 0.0 else None
        f_loc = self._friction(qm, vm, tm, s_now)
        _, Am, _ = self._pose(tm)
        F = mat_vec(Am, f_loc)
        n = (Am[0][2], Am[1][2], Am[2][2])
        M = cross((-r * n[0], -r * n[1], -r * n[2]), F)
        mbs.SetObjectParameter(s.ball_object, "forceVector", list(F) + list(M))

    def _friction(self, q, v, tau, s_start=None):
        """Coulomb friction on a sliding ball in plate axes (u, v, 0): mu F_n against the
        slip; at vanishing slip, along the force that rolling would need. ``s_start``: the
        slip at the step's start; where the slip predicted at (q, v) has turned against it,
        the slip ends inside the step and the friction keeps the starting direction (the
        reversal is then located as the slide -> roll event)."""
        dv = self._relative(q, v, tau)[5]
        Fn = self._slide_normal(q, v, tau)
        if Fn <= 0.0:
            return (0.0, 0.0, 0.0)
        if (s_start is not None and math.hypot(s_start[0], s_start[1]) > SLIP_EPS
                and s_start[0] * dv[0] + s_start[1] * dv[1] <= 0.0):
            dv = s_start
        sn = math.hypot(dv[0], dv[1])
        if sn > SLIP_EPS:
            k = -self.mu * Fn / sn
            return (k * dv[0], k * dv[1], 0.0)
        _, Fu, Fv = self._roll_forces(q, v, tau)
        ft = math.hypot(Fu, Fv)
        if ft == 0.0:
            return (0.0, 0.0, 0.0)
        k = self.mu * Fn / ft
        return (k * Fu, k * Fv, 0.0)

    # --- stepping with events ----------------------------------------------------------
    def _solve_to(self, tau1):
        """Advance from the current state to tau1 (step-relative time), phase changes
        located and handled on the way."""
        s = self._sys
        ta = self._tau
        for _ in range(MAX_EVENTS):
            dt = tau1 - ta
            if dt <= 1e-15:
                return
            q0, v0, a0 = s.q, s.v, s.a
            self._F_end = None
            self._set_phase_terms(tau1, dt)
            it = s.it
            it.currentStepSize = dt
            it.endTime = self._t0 + tau1
            try:
                ok = s.solver.SolveSteps(s.mbs, s.settings)
            except Exception as exc:
                raise SimulationError(self.name, f"Exudyn step failed: {exc}",
                                      time=self.t0 + self._t0 + tau1) from exc
            if not ok:
                raise SimulationError(self.name, "Exudyn step failed: "
                                      + s.solver.GetErrorString().strip(),
                                      time=self.t0 + self._t0 + tau1)
            read_state(s)
            ev = self._event(ta, q0, v0, a0, tau1)
            if ev is None:
                self._tau = tau1
                return
            te, q, v, phase = ev
            self._restart(q, v, te, phase)
            ta = self._tau = te
        raise SimulationError(self.name, f"more than {MAX_EVENTS} contact events in one "
                              "solver step", time=self.t0 + self._t0 + tau1,
                              expected="a finite number of impacts (check contact.restitution)")

    def _event(self, ta, q0, v0, a0, tb):
        """First phase change in (ta, tb] or None: (t_event, q, v, new phase)."""
        s = self._sys
        q1, v1, a1 = s.q, s.v, s.a
        dt = tb - ta
        phase = self.phase

        def state(t):
            x = (t - ta) / dt
            q = _hermite(q0, [dt * z for z in v0], q1, [dt * z for z in v1], x)
            v = _hermite(v0, [dt * z for z in a0], v1, [dt * z for z in a1], x)
            return q, v

        if phase == FLY:
            # exact parabola from the step's start (gravity only) against the exact pose
            g = self.spec.g

            bi = self._bi

            def fly(t):
                # the ball on its parabola; a plate body (coordinates before the ball's)
                # on the step's Hermite interpolant
                x = t - ta
                q, v = state(t) if bi else (list(q0), list(v0))
                for i in range(bi, bi + 3):
                    q[i] = q0[i] + v0[i] * x
                    q[i + 3] = q0[i + 3] + v0[i + 3] * x
                    v[i], v[i + 3] = v0[i], v0[i + 3]
                q[bi + 2] -= 0.5 * g * x * x
                v[bi + 2] = v0[bi + 2] - g * x
                return q, v

            def gap(t):
                return self._gap(fly(t)[0], t)
            gap_b = self._gap(q1, tb)
            if gap_b >= 0.0:
                # both ends above the plate: a ball that approached and recedes again may
                # still have grazed through it inside the step (a fast plate)
                vn_a = self._relative(q0, v0, ta)[5][2]
                vn_b = self._relative(q1, v1, tb)[5][2]
                if not vn_a < 0.0 < vn_b:
                    return None
                lo, hi = ta, tb
                for _ in range(60):          # golden section for the lowest point
                    m1, m2 = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
                    if gap(m1) < gap(m2):
                        hi = m2
                    else:
                        lo = m1
                tmin = 0.5 * (lo + hi)
                if gap(tmin) >= 0.0:
                    return None
                tb, gap_b = tmin, gap(tmin)
            gap_a = self._gap(q0, ta)
            fb = gap(tb)
            te = _root(gap, ta, max(gap_a, 0.0), tb, fb if fb < 0.0 else gap_b)
            q, v = fly(te)
            return (te,) + self._impact(q, v, te)

        candidates = []
        if phase == ROLL:
            Fn1, Fu1, Fv1 = self._F_end = self._roll_forces(q1, v1, tb)
            lift = lambda t: self._roll_forces(*state(t), t)[0]  # noqa: E731

            def stick_margin(t):
                Fn, Fu, Fv = self._roll_forces(*state(t), t)
                return self.mu * Fn - math.hypot(Fu, Fv)
            if Fn1 < 0.0:
                candidates.append((lift, FLY))
            if self.mu * Fn1 - math.hypot(Fu1, Fv1) < 0.0:
                candidates.append((stick_margin, SLIDE))
        else:  # SLIDE
            Fn1 = self._slide_normal(q1, v1, tb)
            if Fn1 < 0.0:
                candidates.append((lambda t: self._slide_normal(*state(t), t), FLY))
            s0 = self._relative(q0, v0, ta)[5]
            s1 = self._relative(q1, v1, tb)[5]
            n0 = math.hypot(s0[0], s0[1])
            if n0 > SLIP_EPS and s0[0] * s1[0] + s0[1] * s1[1] <= 0.0:
                e0 = (s0[0] / n0, s0[1] / n0)

                def along(t):
                    dv = self._relative(*state(t), t)[5]
                    return dv[0] * e0[0] + dv[1] * e0[1]
                candidates.append((along, ROLL))
        if not candidates:
            return None
        best = None
        for f, to in candidates:
            fa = f(ta)
            te = ta if fa < 0.0 else _root(f, ta, fa, tb, f(tb))
            if best is None or te < best[0]:
                best = (te, to)
        te, to = best
        q, v = state(te)
        if to == ROLL:
            v = self._stick_impulse(q, v, te)
            to = self._contact_phase(q, v, te)
        elif to == SLIDE:
            # a slide that starts from rolling may at once need to lift off
            if self._slide_normal(q, v, te) < 0.0:
                to = FLY
        return te, q, v, to

    def _stick_impulse(self, q, v, tau):
        """Velocities after the tangential impulse at the contact that makes the slip zero."""
        A, W, _, _, _, dv = self._relative(q, v, tau)
        return self._apply_impulse(q, v, tau, A, (dv[0], dv[1]), 0.0, full_stick=True)[0]

    def _apply_impulse(self, q, v, tau, A, s, Pn, full_stick):
        """Impulse (P_u, P_v, P_n) at the contact point (plate axes): the tangential part
        stops the slip s if Coulomb allows (|P_t| <= mu P_n) or full_stick, else
        -mu P_n s/|s|. Returns (new v, stuck). The prescribed plate takes any impulse."""
        m, J, r = self.spec.ball.m, self.spec.ball.J, self.spec.ball.r
        k = 1.0 / m + r * r / J
        Pu, Pv = -s[0] / k, -s[1] / k
        stuck = True
        if not full_stick:
            Pt = math.hypot(Pu, Pv)
            lim = self.mu * Pn
            if Pt > lim:
                sn = math.hypot(s[0], s[1])
                Pu, Pv = -lim * s[0] / sn, -lim * s[1] / sn
                stuck = False
        dvc = mat_vec(A, (Pu / m, Pv / m, Pn / m))
        # moment of the impulse about the centre: (-r e_w) x P = r (P_v, -P_u, 0)
        dw = mat_vec(A, (r * Pv / J, -r * Pu / J, 0.0))
        v = list(v)
        for i in range(3):
            v[i] += dvc[i]
            v[3 + i] += dw[i]
        return v, stuck

    def _impact(self, q, v, tau):
        """Landing at tau: Newton's restitution with Coulomb-limited tangential impulse."""
        A, W, rho, _, _, dv = self._relative(q, v, tau)
        vn = min(dv[2], 0.0)
        Pn = -(1.0 + self.e) * self._normal_mass(q, tau, A) * vn
        v, stuck = self._apply_impulse(q, v, tau, A, (dv[0], dv[1]), Pn, full_stick=False)
        rebound = -self.e * vn
        self.events.append((self.t0 + self._t0 + tau, FLY, "impact"))
        if rebound > self.spec.g * self._sys.hs:
            return q, v, FLY
        # too slow to leave again: stays in contact with zero normal rate, on the surface
        # (the ball's normal rate set to the plate's: a plate body keeps its velocity)
        n = (A[0][2], A[1][2], A[2][2])
        dn = -self._relative(q, v, tau)[5][2]
        q = list(q)
        gap = rho[2] - self.spec.ball.r
        bi = self._bi
        for i in range(3):
            v[bi + i] += dn * n[i]
            q[bi + i] -= gap * n[i]
        return q, v, self._contact_phase(q, v, tau)

    def _normal_mass(self, q, tau, A):
        """Effective mass of the contact along the normal (the prescribed plate: m)."""
        return self.spec.ball.m

    def _clear_friction(self):
        s = self._sys
        s.mbs.SetObjectParameter(s.ball_object, "forceVector", [0.0] * 6)

    # --- outputs -----------------------------------------------------------------------
    def _compute_outputs(self, tau):
        s = self._sys
        q, v = s.q, s.v
        A, W, rho, rd, wl, dv = self._relative(q, v, tau)
        w = self._inputs_at(tau)
        sp = self.spec
        mn = self._minimal(rho, rd, wl)
        if self.phase == ROLL:
            F = self._F_end
            # the event check of the last solver step computed them at this very state
            F_n, F_u, F_v = F if F is not None else self._reaction(mn, w)
            gap = 0.0
        elif self.phase == SLIDE:
            F_n = normal_force(sp.ball, sp.g, sp.d, mn, w)
            F_u, F_v, _ = self._friction(q, v, tau)
            gap = 0.0
        else:
            F_n = F_u = F_v = 0.0
            gap = rho[2] - sp.ball.r
        return [mn[0], mn[1], mn[2], mn[3], wl[0], wl[1], wl[2], F_n, F_u, F_v,
                w[0], w[3], w[1], w[4], gap, math.hypot(dv[0], dv[1]), math.hypot(F_u, F_v)]


def make_exudyn_contact_plant(params: dict | None = None, name: str = "plant",
                              initial_inputs: dict | None = None) -> ExudynContactPlate:
    """``exudyn-contact``: the kinematic multibody plant with unilateral contact, Coulomb
    friction and restitution. Settings: those of ``make_exudyn_plant`` plus
    ``contact.mu`` (Coulomb coefficient, default 0.4, ``inf``: never slides),
    ``contact.restitution`` (0..1, default 0.5) and ``gap0`` (m, initial height of the
    ball's lowest point above the plate, default 0)."""
    from cosim.models.ball import G, Ball

    params = dict(params or {})
    mu = parse_contact_mu(params.pop("contact.mu", MU_DEFAULT), name)
    extra = {}
    for key in ("contact.restitution", "gap0"):
        if key in params:
            extra[key] = parse_float(key, params.pop(key), name)
    base = {k: v for k, v in params.items()}
    check_keys(base, CONTACT_KEYS, name)
    base, num, ball, opts = _common(base, KINEMATIC_KEYS, name, Ball())
    e = extra.get("contact.restitution", RESTITUTION_DEFAULT)
    if not 0.0 <= e <= 1.0:
        raise ConfigurationError(name, f"contact.restitution={e!r}",
                                 variable="contact.restitution", expected="a number in [0, 1]")
    gap0 = extra.get("gap0", 0.0)
    if not (0.0 <= gap0 < math.inf):
        raise ConfigurationError(name, f"gap0={gap0!r}", variable="gap0",
                                 expected="a height >= 0 in m")
    spec = PlantSpec(mode="kinematic", ball=ball, g=num.get("g", G), d=num.get("d", 0.0),
                     half_sizes=_half_sizes(name, num, (math.inf, math.inf)),
                     initial={k: num.get(k, 0.0) for k in ("u0", "v0", "u_dot0", "v_dot0",
                                                            "omega_w0")}, solver=opts)
    return ExudynContactPlate(spec, mu=mu, restitution=e, gap0=gap0, name=name,
                              initial_inputs=initial_inputs)


__all__ = ["ExudynContactPlate", "make_exudyn_contact_plant", "CONTACT_OUTPUTS",
           "CONTACT_KEYS", "ROLL", "SLIDE", "FLY"]
