"""The Exudyn multibody ball on plate as a component of the master.

One builder (builder.py), two configurations:

* ``kinematic`` -- Rentsch's robot: the plate angles follow the inputs alpha, alpha_dot,
  alpha_ddot, beta, beta_dot, beta_ddot. Inside a communication step the plate moves on
  the Taylor polynomial of the inputs held at the step's start,
  alpha(t0 + tau) = alpha + alpha_dot tau + alpha_ddot tau^2 / 2 (as the ModelPlant
  adapter does for the analytic models); its pose and rates at every solver step's end
  go into the contact constraints. Generalized-alpha sees the plate only there; at one
  solver step per tick its O(h_s^2) error on a fast prescribed rotation acts on the
  ball like a bias of -h_s^2 alpha''' / 12 in the plate's mean rate over each step (the
  trapezoidal rule's error on the rate): 1e-3 m on Rentsch's 20 deg wave, a quarter per
  halved solver step, whatever per-tick rule the source uses (README.md).
* ``ker`` -- Ker's MS actuators: the plate is a body, free on its central pivot, carrying
  the actuator forces F1, F2 (held over the step) as vertical forces at (a1, b1) and
  (a2, b2); the ball's contact forces load the plate.

The solver is initialised once per run; every solver step moves the end time and calls
``SolveSteps``, so the generalized-alpha state (the algorithmic accelerations) runs on
across communication steps. (Re-initialising per step, or SolveDynamic per step, resets
that state and is far less accurate.)
"""

from __future__ import annotations

import array
import math
from dataclasses import dataclass, field

from cosim.core.component import Component
from cosim.models.motion import extrapolate
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.models.ball import Ball, G
from cosim.models.base import FORCE_INPUTS, KINEMATIC_INPUTS
from cosim.models.plate import ensure_on_plate
from cosim.models.contact import MU_DEFAULT, contact_forces_ker_full
from cosim.models.compiled import kinematic_reaction, twin_parameters
from cosim.models.ker import KerParams
from cosim.models.ker_full import KerFull

from .builder import (consistent_accelerations, finalize, predicted_centre,
                      read_state, set_body_rows, set_plate_parameters, set_plate_rows,
                      set_predicted_body_rows, simulation_settings)
from .kinematics import carry_with_plate, cross, mat_t_vec, mat_vec, omega_local, rot_xyz

#: (angle, rate, acceleration) indices of alpha and beta in KINEMATIC_INPUTS
_TRIPLES = ((0, 1, 2), (3, 4, 5))

# F_t comes last: it was added after the others, and recorded column indices stay
KINEMATIC_OUTPUTS = ("u", "v", "u_dot", "v_dot", "omega_u", "omega_v", "omega_w",
                     "F_n", "F_u", "F_v", "alpha", "beta", "alpha_dot", "beta_dot", "F_t")
KER_OUTPUTS = ("u", "v", "u_dot", "v_dot", "theta_x", "theta_y", "theta_x_dot",
               "theta_y_dot", "omega_u", "omega_v", "omega_w", "F_n", "F_u", "F_v", "F_t")


@dataclass
class SolverOptions:
    """Integrator settings of the multibody plant.

    ``substeps``: solver steps per tick (1: the solver step is the 1 ms tick).
    ``spectral_radius``: generalized-alpha rho_infinity (1: no numerical damping).
    ``newton_relative``/``newton_absolute``: Newton tolerances.
    """

    substeps: int = 1
    spectral_radius: float = 0.9
    newton_relative: float = 1e-10
    newton_absolute: float = 1e-12

    def check(self, name: str) -> None:
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ConfigurationError(name, f"solver.substeps={self.substeps!r}",
                                     variable="solver.substeps", expected="a positive integer")
        self.substeps = int(self.substeps)
        if not 0.0 <= self.spectral_radius <= 1.0:
            raise ConfigurationError(name, f"solver.spectral_radius={self.spectral_radius!r}",
                                     variable="solver.spectral_radius",
                                     expected="a number in [0, 1]")
        if not 0.0 < self.newton_relative < 1e-2:
            raise ConfigurationError(name, f"solver.tolerance={self.newton_relative!r}",
                                     variable="solver.tolerance", expected="a number in (0, 0.01)")


