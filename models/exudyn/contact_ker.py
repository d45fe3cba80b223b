"""``exudyn-contact-ker``: the force-driven twin of ``exudyn-contact`` (models/exudyn/contact.py).

Ker's plate (Ker et al. §IV, Table 1; the configuration of ``make_exudyn_ker_plant``) is a
rigid body on its central pivot, driven by the actuator forces F1, F2 and loaded by the
ball, with unilateral contact, Coulomb friction and restitution. The phases, the event
location and the switching are those of ``exudyn-contact``; what changes is that the plate
is a body:

* **roll**: the contact rows of ``kinematics.coupled_rows`` (the normal one linearised at
  the configuration predicted for the step's end, as in ``plant.py``).
* **slide**: normal row only; the friction force acts on the ball (its generalized force)
  and, opposite, on the plate (a torque about the pivot, P x (-F)).
* **events** need the contact force of the *coupled* system as an expression of state and
  input. Given the plate's motion (p, p', p''), the ball is Rentsch's full model with
  alpha = p0, beta = p1 (the gimbal of the Rxyz plate with p2 = 0), so the force on the
  ball is ``contact_forces_kinematic`` -- affine in (p0'', p1''). The plate's own
  Lagrange equations (T = (Ixx cos^2 p1 + Izz sin^2 p1) p0'^2/2 + Iyy p1'^2/2)

      M00 p0'' + 2 (Izz - Ixx) s1 c1 p0' p1' = Q0,    Iyy p1'' - (Izz - Ixx) s1 c1 p0'^2 = Q1,

  with Q_k = tau_loc . G_k (G_0 = (cos p1, 0, sin p1), G_1 = (0, 1, 0)) for the actuator
  torques and the ball's reaction -F at the contact point, close a 2x2 linear system
  (sliding: 3x3 with F_n, the friction mu F_n along the slip).
* **impact** with the plate's inertia: the contact's inverse mass K (3x3, plate axes: the
  ball's 1/m + r^2/J terms plus the plate's G M^-1 G^T seen at the contact point) gives
  the impulse P with K P = (-s_u, -s_v, -(1 + e) v_n) (stick), or, where that needs more
  than mu P_n, P = P_n (-mu s/|s|, 1) with the normal row alone.

Outputs: ``KER_OUTPUTS`` of the force-driven plant up to ``F_v``, then ``gap``,
``slip_speed`` and ``F_t`` = |(F_u, F_v)| (N).
"""

from __future__ import annotations

import math

import numpy as np

from cosim.core.errors import ConfigurationError
from cosim.models.base import FORCE_INPUTS
from cosim.models.contact import MU_DEFAULT, RESTITUTION_DEFAULT, parse_contact_mu
from cosim.models.compiled import kinematic_reaction
from cosim.models.ker import KER_BALL, KerParams

from cosim.core.settings import check_keys, parse_float

from . import KER_KEYS, _common, _half_sizes
from .builder import attach_solver, predicted, set_body_rows
from .contact import FLY, ROLL, SLIDE, SLIP_EPS, ExudynContactPlate
from .kinematics import cross, mat_vec, omega_local, rot_xyz
from .plant import KER_OUTPUTS, PlantSpec

