/* The analytic plant's RK4 (cosim/plants/analytic.py, ModelPlant.do_step) on a model's C
 * equations: the model_derivatives of the lightweight FMUs (models/fmu/<model>/model.c,
 * with the variables.h its model.json generates), as a CPython extension, one per model
 * (models/compiled.py builds it; RK4_MODULE names it); for the plate models, their
 * contact force too.
 *
 * Every expression is do_step's and extrapolate's (cosim/models/motion.py), in their
 * order, and the FMU models are the Python models term for term, so a step gives the same
 * bits as the Python one (compiled with -ffp-contract=off and without the sin/cos
 * builtins; tests/unit/models/test_compiled_rk4.py compares the two bit for bit). */

#include "model.h"
#include "pyfloats.h"

#define CAT(a, b) a##b
#define INIT(name) CAT(PyInit_, name)
#define STR2(x) #x
#define STR(x) STR2(x)

/* exactly n floats of a list or tuple */
static int doubles(PyObject *seq, double *out, Py_ssize_t n, const char *what) {
    return pyfloats_in(seq, out, n, 1, what);
}

/* motion.extrapolate(w, triples, tau) into out (w itself at tau = 0 or without triples) */
static void extrapolate(const double *w, const int *tr, int ntr, double tau, double *out) {
    memcpy(out, w, sizeof(double) * N_INPUTS);
    if (tau == 0.0) return;
    for (int k = 0; k < ntr; k++) {
        const int i = tr[3 * k], j = tr[3 * k + 1], l = tr[3 * k + 2];
        const double a = w[i], ad = w[j], add = w[l];
        out[i] = a + ad * tau + 0.5 * add * tau * tau;
        out[j] = ad + add * tau;
    }
}

/* step(p, x, w, triples, steps, s) -> x: ModelPlant.do_step's RK4 loop, steps steps of s
 * seconds from x with the inputs w held (their triples extrapolated), the parameters p
 * by the FMU model's value references */
static PyObject *step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "step(p, x, w, triples, steps, s)");
        return NULL;
    }
    double p[N_VARS], x[N_STATES], w[N_INPUTS + 1];
    int tr[3 * 4];
    if (doubles(args[0], p, N_VARS, "p") || doubles(args[1], x, N_STATES, "x")
        || doubles(args[2], w, N_INPUTS, "w"))
        return NULL;
    PyObject *trf = PySequence_Fast(args[3], "triples");
    if (!trf) return NULL;
    const Py_ssize_t ntr = PySequence_Fast_GET_SIZE(trf);
    if (ntr > 4) {
        Py_DECREF(trf);
        PyErr_SetString(PyExc_ValueError, "triples: at most 4");
        return NULL;
    }
    for (Py_ssize_t k = 0; k < ntr; k++) {
        PyObject *t = PySequence_Fast_GET_ITEM(trf, k);
        for (int m = 0; m < 3; m++) {
            PyObject *o = PySequence_GetItem(t, m);
            const long v = o ? PyLong_AsLong(o) : -1;
            Py_XDECREF(o);
            if (v < 0 || v >= N_INPUTS) {
                Py_DECREF(trf);
                if (!PyErr_Occurred())
                    PyErr_SetString(PyExc_ValueError, "triples: input indices");
                return NULL;
            }
            tr[3 * k + m] = (int)v;
        }
    }
    Py_DECREF(trf);
    const long steps = PyLong_AsLong(args[4]);
    const double s = PyFloat_AsDouble(args[5]);
    if (PyErr_Occurred()) return NULL;
    /* (0.5 * s) * k and (s / 6) * (...) are how Python groups the classic form's products */
    const double hs = 0.5 * s, s6 = s / 6.0;
    double w0[N_INPUTS + 1], wm[N_INPUTS + 1], w1[N_INPUTS + 1];
    double k1[N_STATES], k2[N_STATES], k3[N_STATES], k4[N_STATES], y[N_STATES];
    for (long j = 0; j < steps; j++) {
        const double t0 = j * s;
        extrapolate(w, tr, (int)ntr, t0, w0);
        extrapolate(w, tr, (int)ntr, t0 + 0.5 * s, wm);
        extrapolate(w, tr, (int)ntr, t0 + s, w1);
        model_derivatives(p, x, w0, k1);
        for (int i = 0; i < N_STATES; i++) y[i] = x[i] + hs * k1[i];
        model_derivatives(p, y, wm, k2);
        for (int i = 0; i < N_STATES; i++) y[i] = x[i] + hs * k2[i];
        model_derivatives(p, y, wm, k3);
        for (int i = 0; i < N_STATES; i++) y[i] = x[i] + s * k3[i];
        model_derivatives(p, y, w1, k4);
        for (int i = 0; i < N_STATES; i++)
            x[i] = x[i] + s6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    return pyfloats_out(x, N_STATES, 1);
}

/* derivatives(p, x, w) -> dx: the model's equations alone (for the tests) */
static PyObject *derivatives(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "derivatives(p, x, w)");
        return NULL;
    }
    double p[N_VARS], x[N_STATES], w[N_INPUTS + 1], dx[N_STATES];
    if (doubles(args[0], p, N_VARS, "p") || doubles(args[1], x, N_STATES, "x")
        || doubles(args[2], w, N_INPUTS, "w"))
        return NULL;
    model_derivatives(p, x, w, dx);
    return pyfloats_out(dx, N_STATES, 1);
}

#if HAS_PLATE && KINEMATIC_INPUTS && N_POSITIONS == 2
/* reaction(p, x, w) -> (F_n, F_u, F_v): the contact force of a plate model whose states
 * begin u, v, u', v' (Newton's law for the centre r above the plate with the model's own
 * u'', v''; model_outputs' F before its magnitude), models/rentsch_full.py's
 * kinematic_reaction for the full model */
static PyObject *reaction(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "reaction(p, x, w)");
        return NULL;
    }
    double p[N_VARS], x[N_STATES], w[N_INPUTS], dx[N_STATES], F[3];
    if (doubles(args[0], p, N_VARS, "p") || doubles(args[1], x, N_STATES, "x")
        || doubles(args[2], w, N_INPUTS, "w"))
        return NULL;
    model_derivatives(p, x, w, dx);
    contact_force(p[VR_ball_m], p[VR_g], p[VR_d], p[VR_ball_r], x[0], x[1], x[2], x[3], w,
                  dx[2], dx[3], F);
    return Py_BuildValue("(ddd)", F[0], F[1], F[2]);
}
#endif

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))step, METH_FASTCALL,
     "step(p, x, w, triples, steps, s): ModelPlant.do_step's RK4 on the C equations"},
    {"derivatives", (PyCFunction)(void (*)(void))derivatives, METH_FASTCALL,
     "derivatives(p, x, w): the model's right-hand side"},
#if HAS_PLATE && KINEMATIC_INPUTS && N_POSITIONS == 2
    {"reaction", (PyCFunction)(void (*)(void))reaction, METH_FASTCALL,
     "reaction(p, x, w): the contact force (F_n, F_u, F_v)"},
#endif
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, STR(RK4_MODULE),
                                    "An analytic plant's RK4 on its C equations.", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC INIT(RK4_MODULE)(void) {
    PyObject *m = PyModule_Create(&module);
    if (m && (PyModule_AddIntConstant(m, "N_VARS", N_VARS) < 0
              || PyModule_AddIntConstant(m, "N_STATES", N_STATES) < 0
              || PyModule_AddIntConstant(m, "N_INPUTS", N_INPUTS) < 0)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
