"""Builds the Exudyn system of the ball on the plate (imports exudyn; keep it lazy).

The ball (both configurations): a homogeneous sphere -- solid or thin shell -- has the
inertia tensor J I in every orientation, so Euler's equations in global coordinates are
exactly J omega' = torque (no gyroscopic term, no rotation parameters needed). The ball
is therefore an ObjectGenericODE2 with mass matrix diag(m, m, m, J, J, J) on two nodes:
a NodePoint for the centre c and a NodeGenericODE2 "rotor" of three coordinates whose
velocities are omega in global coordinates (their values, integrals of omega, are never
used). Gravity is a LoadCoordinate -m g on c_z. This replaces a rigid body on Euler
parameters, whose Newmark integration of the rotation costs a second-order error that
grows with the number of turns (measured: 2e-6 m after 2 s on a fixed tilted plate at
h = 1 ms, against 1e-14 m here).

The plate:

* kinematic -- not a body: its motion is prescribed, so it is a moving surface. Before
  every solver step the pose and rates at the step's end are evaluated from the held
  inputs (Taylor polynomial) and written into the contact constraints.
* ker -- ObjectRigidBody on a NodeRigidBodyRxyz at the pivot (the global origin),
  A = Rx(p0) Ry(p1) Rz(p2), p0 = theta_y, p1 = -theta_x free; x, y, z and p2 held at zero
  by CoordinateConstraints; body inertia diag(J_py, J_px, J_pz). The actuator forces are
  LoadForceVectors in global z at the plate points (a1, b1, 0) and (a2, b2, 0).

The contact (two ObjectConnectorCoordinateVector constraints on the coordinates of
ball and plate; their Lagrange multipliers are the contact forces):

* normal, index 3: n.(c - x_p) - r = 0. Kinematic: linear in c with the normal n at the
  step's end, exact. Ker: linearised about the configuration predicted for the step's
  end, q* = q + h q' + h^2/2 q''; the residual is second order in q - q* = O(h^3).
* no slip, velocity level: t_k . s = 0, k = 1, 2, linear in the velocities; the rows
  depend on the configuration and are evaluated at q* (the plate part exactly, in the
  kinematic case).

Exudyn sees only linear constraints whose matrices change between steps, so every
solver step runs in C++ (generalized-alpha, modified Newton).
"""

from __future__ import annotations

from operator import mul

import numpy as np

from .compiled import rows as compiled_rows
from .kinematics import (ball_rows, coupled_rows, mat_vec, omega_local,
                         plate_velocity_terms, rot_xyz)


class System:
    """What the component keeps of a built system (a plain namespace)."""

    fast = None   # the compiled rows, once attach_solver has run


def attach_solver(s, exu, opts) -> None:
    """The solver of a built system ``s`` (``s.mbs``, ``s.hs``): its settings
    (:func:`simulation_settings`), the solver, and the system's data and the solver's
    iteration record kept as ``s.sd``, ``s.it`` (each attribute read of
    ``mbs.systemData`` or ``solver.it`` makes a new Python wrapper, which the step loop
    would otherwise pay several times a step); ``s.fast``, the compiled rows
    (:mod:`.compiled`) or None."""
    s.fast = compiled_rows()
    s.settings = simulation_settings(exu, opts, s.hs)
    s.solver = exu.MainSolverImplicitSecondOrder()
    s.sd = s.mbs.systemData
    s.it = s.solver.it


def read_state(s) -> None:
    """The solver's current coordinates, velocities and accelerations into ``s.q``,
    ``s.v``, ``s.a`` (lists of floats: the step loop's arithmetic is on Python floats)."""
    sd = s.sd
    s.q = sd.GetODE2Coordinates().tolist()
    s.v = sd.GetODE2Coordinates_t().tolist()
    s.a = sd.GetODE2Coordinates_tt().tolist()


