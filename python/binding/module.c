/**
 * @file module.c
 * @brief trical._trical: the module (its state, init, constants) and the helpers the other files
 *        of the binding share (binding.h).
 *
 * The module has per-module state (m_size): the Error type and the interned dict keys, made at
 * import and released with the module; nothing is cached process-wide.
 */
#include "binding.h"

/* ------------------------------------------------------------ module state */

binding_state *binding_state_of(PyObject *m) { return (binding_state *)PyModule_GetState(m); }

int binding_put(PyObject *d, PyObject *key, PyObject *value) {
    if (!value) return -1;
    int rc = PyDict_SetItem(d, key, value);
    Py_DECREF(value);
    return rc;
}

PyObject *binding_error(binding_state *st, trical_status status) {
    return PyObject_CallFunction(st->error, "is", (int)status, trical_status_str(status));
}

static int module_traverse(PyObject *m, visitproc visit, void *arg) {
    binding_state *st = binding_state_of(m);
    if (!st) return 0;
    Py_VISIT(st->error);
    Py_VISIT(st->setting_keys);
    for (int i = 0; i < KEY_COUNT; i++) Py_VISIT(st->keys[i]);
    return 0;
}

static int module_clear(PyObject *m) {
    binding_state *st = binding_state_of(m);
    if (!st) return 0;
    Py_CLEAR(st->error);
    Py_CLEAR(st->setting_keys);
    for (int i = 0; i < KEY_COUNT; i++) Py_CLEAR(st->keys[i]);
    return 0;
}

static void module_free(void *m) { module_clear((PyObject *)m); }

/* ------------------------------------------------------------ readings and reals */

/* A tuple of n floats (NULL with an exception on failure). */
PyObject *binding_tuple_of_reals(const trical_real *x, Py_ssize_t n) {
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
PyObject *binding_matrix_tuple(const trical_real m[3][3]) {
    PyObject *rows = PyTuple_New(3);
    if (!rows) return NULL;
    for (Py_ssize_t i = 0; i < 3; i++) {
        PyObject *row = binding_tuple_of_reals(m[i], 3);
        if (!row) {
            Py_DECREF(rows);
            return NULL;
        }
        PyTuple_SET_ITEM(rows, i, row);
    }
    return rows;
}

int binding_double_format(const char *format) {
    return format && (strcmp(format, "d") == 0 || strcmp(format, "@d") == 0 || strcmp(format, "=d") == 0);
}

/* A copy of an (N, 3) buffer of doubles in memory of our own (PyMem_Malloc: aligned for
 * doubles), byte by byte so that a misaligned source is read without a misaligned load. NULL
 * with MemoryError. At least 3 doubles, so that N = 0 has a valid pointer too. */
trical_real *binding_readings_copy(const Py_buffer *view) {
    const size_t bytes = (size_t)view->len;
    trical_real *copy = PyMem_Malloc(bytes > 3 * sizeof(trical_real) ? bytes : 3 * sizeof(trical_real));
    if (!copy) {
        PyErr_NoMemory();
        return NULL;
    }
    if (bytes > 0) memcpy(copy, view->buf, bytes);
    return copy;
}

/* An (N, 3) C-contiguous buffer of doubles, or a TypeError/ValueError naming `what`. */
int binding_readings_buffer(PyObject *obj, Py_buffer *view, const char *what) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s must be a C-contiguous buffer of doubles of shape (N, 3), not %.100s", what,
                     Py_TYPE(obj)->tp_name);
        return -1;
    }
    if (!binding_double_format(view->format) || view->itemsize != (Py_ssize_t)sizeof(double) || view->ndim != 2 ||
        view->shape[1] != 3) {
        PyErr_Format(PyExc_ValueError, "%s must be doubles of shape (N, 3)", what);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------ the module */

PyDoc_STRVAR(module_doc, "trical._trical: the thin binding of the trical C core. Use the trical package instead.");

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_trical", module_doc, sizeof(binding_state), NULL, NULL,
    module_traverse,       module_clear, module_free,
};

#define CONSTANT(name, value)                                                                                      \
    if (PyModule_AddIntConstant(m, name, (long)(value)) < 0) goto fail

PyMODINIT_FUNC PyInit__trical(void) {
    if (binding_load_settings() < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    binding_state *st = binding_state_of(m);
    memset(st, 0, sizeof *st);
    PyMethodDef *tables[] = {binding_calibrate_methods, binding_settings_methods, binding_names_methods,
                             binding_coverage_methods,  binding_stream_methods,   binding_static_methods,
                             binding_scan_methods,      binding_align_methods};
    for (size_t i = 0; i < sizeof tables / sizeof tables[0]; i++)
        if (PyModule_AddFunctions(m, tables[i]) < 0) goto fail;
    static const char *const key_names[KEY_COUNT] = {
#define X(name) #name,
        BINDING_KEYS(X)
#undef X
    };
    for (int i = 0; i < KEY_COUNT; i++)
        if (!(st->keys[i] = PyUnicode_InternFromString(key_names[i]))) goto fail;
    if (!(st->setting_keys = binding_setting_keys())) goto fail;
    st->error = PyErr_NewExceptionWithDoc("trical._trical.Error",
                                          "A trical_calibrate() status other than TRICAL_OK: "
                                          "args are (status_code, message).",
                                          NULL, NULL);
    if (!st->error) goto fail;
    Py_INCREF(st->error);
    if (PyModule_AddObject(m, "Error", st->error) < 0) {
        Py_DECREF(st->error);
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
    CONSTANT("STATUS_ERROR_FAR_READINGS", TRICAL_ERROR_FAR_READINGS);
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
    CONSTANT("MODEL_YAW", TRICAL_MODEL_YAW);
    CONSTANT("YAW_MAX_TILT_DEG", TRICAL_YAW_MAX_TILT_DEG);
    CONSTANT("YAW_MAX_DIP_DEG", TRICAL_YAW_MAX_DIP_DEG);
    CONSTANT("MODEL_COUNT", TRICAL_MODEL_COUNT);
    CONSTANT("VERDICT_GOOD", TRICAL_VERDICT_GOOD);
    CONSTANT("VERDICT_USABLE", TRICAL_VERDICT_USABLE);
    CONSTANT("VERDICT_REFUSED", TRICAL_VERDICT_REFUSED);
    CONSTANT("REASON_COUNT", TRICAL_REASON_COUNT);
    CONSTANT("COVERAGE_CELLS", TRICAL_COVERAGE_CELLS);
    CONSTANT("DIP_NONE", TRICAL_DIP_NONE);
    CONSTANT("DIP_ASSUMED", TRICAL_DIP_ASSUMED);
    CONSTANT("DIP_MEASURED", TRICAL_DIP_MEASURED);
    CONSTANT("DIP_MODEL", TRICAL_DIP_MODEL);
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
