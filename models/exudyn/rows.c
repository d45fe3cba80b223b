/* The Exudyn plants' arithmetic between two solver steps, compiled: the contact rows
 * (models/exudyn/kinematics.py and builder.py, whose Python is the reference and the
 * fallback), the solve of the accelerations after a force jump
 * (builder.consistent_accelerations), the ball's state relative to the plate and Ker's
 * contact force (the plant's outputs, from the ker-full FMU's model.c).
 *
 * Every expression is the Python one, term for term and in its order, so that the
 * results are the same bits (the library is compiled with -ffp-contract=off and without
 * the sin/cos builtins, which would fuse a sin and a cos of one angle into a sincos;
 * Python's math.sin and math.cos are libm's). tests/unit/exudyn/test_rows.py compares
 * each function with its Python twin, bit for bit.
 *
 * Why: the Python arithmetic was a third of a tick of the force-driven plant
 * (benchmarks/README.md); a float operation in Python costs about 100 instructions. */

#include <math.h>

#include "model.h"   /* the ker-full FMU's variables (models/exudyn/compiled.py) */
#include "pyfloats.h"

/* the state lists of read_state and the inputs: at least the floats a function reads */
static int doubles(PyObject *seq, double *out, Py_ssize_t n, const char *what) {
    return pyfloats_in(seq, out, n, 0, what);
}

static PyObject *tuple(const double *x, Py_ssize_t n) { return pyfloats_out(x, n, 0); }

static PyObject *list(const double *x, Py_ssize_t n) { return pyfloats_out(x, n, 1); }

static int check_nargs(Py_ssize_t nargs, Py_ssize_t want, const char *name) {
    if (nargs == want) return 0;
    PyErr_Format(PyExc_TypeError, "%s takes %zd arguments (%zd given)", name, want, nargs);
    return -1;
}

/* kinematics.rot_xyz, row-major */
static void rot_xyz(double p0, double p1, double p2, double *A) {
    const double c0 = cos(p0), s0 = sin(p0);
    const double c1 = cos(p1), s1 = sin(p1);
    const double c2 = cos(p2), s2 = sin(p2);
    A[0] = c1 * c2; A[1] = -c1 * s2; A[2] = s1;
    A[3] = s0 * s1 * c2 + c0 * s2; A[4] = -s0 * s1 * s2 + c0 * c2; A[5] = -s0 * c1;
    A[6] = -c0 * s1 * c2 + s0 * s2; A[7] = c0 * s1 * s2 + s0 * c2; A[8] = c0 * c1;
}

/* kinematics.omega_local */
static void omega_local(double p1, double p2, double d0, double d1, double d2, double *W) {
    const double c1 = cos(p1), s1 = sin(p1);
    const double c2 = cos(p2), s2 = sin(p2);
    W[0] = d0 * c1 * c2 + d1 * s2;
    W[1] = -d0 * c1 * s2 + d1 * c2;
    W[2] = d0 * s1 + d2;
}

/* kinematics.mat_t_vec: A^T x */
static void mat_t_vec(const double *A, const double *x, double *y) {
    y[0] = A[0] * x[0] + A[3] * x[1] + A[6] * x[2];
    y[1] = A[1] * x[0] + A[4] * x[1] + A[7] * x[2];
    y[2] = A[2] * x[0] + A[5] * x[1] + A[8] * x[2];
}

/* kinematics.cross: a x b */
static void cross(const double *a, const double *b, double *y) {
    y[0] = a[1] * b[2] - a[2] * b[1];
    y[1] = a[2] * b[0] - a[0] * b[2];
    y[2] = a[0] * b[1] - a[1] * b[0];
}

/* kinematics.ball_rows: the two no-slip rows (2 x 6) and the normal row (6) */
static void ball_rows(const double *A, double r, double *slip, double *nrow) {
    const double t1[3] = {A[0], A[3], A[6]}, t2[3] = {A[1], A[4], A[7]};
    for (int k = 0; k < 3; k++) {
        slip[k] = t1[k];
        slip[3 + k] = -r * t2[k];
        slip[6 + k] = t2[k];
        slip[9 + k] = r * t1[k];
        nrow[k] = A[3 * k + 2];
        nrow[3 + k] = 0.0;
    }
}

