/* Floats between Python and the compiled twins of the plants' arithmetic (the CPython
 * extensions of cosim.core.cbuild.python_extension, which puts this folder on their
 * include path): a list or tuple of floats into a C array, a C array into a tuple or a
 * list. */
#ifndef COSIM_PYFLOATS_H
#define COSIM_PYFLOATS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* n floats of a list or tuple into out; exact: it must hold n (else at least n) */
static inline int pyfloats_in(PyObject *seq, double *out, Py_ssize_t n, int exact,
                              const char *what) {
    PyObject *fast = PySequence_Fast(seq, what);
    if (!fast) return -1;
    const Py_ssize_t len = PySequence_Fast_GET_SIZE(fast);
    if (exact ? len != n : len < n) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd floats", what, n);
        Py_DECREF(fast);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *x = items[k];
        out[k] = PyFloat_CheckExact(x) ? PyFloat_AS_DOUBLE(x) : PyFloat_AsDouble(x);
        if (out[k] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

/* a new tuple (list: a new list) of the n floats x */
static inline PyObject *pyfloats_out(const double *x, Py_ssize_t n, int list) {
    PyObject *t = list ? PyList_New(n) : PyTuple_New(n);
    if (!t) return NULL;
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *f = PyFloat_FromDouble(x[k]);
        if (!f) {
            Py_DECREF(t);
            return NULL;
        }
        if (list)
            PyList_SET_ITEM(t, k, f);
        else
            PyTuple_SET_ITEM(t, k, f);
    }
    return t;
}

#endif
