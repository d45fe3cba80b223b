/* Floats between Python and the compiled twins of the plants' arithmetic (the CPython
 * extensions of cosim.core.cbuild.python_extension, which puts this folder on their
 * include path): a list or tuple of floats into a C array, a C array into a tuple or a
 * list. */
#ifndef COSIM_PYFLOATS_H
#define COSIM_PYFLOATS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* n floats of a list or tuple, or of a float64 buffer (an array('d'): a parameter
 * vector read every step, copied whole), into out; exact: it must hold n (else at
 * least n) */
static inline int pyfloats_in(PyObject *seq, double *out, Py_ssize_t n, int exact,
                              const char *what) {
    if (!PyList_Check(seq) && !PyTuple_Check(seq) && PyObject_CheckBuffer(seq)) {
        Py_buffer view;
        if (PyObject_GetBuffer(seq, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
        const Py_ssize_t len = view.len / 8;
        const int ok = view.itemsize == 8 && view.format && view.format[0] == 'd'
                       && view.format[1] == 0 && (exact ? len == n : len >= n);
        if (ok) memcpy(out, view.buf, sizeof(double) * (size_t)n);
        PyBuffer_Release(&view);
        if (!ok) PyErr_Format(PyExc_ValueError, "%s: expected %zd floats", what, n);
        return ok ? 0 : -1;
    }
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