static PyObject *matrix3(const double *A) {
    PyObject *r0 = tuple(A, 3), *r1 = tuple(A + 3, 3), *r2 = tuple(A + 6, 3);
    if (!r0 || !r1 || !r2) {
        Py_XDECREF(r0); Py_XDECREF(r1); Py_XDECREF(r2);
        return NULL;
    }
    return Py_BuildValue("(NNN)", r0, r1, r2);
}

static int matrix3_in(PyObject *A, double *out) {
    PyObject *fast = PySequence_Fast(A, "A");
    if (!fast) return -1;
    if (PySequence_Fast_GET_SIZE(fast) != 3) {
        Py_DECREF(fast);
        PyErr_SetString(PyExc_ValueError, "A: expected 3 rows");
        return -1;
    }
    PyObject **rows = PySequence_Fast_ITEMS(fast);
    int bad = doubles(rows[0], out, 3, "A") || doubles(rows[1], out + 3, 3, "A")
              || doubles(rows[2], out + 6, 3, "A");
    Py_DECREF(fast);
    return bad ? -1 : 0;
}

/* builder.predicted: q + dt q' + dt^2/2 q'' */
static void predicted(const double *q, const double *v, const double *a, double dt,
                      double *out, int n) {
    const double hh = 0.5 * dt * dt;
    for (int k = 0; k < n; k++) out[k] = q[k] + dt * v[k] + hh * a[k];
}

/* body_rows(q, v, a, hs, r, predict) -> (normal scalingMarker0, normal scalingMarker1,
 * normal offset, slip scalingMarker0, slip scalingMarker1, rows): the parameters
 * builder.set_body_rows sets, at predicted(q, v, a, hs) (or q), from
 * kinematics.coupled_rows; rows, the 24 floats builder.consistent_accelerations reads
 * (the three rows on the free coordinates p0, p1 and the ball's six). */
static PyObject *body_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 6, "body_rows")) return NULL;
    double q[12], v[12], a[12], qs[12];
    if (doubles(args[0], q, 12, "q")) return NULL;
    const int predict = PyObject_IsTrue(args[5]);
    if (predict < 0) return NULL;
    const double hs = PyFloat_AsDouble(args[3]), r = PyFloat_AsDouble(args[4]);
    if (PyErr_Occurred()) return NULL;
    if (predict) {
        if (doubles(args[1], v, 12, "v") || doubles(args[2], a, 12, "a")) return NULL;
        predicted(q, v, a, hs, qs, 12);
    } else {
        memcpy(qs, q, sizeof qs);
    }
    /* kinematics.coupled_rows(qs[:6], qs[6:], r) */
    const double p0 = qs[3], p1 = qs[4], p2 = qs[5];
    double A[9];
    rot_xyz(p0, p1, p2, A);
    const double t1[3] = {A[0], A[3], A[6]}, t2[3] = {A[1], A[4], A[7]};
    const double n[3] = {A[2], A[5], A[8]};
    const double d[3] = {qs[6] - qs[0], qs[7] - qs[1], qs[8] - qs[2]};
    double P[3];
    mat_t_vec(A, d, P);
    const double px = P[0], py = P[1];
    double pz = P[2];
    pz -= r;
    const double c1 = cos(p1), s1 = sin(p1);
    const double c2 = cos(p2), s2 = sin(p2);
    const double c0 = cos(p0), s0 = sin(p0);
    const double g00 = c1 * c2, g01 = s2;
    const double g10 = -c1 * s2, g11 = c2;
    const double g20 = s1;
    const double a1[3] = {-(pz * g10 - py * g20), -pz * g11, py};
    const double a2[3] = {-(-pz * g00 + px * g20), pz * g01, -px};
    double sb[12], nb[6];
    ball_rows(A, r, sb, nb);
    double sp[12];
    for (int k = 0; k < 3; k++) {
        sp[k] = -t1[k];
        sp[3 + k] = a1[k];
        sp[6 + k] = -t2[k];
        sp[9 + k] = a2[k];
    }
    const double dn0[3] = {0.0, -c0 * c1, -s0 * c1};
    const double dn1[3] = {c1, s0 * s1, -c0 * s1};
    const double npl[6] = {-n[0], -n[1], -n[2],
                           dn0[0] * d[0] + dn0[1] * d[1] + dn0[2] * d[2],
                           dn1[0] * d[0] + dn1[1] * d[1] + dn1[2] * d[2], 0.0};
    const double g = n[0] * d[0] + n[1] * d[1] + n[2] * d[2] - r;
    /* builder.set_body_rows: sum(map(mul, npl + nb, qs)) - g (a float sum from 0) */
    double off = 0.0;
    for (int k = 0; k < 6; k++) off += npl[k] * qs[k];
    for (int k = 0; k < 6; k++) off += nb[k] * qs[6 + k];
    off -= g;
    double nneg[6], sneg[12];
    for (int k = 0; k < 6; k++) nneg[k] = -npl[k];
    for (int k = 0; k < 12; k++) sneg[k] = -sp[k];
    const double rows[24] = {npl[3], npl[4], nb[0], nb[1], nb[2], nb[3], nb[4], nb[5],
                             sp[3], sp[4], sb[0], sb[1], sb[2], sb[3], sb[4], sb[5],
                             sp[9], sp[10], sb[6], sb[7], sb[8], sb[9], sb[10], sb[11]};
    return Py_BuildValue("((N)(N)(d)(NN)(NN)N)", tuple(nneg, 6), tuple(nb, 6), off,
                         tuple(sneg, 6), tuple(sneg + 6, 6), tuple(sb, 6), tuple(sb + 6, 6),
                         tuple(rows, 24));
}