def plate_pose_ker(ic):
    """Gimbal angles (p0, p1) and their rates for Ker's theta_x, theta_y."""
    return ic["theta_y0"], -ic["theta_x0"], ic["theta_y_dot0"], -ic["theta_x_dot0"]


def simulation_settings(exu, opts, hs: float):
    """Exudyn's settings for stepping a plant one solver step of ``hs`` at a time:
    generalized-alpha with ``opts``' spectral radius, modified Newton with a Jacobian per
    step, a dense solver, no files, no output (every plant that builds a system uses
    these, so they step alike)."""
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = 1
    ti.startTime = 0.0
    ti.endTime = hs                     # the solver step; every step moves it.endTime
    ti.verboseMode = 0
    ti.stepInformation = 0
    ti.automaticStepSize = False
    ti.adaptiveStep = True              # a failed Newton solve halves the step
    ti.generalizedAlpha.spectralRadius = opts.spectral_radius
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.useModifiedNewton = True
    ti.newton.modifiedNewtonJacUpdatePerStep = True
    ti.newton.relativeTolerance = opts.newton_relative
    ti.newton.absoluteTolerance = opts.newton_absolute
    ss.linearSolver.solverType = exu.LinearSolverType.EigenDense
    ss.solution.file.write = False
    ss.solution.sensors.active = False
    ss.solution.restart.write = False
    ss.show.statistics = False
    ss.show.computationTime = False
    return ss


def finalize(s) -> None:
    """End a built system's solver (idempotent; a failure here must not hide the run's
    own error)."""
    if s is not None and s.initialised:
        try:
            s.solver.FinalizeSolver(s.mbs, s.settings)
        except Exception:
            pass
        s.initialised = False


def predicted(q, v, a, dt: float) -> list:
    """q + dt q' + dt^2 / 2 q'': the configuration predicted for a solver step's end,
    where the contact rows are evaluated (their residual is then O(dt^3))."""
    hh = 0.5 * dt * dt
    return [x + dt * y + hh * z for x, y, z in zip(q, v, a)]


def predicted_centre(q, v, a, dt: float) -> tuple:
    """The ball centre of :func:`predicted` (the system's first three coordinates), the
    same bits, without the rest: the kinematic plants' contact rows need only it."""
    hh = 0.5 * dt * dt
    return (q[0] + dt * v[0] + hh * a[0], q[1] + dt * v[1] + hh * a[1],
            q[2] + dt * v[2] + hh * a[2])


# The contact rows change between solver steps; they go to Exudyn as tuples (it takes
# them as they are; a numpy array per row costs more than the rest of the step's Python).

def set_plate_rows(s, A, W, c, r: float, slip: bool = True) -> None:
    """The contact rows of a prescribed plate at pose ``A`` with rate ``W`` (plate
    coordinates) for a ball centre ``c`` (the kinematic plants): the normal row and
    (``slip``) the no-slip rows with the plate's velocity at the contact point as their
    offset."""
    rows, nrow = ball_rows(A, r)
    off, _ = plate_velocity_terms(A, W, c, (0.0, 0.0, 0.0), r) if slip else (None, None)
    set_plate_parameters(s, (nrow,), rows, off)


def set_plate_parameters(s, nrow, rows, off) -> None:
    """The parameters of :func:`set_plate_rows` into the connectors (``off`` None: no
    slip rows; ``compiled.rows().plate_rows`` makes them too)."""
    mbs = s.mbs
    mbs.SetObjectParameter(s.normal, "scalingMarker1", nrow)
    if off is not None:
        mbs.SetObjectParameter(s.slip, "scalingMarker1", rows)
        mbs.SetObjectParameter(s.slip, "offset", off)


def set_body_rows(s, qs, r: float, slip: bool = True) -> None:
    """The contact rows of a plate that is a body (the force-driven plants) at the
    configuration ``qs`` (plate node, then ball): the normal row linearised there,
    grad g . q = grad g . qs - g, and (``slip``) the no-slip rows."""
    p = (body_parameters(qs, r) if s.fast is None
         else s.fast.body_rows(qs, qs, qs, 0.0, r, False))
    _set_body_parameters(s, p, slip)