# as CONTACT_OUTPUTS: F_t after gap and slip_speed, so the older columns keep their index
CONTACT_KER_OUTPUTS = KER_OUTPUTS[:-1] + ("gap", "slip_speed", "F_t")
CONTACT_KER_KEYS = KER_KEYS + ("contact.mu", "contact.restitution", "gap0")


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class ExudynContactKerPlate(ExudynContactPlate):
    """Ball on Ker's force-driven plate, unilateral contact with friction and restitution.

    Inputs F1, F2 (N). Outputs ``CONTACT_KER_OUTPUTS``; ``phase``, ``events``, ``reinits``
    and ``set_ball_state`` as ``ExudynContactPlate``; ``energy()``: the system's
    mechanical energy (J).
    """

    inputs = FORCE_INPUTS
    outputs = CONTACT_KER_OUTPUTS
    _bi = 6
    _rebuild_on_inputs = False
    #: the plate is a body: it cannot jump between ticks, nothing to carry over
    _prescribed = False
    _mode = "ker"

    def __init__(self, spec: PlantSpec, mu: float = MU_DEFAULT,
                 restitution: float = RESTITUTION_DEFAULT, gap0: float = 0.0,
                 name: str = "plant", initial_inputs: dict | None = None):
        super().__init__(spec, mu, restitution, gap0, name, initial_inputs)
        # the ball's part of the coupled force: the full model on the plate's motion,
        # the pivot under the plate's centre
        self._reaction = kinematic_reaction(spec.ball, spec.g, 0.0)
        k = spec.ker
        self._I = (k.J_py, k.J_px, k.J_py if spec.J_pz is None else spec.J_pz)

    def do_step(self, tick: int, n: int) -> None:
        s = self._sys
        if self.w != s.loads_applied:   # Ker's controller holds its forces 10 ticks
            F1, F2 = s.loads_applied = list(self.w)
            s.mbs.SetLoadParameter(s.loads[0], "loadVector", [0.0, 0.0, F1])
            s.mbs.SetLoadParameter(s.loads[1], "loadVector", [0.0, 0.0, F2])
        super().do_step(tick, n)

    # --- the plate is a body ---------------------------------------------------------
    def _plate(self, q, v, tau):
        fast = self._sys.fast
        if fast is not None and v is not None:   # the same, compiled
            return fast.body_pose(q, v)
        A = rot_xyz(q[3], q[4], q[5])
        W = None if v is None else omega_local(q[3], q[4], q[5], v[3], v[4], v[5])
        return A, W

    def _inputs_at(self, tau):
        raise RuntimeError("the force-driven plate has no prescribed motion")

    def _plate_terms(self, q, v, A):
        """Mass matrix, velocity terms and actuator forces of the plate's two angles."""
        Ixx, Iyy, Izz = self._I
        s1, c1 = math.sin(q[4]), math.cos(q[4])
        p0d, p1d = v[3], v[4]
        M = ((Ixx * c1 * c1 + Izz * s1 * s1, 0.0), (0.0, Iyy))
        hvec = (2.0 * (Izz - Ixx) * s1 * c1 * p0d * p1d, -(Izz - Ixx) * s1 * c1 * p0d * p0d)
        ez = (A[2][0], A[2][1], A[2][2])            # global z in plate axes
        k = self.spec.ker
        tau = (0.0, 0.0, 0.0)
        for (px, py), F in (((k.a1, k.b1), self.w[0]), ((k.a2, k.b2), self.w[1])):
            t = _cross((px, py, 0.0), (F * ez[0], F * ez[1], F * ez[2]))
            tau = (tau[0] + t[0], tau[1] + t[1], tau[2] + t[2])
        G = ((c1, 0.0, s1), (0.0, 1.0, 0.0))
        Q = tuple(tau[0] * g[0] + tau[1] * g[1] + tau[2] * g[2] for g in G)
        return M, hvec, Q, G

    @staticmethod
    def _gen(G, P_loc, F_loc):
        """Generalized force on the plate's angles of a force F at the plate point P."""
        t = _cross(P_loc, F_loc)
        return tuple(t[0] * g[0] + t[1] * g[1] + t[2] * g[2] for g in G)

    def _ball_state(self, q, v):
        A, W, rho, rd, wl, dv = self._relative(q, v, 0.0)
        return A, rho, self._minimal(rho, rd, wl), dv

    def _roll_forces(self, q, v, tau):
        """Contact force of the coupled rolling system (plate axes): the plate's equations
        with the ball's reaction, the ball's force affine in the plate's accelerations."""
        sp = self.spec
        A, rho, mn, _ = self._ball_state(q, v)
        M, hvec, Q, G = self._plate_terms(q, v, A)
        p0, p1, p0d, p1d = q[3], q[4], v[3], v[4]
        f = lambda a0, a1: self._reaction(mn, (p0, p0d, a0, p1, p1d, a1))  # noqa: E731
        F0, Fa, Fb = f(0.0, 0.0), f(1.0, 0.0), f(0.0, 1.0)
        P = (rho[0], rho[1], rho[2] - sp.ball.r)
        # forces (F_n, F_u, F_v) -> plate-axes vector (F_u, F_v, F_n); the plate gets -F
        vec = lambda F: (-F[1], -F[2], -F[0])  # noqa: E731
        q0 = self._gen(G, P, vec(F0))
        qa = [x - y for x, y in zip(self._gen(G, P, vec(Fa)), q0)]
        qb = [x - y for x, y in zip(self._gen(G, P, vec(Fb)), q0)]
        # (M - C) p'' = Q + q0 - h
        a11, a12 = M[0][0] - qa[0], M[0][1] - qb[0]
        a21, a22 = M[1][0] - qa[1], M[1][1] - qb[1]
        r1, r2 = Q[0] + q0[0] - hvec[0], Q[1] + q0[1] - hvec[1]
        det = a11 * a22 - a12 * a21
        x0, x1 = (a22 * r1 - a12 * r2) / det, (a11 * r2 - a21 * r1) / det
        return tuple(F0[i] + (Fa[i] - F0[i]) * x0 + (Fb[i] - F0[i]) * x1 for i in range(3))

    def _slide_normal(self, q, v, tau):
        """F_n of the coupled sliding system: ball normal force affine in p'', plate
        equations with the reaction -F_n (mu d_u, mu d_v, 1), d the friction direction."""
        sp = self.spec
        A, rho, mn, dv = self._ball_state(q, v)
        sn = math.hypot(dv[0], dv[1])
        if sn > SLIP_EPS:
            d = (-dv[0] / sn, -dv[1] / sn)
        else:
            _, Fu, Fv = self._roll_forces(q, v, tau)
            ft = math.hypot(Fu, Fv) or 1.0
            d = (Fu / ft, Fv / ft)
        mu = self.mu if math.isfinite(self.mu) else 0.0
        M, hvec, Q, G = self._plate_terms(q, v, A)
        p0, p1, p0d, p1d = q[3], q[4], v[3], v[4]
        f = lambda a0, a1: self._reaction(mn, (p0, p0d, a0, p1, p1d, a1))[0]  # noqa: E731
        n0 = f(0.0, 0.0)
        na, nb = f(1.0, 0.0) - n0, f(0.0, 1.0) - n0
        P = (rho[0], rho[1], rho[2] - sp.ball.r)
        qe = self._gen(G, P, (mu * d[0], mu * d[1], 1.0))     # per unit F_n, on the ball
        # M p'' + F_n qe = Q - h ;  F_n - na p0'' - nb p1'' = n0
        Mx = np.array([[M[0][0], M[0][1], qe[0]], [M[1][0], M[1][1], qe[1]], [-na, -nb, 1.0]])
        rhs = np.array([Q[0] - hvec[0], Q[1] - hvec[1], n0])
        return float(np.linalg.solve(Mx, rhs)[2])

    # --- solver terms ------------------------------------------------------------------
    def _set_phase_terms(self, tau, dt):
        s = self._sys
        if self.phase == FLY:
            return
        q, v, a = s.q, s.v, s.a
        qs = predicted(q, v, a, dt)
        set_body_rows(s, qs, self.spec.ball.r, slip=self.phase == ROLL)
        if self.phase == ROLL:
            return
        mbs = s.mbs
        vs = [v[i] + dt * a[i] for i in range(12)]
        s_now = self._relative(q, v, tau - dt)[5] if dt > 0.0 else None
        f_loc = self._friction(qs, vs, tau, s_now)
        A = rot_xyz(qs[3], qs[4], qs[5])
        F = mat_vec(A, f_loc)
        n = (A[0][2], A[1][2], A[2][2])
        r = self.spec.ball.r
        Mb = cross((-r * n[0], -r * n[1], -r * n[2]), F)
        mbs.SetObjectParameter(s.ball_object, "forceVector", list(F) + list(Mb))
        Pg = (qs[6] - r * n[0], qs[7] - r * n[1], qs[8] - r * n[2])
        tp = cross(Pg, (-F[0], -F[1], -F[2]))
        mbs.SetLoadParameter(s.friction_torque, "loadVector", list(tp))

    def _clear_friction(self):
        s = self._sys
        s.mbs.SetObjectParameter(s.ball_object, "forceVector", [0.0] * 6)
        s.mbs.SetLoadParameter(s.friction_torque, "loadVector", [0.0, 0.0, 0.0])

    # --- impulses with the plate's inertia ---------------------------------------------
    def _contact_inverse_mass(self, q, v, A, rho):
        """K (3x3, plate axes): change of the contact's relative velocity per unit impulse
        on the ball (and its opposite on the plate); also the plate's response per unit."""
        sp = self.spec
        m, J, r = sp.ball.m, sp.ball.J, sp.ball.r
        M, _, _, G = self._plate_terms(q, v, A)
        P = (rho[0], rho[1], rho[2] - r)
        K = np.zeros((3, 3))
        dp = np.zeros((2, 3))
        for j in range(3):
            e = [0.0, 0.0, 0.0]
            e[j] = 1.0
            ball = [e[0] / m + r * r / J * e[0], e[1] / m + r * r / J * e[1], e[2] / m]
            Qp = self._gen(G, P, (-e[0], -e[1], -e[2]))
            d0, d1 = Qp[0] / M[0][0], Qp[1] / M[1][1]
            dW = (G[0][0] * d0, d1, G[0][2] * d0)
            pl = _cross(dW, P)
            K[:, j] = [ball[i] - pl[i] for i in range(3)]
            dp[:, j] = (d0, d1)
        return K, dp

    def _apply_P(self, q, v, A, P, dp):
        m, J, r = self.spec.ball.m, self.spec.ball.J, self.spec.ball.r
        dvc = mat_vec(A, (P[0] / m, P[1] / m, P[2] / m))
        dw = mat_vec(A, (r * P[1] / J, -r * P[0] / J, 0.0))
        v = list(v)
        for i in range(3):
            v[6 + i] += dvc[i]
            v[9 + i] += dw[i]
        dpv = dp @ np.asarray(P)
        v[3] += float(dpv[0])
        v[4] += float(dpv[1])
        return v

    def _stick_impulse(self, q, v, tau):
        A, W, rho, _, _, dv = self._relative(q, v, tau)
        K, dp = self._contact_inverse_mass(q, v, A, rho)
        P = np.linalg.solve(K, [-dv[0], -dv[1], 0.0])
        return self._apply_P(q, v, A, P, dp)

    def _impact(self, q, v, tau):
        A, W, rho, _, _, dv = self._relative(q, v, tau)
        K, dp = self._contact_inverse_mass(q, v, A, rho)
        vn = min(dv[2], 0.0)
        self.events.append((self._t0 + tau, FLY, "impact"))
        e = self.e
        if e * -vn <= self.spec.g * self._sys.hs:
            e = 0.0                     # too slow to fly again: stays in contact
        P = np.linalg.solve(K, [-dv[0], -dv[1], -(1.0 + e) * vn])
        sn = math.hypot(dv[0], dv[1])
        if P[2] < 0.0 or math.hypot(P[0], P[1]) > self.mu * P[2]:
            d = np.array([-dv[0] / sn, -dv[1] / sn, 0.0]) if sn > 0.0 else np.zeros(3)
            dirn = np.array([0.0, 0.0, 1.0]) + self.mu * d
            Pn = -(1.0 + e) * vn / float(K[2] @ dirn)
            P = Pn * dirn
        v = self._apply_P(q, v, A, P, dp)
        if e > 0.0:
            return q, v, FLY
        q = list(q)
        gap = rho[2] - self.spec.ball.r
        n = (A[0][2], A[1][2], A[2][2])
        for i in range(3):
            q[6 + i] -= gap * n[i]
        return q, v, self._contact_phase(q, v, tau)

    # --- building ----------------------------------------------------------------------
    def _build(self, w0) -> None:
        from exudyn import itemInterface as ii

        exu, s, mbs = self._new_system(w0)
        sp = self.spec
        ball, r = sp.ball, sp.ball.r
        m, J = ball.m, ball.J
        ic = sp.initial
        opts = sp.solver

        # plate (as builder.py, ker): theta_y = p0 about x, theta_x = -p1
        p0, p1 = ic.get("theta_y0", 0.0), -ic.get("theta_x0", 0.0)
        p0t, p1t = ic.get("theta_y_dot0", 0.0), -ic.get("theta_x_dot0", 0.0)
        gnd = mbs.AddNode(ii.NodePointGround())
        mgc = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=gnd, coordinate=0))
        npl = mbs.AddNode(ii.NodeRigidBodyRxyz(referenceCoordinates=[0.0] * 6,
                                               initialCoordinates=[0, 0, 0, p0, p1, 0],
                                               initialVelocities=[0, 0, 0, p0t, p1t, 0]))
        opl = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=npl, mass=1.0,
                                               inertia=[*self._I, 0, 0, 0]))
        for i in (0, 1, 2, 5):
            mi = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=npl, coordinate=i))
            mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[mgc, mi]))
        k = sp.ker
        s.loads = []
        for (px, py) in ((k.a1, k.b1), (k.a2, k.b2)):
            mk = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=opl, localPosition=[px, py, 0.0]))
            s.loads.append(mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=[0, 0, 0],
                                                          bodyFixed=False)))
        mr = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=opl, localPosition=[0.0, 0.0, 0.0]))
        s.friction_torque = mbs.AddLoad(ii.LoadTorqueVector(markerNumber=mr, loadVector=[0, 0, 0],
                                                            bodyFixed=False))
        # ball
        A = rot_xyz(p0, p1, 0.0)
        Om = omega_local(p0, p1, 0.0, p0t, p1t, 0.0)
        u0, v0 = ic.get("u0", 0.0), ic.get("v0", 0.0)
        ud0, vd0 = ic.get("u_dot0", 0.0), ic.get("v_dot0", 0.0)
        rho = (u0, v0, r + self.gap0)
        wr = cross(Om, rho)
        c0 = mat_vec(A, rho)
        vc0 = mat_vec(A, (ud0 + wr[0], vd0 + wr[1], wr[2]))
        w0l = (Om[0] - vd0 / r, Om[1] + ud0 / r, Om[2] + ic.get("omega_w0", 0.0))
        wg0 = mat_vec(A, w0l)
        nc = mbs.AddNode(ii.NodePoint(referenceCoordinates=[0.0] * 3, initialCoordinates=list(c0),
                                      initialVelocities=list(vc0)))
        nw = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=3,
                                            referenceCoordinates=[0.0] * 3,
                                            initialCoordinates=[0.0] * 3,
                                            initialCoordinates_t=list(wg0)))
        ob = mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[nc, nw],
                                                massMatrix=np.diag([m, m, m, J, J, J]),
                                                forceVector=[0.0] * 6))
        s.ball_object = ob
        mz = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nc, coordinate=2))
        mbs.AddLoad(ii.LoadCoordinate(markerNumber=mz, load=-m * sp.g))
        mb = mbs.AddMarker(ii.MarkerObjectODE2Coordinates(objectNumber=ob))
        m0 = mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=npl))
        s.normal = mbs.AddObject(ii.ObjectConnectorCoordinateVector(
            markerNumbers=[m0, mb], scalingMarker0=np.zeros((1, 6)),
            scalingMarker1=np.zeros((1, 6)), offset=[0.0]))
        s.slip = mbs.AddObject(ii.ObjectConnectorCoordinateVector(
            markerNumbers=[m0, mb], scalingMarker0=np.zeros((2, 6)),
            scalingMarker1=np.zeros((2, 6)), offset=[0.0, 0.0], velocityLevel=True))
        mbs.Assemble()
        if mbs.GetNodeODE2Index(nc) != 6 or mbs.GetNodeODE2Index(npl) != 0:
            raise RuntimeError("unexpected coordinate order in the Exudyn system")
        attach_solver(s, exu, opts)
        q = [0.0, 0.0, 0.0, p0, p1, 0.0] + list(c0) + [0.0] * 3
        v = [0.0, 0.0, 0.0, p0t, p1t, 0.0] + list(vc0) + list(wg0)
        s.q, s.v, s.a = q, v, [0.0] * 12
        for i, load in enumerate(s.loads):
            mbs.SetLoadParameter(load, "loadVector", [0.0, 0.0, self.w[i]])
        s.loads_applied = list(self.w)
        phase = FLY if self.gap0 > 0.0 else self._contact_phase(q, v, 0.0)
        self._tau = 0.0
        self._restart(q, v, 0.0, phase)
        self._y = self._compute_outputs(0.0)

    # --- outputs -----------------------------------------------------------------------
    def _compute_outputs(self, tau):
        s = self._sys
        q, v = s.q, s.v
        A, W, rho, rd, wl, dv = self._relative(q, v, tau)
        if self.phase == ROLL:
            F = self._F_end
            F_n, F_u, F_v = F if F is not None else self._roll_forces(q, v, tau)
            gap = 0.0
        elif self.phase == SLIDE:
            F_n = self._slide_normal(q, v, tau)
            F_u, F_v, _ = self._friction(q, v, tau)
            gap = 0.0
        else:
            F_n = F_u = F_v = 0.0
            gap = rho[2] - self.spec.ball.r
        return [rho[0], rho[1], rd[0], rd[1], -q[4], q[3], -v[4], v[3],
                wl[0], wl[1], wl[2], F_n, F_u, F_v, gap, math.hypot(dv[0], dv[1]),
                math.hypot(F_u, F_v)]

    def energy(self) -> float:
        """Kinetic plus potential energy of plate and ball (J); the plate's centre of mass
        is at the pivot."""
        s = self._sys
        q, v = s.q, s.v
        m, J = self.spec.ball.m, self.spec.ball.J
        W = omega_local(q[3], q[4], q[5], v[3], v[4], v[5])
        Ixx, Iyy, Izz = self._I
        return (0.5 * (Ixx * W[0] ** 2 + Iyy * W[1] ** 2 + Izz * W[2] ** 2)
                + 0.5 * m * (v[6] ** 2 + v[7] ** 2 + v[8] ** 2)
                + 0.5 * J * (v[9] ** 2 + v[10] ** 2 + v[11] ** 2) + m * self.spec.g * q[8])