/* builder.set_plate_rows's parameters ((nrow,), slip rows, offset) for the plate at
 * pose A, rate W and the ball centre c */
static PyObject *plate_parameters(const double *A, const double *W, const double *c,
                                  double r) {
    double slip[12], nrow[6];
    ball_rows(A, r, slip, nrow);
    /* kinematics.plate_velocity_terms(A, W, c, (0, 0, 0), r) */
    const double d[3] = {c[0] - 0.0, c[1] - 0.0, c[2] - 0.0};
    double P[3];
    mat_t_vec(A, d, P);
    P[2] -= r;
    const double off[2] = {W[1] * P[2] - W[2] * P[1], -W[0] * P[2] + W[2] * P[0]};
    return Py_BuildValue("((N)(NN)N)", tuple(nrow, 6), tuple(slip, 6), tuple(slip + 6, 6),
                         tuple(off, 2));
}

/* plate_rows(w, tau, q, v, a, hs, r, predict) -> (pose, normal scalingMarker1, slip
 * scalingMarker1, slip offset): the kinematic plant's _set_kinematic -- the plate at
 * tau into the step (motion.extrapolate of the held triples (0, 1, 2), (3, 4, 5)), its
 * pose (alpha, beta, alpha', beta', A, Omega), and builder.set_plate_rows at the
 * predicted ball centre (or q's). */
static PyObject *plate_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 8, "plate_rows")) return NULL;
    double w[6], q[3], v[3], a[3], c[3];
    if (doubles(args[0], w, 6, "w") || doubles(args[2], q, 3, "q")) return NULL;
    const double tau = PyFloat_AsDouble(args[1]);
    const double hs = PyFloat_AsDouble(args[5]), r = PyFloat_AsDouble(args[6]);
    const int predict = PyObject_IsTrue(args[7]);
    if (predict < 0 || PyErr_Occurred()) return NULL;
    double al = w[0], ald = w[1], be = w[3], bed = w[4];
    if (tau != 0.0) {   /* extrapolate returns w itself at tau = 0 */
        al = w[0] + w[1] * tau + 0.5 * w[2] * tau * tau;
        ald = w[1] + w[2] * tau;
        be = w[3] + w[4] * tau + 0.5 * w[5] * tau * tau;
        bed = w[4] + w[5] * tau;
    }
    double A[9], W[3];
    rot_xyz(al, be, 0.0, A);
    omega_local(be, 0.0, ald, bed, 0.0, W);
    if (predict) {
        if (doubles(args[3], v, 3, "v") || doubles(args[4], a, 3, "a")) return NULL;
        predicted(q, v, a, hs, c, 3);    /* builder.predicted_centre */
    } else {
        memcpy(c, q, sizeof c);
    }
    PyObject *params = plate_parameters(A, W, c, r);
    if (!params) return NULL;
    PyObject *out = Py_BuildValue("((ddddNN)OOO)", al, be, ald, bed, matrix3(A), tuple(W, 3),
                                  PyTuple_GET_ITEM(params, 0), PyTuple_GET_ITEM(params, 1),
                                  PyTuple_GET_ITEM(params, 2));
    Py_DECREF(params);
    return out;
}

