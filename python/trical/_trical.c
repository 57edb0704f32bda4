/**
 * @file _trical.c
 * @brief trical._trical: the thin CPython binding of the C core (include/trical.h).
 *
 * Plain C, no numpy headers: readings come in through the buffer protocol as a
 * C-contiguous (N, 3) buffer of doubles; settings are a dict keyed by the
 * trical_settings field names; the result is a dict keyed by the trical_result
 * field names. No algorithm lives here: this file converts, calls
 * trical_calibrate() with the GIL released, and converts back.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "trical.h"
#include "judge.h"  /* trical_coverage_cell: the coverage figure draws the core's cells */
#include "solver.h" /* trical_solver_find: which methods this build holds */

#if defined(TRICAL_USE_FLOAT)
#error "the Python extension needs the double build of the C core (TRICAL_REAL=double)"
#endif

/* The buffer protocol hands us doubles; the core must compute in doubles. */
typedef char trical_real_is_double[(sizeof(trical_real) == sizeof(double)) ? 1 : -1];

static PyObject *TricalError; /* trical._trical.Error(status_code, message) */

/* ------------------------------------------------------------ settings */

/* The settings' table of the C core (settings.c: name, offset, kind, range, rule), read once at
 * import (load_settings). */
#define SETTINGS_MAX 64
static trical_setting settings_fields[SETTINGS_MAX];
static size_t SETTINGS_COUNT;
typedef trical_setting settings_field;
typedef char trical_enums_are_int[sizeof(trical_sensor) == sizeof(int) && sizeof(trical_method) == sizeof(int) &&
                                          sizeof(trical_canonical) == sizeof(int) && sizeof(trical_model) == sizeof(int)
                                      ? 1
                                      : -1];

static int load_settings(void) {
    SETTINGS_COUNT = trical_setting_count();
    if (SETTINGS_COUNT > SETTINGS_MAX) {
        PyErr_SetString(PyExc_SystemError, "the C core has more settings than the binding's table holds");
        return -1;
    }
    for (size_t i = 0; i < SETTINGS_COUNT; i++) trical_setting_info(i, &settings_fields[i]);
    return 0;
}

static const settings_field *find_setting(const char *name) {
    for (size_t i = 0; i < SETTINGS_COUNT; i++)
        if (strcmp(settings_fields[i].name, name) == 0) return &settings_fields[i];
    return NULL;
}

/* "sensor, method, ..." for error messages. */
static PyObject *settings_names(void) {
    PyObject *names = PyList_New((Py_ssize_t)SETTINGS_COUNT);
    if (!names) return NULL;
    for (size_t i = 0; i < SETTINGS_COUNT; i++) {
        PyObject *s = PyUnicode_FromString(settings_fields[i].name);
        if (!s) {
            Py_DECREF(names);
            return NULL;
        }
        PyList_SET_ITEM(names, (Py_ssize_t)i, s);
    }
    PyObject *sep = PyUnicode_FromString(", ");
    PyObject *joined = sep ? PyUnicode_Join(sep, names) : NULL;
    Py_XDECREF(sep);
    Py_DECREF(names);
    return joined;
}

/* An int from a Python integer (bool refused: True is not a count). -1 with an exception on failure. */
static int int_from_object(PyObject *value, const char *name, long lo, long hi, long *out) {
    if (PyBool_Check(value) || !PyIndex_Check(value)) {
        PyErr_Format(PyExc_TypeError, "setting '%s' must be an integer, not %.100s", name, Py_TYPE(value)->tp_name);
        return -1;
    }
    int overflow = 0;
    PyObject *index = PyNumber_Index(value);
    if (!index) return -1;
    long v = PyLong_AsLongAndOverflow(index, &overflow);
    Py_DECREF(index);
    if (v == -1 && PyErr_Occurred()) return -1;
    if (overflow || v < lo || v > hi) {
        PyErr_Format(PyExc_ValueError, "setting '%s' must be an integer in [%ld, %ld], got %R", name, lo, hi, value);
        return -1;
    }
    *out = v;
    return 0;
}

static int set_field(trical_settings *s, const settings_field *f, PyObject *value) {
    char *base = (char *)s + f->offset;
    if (f->kind == TRICAL_SETTING_REAL) {
        double d = -1.0;
        if (!PyBool_Check(value) && !PyUnicode_Check(value) && !PyBytes_Check(value)) d = PyFloat_AsDouble(value);
        if (d == -1.0 && (PyErr_Occurred() || PyBool_Check(value) || PyUnicode_Check(value) || PyBytes_Check(value))) {
            if (PyErr_Occurred() && !PyErr_ExceptionMatches(PyExc_TypeError)) return -1;
            PyErr_Clear();
            PyErr_Format(PyExc_TypeError, "setting '%s' must be a real number, not %.100s", f->name,
                         Py_TYPE(value)->tp_name);
            return -1;
        }
        *(trical_real *)(void *)base = (trical_real)d;
        return 0;
    }
    /* An int or an enum: an enum within its range, an int or size from its lower bound (the upper
     * bound is the core's to test, as for the reals); robust also as False and True. */
    const int is_enum = f->kind == TRICAL_SETTING_ENUM;
    long v = 0;
    if (strcmp(f->name, "robust") == 0 && PyBool_Check(value))
        v = value == Py_True ? TRICAL_ROBUST_ON : TRICAL_ROBUST_OFF;
    else if (int_from_object(value, f->name, (long)f->lo, is_enum ? (long)f->hi : 2147483647L, &v) < 0)
        return -1;
    if (f->kind == TRICAL_SETTING_SIZE) {
        const size_t x = (size_t)v;
        memcpy(base, &x, sizeof x);
    } else {
        const int x = (int)v; /* int and the enums, int-sized in a hosted build */
        memcpy(base, &x, sizeof x);
    }
    return 0;
}

/*
 * Settings from a dict: the defaults of its sensor and method (MAG and
 * trical_default_method(sensor) when absent), then every other key on top. Unknown keys are a TypeError,
 * like an unexpected keyword argument.
 */
static int settings_from_dict(PyObject *dict, trical_settings *s) {
    if (!PyDict_Check(dict)) {
        PyErr_Format(PyExc_TypeError, "settings must be a dict, not %.100s", Py_TYPE(dict)->tp_name);
        return -1;
    }
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(dict, &pos, &key, &value)) {
        if (!PyUnicode_Check(key)) {
            PyErr_Format(PyExc_TypeError, "settings keys must be str, not %.100s", Py_TYPE(key)->tp_name);
            return -1;
        }
        const char *name = PyUnicode_AsUTF8(key);
        if (!name) return -1;
        if (!find_setting(name)) {
            PyObject *known = settings_names();
            if (known) {
                PyErr_Format(PyExc_TypeError, "unknown setting %R; the settings are: %U", key, known);
                Py_DECREF(known);
            }
            return -1;
        }
    }
    trical_settings probe;
    memset(&probe, 0, sizeof probe);
    probe.sensor = TRICAL_SENSOR_MAG;
    const char *first[2] = {"sensor", "method"};
    for (int i = 0; i < 2; i++) {
        PyObject *v = PyDict_GetItemString(dict, first[i]); /* borrowed */
        if (i == 1 && !v) probe.method = trical_default_method(probe.sensor);
        if (v && set_field(&probe, find_setting(first[i]), v) < 0) return -1;
    }
    *s = trical_settings_default(probe.sensor, probe.method);
    pos = 0;
    while (PyDict_Next(dict, &pos, &key, &value)) {
        const settings_field *f = find_setting(PyUnicode_AsUTF8(key));
        if (set_field(s, f, value) < 0) return -1;
    }
    return 0;
}

