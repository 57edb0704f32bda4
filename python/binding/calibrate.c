/**
 * @file calibrate.c
 * @brief calibrate(), default_settings(), workspace_size(), rejected(): trical_calibrate() with the GIL
 *        released, its result as a dict.
 */
#include "binding.h"

/* -------------------------------------------------------------- result */

/* Each reason bit's cause as its stable code (trical_cause_name), a tuple of TRICAL_REASON_COUNT. */
static PyObject *cause_names(const trical_cause *cause) {
    PyObject *t = PyTuple_New(TRICAL_REASON_COUNT);
    if (!t) return NULL;
    for (Py_ssize_t i = 0; i < TRICAL_REASON_COUNT; i++) {
        const char *name = trical_cause_name(cause[i]);
        PyObject *u = PyUnicode_FromString(name ? name : "none");
        if (!u) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, i, u);
    }
    return t;
}

static PyObject *result_to_dict(binding_state *st, const trical_result *r, trical_status status,
                                const trical_settings *s, const trical_trace *trace) {
    PyObject *d = PyDict_New();
    if (!d) return NULL;
    if (PUT(d, matrix, binding_matrix_tuple(r->matrix)) < 0 || PUT(d, offset, binding_tuple_of_reals(r->offset, 3)) < 0 ||
        PUT(d, method, PyLong_FromLong((long)r->report.method)) < 0 ||
        PUT(d, canonical, PyLong_FromLong((long)r->report.canonical)) < 0 ||
        PUT(d, initial_estimate, PyLong_FromLong((long)r->report.initial_estimate)) < 0 ||
        PUT(d, stop_reason, PyLong_FromLong((long)r->report.stop_reason)) < 0 ||
        PUT(d, converged, PyBool_FromLong(r->report.converged)) < 0 ||
        PUT(d, iterations, PyLong_FromLong(r->report.iterations)) < 0 ||
        PUT(d, final_cost, PyFloat_FromDouble((double)r->report.final_cost)) < 0 ||
        PUT(d, scale, PyFloat_FromDouble((double)r->report.scale)) < 0 ||
        PUT(d, center, binding_tuple_of_reals(r->report.center, 3)) < 0 ||
        PUT(d, samples, PyLong_FromSize_t(r->samples)) < 0 ||
        PUT(d, magnitude_rms_before, PyFloat_FromDouble((double)r->residuals.magnitude_rms_before)) < 0 ||
        PUT(d, before_comparable, PyBool_FromLong(r->residuals.before_comparable)) < 0 ||
        PUT(d, magnitude_rms_after, PyFloat_FromDouble((double)r->residuals.magnitude_rms_after)) < 0 ||
        PUT(d, condition_number, PyFloat_FromDouble((double)r->report.condition_number)) < 0 ||
        PUT(d, singular_ratio, PyFloat_FromDouble((double)r->report.singular_ratio)) < 0 ||
        PUT(d, direction_spread, PyFloat_FromDouble((double)r->coverage.direction_spread)) < 0 ||
        PUT(d, growth_ratio, PyFloat_FromDouble((double)r->report.growth_ratio)) < 0 ||
        PUT(d, model, PyLong_FromLong((long)r->model)) < 0 ||
        PUT(d, verdict, PyLong_FromLong((long)r->verdict)) < 0 ||
        PUT(d, reasons, PyLong_FromUnsignedLong(r->reasons)) < 0 ||
        PUT(d, refusing, PyLong_FromUnsignedLong(r->refusing)) < 0 ||
        PUT(d, cause, cause_names(r->cause)) < 0 ||
        PUT(d, cause_value, binding_tuple_of_reals(r->cause_value, TRICAL_REASON_COUNT)) < 0 ||
        PUT(d, cause_limit, binding_tuple_of_reals(r->cause_limit, TRICAL_REASON_COUNT)) < 0 ||
        PUT(d, field_magnitude, PyFloat_FromDouble((double)r->field_magnitude)) < 0 ||
        PUT(d, uncertainty_matrix, binding_matrix_tuple(r->uncertainty.matrix)) < 0 ||
        PUT(d, uncertainty_offset, binding_tuple_of_reals(r->uncertainty.offset, 3)) < 0 ||
        PUT(d, relative_se, PyFloat_FromDouble((double)r->uncertainty.relative_se)) < 0 ||
        PUT(d, reading_se, PyFloat_FromDouble((double)r->uncertainty.reading_se)) < 0 ||
        PUT(d, residual_rms, PyFloat_FromDouble((double)r->residuals.rms)) < 0 ||
        PUT(d, residual_kurtosis, PyFloat_FromDouble((double)r->residuals.kurtosis)) < 0 ||
        PUT(d, misfit_ratio, PyFloat_FromDouble((double)r->residuals.misfit_ratio)) < 0 ||
        PUT(d, motion, PyFloat_FromDouble((double)r->motion.ratio)) < 0 ||
        PUT(d, coverage_cells_hit, PyLong_FromLong((long)r->coverage.cells_hit)) < 0 ||
        PUT(d, coverage_fraction, PyFloat_FromDouble((double)r->coverage.fraction)) < 0 ||
        PUT(d, coverage_gap_deg, PyFloat_FromDouble((double)r->coverage.gap_deg)) < 0 ||
        PUT(d, coverage_gap_direction, binding_tuple_of_reals(r->coverage.gap_direction, 3)) < 0 ||
        PUT(d, planar_ratio, PyFloat_FromDouble((double)r->coverage.planar_ratio)) < 0 ||
        PUT(d, planar_normal, binding_tuple_of_reals(r->coverage.planar_normal, 3)) < 0 ||
        PUT(d, clipped, PyLong_FromSize_t(r->clipping.clipped)) < 0 ||
        PUT(d, rejected, PyLong_FromSize_t(r->robust.rejected)) < 0 ||
        PUT(d, robust_cut, PyFloat_FromDouble((double)r->robust.cut)) < 0 ||
        PUT(d, rail_value, binding_tuple_of_reals(&r->clipping.rail_value[0][0], 6)) < 0 ||
        PUT(d, robust, PyBool_FromLong(r->robust.used)) < 0 ||
        PUT(d, unique_samples, PyLong_FromSize_t(r->uncertainty.unique_samples)) < 0 ||
        PUT(d, autocorrelation, PyFloat_FromDouble((double)r->uncertainty.autocorrelation)) < 0 ||
        PUT(d, consistency, PyFloat_FromDouble((double)r->consistency.misfit)) < 0 ||
        PUT(d, consistency_part, PyLong_FromLong((long)r->consistency.part)) < 0 ||
        PUT(d, consistency_parts, PyLong_FromLong((long)r->consistency.parts)) < 0 ||
        PUT(d, consistency_offset, binding_tuple_of_reals(r->consistency.offset, 3)) < 0 ||
        PUT(d, consistency_gain, binding_tuple_of_reals(r->consistency.gain, 3)) < 0 ||
        PUT(d, noise, PyFloat_FromDouble((double)r->motion.noise)) < 0 ||
        PUT(d, motion_rms, PyFloat_FromDouble((double)r->motion.rms)) < 0 ||
        PUT(d, quantization, PyFloat_FromDouble((double)r->residuals.quantization)) < 0 ||
        PUT(d, clipping_bias, PyFloat_FromDouble((double)r->clipping.bias)) < 0 ||
        PUT(d, clipping_axis, PyLong_FromLong((long)r->clipping.axis)) < 0 ||
        PUT(d, heading_rms_deg, PyFloat_FromDouble((double)r->heading.rms_deg)) < 0 ||
        PUT(d, heading_worst_deg, PyFloat_FromDouble((double)r->heading.worst_deg)) < 0 ||
        PUT(d, heading_calibration_deg, PyFloat_FromDouble((double)r->heading.calibration_deg)) < 0 ||
        PUT(d, heading_misfit_deg, PyFloat_FromDouble((double)r->heading.misfit_deg)) < 0 ||
        PUT(d, heading_dip_deg, PyFloat_FromDouble((double)r->heading.dip_deg)) < 0 ||
        PUT(d, heading_dip_source, PyLong_FromLong((long)r->heading.dip_source)) < 0 ||
        PUT(d, yaw_dip_deg, PyFloat_FromDouble((double)r->yaw.dip_deg)) < 0 ||
        PUT(d, yaw_tilt_deg, PyFloat_FromDouble((double)r->yaw.tilt_deg)) < 0 ||
        PUT(d, yaw_tilt_rms_deg, PyFloat_FromDouble((double)r->yaw.tilt_rms_deg)) < 0 ||
        PUT(d, yaw_vertical_calibrated, PyBool_FromLong(r->yaw.vertical_calibrated)) < 0 ||
        PUT(d, yaw_arc_gap_deg, PyFloat_FromDouble((double)r->yaw.arc_gap_deg)) < 0 ||
        PUT(d, yaw_up, binding_tuple_of_reals(r->yaw.up, 3)) < 0 ||
        PUT(d, status, PyLong_FromLong((long)status)) < 0 || PUT(d, settings, binding_settings_to_dict(st, s)) < 0)
        goto fail;
    size_t length = trace ? trace->length : 0;
    if (trace && length > trace->capacity) length = trace->capacity;
    Py_ssize_t bytes = (Py_ssize_t)(length * sizeof(double));
    if (PUT(d, trace_length, PyLong_FromSize_t(length)) < 0 ||
        PUT(d, trace_cost, PyBytes_FromStringAndSize(trace ? (const char *)trace->cost : "", bytes)) < 0 ||
        PUT(d, trace_cost_other, PyBytes_FromStringAndSize(trace ? (const char *)trace->cost_other : "", bytes)) <
            0)
        goto fail;
    return d;
fail:
    Py_DECREF(d);
    return NULL;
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

/* The (N, 3) doubles of obj (argument `name`) copied into memory of our own, aligned for doubles (with
 * the GIL held: another thread that writes or resizes the caller's array while the C core runs, or a
 * misaligned view, cannot reach the core); NULL with an exception set. */
static trical_real *readings_argument(PyObject *obj, const char *name, size_t *n) {
    Py_buffer view;
    if (PyObject_GetBuffer(obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError,
                     "%s must be a C-contiguous buffer of doubles of shape (N, 3) "
                     "(for example numpy.ascontiguousarray(x, dtype=numpy.float64)), not %.100s",
                     name, Py_TYPE(obj)->tp_name);
        return NULL;
    }
    if (!binding_double_format(view.format) || view.itemsize != (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s must hold doubles (buffer format 'd'), got format '%s'", name,
                     view.format ? view.format : "B");
        PyBuffer_Release(&view);
        return NULL;
    }
    if (view.ndim != 2 || view.shape[1] != 3) {
        if (view.ndim == 2)
            PyErr_Format(PyExc_ValueError, "%s must have shape (N, 3), got (%zd, %zd)", name, view.shape[0],
                         view.shape[1]);
        else
            PyErr_Format(PyExc_ValueError, "%s must have shape (N, 3), got %d dimension(s)", name, view.ndim);
        PyBuffer_Release(&view);
        return NULL;
    }
    *n = (size_t)view.shape[0];
    trical_real *copy = binding_readings_copy(&view);
    PyBuffer_Release(&view);
    return copy;
}

PyDoc_STRVAR(calibrate_doc,
             "calibrate(samples, settings, trace_capacity=0, progress=None, up=None, dip_deg=0) -> dict\n"
             "\n"
             "Run trical_calibrate() on samples, a C-contiguous (N, 3) buffer of doubles\n"
             "(format 'd'), with settings a dict keyed by trical_settings field names\n"
             "(missing keys take trical_settings_default(sensor, method); sensor and method\n"
             "default to SENSOR_MAG and METHOD_GN). trace_capacity (>= 0) is the number of\n"
             "per-iteration costs to record. With up (an (N, 3) buffer of doubles: each reading's\n"
             "up direction), trical_calibrate_yaw() at the dip dip_deg (degrees, signed).\n"
             "progress (optional) is called as\n"
             "progress(iteration, max_iterations) every few milliseconds of solving; what it\n"
             "raises (and KeyboardInterrupt on Ctrl-C) cancels the calibration and is raised.\n"
             "\n"
             "Returns a dict keyed by the trical_result field names, plus 'status',\n"
             "'settings' (the settings used, as default_settings() returns them),\n"
             "'trace_length', and 'trace_cost' / 'trace_cost_other' (bytes holding\n"
             "trace_length native doubles each). Raises Error(status, message) when the\n"
             "status is not STATUS_OK; the partial result dict is its 'result' attribute.");

static PyObject *py_calibrate(PyObject *self, PyObject *args, PyObject *kwargs) {
    static char *keywords[] = {"samples", "settings", "trace_capacity", "progress", "up", "dip_deg", NULL};
    PyObject *samples_obj, *settings_obj, *progress_obj = Py_None, *up_obj = Py_None;
    Py_ssize_t trace_capacity = 0;
    double dip_deg = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OO|nOOd:calibrate", keywords, &samples_obj, &settings_obj,
                                     &trace_capacity, &progress_obj, &up_obj, &dip_deg))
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
    if (binding_settings_from_dict(settings_obj, &settings) < 0) return NULL;

    size_t n = 0, n_up = 0;
    trical_real *samples = readings_argument(samples_obj, "samples", &n);
    if (!samples) return NULL;
    trical_real *up = NULL;
    if (up_obj != Py_None) {
        if (!(up = readings_argument(up_obj, "up", &n_up))) {
            PyMem_Free(samples);
            return NULL;
        }
        if (n_up != n) {
            PyMem_Free(samples);
            PyMem_Free(up);
            return PyErr_Format(PyExc_ValueError, "up must have as many rows as samples (%zu), got %zu", n, n_up);
        }
    }

    const size_t workspace_bytes = trical_workspace_size(n, settings.method);
    void *workspace = NULL;
    trical_real *cost = NULL, *cost_other = NULL;
    if (workspace_bytes == (size_t)-1) {
        PyMem_Free(samples);
        PyMem_Free(up);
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
    if (up)
        status = trical_calibrate_yaw(samples, up, n, (trical_real)dip_deg, &settings, workspace, workspace_bytes,
                                      trace_capacity > 0 ? &trace : NULL, &result);
    else
        status = trical_calibrate(samples, n, &settings, workspace, workspace_bytes,
                                  trace_capacity > 0 ? &trace : NULL, &result);
    PyEval_RestoreThread(progress.save);
    PyMem_Free(samples);
    PyMem_Free(up);
    PyMem_Free(workspace);
    if (progress.failed) { /* KeyboardInterrupt, or what the progress callable raised */
        PyMem_Free(cost);
        PyMem_Free(cost_other);
        return NULL;
    }

    binding_state *st = binding_state_of(self);
    PyObject *out = result_to_dict(st, &result, status, &settings, trace_capacity > 0 ? &trace : NULL);
    PyMem_Free(cost);
    PyMem_Free(cost_other);
    if (!out) return NULL;
    if (status == TRICAL_OK) return out;

    PyObject *exc = binding_error(st, status);
    if (exc) {
        PyObject *code = PyLong_FromLong((long)status);
        if (!code || PyObject_SetAttrString(exc, "status", code) < 0 || PyObject_SetAttrString(exc, "result", out) < 0)
            Py_CLEAR(exc);
        Py_XDECREF(code);
    }
    Py_DECREF(out);
    if (exc) {
        PyErr_SetObject(st->error, exc);
        Py_DECREF(exc);
    }
    return NULL;

nomem:
    PyMem_Free(samples);
    PyMem_Free(up);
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
    PyObject *sensor_obj, *method_obj;
    if (!PyArg_ParseTuple(args, "OO:default_settings", &sensor_obj, &method_obj)) return NULL;
    return binding_default_settings(self, sensor_obj, method_obj);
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
    r.robust.cut = cut;
    PyObject *objs[3] = {matrix_obj, offset_obj, rails_obj};
    trical_real *dst[3] = {&r.matrix[0][0], r.offset, &r.clipping.rail_value[0][0]};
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
    if (!binding_double_format(view.format) || view.ndim != 2 || view.shape[1] != 3) {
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

PyMethodDef binding_calibrate_methods[] = {
    {"calibrate", (PyCFunction)(void (*)(void))py_calibrate, METH_VARARGS | METH_KEYWORDS, calibrate_doc},
    {"default_settings", py_default_settings, METH_VARARGS, default_settings_doc},
    {"workspace_size", py_workspace_size, METH_VARARGS, workspace_size_doc},
    {"rejected", py_rejected, METH_VARARGS, rejected_doc},
    {NULL, NULL, 0, NULL},
};