@dataclass
class PlantSpec:
    """Everything the builder needs; the factories fill it from a params dict."""

    mode: str                       # "kinematic" or "ker"
    ball: Ball
    g: float = G
    d: float = 0.0                  # kinematic: pivot offset along v (m)
    ker: KerParams = field(default_factory=KerParams)
    J_pz: float | None = None       # ker: plate inertia about its normal (default J_py)
    half_sizes: tuple[float, float] = (math.inf, math.inf)
    initial: dict = field(default_factory=dict)
    solver: SolverOptions = field(default_factory=SolverOptions)


class ExudynBallPlate(Component):
    """A rigid ball rolling without slip on a rigid plate, integrated by Exudyn.

    Outputs (kinematic): u, v (m), u_dot, v_dot (m/s, time derivatives of the plate
    coordinates -- not the plate-frame components of the ball's velocity), omega_u,
    omega_v, omega_w (rad/s, the ball's absolute angular velocity in plate coordinates;
    omega_w is the spin), F_n, F_u, F_v (N, contact force of the plate on the ball in
    plate coordinates), alpha, beta (rad), alpha_dot, beta_dot (rad/s) of the plate,
    F_t = |(F_u, F_v)| (N).
    Outputs (ker): u, v, u_dot, v_dot, theta_x, theta_y, theta_x_dot, theta_y_dot as
    models/ker.py, then omega_u, omega_v, omega_w, F_n, F_u, F_v, F_t.

    The contact force is the one the plant's own motion implies, an expression of its
    state and input (no Lagrange multiplier): Newton's law for the ball centre
    (Rentsch eq 3.31) with the accelerations of the same physics at the state --
    kinematic, Rentsch's full model at (u, v, u', v', omega_w) and the plate motion of
    the tick's end (``models.rentsch_full.kinematic_reaction``); ker, the coupled ball
    and plate of ``models.ker_full.KerFull`` at the ball's and plate's state under the
    held forces (``contact_forces_ker_full``). The constraint multipliers, which ring
    from tick to tick after an acceleration jump of the inputs (generalized-alpha's
    Lagrange multipliers are not smooth in time), are :meth:`constraint_forces`.
    ``contact_mu`` (setting ``contact.mu``, default 0.4): the Coulomb coefficient, only
    exposed (this ball always rolls) for the run summaries.
    """

    feedthrough = False

    def __init__(self, spec: PlantSpec, name: str = "plant", initial_inputs: dict | None = None,
                 contact_mu: float = MU_DEFAULT):
        self.name = name
        self.spec = spec
        self.contact_mu = float(contact_mu)
        spec.solver.check(name)
        if spec.mode == "kinematic":
            self.inputs, self.outputs = KINEMATIC_INPUTS, KINEMATIC_OUTPUTS
        elif spec.mode == "ker":
            self.inputs, self.outputs = FORCE_INPUTS, KER_OUTPUTS
        else:
            raise ConfigurationError(name, f"mode {spec.mode!r}", variable="mode",
                                     expected="kinematic or ker")
        w0 = [0.0] * len(self.inputs)
        for k, val in (initial_inputs or {}).items():
            w0[self.input_index(k)] = float(val)
        self._w0 = tuple(w0)     # inputs at t = 0; every setup starts from them again
        self.w = list(w0)
        self._kin = spec.mode == "kinematic"
        # the force-driven plant's contact force: the same physics as an analytic model
        self._ker_model = None if self._kin else KerFull(
            ball=spec.ball, plate=spec.ker, g=spec.g, half_sizes=None, J_pz=spec.J_pz)
        # the kinematic plant's contact force: Rentsch's full model at its state
        self._reaction = kinematic_reaction(spec.ball, spec.g, spec.d) if self._kin else None
        self._sys = None
        self._built_with = None
        self._y = None
        self.h = None
        self.steps = 0
        self.cut_steps = 0      # solver steps that Exudyn had to cut (see do_step)
        self.jumps = 0          # ticks whose inputs moved the plate (see _carry_over_jump)
        self.force_jumps = 0    # ticks with new actuator forces (see _apply_forces)

    # --- protocol ----------------------------------------------------------------------
    def setup(self, h: float) -> None:
        # a new run: the initial inputs and state again, not the last run's inputs
        self.h = float(h)
        self.steps = 0
        self.cut_steps = 0
        self.jumps = 0
        self.force_jumps = 0
        self.w = list(self._w0)
        self._build(list(self.w))

    def set_inputs(self, values) -> None:
        self.w = list(values)

    def do_step(self, tick: int, n: int) -> None:
        if tick == 0 and self._kin and self.w != self._built_with:
            # the plate's initial angles and rates are the inputs at t = 0
            self._build(list(self.w))
        elif self._kin:
            self._carry_over_jump()
        s = self._sys
        if not self._kin and self.w != s.loads_applied:
            self._apply_forces()
        sub = self.spec.solver.substeps
        hs = s.hs
        base = tick * sub
        solver, mbs, settings, it = s.solver, s.mbs, s.settings, s.it
        last = n * sub
        for j in range(1, last + 1):
            t_end = (base + j) * hs
            if self._kin:
                # the last step ends exactly at n h: the pose the next tick starts from
                # is then bit for bit the one an exactly integrating source delivers
                self._set_kinematic(n * self.h if j == last else j * hs)
            else:
                self._set_coupled()
            it.endTime = t_end
            try:
                ok = solver.SolveSteps(mbs, settings)
            except Exception as exc:  # Exudyn raises on singular systems and the like
                raise SimulationError(self.name, f"Exudyn step failed: {exc}",
                                      time=self.t0 + t_end) from exc
            if not ok:
                raise SimulationError(self.name, "Exudyn step failed: "
                                      + solver.GetErrorString().strip(), time=self.t0 + t_end)
            if it.currentStepSize < 0.999 * hs:
                # Newton failed and the solver halved the step: the part-steps used the
                # contact coefficients of the full step's end. Counted, and the step size
                # is set back so that the next step is whole again.
                self.cut_steps += 1
                it.currentStepSize = hs
            read_state(s)
        self.steps += n * sub
        self._y = y = self._compute_outputs()
        hu, hv = self.spec.half_sizes
        if not (math.isfinite(sum(y)) and abs(y[0]) <= hu and abs(y[1]) <= hv):
            self._refuse(y, self.t0 + (tick + n) * self.h)

    def _refuse(self, y, t_end):
        for nm, val in zip(self.outputs, y):
            if not math.isfinite(val):
                raise SimulationError(self.name, "output is not finite", variable=nm,
                                      time=t_end, expected="a finite value")
        ensure_on_plate(self.name, (("u", y[0]), ("v", y[1])), self.spec.half_sizes, t_end)

    def get_outputs(self):
        return self._y

    def terminate(self) -> None:
        finalize(self._sys)

    # --- building ----------------------------------------------------------------------
    def _build(self, w0) -> None:
        from .builder import build_system  # imports exudyn

        self.terminate()
        s = self._sys = build_system(self.spec, w0, self.h, self.name)
        s.initialised = False
        self._built_with = list(w0)
        if s.fast is not None and not self._kin:
            # for s.fast.ker_forces: a float64 array, read by one copy at every step
            s.ker_p = array.array("d", twin_parameters(self._ker_model)[1])
        # constraint rows at the initial configuration, then the solver's initialisation
        # (initial accelerations); the state it leaves is t = 0
        sd = s.sd
        s.q = sd.GetODE2Coordinates().tolist()
        s.v = sd.GetODE2Coordinates_t().tolist()
        s.a = [0.0] * s.nq
        if self._kin:
            self._set_kinematic(0.0, predict=False)
        else:
            self._set_coupled(predict=False)
        if not s.solver.InitializeSolver(s.mbs, s.settings):
            raise SimulationError(self.name, "Exudyn solver did not initialise: "
                                  + s.solver.GetErrorString().strip(), time=0.0)
        s.initialised = True
        s.loads_applied = [0.0, 0.0]   # the loads the system was built and initialised with
        if not self._kin:   # what _apply_forces initialises with
            s.keep = simulation_settings(s.exu, self.spec.solver, s.hs)
            s.keep.timeIntegration.generalizedAlpha.computeInitialAccelerations = False
            s.initial = s.exu.ConfigurationType.Initial
        read_state(s)
        if self._kin:
            self._set_kinematic(0.0, predict=False)   # pose at t = 0 for the outputs
        self._y = self._compute_outputs()

    def _apply_forces(self) -> None:
        """New actuator forces (held over the step), and the accelerations they cause.

        Generalized-alpha takes the acceleration at a step's start from the end of the
        last step, which was computed with the old forces: it would integrate a force
        jump as a ramp over the step and keep a velocity error of (1 - gamma) h times the
        jump of the acceleration (measured: 1.5e-5 rad in the plate angle after one tick
        of 3 N, halving only with the step). So the solver's accelerations are computed
        anew for the current state and the new forces -- the equations of Exudyn's
        initial-acceleration step, solved here (``consistent_accelerations``, without
        its numerical derivative of the constraints, which is zero here) -- and a held
        force is integrated to second order like a smooth one (1e-11 rad after that
        tick). The constraints of the force-driven plant do not depend on time, so these
        accelerations are consistent (those of the kinematic plant would miss the
        plate's motion).
        """
        s = self._sys
        F1, F2 = self.w
        s.mbs.SetLoadParameter(s.loads[0], "loadVector", [0.0, 0.0, F1])
        s.mbs.SetLoadParameter(s.loads[1], "loadVector", [0.0, 0.0, F2])
        s.loads_applied = list(self.w)
        s.a = a = consistent_accelerations(s)
        # Exudyn sets its algorithmic accelerations only where it initialises, from the
        # initial state (they have no setter): the current state with the new
        # accelerations becomes the initial one, and the solver initialises from it
        # without a solve of its own (s.keep: computeInitialAccelerations off)
        # positional: a keyword costs pybind 3.7k instructions a call
        sd, initial = s.sd, s.initial
        sd.SetODE2Coordinates(s.q, initial)
        sd.SetODE2Coordinates_t(s.v, initial)
        sd.SetODE2Coordinates_tt(a, initial)
        it = s.it
        t = it.currentTime
        s.solver.InitializeSolverInitialConditions(s.mbs, s.keep)
        # it also sets the clock back to 0; the step size it sets, s.keep's one step over
        # [0, hs], is hs, which every step starts from (do_step)
        it.currentTime = t
        self.force_jumps += 1

    def _carry_over_jump(self) -> None:
        """Move the ball with the plate where the new inputs do not continue its motion.

        Inside a tick the plate follows the Taylor polynomial of the inputs held at the
        tick's start. An exactly integrating source (the servo) starts the next tick
        where the last one ended; a source that knows the motion holds the quadratic
        through its angles at both tick ends (``cosim.models.motion.tick_triple``), so the
        angle continues and only the rate jumps, by the change of the least-squares
        line's O(h^2 a''' / 12) from tick to tick (at most 1.4e-5 rad/s on Rentsch's
        20 deg wave, at the kinks of its acceleration); other sources (a sampled
        acceleration, an angle that jumps) move the plate under the ball by more. The
        analytic plants (cosim.plants.analytic.ModelPlant) integrate the ball's state
        relative to the plate, so there the ball jumps with the plate: u, v, u', v' and
        the absolute spin omega_w (plate coordinates) carry over, and omega_u, omega_v
        follow from the rolling condition with the new plate rate. This does the same to
        the inertial state of the multibody ball, so that both kinds of plant see one
        plate motion, and the contact stays closed (no gap, no slip) instead of being
        restored by an impulse of the solver.

        The generalized-alpha algorithmic accelerations are kept (Exudyn has no setter for
        them); their misalignment with the jumped pose costs O(h^2 jump) in position.
        """
        s = self._sys
        al, be, ald, bed, A0, W0 = s.pose
        a0, a1, _, b0, b1, _ = self.w
        if a0 == al and b0 == be and a1 == ald and b1 == bed:
            return
        self.jumps += 1
        A1 = rot_xyz(a0, b0, 0.0)
        W1 = omega_local(a0, b0, 0.0, a1, b1, 0.0)
        s.q, s.v = carry_with_plate(A0, W0, A1, W1, s.q, s.v)
        sd = s.sd
        sd.SetODE2Coordinates(s.q)
        sd.SetODE2Coordinates_t(s.v)
        s.pose = (a0, b0, a1, b1, A1, W1)

    def _set_kinematic(self, tau: float, predict: bool = True) -> None:
        """Plate pose at tau after the step's start; contact rows for that instant."""
        s = self._sys
        if s.fast is not None:  # the same, compiled
            s.pose, nrow, rows, off = s.fast.plate_rows(self.w, tau, s.q, s.v, s.a, s.hs,
                                                        self.spec.ball.r, predict)
            set_plate_parameters(s, nrow, rows, off)
            return
        al, ald, _, be, bed, _ = extrapolate(self.w, _TRIPLES, tau)
        A = rot_xyz(al, be, 0.0)
        W = omega_local(al, be, 0.0, ald, bed, 0.0)
        s.pose = (al, be, ald, bed, A, W)
        q, v, a = s.q, s.v, s.a
        c = predicted_centre(q, v, a, s.hs) if predict else (q[0], q[1], q[2])
        set_plate_rows(s, A, W, c, self.spec.ball.r)

    def _set_coupled(self, predict: bool = True) -> None:
        """Contact rows of the force-driven case at the predicted configuration."""
        s = self._sys
        if predict:
            set_predicted_body_rows(s, s.hs, self.spec.ball.r)
        else:
            set_body_rows(s, s.q, self.spec.ball.r)

    # --- outputs -----------------------------------------------------------------------
    def plate_state(self):
        """(A, Omega_loc, x_p, v_p, angles) of the plate at the current state."""
        s = self._sys
        if self._kin:
            al, be, ald, bed, A, W = s.pose
            return A, W, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (al, be, ald, bed)
        q, v = s.q, s.v
        if s.fast is not None:
            A, W = s.fast.body_pose(q, v)
        else:
            A = rot_xyz(q[3], q[4], q[5])
            W = omega_local(q[3], q[4], q[5], v[3], v[4], v[5])
        return A, W, (q[0], q[1], q[2]), (v[0], v[1], v[2]), (q[3], q[4], v[3], v[4])

    def _compute_outputs(self):
        s = self._sys
        A, W, xp, vp, (p0, p1, p0d, p1d) = self.plate_state()
        i = s.ball_index
        q, v = s.q, s.v
        if s.fast is not None:
            rho0, rho1, _, ud, vd, *wb = s.fast.relative(A, W, xp, vp, q, v, i)
        else:
            rho = mat_t_vec(A, (q[i] - xp[0], q[i + 1] - xp[1], q[i + 2] - xp[2]))
            vrel = mat_t_vec(A, (v[i] - vp[0], v[i + 1] - vp[1], v[i + 2] - vp[2]))
            wxr = cross(W, rho)
            ud, vd = vrel[0] - wxr[0], vrel[1] - wxr[1]
            wb = mat_t_vec(A, (v[i + 3], v[i + 4], v[i + 5]))
            rho0, rho1 = rho[0], rho[1]
        sp = self.spec
        u, vv = rho0, rho1 - sp.d
        if self._kin:
            # the plate's accelerations over the tick are the held inputs'
            w = (p0, p0d, self.w[2], p1, p1d, self.w[5])
            F_n, F_u, F_v = self._reaction((u, vv, ud, vd, wb[2]), w)
            return [u, vv, ud, vd, wb[0], wb[1], wb[2], F_n, F_u, F_v, p0, p1, p0d, p1d,
                    math.hypot(F_u, F_v)]
        # ker: theta_y = p0 (about x), theta_x = -p1 (about the turned y axis)
        X = (u, ud, -p1, -p1d, vv, vd, p0, p0d, wb[2])
        if s.fast is not None:
            F_n, F_u, F_v = s.fast.ker_forces(s.ker_p, X, self.w)
        else:
            F_n, F_u, F_v = contact_forces_ker_full(self._ker_model, X, self.w)
        return [u, vv, ud, vd, -p1, p0, -p1d, p0d, wb[0], wb[1], wb[2], F_n, F_u, F_v,
                math.hypot(F_u, F_v)]

    def constraint_forces(self):
        """(F_n, F_u, F_v) (N, plate axes) of the contact constraints' Lagrange
        multipliers at the current state: the solver's reaction, which rings from tick to
        tick after an acceleration jump of the inputs (not an output: see the class doc)."""
        s = self._sys
        mbs, OV = s.mbs, s.OV
        fn = mbs.GetObjectOutput(s.normal, OV.Force)    # one equation: a float
        ft = mbs.GetObjectOutput(s.slip, OV.Force)
        # the constraint force on the ball is -X1^T lambda: rows are n, t1, t2 (unit)
        return -float(fn), -float(ft[0]), -float(ft[1])

    # --- checks (not used in the step loop) --------------------------------------------
    def diagnostics(self) -> dict:
        """Contact checks at the current state.

        With dv the velocity of the ball's material point at the contact minus that of the
        plate's material point there, in plate coordinates: ``slip`` = |(dv_u, dv_v)|
        (m/s), ``normal_velocity`` = dv_w (m/s, the rate of the gap; the index-3 normal
        constraint holds the gap, not its rate, so this is the integrator's O(h^2));
        ``gap``: height of the ball centre above the plate surface minus r (m). For the
        force-driven plant the plate's velocity comes
        from Exudyn's body output at that point.
        """
        s = self._sys
        r = self.spec.ball.r
        A, W, xp, vp, _ = self.plate_state()
        i = s.ball_index
        c = tuple(s.q[i:i + 3])
        vc = tuple(s.v[i:i + 3])
        w = tuple(s.v[i + 3:i + 6])
        n = (A[0][2], A[1][2], A[2][2])
        P = (c[0] - r * n[0], c[1] - r * n[1], c[2] - r * n[2])
        wxn = cross(w, n)
        v_ball = (vc[0] - r * wxn[0], vc[1] - r * wxn[1], vc[2] - r * wxn[2])
        if self._kin:
            v_plate = cross(mat_vec(A, W), P)
        else:
            Ploc = mat_t_vec(A, (P[0] - xp[0], P[1] - xp[1], P[2] - xp[2]))
            v_plate = tuple(s.mbs.GetObjectOutputBody(s.plate_body, s.OV.Velocity, list(Ploc)))
        dv = mat_t_vec(A, [v_ball[k] - v_plate[k] for k in range(3)])
        rho = mat_t_vec(A, (c[0] - xp[0], c[1] - xp[1], c[2] - xp[2]))
        return {"slip": math.hypot(dv[0], dv[1]), "normal_velocity": dv[2], "gap": rho[2] - r}

    def energy(self) -> float:
        """Force-driven plant: kinetic plus potential energy of plate and ball (J); the
        plate's centre of mass is at the pivot, so only the ball has potential energy."""
        if self._kin:
            raise ConfigurationError(self.name, "energy() needs the force-driven plant")
        s = self._sys
        m, J = self.spec.ball.m, self.spec.ball.J
        q, v = s.q, s.v
        W = omega_local(q[3], q[4], q[5], v[3], v[4], v[5])
        Ixx, Iyy, Izz = s.plate_inertia
        return (0.5 * (Ixx * W[0] ** 2 + Iyy * W[1] ** 2 + Izz * W[2] ** 2)
                + 0.5 * m * (v[6] ** 2 + v[7] ** 2 + v[8] ** 2)
                + 0.5 * J * (v[9] ** 2 + v[10] ** 2 + v[11] ** 2) + m * self.spec.g * q[8])

    def ball_acceleration(self):
        """Acceleration of the ball centre (global, m/s^2) at the current state."""
        s = self._sys
        i = s.ball_index
        return tuple(s.a[i:i + 3])


__all__ = ["ExudynBallPlate", "PlantSpec", "SolverOptions", "KINEMATIC_OUTPUTS",
           "KER_OUTPUTS"]