/* pose_rows(A, W, q, v, a, dt, r) -> (normal scalingMarker1, slip scalingMarker1, slip
 * offset): builder.set_plate_rows(s, A, W, predicted_centre(q, v, a, dt), r) (the contact
 * plant's rows at its own pose) */
static PyObject *pose_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 7, "pose_rows")) return NULL;
    double A[9], W[3], q[3], v[3], a[3], c[3];
    if (matrix3_in(args[0], A) || doubles(args[1], W, 3, "W") || doubles(args[2], q, 3, "q")
        || doubles(args[3], v, 3, "v") || doubles(args[4], a, 3, "a"))
        return NULL;
    const double dt = PyFloat_AsDouble(args[5]), r = PyFloat_AsDouble(args[6]);
    if (PyErr_Occurred()) return NULL;
    predicted(q, v, a, dt, c, 3);
    return plate_parameters(A, W, c, r);
}

/* inputs_pose(w, tau) -> (inputs at tau, A, Omega): the contact plant's _pose, its held
 * triples moved tau into the step (ExudynContactPlate._inputs_at) */
static PyObject *inputs_pose(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 2, "inputs_pose")) return NULL;
    double w[6], A[9], W[3];
    if (doubles(args[0], w, 6, "w")) return NULL;
    const double tau = PyFloat_AsDouble(args[1]);
    if (tau == -1.0 && PyErr_Occurred()) return NULL;
    const double x[6] = {w[0] + w[1] * tau + 0.5 * w[2] * tau * tau, w[1] + w[2] * tau, w[2],
                         w[3] + w[4] * tau + 0.5 * w[5] * tau * tau, w[4] + w[5] * tau, w[5]};
    rot_xyz(x[0], x[3], 0.0, A);
    omega_local(x[3], 0.0, x[1], x[4], 0.0, W);
    return Py_BuildValue("(NNN)", tuple(x, 6), matrix3(A), tuple(W, 3));
}

/* contact_relative(A, W, q, v, i, r) -> (rho, rho', omega, dv): the contact plant's
 * _relative -- the centre in plate axes, its plate-frame rate, the ball's angular
 * velocity in plate axes and the slip velocity of its lowest point */
static PyObject *contact_relative(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 6, "contact_relative")) return NULL;
    double A[9], W[3], q[12], v[12];
    const Py_ssize_t i = PyLong_AsSsize_t(args[4]);
    const double r = PyFloat_AsDouble(args[5]);
    if (PyErr_Occurred() || matrix3_in(args[0], A) || doubles(args[1], W, 3, "W")) return NULL;
    if (i < 0 || i > 6) {
        PyErr_SetString(PyExc_ValueError, "contact_relative: the ball's index is 0 or 6");
        return NULL;
    }
    if (doubles(args[2], q, i + 3, "q") || doubles(args[3], v, i + 6, "v")) return NULL;
    double rho[3], vl[3], wl[3];
    mat_t_vec(A, q + i, rho);
    mat_t_vec(A, v + i, vl);
    double wr[3], wp[3];
    cross(W, rho, wr);
    const double rd[3] = {vl[0] - wr[0], vl[1] - wr[1], vl[2] - wr[2]};
    mat_t_vec(A, v + i + 3, wl);
    const double P[3] = {rho[0], rho[1], rho[2] - r};
    cross(W, P, wp);
    const double dv[3] = {vl[0] - r * wl[1] - wp[0], vl[1] + r * wl[0] - wp[1], vl[2] - wp[2]};
    return Py_BuildValue("(NNNN)", tuple(rho, 3), tuple(rd, 3), tuple(wl, 3), tuple(dv, 3));
}

/* body_pose(q, v) -> (A, Omega): the plate node's rotation and its angular velocity in
 * plate coordinates (ExudynBallPlate.plate_state of the force-driven plant) */
static PyObject *body_pose(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 2, "body_pose")) return NULL;
    double q[6], v[6], A[9], W[3];
    if (doubles(args[0], q, 6, "q") || doubles(args[1], v, 6, "v")) return NULL;
    rot_xyz(q[3], q[4], q[5], A);
    omega_local(q[4], q[5], v[3], v[4], v[5], W);
    return Py_BuildValue("(NN)", matrix3(A), tuple(W, 3));
}