def body_parameters(qs, r: float) -> tuple:
    """What :func:`set_body_rows` sets: the normal connector's scalingMarker0,
    scalingMarker1 and offset, the slip connector's scalingMarker0 and scalingMarker1,
    and the three rows on the free coordinates (p0, p1, the ball's six; 24 floats) that
    :func:`consistent_accelerations` reads (``compiled.rows().body_rows``, the same)."""
    sp, sb, npl, nb, g = coupled_rows(qs[:6], qs[6:], r)
    # ObjectConnectorCoordinateVector: X1 q1 - X0 q0 - offset = 0
    off = sum(map(mul, npl + nb, qs)) - g
    rows = (npl[3], npl[4], *nb, sp[0][3], sp[0][4], *sb[0], sp[1][3], sp[1][4], *sb[1])
    return (([-x for x in npl],), (nb,), (off,), ([-x for x in sp[0]], [-x for x in sp[1]]),
            sb, rows)


def set_predicted_body_rows(s, dt: float, r: float) -> None:
    """:func:`set_body_rows` with slip at ``predicted(s.q, s.v, s.a, dt)``, the same bits
    (compiled, the prediction too)."""
    if s.fast is None:
        set_body_rows(s, predicted(s.q, s.v, s.a, dt), r)
    else:
        _set_body_parameters(s, s.fast.body_rows(s.q, s.v, s.a, dt, r, True), True)


def _set_body_parameters(s, p, slip: bool) -> None:
    n0, n1, off, s0, s1, s.rows = p   # the rows on the free coordinates, for the solve
    mbs = s.mbs
    mbs.SetObjectParameter(s.normal, "scalingMarker0", n0)
    mbs.SetObjectParameter(s.normal, "scalingMarker1", n1)
    mbs.SetObjectParameter(s.normal, "offset", off)
    if slip:
        mbs.SetObjectParameter(s.slip, "scalingMarker0", s0)
        mbs.SetObjectParameter(s.slip, "scalingMarker1", s1)


def consistent_accelerations(s) -> list:
    """The accelerations of the force-driven system at its current state and loads that
    satisfy its constraints at acceleration level: Exudyn's initial-acceleration solve
    (``computeInitialAccelerations``), M a + C^T lambda = f, C a = 0, done here.

    M and f (the loads, gravity and the plate's gyroscopic terms) are Exudyn's; C are the
    contact rows last set (``set_body_rows``, ``s.rows``) and
    the coordinate constraints that hold the plate's x, y, z and p2, whose accelerations
    are therefore zero. Exudyn's own solve also differentiates every constraint's
    Jacobian numerically, for the quadratic velocity term (d/dq (C q')) q', which is
    exactly zero here (the connectors are linear in the coordinates, their rows held over
    a step): that derivative was three quarters of its cost. The rest is a Schur
    complement on the eight free coordinates (p0, p1; the ball's six), whose mass matrix
    is the plate's 2x2 block and the ball's diagonal: S lambda = C M^-1 f with
    S = C M^-1 C^T, then a = M^-1 (f - C^T lambda). The same equations, rounded
    differently (measured: 4e-16 of 6.6 rad/s^2).
    """
    sv = s.solver
    sv.ComputeMassMatrix(s.mbs)
    sv.ComputeODE2RHS(s.mbs)
    M, f = sv.GetSystemMassMatrix(), sv.GetSystemResidual()
    return (schur_accelerations if s.fast is None else s.fast.accelerations)(M, f, s.rows)


