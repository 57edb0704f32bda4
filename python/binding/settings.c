/**
 * @file settings.c
 * @brief trical_settings <-> dict from the C core's table of the settings (trical_setting_info:
 *        name, offset, kind, range, rule), default_settings(), and the table itself for Python
 *        (setting_ranges(), method_robust(), default_method()).
 */
#include "binding.h"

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

int binding_load_settings(void) {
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

/* The keys are the interned names of the module state (binding_setting_keys(), in table order). */
PyObject *binding_settings_to_dict(binding_state *st, const trical_settings *s) {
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

PyMethodDef binding_settings_methods[] = {
    {"method_robust", py_method_robust, METH_O, method_robust_doc},
    {"default_method", py_default_method, METH_O, default_method_doc},
    {"setting_ranges", py_setting_ranges, METH_NOARGS, setting_ranges_doc},
    {NULL, NULL, 0, NULL},
};
