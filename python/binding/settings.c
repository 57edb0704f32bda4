/**
 * @file settings.c
 * @brief trical_settings <-> dict: the table of settings (name, kind), the checks of each kind,
 *        and default_settings().
 */
#include "binding.h"

/* ------------------------------------------------------------ settings */

typedef enum {
    FIELD_ENUM,
    FIELD_INT,    /* an int >= 1 */
    FIELD_COUNT,  /* an int >= 0 */
    FIELD_SIZE,
    FIELD_REAL,
    FIELD_ROBUST  /* TRICAL_ROBUST_OFF/ON/AUTO: also False and True */
} field_kind;

typedef struct {
    const char *name;
    field_kind kind;
    size_t offset;
} settings_field;

#define SETTING(name, kind) {#name, kind, offsetof(trical_settings, name)}

static const settings_field settings_fields[] = {
    SETTING(sensor, FIELD_ENUM),
    SETTING(method, FIELD_ENUM),
    SETTING(canonical, FIELD_ENUM),
    SETTING(model, FIELD_ENUM),
    SETTING(lambda, FIELD_REAL),
    SETTING(initial_step, FIELD_REAL),
    SETTING(armijo_alpha, FIELD_REAL),
    SETTING(backtrack_beta, FIELD_REAL),
    SETTING(max_iterations, FIELD_INT),
    SETTING(max_backtracks, FIELD_INT),
    SETTING(relative_tolerance, FIELD_REAL),
    SETTING(gradient_tolerance, FIELD_REAL),
    SETTING(step_tolerance, FIELD_REAL),
    SETTING(collapse_ratio, FIELD_REAL),
    SETTING(min_spread, FIELD_REAL),
    SETTING(coverage_gap_deg, FIELD_REAL),
    SETTING(coverage_refuse_deg, FIELD_REAL),
    SETTING(planar_ratio, FIELD_REAL),
    SETTING(max_relative_se, FIELD_REAL),
    SETTING(max_reading_se, FIELD_REAL),
    SETTING(max_residual, FIELD_REAL),
    SETTING(max_misfit_ratio, FIELD_REAL),
    SETTING(outlier_kurtosis, FIELD_REAL),
    SETTING(motion_window, FIELD_SIZE),
    SETTING(motion_threshold, FIELD_REAL),
    SETTING(motion_min, FIELD_REAL),
    SETTING(field_min, FIELD_REAL),
    SETTING(field_max, FIELD_REAL),
    SETTING(robust, FIELD_ROBUST),
    SETTING(robust_constant, FIELD_REAL),
    SETTING(consistency_parts, FIELD_COUNT),
    SETTING(consistency_flag, FIELD_REAL),
    SETTING(consistency_refuse, FIELD_REAL),
    SETTING(clipping_bias, FIELD_REAL),
};

#define SETTINGS_COUNT (sizeof settings_fields / sizeof settings_fields[0])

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
    if (f->kind == FIELD_REAL) {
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
    long lo = 0, hi = 0, v = 0;
    if (f->kind == FIELD_ROBUST) { /* off (0, False), on (1, True) or auto (2) */
        if (PyBool_Check(value))
            v = value == Py_True ? TRICAL_ROBUST_ON : TRICAL_ROBUST_OFF;
        else if (int_from_object(value, f->name, TRICAL_ROBUST_OFF, TRICAL_ROBUST_AUTO, &v) < 0)
            return -1;
        *(int *)(void *)base = (int)v;
        return 0;
    }
    if (f->kind == FIELD_COUNT) {
        if (int_from_object(value, f->name, 0, 2147483647L, &v) < 0) return -1;
        *(int *)(void *)base = (int)v;
        return 0;
    }
    if (f->kind == FIELD_SIZE) { /* a count that may be 0 */
        if (int_from_object(value, f->name, 0, 2147483647L, &v) < 0) return -1;
        *(size_t *)(void *)base = (size_t)v;
        return 0;
    }
    if (f->kind == FIELD_INT) {
        lo = 1;
        hi = 2147483647L;
    } else if (strcmp(f->name, "sensor") == 0) {
        lo = TRICAL_SENSOR_ACCEL;
        hi = TRICAL_SENSOR_MAG;
    } else if (strcmp(f->name, "method") == 0) {
        lo = 0;
        hi = TRICAL_METHOD_COUNT - 1;
    } else if (strcmp(f->name, "model") == 0) {
        lo = 0;
        hi = TRICAL_MODEL_COUNT - 1;
    } else {
        lo = TRICAL_CANONICAL_SYMMETRIC;
        hi = TRICAL_CANONICAL_UPPER_TRIANGULAR;
    }
    if (int_from_object(value, f->name, lo, hi, &v) < 0) return -1;
    if (f->kind == FIELD_INT)
        *(int *)(void *)base = (int)v;
    else if (strcmp(f->name, "sensor") == 0)
        s->sensor = (trical_sensor)v;
    else if (strcmp(f->name, "method") == 0)
        s->method = (trical_method)v;
    else if (strcmp(f->name, "model") == 0)
        s->model = (trical_model)v;
    else
        s->canonical = (trical_canonical)v;
    return 0;
}

