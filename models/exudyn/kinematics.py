"""Plain-Python geometry of the plate and of the rolling contact.

Conventions:

* Plate rotation A = Rx(p0) Ry(p1) Rz(p2), the rotation of Exudyn's NodeRigidBodyRxyz
  (checked in tests/unit/exudyn/test_exudyn.py). With p2 = 0 this is Rentsch's gimbal T = T_alpha
  T_beta (alpha = p0 about the fixed x axis, beta = p1 about the turned v axis). The
  columns of A are the plate axes t1 (u), t2 (v) and the normal n (w) in global
  coordinates. The plate's angular velocity in plate coordinates is
  Omega = (p0' cos p1 cos p2 + p1' sin p2, -p0' cos p1 sin p2 + p1' cos p2, p0' sin p1 + p2'),
  for p2 = 0 Rentsch eq 3.25.
* The ball has six coordinates: the centre c (global) and three rotor coordinates whose
  velocities are the ball's angular velocity omega in global coordinates (see builder.py:
  for a ball, J = J I, so J omega' = torque holds in global coordinates and no rotation
  parameters are needed).
* Contact point P = c - r n; slip velocity s = v_c + omega x (-r n) - v_plate(P).

Everything works on tuples of floats: these run once per solver step and a numpy array
per 3-vector costs more than the arithmetic.
"""

from __future__ import annotations

import math


def rot_xyz(p0: float, p1: float, p2: float = 0.0):
    """Rotation matrix Rx(p0) Ry(p1) Rz(p2) as a tuple of rows."""
    c0, s0 = math.cos(p0), math.sin(p0)
    c1, s1 = math.cos(p1), math.sin(p1)
    c2, s2 = math.cos(p2), math.sin(p2)
    return ((c1 * c2, -c1 * s2, s1),
            (s0 * s1 * c2 + c0 * s2, -s0 * s1 * s2 + c0 * c2, -s0 * c1),
            (-c0 * s1 * c2 + s0 * s2, c0 * s1 * s2 + s0 * c2, c0 * c1))


def omega_local(p0, p1, p2, d0, d1, d2):
    """Angular velocity of the Rxyz plate in plate (body) coordinates."""
    c1, s1 = math.cos(p1), math.sin(p1)
    c2, s2 = math.cos(p2), math.sin(p2)
    return (d0 * c1 * c2 + d1 * s2, -d0 * c1 * s2 + d1 * c2, d0 * s1 + d2)


def mat_t_vec(A, x):
    """A^T x for a 3x3 tuple matrix."""
    return (A[0][0] * x[0] + A[1][0] * x[1] + A[2][0] * x[2],
            A[0][1] * x[0] + A[1][1] * x[1] + A[2][1] * x[2],
            A[0][2] * x[0] + A[1][2] * x[1] + A[2][2] * x[2])


