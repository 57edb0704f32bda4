/**
 * @file names.c
 * @brief The names of the core's codes (methods, models, reasons, verdicts, stop reasons, statuses)
 *        and which methods this build holds.
 */
#include "binding.h"
#include "solver.h" /* trical_solver_find: which solvers this build holds */

PyDoc_STRVAR(method_available_doc, "method_available(method) -> bool: the method's solver is in this build "
                                   "(TRICAL_WITH_<METHOD>).");

static PyObject *py_method_available(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    return PyBool_FromLong(v >= 0 && v < TRICAL_METHOD_COUNT && trical_solver_find((trical_method)v) != NULL);
}

PyDoc_STRVAR(method_name_doc, "method_name(method) -> str or None: the contract name of a method code.");

static PyObject *py_method_name(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    const char *name = (v < 0 || v >= TRICAL_METHOD_COUNT) ? NULL : trical_method_name((trical_method)v);
    if (!name) Py_RETURN_NONE;
    return PyUnicode_FromString(name);
}

PyDoc_STRVAR(method_from_name_doc, "method_from_name(name) -> int: the method code of a contract name "
                                   "(ValueError when unknown).");

static PyObject *py_method_from_name(PyObject *self, PyObject *arg) {
    (void)self;
    const char *name = PyUnicode_Check(arg) ? PyUnicode_AsUTF8(arg) : NULL;
    if (!name) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_TypeError, "method name must be str, not %.100s", Py_TYPE(arg)->tp_name);
        return NULL;
    }
    trical_method m;
    if (trical_method_from_name(name, &m) != TRICAL_OK) {
        PyErr_Format(PyExc_ValueError, "unknown method %R", arg);
        return NULL;
    }
    return PyLong_FromLong((long)m);
}

PyDoc_STRVAR(model_name_doc, "model_name(model) -> str or None: the contract name of a model code.");

static PyObject *py_model_name(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    const char *name = (v < 0 || v >= TRICAL_MODEL_COUNT) ? NULL : trical_model_name((trical_model)v);
    if (!name) Py_RETURN_NONE;
    return PyUnicode_FromString(name);
}

PyDoc_STRVAR(model_parameters_doc, "model_parameters(model) -> int: trical_model_parameters(), the parameters a\n"
                                   "model estimates and the fewest readings it takes.");

static PyObject *py_model_parameters(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    if (v < 0 || v >= TRICAL_MODEL_COUNT) return PyErr_Format(PyExc_ValueError, "no model %ld", v);
    return PyLong_FromLong(trical_model_parameters((trical_model)v));
}

PyDoc_STRVAR(reason_name_doc, "reason_name(bit) -> str or None: the contract code of one reason bit.");

static PyObject *py_reason_name(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    const char *name = (v <= 0 || v > (1L << (TRICAL_REASON_COUNT - 1))) ? NULL : trical_reason_name((trical_reason)v);
    if (!name) Py_RETURN_NONE;
    return PyUnicode_FromString(name);
}

PyDoc_STRVAR(verdict_name_doc, "verdict_name(verdict) -> str or None: the name of a verdict code.");

static PyObject *py_verdict_name(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    const char *name = (v < 0 || v > TRICAL_VERDICT_REFUSED) ? NULL : trical_verdict_name((trical_verdict)v);
    if (!name) Py_RETURN_NONE;
    return PyUnicode_FromString(name);
}

PyDoc_STRVAR(stop_reason_name_doc, "stop_reason_name(reason) -> str: trical_stop_reason_name(reason).");

static PyObject *py_stop_reason_name(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    if (v < -2147483647L || v > 2147483647L) return PyUnicode_FromString("unknown");
    return PyUnicode_FromString(trical_stop_reason_name((trical_stop_reason)v));
}

PyDoc_STRVAR(status_str_doc, "status_str(status) -> str: trical_status_str(status).");

static PyObject *py_status_str(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    if (v < -2147483647L || v > 2147483647L) return PyUnicode_FromString("unknown status");
    return PyUnicode_FromString(trical_status_str((trical_status)v));
}

PyMethodDef binding_names_methods[] = {
    {"method_name", py_method_name, METH_O, method_name_doc},
    {"method_from_name", py_method_from_name, METH_O, method_from_name_doc},
    {"stop_reason_name", py_stop_reason_name, METH_O, stop_reason_name_doc},
    {"model_name", py_model_name, METH_O, model_name_doc},
    {"model_parameters", py_model_parameters, METH_O, model_parameters_doc},
    {"method_available", py_method_available, METH_O, method_available_doc},
    {"reason_name", py_reason_name, METH_O, reason_name_doc},
    {"verdict_name", py_verdict_name, METH_O, verdict_name_doc},
    {"status_str", py_status_str, METH_O, status_str_doc},
    {NULL, NULL, 0, NULL},
};