/* relative(A, W, xp, vp, q, v, i) -> (rho_u, rho_v, rho_w, u', v', omega (plate axes)):
 * the ball (coordinates from i) relative to a plate at pose A, rate W (plate axes),
 * pivot xp moving at vp (ExudynBallPlate._compute_outputs) */
static PyObject *relative(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 7, "relative")) return NULL;
    double A[9], W[3], xp[3], vp[3], q[12], v[12];
    const Py_ssize_t i = PyLong_AsSsize_t(args[6]);
    if ((i == -1 && PyErr_Occurred()) || matrix3_in(args[0], A) || doubles(args[1], W, 3, "W")
        || doubles(args[2], xp, 3, "xp") || doubles(args[3], vp, 3, "vp"))
        return NULL;
    if (i < 0 || i > 6) {
        PyErr_SetString(PyExc_ValueError, "relative: the ball's index is 0 or 6");
        return NULL;
    }
    if (doubles(args[4], q, i + 3, "q") || doubles(args[5], v, i + 6, "v")) return NULL;
    const double dq[3] = {q[i] - xp[0], q[i + 1] - xp[1], q[i + 2] - xp[2]};
    const double dv[3] = {v[i] - vp[0], v[i + 1] - vp[1], v[i + 2] - vp[2]};
    double rho[3], vrel[3], wb[3], wxr[3];
    mat_t_vec(A, dq, rho);
    mat_t_vec(A, dv, vrel);
    cross(W, rho, wxr);
    mat_t_vec(A, v + i + 3, wb);
    const double out[8] = {rho[0], rho[1], rho[2], vrel[0] - wxr[0], vrel[1] - wxr[1],
                           wb[0], wb[1], wb[2]};
    return tuple(out, 8);
}

static double dot8(const double *x, const double *y) {
    return (x[0] * y[0] + x[1] * y[1] + x[2] * y[2] + x[3] * y[3] + x[4] * y[4]
            + x[5] * y[5] + x[6] * y[6] + x[7] * y[7]);
}

/* a C-contiguous float64 array of at least n items, as Exudyn returns its matrices */
static int array_in(PyObject *obj, Py_buffer *view, Py_ssize_t n, const char *what) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    if (view->itemsize != 8 || !view->format || strcmp(view->format, "d") != 0
        || view->len < n * 8) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_ValueError, "%s: expected %zd float64 values", what, n);
        return -1;
    }
    return 0;
}

/* accelerations(M, f, rows) -> a: builder.consistent_accelerations after Exudyn's M
 * (12 x 12) and f (12) -- the Schur complement on the eight free coordinates, Cramer's
 * rule for the 3 x 3 system (builder._solve3) */
static PyObject *accelerations(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 3, "accelerations")) return NULL;
    double rows[24];
    if (doubles(args[2], rows, 24, "rows")) return NULL;
    Py_buffer Mb, fb;
    if (array_in(args[0], &Mb, 144, "M")) return NULL;
    if (array_in(args[1], &fb, 12, "f")) {
        PyBuffer_Release(&Mb);
        return NULL;
    }
    const double *M = Mb.buf, *fv = fb.buf;
    const double m00 = M[3 * 12 + 3], m01 = M[3 * 12 + 4];
    const double m10 = M[4 * 12 + 3], m11 = M[4 * 12 + 4];
    double dg[6], f[8] = {fv[3], fv[4], fv[6], fv[7], fv[8], fv[9], fv[10], fv[11]};
    for (int k = 0; k < 6; k++) dg[k] = M[(6 + k) * 13];
    PyBuffer_Release(&Mb);
    PyBuffer_Release(&fb);
    const double det = m00 * m11 - m01 * m10;
    const double i00 = m11 / det, i01 = -m01 / det, i10 = -m10 / det, i11 = m00 / det;
    double Y[4][8];   /* M^-1 of the three rows, then of f */
    for (int j = 0; j < 4; j++) {
        const double *x = j < 3 ? rows + 8 * j : f;
        Y[j][0] = i00 * x[0] + i01 * x[1];
        Y[j][1] = i10 * x[0] + i11 * x[1];
        for (int k = 0; k < 6; k++) Y[j][2 + k] = x[2 + k] / dg[k];
    }
    const double *r0 = rows, *r1 = rows + 8, *r2 = rows + 16, *y = Y[3];
    const double s01 = dot8(r0, Y[1]), s02 = dot8(r0, Y[2]), s12 = dot8(r1, Y[2]);
    /* builder._solve3 */
    const double sa = dot8(r0, Y[0]), sbb = s01, sc = s02, sd = s01, se = dot8(r1, Y[1]);
    const double sf = s12, sg = s02, sh = s12, sk = dot8(r2, Y[2]);
    const double b0 = dot8(r0, y), b1 = dot8(r1, y), b2 = dot8(r2, y);
    const double CA = se * sk - sf * sh, CB = sf * sg - sd * sk, CC = sd * sh - se * sg;
    const double det3 = sa * CA + sbb * CB + sc * CC;
    const double l0 = (b0 * CA + sbb * (sf * b2 - b1 * sk) + sc * (b1 * sh - se * b2)) / det3;
    const double l1 = (sa * (b1 * sk - sf * b2) + b0 * CB + sc * (sd * b2 - b1 * sg)) / det3;
    const double l2 = (sa * (se * b2 - b1 * sh) + sbb * (b1 * sg - sd * b2) + b0 * CC) / det3;
    double acc[8], out[12];
    for (int k = 0; k < 8; k++)
        acc[k] = y[k] - l0 * Y[0][k] - l1 * Y[1][k] - l2 * Y[2][k];
    out[0] = out[1] = out[2] = out[5] = 0.0;
    out[3] = acc[0];
    out[4] = acc[1];
    for (int k = 0; k < 6; k++) out[6 + k] = acc[2 + k];
    return list(out, 12);
}