def schur_accelerations(M, f, rows) -> list:
    """The accelerations of :func:`consistent_accelerations` from the mass matrix ``M``
    (12 x 12), the right-hand side ``f`` and the 24 floats of :func:`body_parameters`'
    rows (``compiled.rows().accelerations``, the same)."""
    (m00, m01), (m10, m11) = M[3:5, 3:5].tolist()   # floats: numpy scalars are slow
    d6, d7, d8, d9, d10, d11 = M.diagonal()[6:12].tolist()
    f = f.tolist()
    det = m00 * m11 - m01 * m10
    i00, i01, i10, i11 = m11 / det, -m01 / det, -m10 / det, m00 / det

    def minv(x):  # M^-1 x, x on the free coordinates (plate p0, p1, then the ball's six)
        return (i00 * x[0] + i01 * x[1], i10 * x[0] + i11 * x[1], x[2] / d6, x[3] / d7,
                x[4] / d8, x[5] / d9, x[6] / d10, x[7] / d11)

    r0, r1, r2 = rows[:8], rows[8:16], rows[16:]
    Y0, Y1, Y2 = minv(r0), minv(r1), minv(r2)
    y = minv((f[3], f[4], *f[6:12]))
    s01, s02, s12 = _dot8(r0, Y1), _dot8(r0, Y2), _dot8(r1, Y2)
    l0, l1, l2 = _solve3(((_dot8(r0, Y0), s01, s02), (s01, _dot8(r1, Y1), s12),
                          (s02, s12, _dot8(r2, Y2))), (_dot8(r0, y), _dot8(r1, y), _dot8(r2, y)))
    a = [yk - l0 * u0 - l1 * u1 - l2 * u2 for yk, u0, u1, u2 in zip(y, Y0, Y1, Y2)]
    return [0.0, 0.0, 0.0, a[0], a[1], 0.0, *a[2:]]


def _dot8(x, y):
    return (x[0] * y[0] + x[1] * y[1] + x[2] * y[2] + x[3] * y[3] + x[4] * y[4]
            + x[5] * y[5] + x[6] * y[6] + x[7] * y[7])


def _solve3(S, b):
    """S x = b for a 3x3 system by Cramer's rule (S = C M^-1 C^T is symmetric positive
    definite and well conditioned here: the rows are unit vectors of the contact frame)."""
    (a, bb, c), (d, e, f), (g, h, k) = S
    A, B, C = e * k - f * h, f * g - d * k, d * h - e * g
    det = a * A + bb * B + c * C
    x0 = (b[0] * A + bb * (f * b[2] - b[1] * k) + c * (b[1] * h - e * b[2])) / det
    x1 = (a * (b[1] * k - f * b[2]) + b[0] * B + c * (d * b[2] - b[1] * g)) / det
    x2 = (a * (e * b[2] - b[1] * h) + bb * (b[1] * g - d * b[2]) + b[0] * C) / det
    return x0, x1, x2