def mat_vec(A, x):
    return (A[0][0] * x[0] + A[0][1] * x[1] + A[0][2] * x[2],
            A[1][0] * x[0] + A[1][1] * x[1] + A[1][2] * x[2],
            A[2][0] * x[0] + A[2][1] * x[1] + A[2][2] * x[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def ball_rows(A, r):
    """Ball columns (c', omega) of the two no-slip rows t_k . s and of the normal row."""
    t1 = (A[0][0], A[1][0], A[2][0])
    t2 = (A[0][1], A[1][1], A[2][1])
    n = (A[0][2], A[1][2], A[2][2])
    # t1.(omega x (-r n)) = -r omega.(n x t1) = -r omega.t2 ; t2.(...) = +r omega.t1
    slip = (t1 + (-r * t2[0], -r * t2[1], -r * t2[2]),
            t2 + (r * t1[0], r * t1[1], r * t1[2]))
    return slip, n + (0.0, 0.0, 0.0)


def plate_velocity_terms(A, W, c, xp, r):
    """t_k . (Omega x (P - x_p)) for k = 1, 2 and P_loc = A^T (c - x_p) - r e_w.

    With P_loc in plate coordinates, t_k.(Omega x P) = Omega_loc . (P_loc x e_k), and
    P_loc x e_u = (0, Pz, -Py), P_loc x e_v = (-Pz, 0, Px).
    """
    px, py, pz = mat_t_vec(A, (c[0] - xp[0], c[1] - xp[1], c[2] - xp[2]))
    pz -= r
    return (W[1] * pz - W[2] * py, -W[0] * pz + W[2] * px), (px, py, pz)


def coupled_rows(qp, qb, r):
    """Rows of the contact constraints for a plate that is a body (force-driven case).

    ``qp``: plate node coordinates (x, y, z, p0, p1, p2), ``qb``: ball coordinates
    (c, rotor). Returns (slip_plate 2x6, slip_ball 2x6, normal_plate 1x6, normal_ball 1x6,
    g) where the slip rows give t_k.s = row . (qp', qb') and the normal rows are the
    gradient of g(q) = n.(c - x_p) - r, g its value at (qp, qb).
    """
    p0, p1, p2 = qp[3], qp[4], qp[5]
    A = rot_xyz(p0, p1, p2)
    t1 = (A[0][0], A[1][0], A[2][0])
    t2 = (A[0][1], A[1][1], A[2][1])
    n = (A[0][2], A[1][2], A[2][2])
    d = (qb[0] - qp[0], qb[1] - qp[1], qb[2] - qp[2])
    px, py, pz = mat_t_vec(A, d)
    pz -= r
    c1, s1 = math.cos(p1), math.sin(p1)
    c2, s2 = math.cos(p2), math.sin(p2)
    c0, s0 = math.cos(p0), math.sin(p0)
    # columns of Omega_loc with respect to (p0', p1', p2')
    g00, g01 = c1 * c2, s2
    g10, g11 = -c1 * s2, c2
    g20 = s1
    # -(P_loc x e_u) . G and -(P_loc x e_v) . G
    a1 = (-(pz * g10 - py * g20), -pz * g11, py)
    a2 = (-(-pz * g00 + px * g20), pz * g01, -px)
    sb, nb = ball_rows(A, r)
    slip_plate = ((-t1[0], -t1[1], -t1[2]) + a1, (-t2[0], -t2[1], -t2[2]) + a2)
    # n = (s1, -s0 c1, c0 c1) does not depend on p2
    dn0 = (0.0, -c0 * c1, -s0 * c1)
    dn1 = (c1, s0 * s1, -c0 * s1)
    normal_plate = (-n[0], -n[1], -n[2],
                    dn0[0] * d[0] + dn0[1] * d[1] + dn0[2] * d[2],
                    dn1[0] * d[0] + dn1[1] * d[1] + dn1[2] * d[2], 0.0)
    g = n[0] * d[0] + n[1] * d[1] + n[2] * d[2] - r
    return slip_plate, sb, normal_plate, nb, g


def carry_with_plate(A0, W0, A1, W1, q, v):
    """Ball state (c, rotor; c', omega) moved rigidly with a plate that jumps from pose
    (A0, Omega_loc W0) to (A1, W1) about the pivot at the origin, keeping the ball's state
    relative to the plate: position and rate in plate coordinates, omega_u - Omega_u,
    omega_v - Omega_v (the rolling condition) and the absolute omega_w.

    With R = A1 A0^T and dW = A1 (W1 - W0): c1 = R c0, c1' = R c0' + dW x c1 (the plate's
    part of the centre velocity follows the new rate), omega1 = R omega0 + dW - n1 dW_w,
    n1 the new normal. Written out: it runs once per tick whose inputs jump.
    """
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = A1
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = A0
    r00 = a00 * b00 + a01 * b01 + a02 * b02
    r01 = a00 * b10 + a01 * b11 + a02 * b12
    r02 = a00 * b20 + a01 * b21 + a02 * b22
    r10 = a10 * b00 + a11 * b01 + a12 * b02
    r11 = a10 * b10 + a11 * b11 + a12 * b12
    r12 = a10 * b20 + a11 * b21 + a12 * b22
    r20 = a20 * b00 + a21 * b01 + a22 * b02
    r21 = a20 * b10 + a21 * b11 + a22 * b12
    r22 = a20 * b20 + a21 * b21 + a22 * b22
    d0, d1, d2 = W1[0] - W0[0], W1[1] - W0[1], W1[2] - W0[2]
    w0 = a00 * d0 + a01 * d1 + a02 * d2
    w1 = a10 * d0 + a11 * d1 + a12 * d2
    w2 = a20 * d0 + a21 * d1 + a22 * d2
    x, y, z = q[0], q[1], q[2]
    c0 = r00 * x + r01 * y + r02 * z
    c1 = r10 * x + r11 * y + r12 * z
    c2 = r20 * x + r21 * y + r22 * z
    x, y, z = v[0], v[1], v[2]
    v0 = r00 * x + r01 * y + r02 * z + w1 * c2 - w2 * c1
    v1 = r10 * x + r11 * y + r12 * z + w2 * c0 - w0 * c2
    v2 = r20 * x + r21 * y + r22 * z + w0 * c1 - w1 * c0
    x, y, z = v[3], v[4], v[5]
    o0 = r00 * x + r01 * y + r02 * z + w0 - a02 * d2
    o1 = r10 * x + r11 * y + r12 * z + w1 - a12 * d2
    o2 = r20 * x + r21 * y + r22 * z + w2 - a22 * d2
    return [c0, c1, c2, q[3], q[4], q[5]], [v0, v1, v2, o0, o1, o2]