/* A dict key by the address of its string literal, made and interned once (a new reference).
 * Making a str per key and call costs as much as calibrating a few hundred readings. The
 * GIL is held wherever this runs. */
static PyObject *key_object(const char *name) {
    enum { CACHED = 128 };
    static const char *names[CACHED];
    static PyObject *keys[CACHED];
    for (int i = 0; i < CACHED; i++) {
        if (!names[i]) {
            if (!(keys[i] = PyUnicode_InternFromString(name))) return NULL;
            names[i] = name;
        }
        if (names[i] == name) {
            Py_INCREF(keys[i]);
            return keys[i];
        }
    }
    return PyUnicode_InternFromString(name);
}

/* d[name] = value; steals the reference to value (NULL means an error is set). */
static int put(PyObject *d, const char *name, PyObject *value) {
    if (!value) return -1;
    PyObject *key = key_object(name);
    int rc = key ? PyDict_SetItem(d, key, value) : -1;
    Py_XDECREF(key);
    Py_DECREF(value);
    return rc;
}

static PyObject *settings_to_dict(const trical_settings *s) {
    PyObject *d = PyDict_New();
    if (!d) return NULL;
    for (size_t i = 0; i < SETTINGS_COUNT; i++) {
        const settings_field *f = &settings_fields[i];
        const char *base = (const char *)s + f->offset;
        PyObject *v;
        if (f->kind == TRICAL_SETTING_REAL) {
            trical_real x;
            memcpy(&x, base, sizeof x);
            v = PyFloat_FromDouble((double)x);
        } else if (f->kind == TRICAL_SETTING_SIZE) {
            size_t x;
            memcpy(&x, base, sizeof x);
            v = PyLong_FromSize_t(x);
        } else {
            int x;
            memcpy(&x, base, sizeof x);
            v = PyLong_FromLong(x);
        }
        if (put(d, f->name, v) < 0) {
            Py_DECREF(d);
            return NULL;
        }
    }
    return d;
}

/* -------------------------------------------------------------- result */

static PyObject *tuple_of_reals(const trical_real *x, Py_ssize_t n) {
    PyObject *t = PyTuple_New(n);
    if (!t) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *f = PyFloat_FromDouble((double)x[i]);
        if (!f) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, i, f);
    }
    return t;
}


/* A 3x3 matrix as a tuple of three row tuples (NULL with an exception on failure). */
static PyObject *matrix_tuple(const trical_real m[3][3]) {
    PyObject *rows = PyTuple_New(3);
    if (!rows) return NULL;
    for (Py_ssize_t i = 0; i < 3; i++) {
        PyObject *row = tuple_of_reals(m[i], 3);
        if (!row) {
            Py_DECREF(rows);
            return NULL;
        }
        PyTuple_SET_ITEM(rows, i, row);
    }
    return rows;
}

static PyObject *result_to_dict(const trical_result *r, trical_status status, const trical_settings *s,
                                const trical_trace *trace) {
    PyObject *d = PyDict_New();
    if (!d) return NULL;
    if (put(d, "matrix", matrix_tuple(r->matrix)) < 0 || put(d, "offset", tuple_of_reals(r->offset, 3)) < 0 ||
        put(d, "method", PyLong_FromLong((long)r->method)) < 0 ||
        put(d, "canonical", PyLong_FromLong((long)r->canonical)) < 0 ||
        put(d, "initial_estimate", PyLong_FromLong((long)r->initial_estimate)) < 0 ||
        put(d, "stop_reason", PyLong_FromLong((long)r->stop_reason)) < 0 ||
        put(d, "converged", PyBool_FromLong(r->converged)) < 0 ||
        put(d, "iterations", PyLong_FromLong(r->iterations)) < 0 ||
        put(d, "final_cost", PyFloat_FromDouble((double)r->final_cost)) < 0 ||
        put(d, "scale", PyFloat_FromDouble((double)r->scale)) < 0 ||
        put(d, "center", tuple_of_reals(r->center, 3)) < 0 ||
        put(d, "samples", PyLong_FromSize_t(r->samples)) < 0 ||
        put(d, "magnitude_rms_before", PyFloat_FromDouble((double)r->magnitude_rms_before)) < 0 ||
        put(d, "before_comparable", PyBool_FromLong(r->before_comparable)) < 0 ||
        put(d, "magnitude_rms_after", PyFloat_FromDouble((double)r->magnitude_rms_after)) < 0 ||
        put(d, "condition_number", PyFloat_FromDouble((double)r->condition_number)) < 0 ||
        put(d, "singular_ratio", PyFloat_FromDouble((double)r->singular_ratio)) < 0 ||
        put(d, "direction_spread", PyFloat_FromDouble((double)r->direction_spread)) < 0 ||
        put(d, "growth_ratio", PyFloat_FromDouble((double)r->growth_ratio)) < 0 ||
        put(d, "model", PyLong_FromLong((long)r->model)) < 0 ||
        put(d, "verdict", PyLong_FromLong((long)r->verdict)) < 0 ||
        put(d, "reasons", PyLong_FromUnsignedLong(r->reasons)) < 0 ||
        put(d, "refusing", PyLong_FromUnsignedLong(r->refusing)) < 0 ||
        put(d, "field_magnitude", PyFloat_FromDouble((double)r->field_magnitude)) < 0 ||
        put(d, "uncertainty_matrix", matrix_tuple(r->uncertainty_matrix)) < 0 ||
        put(d, "uncertainty_offset", tuple_of_reals(r->uncertainty_offset, 3)) < 0 ||
        put(d, "relative_se", PyFloat_FromDouble((double)r->relative_se)) < 0 ||
        put(d, "reading_se", PyFloat_FromDouble((double)r->reading_se)) < 0 ||
        put(d, "residual_rms", PyFloat_FromDouble((double)r->residual_rms)) < 0 ||
        put(d, "residual_kurtosis", PyFloat_FromDouble((double)r->residual_kurtosis)) < 0 ||
        put(d, "misfit_ratio", PyFloat_FromDouble((double)r->misfit_ratio)) < 0 ||
        put(d, "motion", PyFloat_FromDouble((double)r->motion)) < 0 ||
        put(d, "coverage_cells_hit", PyLong_FromLong((long)r->coverage_cells_hit)) < 0 ||
        put(d, "coverage_fraction", PyFloat_FromDouble((double)r->coverage_fraction)) < 0 ||
        put(d, "coverage_gap_deg", PyFloat_FromDouble((double)r->coverage_gap_deg)) < 0 ||
        put(d, "coverage_gap_direction", tuple_of_reals(r->coverage_gap_direction, 3)) < 0 ||
        put(d, "planar_ratio", PyFloat_FromDouble((double)r->planar_ratio)) < 0 ||
        put(d, "planar_normal", tuple_of_reals(r->planar_normal, 3)) < 0 ||
        put(d, "clipped", PyLong_FromSize_t(r->clipped)) < 0 ||
        put(d, "rejected", PyLong_FromSize_t(r->rejected)) < 0 ||
        put(d, "robust_cut", PyFloat_FromDouble((double)r->robust_cut)) < 0 ||
        put(d, "rail_value", tuple_of_reals(&r->rail_value[0][0], 6)) < 0 ||
        put(d, "robust", PyBool_FromLong(r->robust)) < 0 ||
        put(d, "unique_samples", PyLong_FromSize_t(r->unique_samples)) < 0 ||
        put(d, "autocorrelation", PyFloat_FromDouble((double)r->autocorrelation)) < 0 ||
        put(d, "consistency", PyFloat_FromDouble((double)r->consistency)) < 0 ||
        put(d, "consistency_part", PyLong_FromLong((long)r->consistency_part)) < 0 ||
        put(d, "consistency_parts", PyLong_FromLong((long)r->consistency_parts)) < 0 ||
        put(d, "consistency_offset", tuple_of_reals(r->consistency_offset, 3)) < 0 ||
        put(d, "consistency_gain", tuple_of_reals(r->consistency_gain, 3)) < 0 ||
        put(d, "noise", PyFloat_FromDouble((double)r->noise)) < 0 ||
        put(d, "motion_rms", PyFloat_FromDouble((double)r->motion_rms)) < 0 ||
        put(d, "quantization", PyFloat_FromDouble((double)r->quantization)) < 0 ||
        put(d, "clipping_bias", PyFloat_FromDouble((double)r->clipping_bias)) < 0 ||
        put(d, "clipping_axis", PyLong_FromLong((long)r->clipping_axis)) < 0 ||
        put(d, "status", PyLong_FromLong((long)status)) < 0 || put(d, "settings", settings_to_dict(s)) < 0)
        goto fail;
    size_t length = trace ? trace->length : 0;
    if (trace && length > trace->capacity) length = trace->capacity;
    Py_ssize_t bytes = (Py_ssize_t)(length * sizeof(double));
    if (put(d, "trace_length", PyLong_FromSize_t(length)) < 0 ||
        put(d, "trace_cost", PyBytes_FromStringAndSize(trace ? (const char *)trace->cost : "", bytes)) < 0 ||
        put(d, "trace_cost_other", PyBytes_FromStringAndSize(trace ? (const char *)trace->cost_other : "", bytes)) <
            0)
        goto fail;
    return d;
fail:
    Py_DECREF(d);
    return NULL;
}

