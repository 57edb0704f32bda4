/**
 * @file static.c
 * @brief Static-pose detection: trical_static_detect() and its settings as a dict.
 */
#include "binding.h"

/* ------------------------------------------------------------ static-pose detection */

typedef struct {
    const char *name;
    int is_size; /* size_t field, else trical_real */
    size_t offset;
} static_field;

#define STATIC_FIELD(name, is_size) {#name, is_size, offsetof(trical_static_settings, name)}

static const static_field static_fields[] = {
    STATIC_FIELD(window, 1),       STATIC_FIELD(min_samples, 1), STATIC_FIELD(edge_blocks, 1),
    STATIC_FIELD(accel_factor, 0), STATIC_FIELD(gyro_factor, 0), STATIC_FIELD(accel_floor, 0),
    STATIC_FIELD(gyro_floor, 0),   STATIC_FIELD(motion_threshold, 0), STATIC_FIELD(max_noise, 0),
};

#define STATIC_FIELDS (sizeof static_fields / sizeof static_fields[0])

static PyObject *static_settings_to_dict(const trical_static_settings *s) {
    PyObject *d = PyDict_New();
    if (!d) return NULL;
    for (size_t i = 0; i < STATIC_FIELDS; i++) {
        const char *base = (const char *)s + static_fields[i].offset;
        PyObject *v = static_fields[i].is_size ? PyLong_FromSize_t(*(const size_t *)(const void *)base)
                                               : PyFloat_FromDouble(*(const trical_real *)(const void *)base);
        if (!v || PyDict_SetItemString(d, static_fields[i].name, v) < 0) {
            Py_XDECREF(v);
            Py_DECREF(d);
            return NULL;
        }
        Py_DECREF(v);
    }
    return d;
}

/* Settings from a dict holding every field (static_default_settings() plus changes). */
int binding_static_settings_from_dict(PyObject *dict, trical_static_settings *s) {
    if (!PyDict_Check(dict)) {
        PyErr_Format(PyExc_TypeError, "settings must be a dict, not %.100s", Py_TYPE(dict)->tp_name);
        return -1;
    }
    if (PyDict_Size(dict) != (Py_ssize_t)STATIC_FIELDS) {
        PyErr_Format(PyExc_TypeError, "static settings must hold exactly the %d keys of static_default_settings()",
                     (int)STATIC_FIELDS);
        return -1;
    }
    memset(s, 0, sizeof *s);
    for (size_t i = 0; i < STATIC_FIELDS; i++) {
        PyObject *v = PyDict_GetItemString(dict, static_fields[i].name); /* borrowed */
        if (!v) {
            PyErr_Format(PyExc_TypeError, "static setting '%s' is missing", static_fields[i].name);
            return -1;
        }
        char *base = (char *)s + static_fields[i].offset;
        if (static_fields[i].is_size) {
            if (PyBool_Check(v) || !PyLong_Check(v)) {
                PyErr_Format(PyExc_TypeError, "static setting '%s' must be an integer", static_fields[i].name);
                return -1;
            }
            size_t n = PyLong_AsSize_t(v);
            if (n == (size_t)-1 && PyErr_Occurred()) return -1;
            *(size_t *)(void *)base = n;
        } else {
            double x = PyFloat_AsDouble(v);
            if (x == -1.0 && PyErr_Occurred()) return -1;
            *(trical_real *)(void *)base = (trical_real)x;
        }
    }
    return 0;
}

/* An (N, 3) C-contiguous buffer of doubles, or a TypeError/ValueError naming `what`. */
PyDoc_STRVAR(static_default_settings_doc, "static_default_settings(window) -> dict\n"
                                          "\n"
                                          "trical_static_settings_default(window) as a dict keyed by the\n"
                                          "trical_static_settings field names.");

static PyObject *py_static_default_settings(PyObject *self, PyObject *args) {
    (void)self;
    Py_ssize_t window;
    if (!PyArg_ParseTuple(args, "n:static_default_settings", &window)) return NULL;
    if (window < 0) {
        PyErr_SetString(PyExc_ValueError, "window must be >= 0");
        return NULL;
    }
    trical_static_settings s = trical_static_settings_default((size_t)window);
    return static_settings_to_dict(&s);
}

PyDoc_STRVAR(static_detect_doc,
             "static_detect(readings, gyro, settings) -> (intervals, report)\n"
             "\n"
             "trical_static_detect(): readings and gyro (or None) are (N, 3) C-contiguous\n"
             "doubles, settings a dict as static_default_settings() returns it. intervals is a\n"
             "list of (start, count, (mean x, y, z), (spread x, y, z)); report a dict keyed by\n"
             "the trical_static_report field names. Raises Error(status, message).");