def make_exudyn_contact_ker_plant(params: dict | None = None, name: str = "plant",
                                  initial_inputs: dict | None = None) -> ExudynContactKerPlate:
    """``exudyn-contact-ker``: the force-driven multibody plant (Ker's actuators and
    Table 1, as ``make_exudyn_ker_plant``) with unilateral contact, Coulomb friction and
    restitution; settings of ``make_exudyn_ker_plant`` plus ``contact.mu``,
    ``contact.restitution`` and ``gap0`` (as ``make_exudyn_contact_plant``)."""
    params = dict(params or {})
    mu = parse_contact_mu(params.pop("contact.mu", MU_DEFAULT), name)
    extra = {}
    for key in ("contact.restitution", "gap0"):
        if key in params:
            extra[key] = parse_float(key, params.pop(key), name)
    check_keys(params, CONTACT_KER_KEYS, name)
    params, num, ball, opts = _common(params, KER_KEYS, name, KER_BALL)
    table = KerParams()
    ker = KerParams(J_px=num.get("plate.J_px", table.J_px), J_py=num.get("plate.J_py", table.J_py))
    for key, val in (("plate.J_px", ker.J_px), ("plate.J_py", ker.J_py),
                     ("plate.J_pz", num.get("plate.J_pz", 1.0))):
        if not val > 0:
            raise ConfigurationError(name, f"{key}={val!r}", variable=key,
                                     expected="a positive moment of inertia")
    e = extra.get("contact.restitution", RESTITUTION_DEFAULT)
    if not 0.0 <= e <= 1.0:
        raise ConfigurationError(name, f"contact.restitution={e!r}",
                                 variable="contact.restitution", expected="a number in [0, 1]")
    gap0 = extra.get("gap0", 0.0)
    if not (0.0 <= gap0 < math.inf):
        raise ConfigurationError(name, f"gap0={gap0!r}", variable="gap0",
                                 expected="a height >= 0 in m")
    from cosim.models.ball import G
    keys = ("u0", "v0", "u_dot0", "v_dot0", "omega_w0", "theta_x0", "theta_y0",
            "theta_x_dot0", "theta_y_dot0")
    spec = PlantSpec(mode="ker", ball=ball, g=num.get("g", G), ker=ker,
                     J_pz=num.get("plate.J_pz"),
                     half_sizes=_half_sizes(name, num, (table.half_x, table.half_y)),
                     initial={k: num.get(k, 0.0) for k in keys}, solver=opts)
    return ExudynContactKerPlate(spec, mu=mu, restitution=e, gap0=gap0, name=name,
                                 initial_inputs=initial_inputs)


__all__ = ["ExudynContactKerPlate", "make_exudyn_contact_ker_plant", "CONTACT_KER_OUTPUTS",
           "CONTACT_KER_KEYS"]