/* ------------------------------------------------------------ functions */

static int native_double_format(const char *format) {
    return format && (strcmp(format, "d") == 0 || strcmp(format, "@d") == 0 || strcmp(format, "=d") == 0);
}

/* A copy of an (N, 3) buffer of doubles in memory of our own (PyMem_Malloc: aligned for
 * doubles), byte by byte so that a misaligned source is read without a misaligned load. NULL
 * with MemoryError. At least 3 doubles, so that N = 0 has a valid pointer too. */
static trical_real *readings_copy(const Py_buffer *view) {
    const size_t bytes = (size_t)view->len;
    trical_real *copy = PyMem_Malloc(bytes > 3 * sizeof(trical_real) ? bytes : 3 * sizeof(trical_real));
    if (!copy) {
        PyErr_NoMemory();
        return NULL;
    }
    if (bytes > 0) memcpy(copy, view->buf, bytes);
    return copy;
}

/* The progress callback of trical_calibrate() (trical.h) while the GIL is released: every
 * `every` iterations (about PROGRESS_READINGS readings of work, a few milliseconds) it takes
 * the GIL, runs the pending signal handlers (Ctrl-C: KeyboardInterrupt) and the caller's
 * progress callable; an exception cancels the calibration and is raised by calibrate(). */
#define PROGRESS_READINGS 100000
typedef struct {
    PyThreadState *save;
    PyObject *callable; /* Py_None: none */
    int every;
    int failed;
} progress_state;

static int progress_call(void *context, int iteration, int max_iterations) {
    progress_state *ps = context;
    if (iteration % ps->every != 0 && iteration != 1) return 0;
    PyEval_RestoreThread(ps->save);
    int failed = PyErr_CheckSignals() < 0;
    if (!failed && ps->callable != Py_None) {
        PyObject *r = PyObject_CallFunction(ps->callable, "ii", iteration, max_iterations);
        failed = r == NULL;
        Py_XDECREF(r);
    }
    ps->failed = failed;
    ps->save = PyEval_SaveThread();
    return failed;
}

PyDoc_STRVAR(calibrate_doc,
             "calibrate(samples, settings, trace_capacity) -> dict\n"
             "\n"
             "Run trical_calibrate() on samples, a C-contiguous (N, 3) buffer of doubles\n"
             "(format 'd'), with settings a dict keyed by trical_settings field names\n"
             "(missing keys take trical_settings_default(sensor, method); sensor and method\n"
             "default to SENSOR_MAG and METHOD_GN). trace_capacity (>= 0) is the number of\n"
             "per-iteration costs to record. progress (optional) is called as\n"
             "progress(iteration, max_iterations) every few milliseconds of solving; what it\n"
             "raises (and KeyboardInterrupt on Ctrl-C) cancels the calibration and is raised.\n"
             "\n"
             "Returns a dict keyed by the trical_result field names, plus 'status',\n"
             "'settings' (the settings used, as default_settings() returns them),\n"
             "'trace_length', and 'trace_cost' / 'trace_cost_other' (bytes holding\n"
             "trace_length native doubles each). Raises Error(status, message) when the\n"
             "status is not STATUS_OK; the partial result dict is its 'result' attribute.");