static PyObject *py_static_detect(PyObject *self, PyObject *args) {
    binding_state *st = binding_state_of(self);
    PyObject *readings_obj, *gyro_obj, *settings_obj;
    if (!PyArg_ParseTuple(args, "OOO:static_detect", &readings_obj, &gyro_obj, &settings_obj)) return NULL;
    trical_static_settings settings;
    if (binding_static_settings_from_dict(settings_obj, &settings) < 0) return NULL;
    Py_buffer view, gview;
    if (binding_readings_buffer(readings_obj, &view, "readings") < 0) return NULL;
    const int has_gyro = gyro_obj != Py_None;
    if (has_gyro) {
        if (binding_readings_buffer(gyro_obj, &gview, "gyro") < 0) {
            PyBuffer_Release(&view);
            return NULL;
        }
        if (gview.shape[0] != view.shape[0]) {
            PyErr_Format(PyExc_ValueError, "gyro has %zd rows, readings %zd", gview.shape[0], view.shape[0]);
            PyBuffer_Release(&gview);
            PyBuffer_Release(&view);
            return NULL;
        }
    }
    const size_t n = (size_t)view.shape[0];
    /* The intervals are disjoint and hold at least max(min_samples, 1) readings each. */
    const size_t capacity = n / (settings.min_samples > 0 ? settings.min_samples : 1) + 1;
    trical_static_interval *iv = PyMem_Malloc(capacity * sizeof *iv);
    if (!iv) {
        PyBuffer_Release(&view);
        if (has_gyro) PyBuffer_Release(&gview);
        return PyErr_NoMemory();
    }
    /* Copies of our own, as in calibrate(): no other thread or misaligned view reaches the core. */
    trical_real *readings = binding_readings_copy(&view), *gyro = has_gyro ? binding_readings_copy(&gview) : NULL;
    PyBuffer_Release(&view);
    if (has_gyro) PyBuffer_Release(&gview);
    if (!readings || (has_gyro && !gyro)) {
        PyMem_Free(readings);
        PyMem_Free(gyro);
        PyMem_Free(iv);
        return NULL;
    }
    trical_static_report report;
    memset(&report, 0, sizeof report);
    trical_status status;
    Py_BEGIN_ALLOW_THREADS
    status = trical_static_detect(readings, gyro, n, &settings, iv, capacity, &report);
    Py_END_ALLOW_THREADS
    PyMem_Free(readings);
    PyMem_Free(gyro);
    if (status != TRICAL_OK) {
        PyMem_Free(iv);
        PyObject *exc = binding_error(st, status);
        if (exc) {
            PyErr_SetObject(st->error, exc);
            Py_DECREF(exc);
        }
        return NULL;
    }
    const size_t found = report.intervals < capacity ? report.intervals : capacity;
    PyObject *list = PyList_New((Py_ssize_t)found);
    for (size_t i = 0; list && i < found; i++) {
        PyObject *item = Py_BuildValue("nn(ddd)(ddd)", (Py_ssize_t)iv[i].start, (Py_ssize_t)iv[i].count,
                                       iv[i].mean[0], iv[i].mean[1], iv[i].mean[2], iv[i].spread[0],
                                       iv[i].spread[1], iv[i].spread[2]);
        if (!item) Py_CLEAR(list);
        else PyList_SET_ITEM(list, (Py_ssize_t)i, item);
    }
    PyMem_Free(iv);
    if (!list) return NULL;
    PyObject *rep = Py_BuildValue("{s:n,s:n,s:n,s:d,s:d,s:d}", "intervals", (Py_ssize_t)report.intervals,
                                  "still_samples", (Py_ssize_t)report.still_samples, "blocks",
                                  (Py_ssize_t)report.blocks, "accel_floor", report.accel_floor, "gyro_floor",
                                  report.gyro_floor, "motion", report.motion);
    if (!rep) {
        Py_DECREF(list);
        return NULL;
    }
    return Py_BuildValue("(NN)", list, rep);
}

PyMethodDef binding_static_methods[] = {
    {"static_default_settings", py_static_default_settings, METH_VARARGS, static_default_settings_doc},
    {"static_detect", py_static_detect, METH_VARARGS, static_detect_doc},
    {NULL, NULL, 0, NULL},
};