/*
 * Settings from a dict: the defaults of its sensor and method (MAG and GN
 * when absent), then every other key on top. Unknown keys are a TypeError,
 * like an unexpected keyword argument.
 */
int binding_settings_from_dict(PyObject *dict, trical_settings *s) {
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
    probe.method = TRICAL_METHOD_GN;
    const char *first[2] = {"sensor", "method"};
    for (int i = 0; i < 2; i++) {
        PyObject *v = PyDict_GetItemString(dict, first[i]); /* borrowed */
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

/* The keys are the interned names of the module state (binding_setting_keys(), in table order). */
PyObject *binding_settings_to_dict(binding_state *st, const trical_settings *s) {
    PyObject *d = PyDict_New();
    if (!d) return NULL;
    for (size_t i = 0; i < SETTINGS_COUNT; i++) {
        const settings_field *f = &settings_fields[i];
        const char *base = (const char *)s + f->offset;
        PyObject *v;
        if (f->kind == FIELD_REAL)
            v = PyFloat_FromDouble((double)*(const trical_real *)(const void *)base);
        else if (f->kind == FIELD_INT || f->kind == FIELD_COUNT || f->kind == FIELD_ROBUST)
            v = PyLong_FromLong(*(const int *)(const void *)base);
        else if (f->kind == FIELD_SIZE)
            v = PyLong_FromSize_t(*(const size_t *)(const void *)base);
        else if (strcmp(f->name, "sensor") == 0)
            v = PyLong_FromLong((long)s->sensor);
        else if (strcmp(f->name, "method") == 0)
            v = PyLong_FromLong((long)s->method);
        else if (strcmp(f->name, "model") == 0)
            v = PyLong_FromLong((long)s->model);
        else
            v = PyLong_FromLong((long)s->canonical);
        if (binding_put(d, PyTuple_GET_ITEM(st->setting_keys, (Py_ssize_t)i), v) < 0) {
            Py_DECREF(d);
            return NULL;
        }
    }
    return d;
}

PyObject *binding_setting_keys(void) {
    PyObject *keys = PyTuple_New((Py_ssize_t)SETTINGS_COUNT);
    for (size_t i = 0; keys && i < SETTINGS_COUNT; i++) {
        PyObject *key = PyUnicode_InternFromString(settings_fields[i].name);
        if (!key) Py_CLEAR(keys);
        else PyTuple_SET_ITEM(keys, (Py_ssize_t)i, key);
    }
    return keys;
}

PyObject *binding_default_settings(PyObject *self, PyObject *sensor_obj, PyObject *method_obj) {
    trical_settings probe;
    memset(&probe, 0, sizeof probe);
    if (set_field(&probe, find_setting("sensor"), sensor_obj) < 0 ||
        set_field(&probe, find_setting("method"), method_obj) < 0)
        return NULL;
    trical_settings s = trical_settings_default(probe.sensor, probe.method);
    return binding_settings_to_dict(binding_state_of(self), &s);
}