static PyObject *py_calibrate(PyObject *self, PyObject *args, PyObject *kwargs) {
    (void)self;
    static char *keywords[] = {"samples", "settings", "trace_capacity", "progress", NULL};
    PyObject *samples_obj, *settings_obj, *progress_obj = Py_None;
    Py_ssize_t trace_capacity = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|nO:calibrate", keywords, &samples_obj, &settings_obj,
                                     &trace_capacity, &progress_obj))
        return NULL;
    if (progress_obj != Py_None && !PyCallable_Check(progress_obj)) {
        PyErr_Format(PyExc_TypeError, "progress must be callable or None, not %.100s", Py_TYPE(progress_obj)->tp_name);
        return NULL;
    }
    if (trace_capacity < 0) {
        PyErr_Format(PyExc_ValueError, "trace_capacity must be >= 0, got %zd", trace_capacity);
        return NULL;
    }
    if ((size_t)trace_capacity > (size_t)PY_SSIZE_T_MAX / sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "trace_capacity %zd is too large", trace_capacity);
        return NULL;
    }
    trical_settings settings;
    if (settings_from_dict(settings_obj, &settings) < 0) return NULL;

    Py_buffer view;
    if (PyObject_GetBuffer(samples_obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError,
                     "samples must be a C-contiguous buffer of doubles of shape (N, 3) "
                     "(for example numpy.ascontiguousarray(x, dtype=numpy.float64)), not %.100s",
                     Py_TYPE(samples_obj)->tp_name);
        return NULL;
    }
    if (!native_double_format(view.format) || view.itemsize != (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "samples must hold doubles (buffer format 'd'), got format '%s'",
                     view.format ? view.format : "B");
        PyBuffer_Release(&view);
        return NULL;
    }
    if (view.ndim != 2 || view.shape[1] != 3) {
        if (view.ndim == 2)
            PyErr_Format(PyExc_ValueError, "samples must have shape (N, 3), got (%zd, %zd)", view.shape[0],
                         view.shape[1]);
        else
            PyErr_Format(PyExc_ValueError, "samples must have shape (N, 3), got %d dimension(s)", view.ndim);
        PyBuffer_Release(&view);
        return NULL;
    }
    const size_t n = (size_t)view.shape[0];
    /* The readings are copied, with the GIL held, into memory of our own (aligned for doubles):
     * another thread that writes or resizes the caller's array while the C core runs, or a
     * misaligned view, cannot reach the core. */
    trical_real *samples = readings_copy(&view);
    PyBuffer_Release(&view);
    if (!samples) return NULL;

    const size_t workspace_bytes = trical_workspace_size(n, settings.method);
    void *workspace = NULL;
    trical_real *cost = NULL, *cost_other = NULL;
    if (workspace_bytes == (size_t)-1) {
        PyMem_Free(samples);
        PyErr_Format(PyExc_MemoryError, "%zu readings need a workspace larger than memory can address", n);
        return NULL;
    }
    if (workspace_bytes > 0 && !(workspace = PyMem_Malloc(workspace_bytes))) goto nomem;
    if (trace_capacity > 0) {
        cost = PyMem_Malloc((size_t)trace_capacity * sizeof(double));
        cost_other = PyMem_Malloc((size_t)trace_capacity * sizeof(double));
        if (!cost || !cost_other) goto nomem;
    }
    trical_trace trace = {cost, cost_other, (size_t)trace_capacity, 0};
    trical_result result;
    memset(&result, 0, sizeof result);
    trical_status status;
    progress_state progress = {NULL, progress_obj, 0, 0};
    progress.every = n >= PROGRESS_READINGS ? 1 : (int)(PROGRESS_READINGS / (n > 0 ? n : 1));
    settings.progress = progress_call;
    settings.progress_context = &progress;
    progress.save = PyEval_SaveThread();
    status = trical_calibrate(samples, n, &settings, workspace, workspace_bytes,
                              trace_capacity > 0 ? &trace : NULL, &result);
    PyEval_RestoreThread(progress.save);
    PyMem_Free(samples);
    PyMem_Free(workspace);
    if (progress.failed) { /* KeyboardInterrupt, or what the progress callable raised */
        PyMem_Free(cost);
        PyMem_Free(cost_other);
        return NULL;
    }

    PyObject *out = result_to_dict(&result, status, &settings, trace_capacity > 0 ? &trace : NULL);
    PyMem_Free(cost);
    PyMem_Free(cost_other);
    if (!out) return NULL;
    if (status == TRICAL_OK) return out;

    PyObject *exc = PyObject_CallFunction(TricalError, "is", (int)status, trical_status_str(status));
    if (exc) {
        PyObject *code = PyLong_FromLong((long)status);
        if (!code || PyObject_SetAttrString(exc, "status", code) < 0 || PyObject_SetAttrString(exc, "result", out) < 0)
            Py_CLEAR(exc);
        Py_XDECREF(code);
    }
    Py_DECREF(out);
    if (exc) {
        PyErr_SetObject(TricalError, exc);
        Py_DECREF(exc);
    }
    return NULL;

nomem:
    PyMem_Free(samples);
    PyMem_Free(workspace);
    PyMem_Free(cost);
    PyMem_Free(cost_other);
    return PyErr_NoMemory();
}

PyDoc_STRVAR(default_settings_doc, "default_settings(sensor, method) -> dict\n"
                                   "\n"
                                   "trical_settings_default(sensor, method) as a dict keyed by the\n"
                                   "trical_settings field names.");

static PyObject *py_default_settings(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *sensor_obj, *method_obj;
    if (!PyArg_ParseTuple(args, "OO:default_settings", &sensor_obj, &method_obj)) return NULL;
    trical_settings probe;
    memset(&probe, 0, sizeof probe);
    if (set_field(&probe, find_setting("sensor"), sensor_obj) < 0 ||
        set_field(&probe, find_setting("method"), method_obj) < 0)
        return NULL;
    trical_settings s = trical_settings_default(probe.sensor, probe.method);
    return settings_to_dict(&s);
}

PyDoc_STRVAR(workspace_size_doc, "workspace_size(n, method) -> int: trical_workspace_size(n, method) in bytes.");

static PyObject *py_workspace_size(PyObject *self, PyObject *args) {
    (void)self;
    Py_ssize_t n;
    int method;
    if (!PyArg_ParseTuple(args, "ni:workspace_size", &n, &method)) return NULL;
    if (n < 0) {
        PyErr_SetString(PyExc_ValueError, "n must be >= 0");
        return NULL;
    }
    return PyLong_FromSize_t(trical_workspace_size((size_t)n, (trical_method)method));
}

PyDoc_STRVAR(rejected_doc, "rejected(samples, matrix, offset, robust_cut, rail_value) -> bytes: trical_rejected()\n"
                            "for a calibration given by its row-major matrix (9), offset (3), robust_cut and rail\n"
                            "values (6, axis by axis: lowest, highest); one byte (1: rejected) per row of samples,\n"
                            "a C-contiguous (N, 3) buffer of doubles.");