def build_system(spec, w0, h, name):
    import exudyn as exu
    from exudyn import itemInterface as ii

    ball, r = spec.ball, spec.ball.r
    m, J = ball.m, ball.J
    ic = spec.initial
    kin = spec.mode == "kinematic"
    opts = spec.solver

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    s = System()
    s.SC, s.mbs, s.OV, s.exu = SC, mbs, exu.OutputVariableType, exu
    s.hs = h / opts.substeps

    # initial plate pose
    if kin:
        p0, p1, p0t, p1t = w0[0], w0[3], w0[1], w0[4]
    else:
        p0, p1, p0t, p1t = plate_pose_ker(ic)
    A = rot_xyz(p0, p1, 0.0)
    Om = omega_local(p0, p1, 0.0, p0t, p1t, 0.0)

    gnd = mbs.AddNode(ii.NodePointGround())
    mgc = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=gnd, coordinate=0))
    mgv = mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=gnd))
    if not kin:
        k = spec.ker
        s.plate_inertia = (k.J_py, k.J_px, k.J_py if spec.J_pz is None else spec.J_pz)
        npl = mbs.AddNode(ii.NodeRigidBodyRxyz(referenceCoordinates=[0.0] * 6,
                                               initialCoordinates=[0, 0, 0, p0, p1, 0],
                                               initialVelocities=[0, 0, 0, p0t, p1t, 0]))
        opl = mbs.AddObject(ii.ObjectRigidBody(nodeNumber=npl, mass=1.0,
                                               inertia=[*s.plate_inertia, 0, 0, 0]))
        s.plate_node, s.plate_body = npl, opl
        for i in (0, 1, 2, 5):           # translations and the third angle
            mi = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=npl, coordinate=i))
            mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[mgc, mi]))
        s.loads = []
        for (px, py) in ((k.a1, k.b1), (k.a2, k.b2)):
            mk = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=opl, localPosition=[px, py, 0.0]))
            s.loads.append(mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=[0, 0, 0],
                                                          bodyFixed=False)))

    # --- ball --------------------------------------------------------------------------
    u0, v0 = ic.get("u0", 0.0), ic.get("v0", 0.0)
    ud0, vd0 = ic.get("u_dot0", 0.0), ic.get("v_dot0", 0.0)
    rho = (u0, v0 + spec.d, r)
    c0 = mat_vec(A, rho)
    wr = (Om[1] * rho[2] - Om[2] * rho[1], Om[2] * rho[0] - Om[0] * rho[2],
          Om[0] * rho[1] - Om[1] * rho[0])
    vc0 = mat_vec(A, (ud0 + wr[0], vd0 + wr[1], wr[2]))
    # rolling: u' = r (omega_v - Omega_v), v' = -r (omega_u - Omega_u); spin relative to plate
    w0l = (Om[0] - vd0 / r, Om[1] + ud0 / r, Om[2] + ic.get("omega_w0", 0.0))
    wg0 = mat_vec(A, w0l)
    nc = mbs.AddNode(ii.NodePoint(referenceCoordinates=[0.0, 0.0, 0.0], initialCoordinates=list(c0),
                                  initialVelocities=list(vc0)))
    nw = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=3, referenceCoordinates=[0.0] * 3,
                                        initialCoordinates=[0.0] * 3,
                                        initialCoordinates_t=list(wg0)))
    ob = mbs.AddObject(ii.ObjectGenericODE2(nodeNumbers=[nc, nw],
                                            massMatrix=np.diag([m, m, m, J, J, J])))
    s.ball_nodes, s.ball_object = (nc, nw), ob
    mz = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nc, coordinate=2))
    mbs.AddLoad(ii.LoadCoordinate(markerNumber=mz, load=-m * spec.g))

    # --- contact -----------------------------------------------------------------------
    mb = mbs.AddMarker(ii.MarkerObjectODE2Coordinates(objectNumber=ob))
    m0 = mgv if kin else mbs.AddMarker(ii.MarkerNodeCoordinates(nodeNumber=s.plate_node))
    n0 = 0 if kin else 6
    s.normal = mbs.AddObject(ii.ObjectConnectorCoordinateVector(
        markerNumbers=[m0, mb], scalingMarker0=np.zeros((1, n0)),
        scalingMarker1=np.zeros((1, 6)), offset=[r if kin else 0.0]))
    s.slip = mbs.AddObject(ii.ObjectConnectorCoordinateVector(
        markerNumbers=[m0, mb], scalingMarker0=np.zeros((2, n0)),
        scalingMarker1=np.zeros((2, 6)), offset=[0.0, 0.0], velocityLevel=True))
    mbs.Assemble()
    nq = 6 if kin else 12
    s.nq = nq
    s.ball_index = 0 if kin else 6
    if (mbs.GetNodeODE2Index(nc) != s.ball_index
            or (not kin and mbs.GetNodeODE2Index(s.plate_node) != 0)):
        raise RuntimeError("unexpected coordinate order in the Exudyn system")

    attach_solver(s, exu, opts)
    return s