/* models/fmu/ker_full/model.c: the ker-full FMU's contact force */
void ker_full_contact_force(const double *p, const double *X, const double *w, double *F);

/* ker_forces(p, X, w) -> (F_n, F_u, F_v): models/contact.py's contact_forces_ker_full
 * with the ker-full FMU's physics; p, its variables by value reference (as
 * models/compiled.py's twin_parameters fills them) */
static PyObject *ker_forces(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (check_nargs(nargs, 3, "ker_forces")) return NULL;
    double p[N_VARS], X[N_STATES], w[N_INPUTS], F[3];
    if (doubles(args[0], p, N_VARS, "p") || doubles(args[1], X, N_STATES, "X")
        || doubles(args[2], w, N_INPUTS, "w"))
        return NULL;
    ker_full_contact_force(p, X, w, F);
    return tuple(F, 3);
}

static PyMethodDef methods[] = {
    {"body_rows", (PyCFunction)(void (*)(void))body_rows, METH_FASTCALL,
     "body_rows(q, v, a, hs, r, predict): builder.set_body_rows's parameters and rows"},
    {"plate_rows", (PyCFunction)(void (*)(void))plate_rows, METH_FASTCALL,
     "plate_rows(w, tau, q, v, a, hs, r, predict): the kinematic plate's pose and rows"},
    {"pose_rows", (PyCFunction)(void (*)(void))pose_rows, METH_FASTCALL,
     "pose_rows(A, W, q, v, a, dt, r): builder.set_plate_rows's parameters"},
    {"inputs_pose", (PyCFunction)(void (*)(void))inputs_pose, METH_FASTCALL,
     "inputs_pose(w, tau): the contact plant's plate at tau"},
    {"contact_relative", (PyCFunction)(void (*)(void))contact_relative, METH_FASTCALL,
     "contact_relative(A, W, q, v, i, r): the contact plant's ball relative to the plate"},
    {"body_pose", (PyCFunction)(void (*)(void))body_pose, METH_FASTCALL,
     "body_pose(q, v): the plate body's (A, Omega)"},
    {"relative", (PyCFunction)(void (*)(void))relative, METH_FASTCALL,
     "relative(A, W, xp, vp, q, v, i): the ball relative to the plate"},
    {"accelerations", (PyCFunction)(void (*)(void))accelerations, METH_FASTCALL,
     "accelerations(M, f, rows): builder.consistent_accelerations"},
    {"ker_forces", (PyCFunction)(void (*)(void))ker_forces, METH_FASTCALL,
     "ker_forces(p, X, w): contact_forces_ker_full of the ker-full FMU's physics"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rows",
                                    "The Exudyn plants' contact rows, compiled.", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__rows(void) { return PyModule_Create(&module); }