static PyObject *py_rejected(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *samples_obj, *matrix_obj, *offset_obj, *rails_obj;
    double cut;
    if (!PyArg_ParseTuple(args, "OOOdO:rejected", &samples_obj, &matrix_obj, &offset_obj, &cut, &rails_obj)) return NULL;
    trical_result r;
    memset(&r, 0, sizeof r);
    r.robust_cut = cut;
    PyObject *objs[3] = {matrix_obj, offset_obj, rails_obj};
    trical_real *dst[3] = {&r.matrix[0][0], r.offset, &r.rail_value[0][0]};
    const Py_ssize_t len[3] = {9, 3, 6};
    for (int a = 0; a < 3; a++) {
        PyObject *seq = PySequence_Fast(objs[a], "matrix, offset and rail_value must be sequences of numbers");
        if (!seq) return NULL;
        if (PySequence_Fast_GET_SIZE(seq) != len[a]) {
            Py_DECREF(seq);
            return PyErr_Format(PyExc_ValueError, "expected %zd numbers", len[a]);
        }
        for (Py_ssize_t i = 0; i < len[a]; i++) {
            dst[a][i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
            if (PyErr_Occurred()) {
                Py_DECREF(seq);
                return NULL;
            }
        }
        Py_DECREF(seq);
    }
    Py_buffer view;
    if (PyObject_GetBuffer(samples_obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    if (!native_double_format(view.format) || view.ndim != 2 || view.shape[1] != 3) {
        PyBuffer_Release(&view);
        PyErr_SetString(PyExc_ValueError, "samples must be a C-contiguous (N, 3) buffer of doubles");
        return NULL;
    }
    PyObject *out = PyBytes_FromStringAndSize(NULL, view.shape[0]);
    if (out) {
        /* row by row through an aligned copy: a misaligned view is read safely */
        const char *base = view.buf;
        unsigned char *mask = (unsigned char *)PyBytes_AS_STRING(out);
        for (Py_ssize_t k = 0; k < view.shape[0]; k++) {
            trical_real y[3];
            memcpy(y, base + 3 * sizeof(double) * (size_t)k, sizeof y);
            trical_rejected(&r, y, 1, mask + k);
        }
    }
    PyBuffer_Release(&view);
    return out;
}

PyDoc_STRVAR(method_available_doc, "method_available(method) -> bool: the method's solver is in this build "
                                   "(TRICAL_WITH_<METHOD>).");

static PyObject *py_method_available(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    return PyBool_FromLong(v >= 0 && v < TRICAL_METHOD_COUNT && trical_solver_find((trical_method)v) != NULL);
}

PyDoc_STRVAR(method_robust_doc, "method_robust(method) -> bool: trical_method_robust(): robust=True (on) is "
                                 "allowed with the method in this build.");

static PyObject *py_method_robust(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    return PyBool_FromLong(v >= 0 && v < TRICAL_METHOD_COUNT && trical_method_robust((trical_method)v));
}

PyDoc_STRVAR(default_method_doc, "default_method(sensor) -> int: trical_default_method(sensor), the method "
                                 "used when none is given.");

static PyObject *py_default_method(PyObject *self, PyObject *arg) {
    (void)self;
    long v = PyLong_AsLong(arg);
    if (v == -1 && PyErr_Occurred()) return NULL;
    if (v != TRICAL_SENSOR_ACCEL && v != TRICAL_SENSOR_MAG) {
        PyErr_Format(PyExc_ValueError, "sensor must be SENSOR_ACCEL or SENSOR_MAG, got %ld", v);
        return NULL;
    }
    return PyLong_FromLong((long)trical_default_method((trical_sensor)v));
}

PyDoc_STRVAR(setting_ranges_doc,
             "setting_ranges() -> tuple of (name, kind, lo, lo_open, hi, hi_open, rule): the C core's table of\n"
             "the settings (trical_setting_info), in field order; kind 'real', 'int', 'size' or 'enum';\n"
             "rule a further condition in words, or None.");

static PyObject *py_setting_ranges(PyObject *self, PyObject *unused) {
    (void)self;
    (void)unused;
    static const char *const kinds[] = {"real", "int", "size", "enum"};
    PyObject *out = PyTuple_New((Py_ssize_t)SETTINGS_COUNT);
    if (!out) return NULL;
    for (size_t i = 0; i < SETTINGS_COUNT; i++) {
        const trical_setting *f = &settings_fields[i];
        PyObject *row = Py_BuildValue("(ssdOdOz)", f->name, kinds[f->kind], (double)f->lo,
                                      (f->bounds & TRICAL_SETTING_LO_OPEN) ? Py_True : Py_False, (double)f->hi,
                                      (f->bounds & TRICAL_SETTING_HI_OPEN) ? Py_True : Py_False, f->rule);
        if (!row) {
            Py_DECREF(out);
            return NULL;
        }
        PyTuple_SET_ITEM(out, (Py_ssize_t)i, row);
    }
    return out;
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

PyDoc_STRVAR(coverage_cells_doc,
             "coverage_cells(directions) -> bytes: the cell (0 .. COVERAGE_CELLS - 1) of the core's\n"
             "equal-area partition holding each row of directions, a C-contiguous (N, 3) buffer of doubles\n"
             "(unit vectors); one byte per row.");

static PyObject *py_coverage_cells(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    if (!native_double_format(view.format) || view.ndim != 2 || view.shape[1] != 3) {
        PyBuffer_Release(&view);
        PyErr_SetString(PyExc_ValueError, "directions must be a C-contiguous (N, 3) buffer of doubles");
        return NULL;
    }
    const Py_ssize_t n = view.shape[0];
    PyObject *out = PyBytes_FromStringAndSize(NULL, n);
    if (out) {
        char *cells = PyBytes_AS_STRING(out);
        const char *u = view.buf;
        for (Py_ssize_t k = 0; k < n; k++) {
            double d[3]; /* copied: the view may be misaligned */
            memcpy(d, u + 3 * sizeof(double) * (size_t)k, sizeof d);
            cells[k] = (char)trical_coverage_cell(d);
        }
    }
    PyBuffer_Release(&view);
    return out;
}

/* ------------------------------------------------------------ the stream calibrator */

/* The stream in a writable buffer (a bytearray the Python StreamCalibrator owns). */
static trical_stream *stream_of(Py_buffer *view) {
    if (view->readonly || view->len < 0) {
        PyErr_SetString(PyExc_ValueError, "the stream's memory must be a writable buffer");
        return NULL;
    }
    return (trical_stream *)view->buf;
}

PyDoc_STRVAR(stream_init_doc, "stream_init(memory) -> int: trical_stream_init() in the writable buffer memory;\n"
                              "returns the capacity in readings.");

static PyObject *py_stream_init(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_WRITABLE) < 0) return NULL;
    trical_stream *s = NULL;
    trical_status st = trical_stream_init(view.buf, (size_t)view.len, &s);
    PyBuffer_Release(&view);
    if (st != TRICAL_OK) {
        PyErr_Format(PyExc_ValueError, "cannot lay a stream out in %zd bytes: %s", view.len, trical_status_str(st));
        return NULL;
    }
    return PyLong_FromSize_t(trical_stream_capacity((size_t)view.len));
}

PyDoc_STRVAR(stream_add_doc, "stream_add(memory, readings) -> None: trical_stream_add() for each row of readings,\n"
                             "a C-contiguous (N, 3) buffer of doubles; ValueError at the first non-finite row.");

static PyObject *py_stream_add(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *mem_obj, *readings_obj;
    if (!PyArg_ParseTuple(args, "OO:stream_add", &mem_obj, &readings_obj)) return NULL;
    Py_buffer mem, view;
    if (PyObject_GetBuffer(mem_obj, &mem, PyBUF_WRITABLE) < 0) return NULL;
    if (PyObject_GetBuffer(readings_obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&mem);
        return NULL;
    }
    trical_stream *s = stream_of(&mem);
    Py_ssize_t bad = -1;
    if (s && (!native_double_format(view.format) || view.ndim != 2 || view.shape[1] != 3)) {
        PyErr_SetString(PyExc_ValueError, "readings must be a C-contiguous (N, 3) buffer of doubles");
        s = NULL;
    }
    if (s) {
        const char *y = view.buf;
        for (Py_ssize_t k = 0; k < view.shape[0] && bad < 0; k++) {
            double d[3]; /* copied: the view may be misaligned */
            memcpy(d, y + 3 * sizeof(double) * (size_t)k, sizeof d);
            if (trical_stream_add(s, d) != TRICAL_OK) bad = k;
        }
    }
    PyBuffer_Release(&view);
    PyBuffer_Release(&mem);
    if (!s) return NULL;
    if (bad >= 0) return PyErr_Format(PyExc_ValueError, "reading %zd (0-based) is NaN or infinite", bad);
    Py_RETURN_NONE;
}

PyDoc_STRVAR(stream_state_doc, "stream_state(memory) -> dict: count, seen, coverage_fraction, coverage_gap_deg,\n"
                               "coverage_gap_direction, and 'readings' (bytes: count rows of 3 doubles).");

static PyObject *py_stream_state(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer mem;
    if (PyObject_GetBuffer(arg, &mem, PyBUF_WRITABLE) < 0) return NULL;
    trical_stream *s = stream_of(&mem);
    PyObject *d = s ? PyDict_New() : NULL;
    if (d) {
        trical_real fraction, gap, dir[3];
        trical_stream_coverage(s, &fraction, &gap, dir);
        const size_t count = trical_stream_count(s);
        if (put(d, "count", PyLong_FromSize_t(count)) < 0 || put(d, "seen", PyLong_FromSize_t(trical_stream_seen(s))) < 0 ||
            put(d, "coverage_fraction", PyFloat_FromDouble(fraction)) < 0 ||
            put(d, "coverage_gap_deg", PyFloat_FromDouble(gap)) < 0 ||
            put(d, "coverage_gap_direction", tuple_of_reals(dir, 3)) < 0 ||
            put(d, "readings", PyBytes_FromStringAndSize((const char *)trical_stream_readings(s),
                                                         (Py_ssize_t)(3 * count * sizeof(double)))) < 0)
            Py_CLEAR(d);
    }
    PyBuffer_Release(&mem);
    return d;
}

/* The fields of a result the settle rule reads, from a dict of the result's keys (as calibrate()
 * gives them): -1 with an exception when one is missing or of the wrong type. */
static int settle_fields(PyObject *d, trical_result *r) {
    memset(r, 0, sizeof *r);
    PyObject *m = PyDict_Check(d) ? PyDict_GetItemString(d, "matrix") : NULL;
    PyObject *sm = PyDict_Check(d) ? PyDict_GetItemString(d, "uncertainty_matrix") : NULL;
    PyObject *o = PyDict_Check(d) ? PyDict_GetItemString(d, "offset") : NULL;
    PyObject *so = PyDict_Check(d) ? PyDict_GetItemString(d, "uncertainty_offset") : NULL;
    PyObject *v = PyDict_Check(d) ? PyDict_GetItemString(d, "verdict") : NULL;
    PyObject *mo = PyDict_Check(d) ? PyDict_GetItemString(d, "model") : NULL;
    PyObject *c = PyDict_Check(d) ? PyDict_GetItemString(d, "canonical") : NULL;
    PyObject *g = PyDict_Check(d) ? PyDict_GetItemString(d, "coverage_gap_deg") : NULL;
    if (!m || !sm || !o || !so || !v || !mo || !c || !g) {
        PyErr_SetString(PyExc_TypeError, "stream_settled: a result dict with matrix, uncertainty_matrix, offset, "
                                         "uncertainty_offset, verdict, model, canonical, coverage_gap_deg");
        return -1;
    }
    for (int i = 0; i < 3; i++) {
        PyObject *row = PySequence_GetItem(m, i), *srow = PySequence_GetItem(sm, i);
        PyObject *oi = PySequence_GetItem(o, i), *soi = PySequence_GetItem(so, i);
        int bad = !row || !srow || !oi || !soi;
        if (!bad) {
            r->offset[i] = (trical_real)PyFloat_AsDouble(oi);
            r->uncertainty_offset[i] = (trical_real)PyFloat_AsDouble(soi);
            for (int j = 0; j < 3 && !bad; j++) {
                PyObject *x = PySequence_GetItem(row, j), *sx = PySequence_GetItem(srow, j);
                bad = !x || !sx;
                if (!bad) {
                    r->matrix[i][j] = (trical_real)PyFloat_AsDouble(x);
                    r->uncertainty_matrix[i][j] = (trical_real)PyFloat_AsDouble(sx);
                }
                Py_XDECREF(x);
                Py_XDECREF(sx);
            }
        }
        Py_XDECREF(row);
        Py_XDECREF(srow);
        Py_XDECREF(oi);
        Py_XDECREF(soi);
        if (bad || PyErr_Occurred()) return -1;
    }
    r->verdict = (trical_verdict)PyLong_AsLong(v);
    r->model = (trical_model)PyLong_AsLong(mo);
    r->canonical = (trical_canonical)PyLong_AsLong(c);
    r->coverage_gap_deg = (trical_real)PyFloat_AsDouble(g);
    return PyErr_Occurred() ? -1 : 0;
}

PyDoc_STRVAR(stream_settled_doc,
             "stream_settled(earlier, later, coverage_gap_deg, tolerance) -> bool: trical_stream_settled() of two\n"
             "results, each a dict of matrix, uncertainty_matrix, offset, uncertainty_offset (rows of floats),\n"
             "verdict, model, canonical (their C codes) and coverage_gap_deg.");

static PyObject *py_stream_settled(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *a_obj, *b_obj;
    double gap, tolerance;
    if (!PyArg_ParseTuple(args, "OOdd:stream_settled", &a_obj, &b_obj, &gap, &tolerance)) return NULL;
    trical_result a, b;
    if (settle_fields(a_obj, &a) < 0 || settle_fields(b_obj, &b) < 0) return NULL;
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    st.coverage_gap_deg = (trical_real)gap;
    return PyBool_FromLong(trical_stream_settled(&a, &b, &st, (trical_real)tolerance));
}

PyDoc_STRVAR(stream_bytes_doc, "stream_bytes(capacity) -> int: trical_stream_bytes(capacity).");

static PyObject *py_stream_bytes(PyObject *self, PyObject *arg) {
    (void)self;
    Py_ssize_t n = PyLong_AsSsize_t(arg);
    if (n == -1 && PyErr_Occurred()) return NULL;
    if (n < 0) {
        PyErr_SetString(PyExc_ValueError, "capacity must be >= 0");
        return NULL;
    }
    return PyLong_FromSize_t(trical_stream_bytes((size_t)n));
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
static int static_settings_from_dict(PyObject *dict, trical_static_settings *s) {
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
static int readings_buffer(PyObject *obj, Py_buffer *view, const char *what) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s must be a C-contiguous buffer of doubles of shape (N, 3), not %.100s", what,
                     Py_TYPE(obj)->tp_name);
        return -1;
    }
    if (!native_double_format(view->format) || view->itemsize != (Py_ssize_t)sizeof(double) || view->ndim != 2 ||
        view->shape[1] != 3) {
        PyErr_Format(PyExc_ValueError, "%s must be doubles of shape (N, 3)", what);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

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
    (void)self;
    PyObject *readings_obj, *gyro_obj, *settings_obj;
    if (!PyArg_ParseTuple(args, "OOO:static_detect", &readings_obj, &gyro_obj, &settings_obj)) return NULL;
    trical_static_settings settings;
    if (static_settings_from_dict(settings_obj, &settings) < 0) return NULL;
    Py_buffer view, gview;
    if (readings_buffer(readings_obj, &view, "readings") < 0) return NULL;
    const int has_gyro = gyro_obj != Py_None;
    if (has_gyro) {
        if (readings_buffer(gyro_obj, &gview, "gyro") < 0) {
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
    trical_real *readings = readings_copy(&view), *gyro = has_gyro ? readings_copy(&gview) : NULL;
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
        PyObject *exc = PyObject_CallFunction(TricalError, "is", (int)status, trical_status_str(status));
        if (exc) {
            PyErr_SetObject(TricalError, exc);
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

/* ------------------------------------------------------------ reading text logs */

/* Byte classes of the reader (python/trical/table.py): the classes a token is made of last. */
enum { B_OTHER, B_SPACE, B_NL, B_SIGN, B_DIGIT, B_DOT, B_E, B_WORD };

static unsigned char byte_class(unsigned char c) {
    if (c >= '0' && c <= '9') return B_DIGIT;
    if (c == '.') return B_DOT;
    if (c == '+' || c == '-') return B_SIGN;
    if (c == 'e' || c == 'E') return B_E;
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c >= 128) return B_WORD;
    if (c == ' ' || c == '\t' || c == 0x0b || c == 0x0c) return B_SPACE;
    if (c == '\n') return B_NL;
    return B_OTHER;
}

PyDoc_STRVAR(scan_text_doc,
             "scan_text(data) -> (shapes, numbers)\n"
             "\n"
             "One pass over the bytes of a text log (newline-terminated, LF only). shapes: every\n"
             "line's shape, the lines joined by b'\\n' as in data: a number -> b'0', a word -> b'a',\n"
             "a number with letters in it (12.5x) -> b'x', a run of blanks -> one b' ', other\n"
             "bytes kept. A token is a run of digits, dots and letters; a sign belongs to it when\n"
             "it leads a number (-5, +.5: not after a digit, dot or letter) or a word (+X, -Z: the\n"
             "token is a word) or is an exponent's (1e-5); an e/E between a mantissa and an\n"
             "exponent is the number's. numbers: data\n"
             "with every byte that is not part of a number (and every newline) made a space.");

static PyObject *py_scan_text(PyObject *self, PyObject *arg) {
    (void)self;
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_SIMPLE) < 0) return NULL;
    const unsigned char *b = view.buf;
    const Py_ssize_t n = view.len;
    PyObject *shapes = PyBytes_FromStringAndSize(NULL, n);
    PyObject *numbers = PyBytes_FromStringAndSize(NULL, n);
    if (!shapes || !numbers) {
        Py_XDECREF(shapes);
        Py_XDECREF(numbers);
        PyBuffer_Release(&view);
        return NULL;
    }
    unsigned char *out = (unsigned char *)PyBytes_AS_STRING(shapes);
    unsigned char *num = (unsigned char *)PyBytes_AS_STRING(numbers);
    Py_ssize_t len = 0;
    Py_BEGIN_ALLOW_THREADS
    Py_ssize_t tok_start = -1, tok_out = 0; /* the token in progress (tok_start >= 0): its first byte, its shape byte */
    int tok_number = 0, tok_glued = 0;
#define CLS(j) ((j) >= 0 && (j) < n ? byte_class(b[j]) : (unsigned char)B_NL)
    for (Py_ssize_t i = 0; i < n; i++) {
        const unsigned char c = byte_class(b[i]);
        int tok = c >= B_DIGIT, exp_e = 0, sign_word = 0;
        if (c == B_SIGN) {
            const unsigned char p1 = CLS(i - 1), p2 = CLS(i - 2), n1 = CLS(i + 1), n2 = CLS(i + 2);
            const int lead = p1 < B_DIGIT && (n1 == B_DIGIT || (n1 == B_DOT && n2 == B_DIGIT));
            const int expo = p1 == B_E && (p2 == B_DIGIT || p2 == B_DOT) && n1 == B_DIGIT;
            sign_word = p1 < B_DIGIT && (n1 == B_WORD || n1 == B_E); /* a label such as +X or -Z */
            tok = lead || expo || sign_word;
        } else if (c == B_E) {
            const unsigned char p1 = CLS(i - 1), n1 = CLS(i + 1), n2 = CLS(i + 2);
            exp_e = (p1 == B_DIGIT || p1 == B_DOT) && (n1 == B_DIGIT || (n1 == B_SIGN && n2 == B_DIGIT));
        }
        if (tok_start >= 0 && !tok) { /* the token ended at i */
            if (tok_number && tok_glued) {
                out[tok_out] = 'x';
                memset(num + tok_start, ' ', (size_t)(i - tok_start));
            }
            tok_start = -1;
        }
        if (tok) {
            if (tok_start < 0) {
                tok_start = i;
                tok_out = len;
                tok_number = c == B_DIGIT || c == B_DOT || (c == B_SIGN && !sign_word);
                tok_glued = 0;
                out[len++] = tok_number ? '0' : 'a';
            }
            if (tok_number && (c == B_WORD || (c == B_E && !exp_e))) tok_glued = 1;
            num[i] = tok_number ? b[i] : ' ';
        } else {
            num[i] = ' ';
            if (c == B_SPACE) {
                if (CLS(i + 1) != B_SPACE) out[len++] = ' ';
            } else {
                out[len++] = b[i];
            }
        }
    }
    if (tok_start >= 0 && tok_number && tok_glued) {
        out[tok_out] = 'x';
        memset(num + tok_start, ' ', (size_t)(n - tok_start));
    }
#undef CLS
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&view);
    if (_PyBytes_Resize(&shapes, len) < 0) {
        Py_DECREF(numbers);
        return NULL;
    }
    return Py_BuildValue("(NN)", shapes, numbers);
}

static PyMethodDef methods[] = {
    {"calibrate", (PyCFunction)(void (*)(void))py_calibrate, METH_VARARGS | METH_KEYWORDS, calibrate_doc},
    {"default_settings", py_default_settings, METH_VARARGS, default_settings_doc},
    {"workspace_size", py_workspace_size, METH_VARARGS, workspace_size_doc},
    {"method_name", py_method_name, METH_O, method_name_doc},
    {"method_from_name", py_method_from_name, METH_O, method_from_name_doc},
    {"stop_reason_name", py_stop_reason_name, METH_O, stop_reason_name_doc},
    {"model_name", py_model_name, METH_O, model_name_doc},
    {"model_parameters", py_model_parameters, METH_O, model_parameters_doc},
    {"method_available", py_method_available, METH_O, method_available_doc},
    {"method_robust", py_method_robust, METH_O, method_robust_doc},
    {"default_method", py_default_method, METH_O, default_method_doc},
    {"setting_ranges", py_setting_ranges, METH_NOARGS, setting_ranges_doc},
    {"rejected", py_rejected, METH_VARARGS, rejected_doc},
    {"coverage_cells", py_coverage_cells, METH_O, coverage_cells_doc},
    {"stream_init", py_stream_init, METH_O, stream_init_doc},
    {"stream_add", py_stream_add, METH_VARARGS, stream_add_doc},
    {"stream_state", py_stream_state, METH_O, stream_state_doc},
    {"stream_bytes", py_stream_bytes, METH_O, stream_bytes_doc},
    {"stream_settled", py_stream_settled, METH_VARARGS, stream_settled_doc},
    {"reason_name", py_reason_name, METH_O, reason_name_doc},
    {"verdict_name", py_verdict_name, METH_O, verdict_name_doc},
    {"status_str", py_status_str, METH_O, status_str_doc},
    {"static_default_settings", py_static_default_settings, METH_VARARGS, static_default_settings_doc},
    {"static_detect", py_static_detect, METH_VARARGS, static_detect_doc},
    {"scan_text", py_scan_text, METH_O, scan_text_doc},
    {NULL, NULL, 0, NULL},
};

PyDoc_STRVAR(module_doc, "trical._trical: the thin binding of the trical C core. Use the trical package instead.");

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_trical", module_doc, -1, methods, NULL, NULL, NULL, NULL,
};

#define CONSTANT(name, value)                                                                                      \
    if (PyModule_AddIntConstant(m, name, (long)(value)) < 0) goto fail

PyMODINIT_FUNC PyInit__trical(void) {
    if (load_settings() < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    TricalError = PyErr_NewExceptionWithDoc("trical._trical.Error",
                                            "A trical_calibrate() status other than TRICAL_OK: "
                                            "args are (status_code, message).",
                                            NULL, NULL);
    if (!TricalError) goto fail;
    Py_INCREF(TricalError);
    if (PyModule_AddObject(m, "Error", TricalError) < 0) {
        Py_DECREF(TricalError);
        goto fail;
    }
    CONSTANT("STATUS_OK", TRICAL_OK);
    CONSTANT("STATUS_ERROR_NULL_ARGUMENT", TRICAL_ERROR_NULL_ARGUMENT);
    CONSTANT("STATUS_ERROR_INVALID_SETTINGS", TRICAL_ERROR_INVALID_SETTINGS);
    CONSTANT("STATUS_ERROR_TOO_FEW_SAMPLES", TRICAL_ERROR_TOO_FEW_SAMPLES);
    CONSTANT("STATUS_ERROR_NONFINITE_INPUT", TRICAL_ERROR_NONFINITE_INPUT);
    CONSTANT("STATUS_ERROR_WORKSPACE_TOO_SMALL", TRICAL_ERROR_WORKSPACE_TOO_SMALL);
    CONSTANT("STATUS_ERROR_WORKSPACE_MISALIGNED", TRICAL_ERROR_WORKSPACE_MISALIGNED);
    CONSTANT("STATUS_ERROR_DEGENERATE_INPUT", TRICAL_ERROR_DEGENERATE_INPUT);
    CONSTANT("STATUS_ERROR_NOT_ELLIPSOID", TRICAL_ERROR_NOT_ELLIPSOID);
    CONSTANT("STATUS_ERROR_COLLAPSED", TRICAL_ERROR_COLLAPSED);
    CONSTANT("STATUS_ERROR_SINGULAR", TRICAL_ERROR_SINGULAR);
    CONSTANT("STATUS_ERROR_NUMERICAL", TRICAL_ERROR_NUMERICAL);
    CONSTANT("STATUS_ERROR_REFUSED", TRICAL_ERROR_REFUSED);
    CONSTANT("STATUS_ERROR_CANCELLED", TRICAL_ERROR_CANCELLED);
    CONSTANT("STATUS_ERROR_OUT_OF_RANGE", TRICAL_ERROR_OUT_OF_RANGE);
    CONSTANT("RANGE_EXP", TRICAL_RANGE_EXP);
    CONSTANT("MODEL_FULL", TRICAL_MODEL_FULL);
    CONSTANT("MODEL_DIAGONAL", TRICAL_MODEL_DIAGONAL);
    CONSTANT("MODEL_OFFSET", TRICAL_MODEL_OFFSET);
    CONSTANT("MODEL_AUTO", TRICAL_MODEL_AUTO);
    CONSTANT("MODEL_COUNT", TRICAL_MODEL_COUNT);
    CONSTANT("VERDICT_GOOD", TRICAL_VERDICT_GOOD);
    CONSTANT("VERDICT_USABLE", TRICAL_VERDICT_USABLE);
    CONSTANT("VERDICT_REFUSED", TRICAL_VERDICT_REFUSED);
    CONSTANT("REASON_COUNT", TRICAL_REASON_COUNT);
    CONSTANT("COVERAGE_CELLS", TRICAL_COVERAGE_CELLS);
    CONSTANT("STREAM_DEFAULT_BYTES", TRICAL_STREAM_DEFAULT_BYTES);
    CONSTANT("STREAM_STATE_BYTES", TRICAL_STREAM_STATE_BYTES);
    CONSTANT("STREAM_MIN_CAPACITY", TRICAL_STREAM_MIN_CAPACITY);
    CONSTANT("STREAM_MAX_CAPACITY", TRICAL_STREAM_MAX_CAPACITY);
    CONSTANT("SENSOR_ACCEL", TRICAL_SENSOR_ACCEL);
    CONSTANT("SENSOR_MAG", TRICAL_SENSOR_MAG);
    CONSTANT("METHOD_PAPER", TRICAL_METHOD_PAPER);
    CONSTANT("METHOD_QUARTIC", TRICAL_METHOD_QUARTIC);
    CONSTANT("METHOD_ELLIPSOID", TRICAL_METHOD_ELLIPSOID);
    CONSTANT("METHOD_GN", TRICAL_METHOD_GN);
    CONSTANT("METHOD_ML", TRICAL_METHOD_ML);
    CONSTANT("METHOD_COUNT", TRICAL_METHOD_COUNT);
    CONSTANT("CANONICAL_SYMMETRIC", TRICAL_CANONICAL_SYMMETRIC);
    CONSTANT("CANONICAL_UPPER_TRIANGULAR", TRICAL_CANONICAL_UPPER_TRIANGULAR);
    CONSTANT("STOP_CLOSED_FORM", TRICAL_STOP_CLOSED_FORM);
    CONSTANT("STOP_RELATIVE_DECREASE", TRICAL_STOP_RELATIVE_DECREASE);
    CONSTANT("STOP_GRADIENT", TRICAL_STOP_GRADIENT);
    CONSTANT("STOP_MAX_ITERATIONS", TRICAL_STOP_MAX_ITERATIONS);
    CONSTANT("STOP_STALLED", TRICAL_STOP_STALLED);
    CONSTANT("STOP_SETTLED", TRICAL_STOP_SETTLED);
    CONSTANT("STOP_CANCELLED", TRICAL_STOP_CANCELLED);
    CONSTANT("INIT_IDENTITY", TRICAL_INIT_IDENTITY);
    CONSTANT("INIT_ELLIPSOID", TRICAL_INIT_ELLIPSOID);
    CONSTANT("INIT_SPHERE", TRICAL_INIT_SPHERE);
    CONSTANT("MIN_SAMPLES", TRICAL_MIN_SAMPLES);
    CONSTANT("STATIC_MAX_EDGE", TRICAL_STATIC_MAX_EDGE);
    CONSTANT("LANES", TRICAL_LANES);
    CONSTANT("VERSION_MAJOR", TRICAL_VERSION_MAJOR);
    CONSTANT("VERSION_MINOR", TRICAL_VERSION_MINOR);
    CONSTANT("VERSION_PATCH", TRICAL_VERSION_PATCH);
    if (PyModule_AddStringConstant(m, "REAL", "double") < 0) goto fail;
    {
        PyObject *version = PyUnicode_FromFormat("%d.%d.%d", TRICAL_VERSION_MAJOR, TRICAL_VERSION_MINOR,
                                                 TRICAL_VERSION_PATCH);
        if (!version || PyModule_AddObject(m, "VERSION", version) < 0) {
            Py_XDECREF(version);
            goto fail;
        }
    }
    return m;
fail:
    Py_DECREF(m);
    return NULL;
}
