/**
 * @file align.c
 * @brief The magnetometer aligned to the accelerometer: trical_align() and its defaults.
 */
#include "binding.h"

/* A calibration as the (4, 3) doubles [M; b] into the matrix and offset of a result (the only
 * fields trical_align reads: trical_apply). -1 with an exception. */
static int calibration_from(PyObject *obj, const char *what, trical_result *r) {
    Py_buffer view;
    if (binding_readings_buffer(obj, &view, what) < 0) return -1;
    if (view.shape[0] != 4) {
        PyErr_Format(PyExc_ValueError, "%s must be (4, 3): the matrix's rows, then the offset", what);
        PyBuffer_Release(&view);
        return -1;
    }
    const double *x = view.buf;
    memset(r, 0, sizeof *r);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) r->matrix[i][j] = x[3 * i + j];
        r->offset[i] = x[9 + i];
    }
    PyBuffer_Release(&view);
    return 0;
}

static PyObject *alignment_dict(const trical_alignment *a) {
    return Py_BuildValue("{s:N,s:d,s:N,s:d,s:d,s:d,s:d,s:d,s:n,s:n,s:i,s:O,s:s}", "rotation", binding_matrix_tuple(a->rotation),
                         "angle_deg", a->angle_deg, "rotation_se_deg", binding_tuple_of_reals(a->rotation_se_deg, 3),
                         "angle_se_deg", a->angle_se_deg, "dip_deg", a->dip_deg, "dip_se_deg", a->dip_se_deg,
                         "misfit_deg", a->misfit_deg, "up_spread", a->up_spread, "poses", (Py_ssize_t)a->poses,
                         "still_samples", (Py_ssize_t)a->still_samples, "iterations", a->iterations, "determined",
                         a->determined ? Py_True : Py_False, "cause", trical_align_cause_name(a->cause));
}

PyDoc_STRVAR(align_default_settings_doc, "align_default_settings(window) -> dict\n"
                                         "\n"
                                         "trical_align_settings_default(window): min_poses, max_angle_se_deg,\n"
                                         "max_iterations (the still detector's are static_default_settings(window)).");

static PyObject *py_align_default_settings(PyObject *self, PyObject *args) {
    (void)self;
    Py_ssize_t window;
    if (!PyArg_ParseTuple(args, "n:align_default_settings", &window)) return NULL;
    if (window < 0) {
        PyErr_SetString(PyExc_ValueError, "window must be >= 0");
        return NULL;
    }
    const trical_align_settings s = trical_align_settings_default((size_t)window);
    return Py_BuildValue("{s:n,s:d,s:i}", "min_poses", (Py_ssize_t)s.min_poses, "max_angle_se_deg", s.max_angle_se_deg,
                         "max_iterations", s.max_iterations);
}

PyDoc_STRVAR(align_doc,
             "align(accel, mag, accel_calibration, mag_calibration, still, min_poses, max_angle_se_deg, max_iterations) -> dict\n"
             "\n"
             "trical_align(): accel and mag are (N, 3) C-contiguous doubles of raw readings taken together,\n"
             "each calibration a (4, 3) array [M; b], still the static detector's settings dict. Returns a\n"
             "dict keyed by the trical_alignment field names (rotation as three row tuples). Raises\n"
             "Error(status, message).");

static PyObject *py_align(PyObject *self, PyObject *args) {
    binding_state *st = binding_state_of(self);
    PyObject *accel_obj, *mag_obj, *acal_obj, *mcal_obj, *still_obj;
    Py_ssize_t min_poses;
    double max_se;
    int max_iterations;
    if (!PyArg_ParseTuple(args, "OOOOOndi:align", &accel_obj, &mag_obj, &acal_obj, &mcal_obj, &still_obj, &min_poses,
                          &max_se, &max_iterations))
        return NULL;
    trical_align_settings settings = trical_align_settings_default(0);
    if (binding_static_settings_from_dict(still_obj, &settings.still) < 0) return NULL;
    if (min_poses < 0) {
        PyErr_SetString(PyExc_ValueError, "min_poses must be >= 0");
        return NULL;
    }
    settings.min_poses = (size_t)min_poses;
    settings.max_angle_se_deg = max_se;
    settings.max_iterations = max_iterations;
    trical_result acal, mcal;
    if (calibration_from(acal_obj, "accel_calibration", &acal) < 0 || calibration_from(mcal_obj, "mag_calibration", &mcal) < 0)
        return NULL;
    Py_buffer av, mv;
    if (binding_readings_buffer(accel_obj, &av, "accel") < 0) return NULL;
    if (binding_readings_buffer(mag_obj, &mv, "mag") < 0) {
        PyBuffer_Release(&av);
        return NULL;
    }
    if (av.shape[0] != mv.shape[0]) {
        PyErr_Format(PyExc_ValueError, "mag has %zd rows, accel %zd", mv.shape[0], av.shape[0]);
        PyBuffer_Release(&av);
        PyBuffer_Release(&mv);
        return NULL;
    }
    const size_t n = (size_t)av.shape[0];
    trical_real *accel = binding_readings_copy(&av), *mag = binding_readings_copy(&mv);
    PyBuffer_Release(&av);
    PyBuffer_Release(&mv);
    const size_t need = trical_align_workspace_size(n, &settings);
    void *work = accel && mag && need != SIZE_MAX ? PyMem_Malloc(need > 0 ? need : 1) : NULL;
    if (!work) {
        PyMem_Free(accel);
        PyMem_Free(mag);
        return PyErr_NoMemory();
    }
    trical_alignment a;
    trical_status status;
    Py_BEGIN_ALLOW_THREADS
    status = trical_align(accel, mag, n, &acal, &mcal, &settings, work, need, &a);
    Py_END_ALLOW_THREADS
    PyMem_Free(accel);
    PyMem_Free(mag);
    PyMem_Free(work);
    if (status != TRICAL_OK) {
        PyObject *exc = binding_error(st, status);
        if (exc) {
            /* The poses found travel with the error: the message says how many. */
            PyObject *poses = PyLong_FromSize_t(a.poses);
            if (!poses || PyObject_SetAttrString(exc, "poses", poses) < 0) {
                Py_XDECREF(poses);
                Py_DECREF(exc);
                return NULL;
            }
            Py_DECREF(poses);
            PyErr_SetObject(st->error, exc);
            Py_DECREF(exc);
        }
        return NULL;
    }
    return alignment_dict(&a);
}

PyMethodDef binding_align_methods[] = {
    {"align_default_settings", py_align_default_settings, METH_VARARGS, align_default_settings_doc},
    {"align", py_align, METH_VARARGS, align_doc},
    {NULL, NULL, 0, NULL},
};
