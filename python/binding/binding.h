/**
 * @file binding.h
 * @brief What the files of the extension module trical._trical (python/binding/) share: the
 *        module state, the interned dict keys, the conversions of readings and reals, and each
 *        file's table of functions.
 *
 * The binding converts, calls the C core with the GIL released, and converts back; no
 * algorithm lives here. Public CPython API only (no _Py* names). Nothing is process-wide: the
 * exception type and the interned keys live in the module's state, made once at import.
 */
#ifndef TRICAL_BINDING_H
#define TRICAL_BINDING_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "trical.h"

#if defined(TRICAL_USE_FLOAT)
#error "the Python extension needs the double build of the C core (TRICAL_REAL=double)"
#endif

/* The buffer protocol hands us doubles; the core must compute in doubles. */
typedef char trical_real_is_double[(sizeof(trical_real) == sizeof(double)) ? 1 : -1];

/* The keys of the dicts the binding returns (calibrate's result, stream_state): interned once at
 * import into the module state, st->keys[KEY_name]. */
#define BINDING_KEYS(X) \
    X(matrix) X(offset) X(method) X(canonical) X(initial_estimate) X(stop_reason) X(converged) X(iterations)    \
    X(final_cost) X(scale) X(center) X(samples) X(magnitude_rms_before) X(before_comparable)                    \
    X(magnitude_rms_after) X(condition_number) X(singular_ratio) X(direction_spread) X(growth_ratio) X(model)   \
    X(verdict) X(reasons) X(refusing) X(cause) X(cause_value) X(cause_limit) X(field_magnitude) X(uncertainty_matrix) X(uncertainty_offset)            \
    X(relative_se) X(reading_se) X(residual_rms) X(residual_kurtosis) X(misfit_ratio) X(motion)                 \
    X(coverage_cells_hit) X(coverage_fraction) X(coverage_gap_deg) X(coverage_gap_direction) X(planar_ratio)    \
    X(planar_normal) X(clipped) X(rejected) X(robust_cut) X(rail_value) X(robust) X(unique_samples)             \
    X(autocorrelation) X(consistency) X(consistency_part) X(consistency_parts) X(consistency_offset)            \
    X(consistency_gain) X(noise) X(motion_rms) X(quantization) X(clipping_bias) X(clipping_axis) X(status)      \
    X(heading_rms_deg) X(heading_worst_deg) X(heading_calibration_deg) X(heading_misfit_deg) X(heading_dip_deg)  \
    X(heading_dip_source) X(yaw_dip_deg) X(yaw_tilt_deg) X(yaw_arc_gap_deg) X(yaw_up)                             \
    X(yaw_tilt_rms_deg) X(yaw_vertical_calibrated)                                                              \
    X(settings) X(trace_length) X(trace_cost) X(trace_cost_other) X(count) X(seen) X(readings)

enum {
#define X(name) KEY_##name,
    BINDING_KEYS(X)
#undef X
    KEY_COUNT
};

typedef struct {
    PyObject *error;             /* trical._trical.Error(status_code, message) */
    PyObject *keys[KEY_COUNT];   /* interned str of each key */
    PyObject *setting_keys;      /* tuple: the settings table's names (settings.c), interned, in order */
} binding_state;

/* The state of the module (self in every module-level function). */
binding_state *binding_state_of(PyObject *module);

/* d[key] = value; steals the reference to value (NULL means an error is set). -1 on failure. */
int binding_put(PyObject *d, PyObject *key, PyObject *value);
/* PUT(d, name, value) with a binding_state *st in scope. */
#define PUT(d, name, value) binding_put((d), st->keys[KEY_##name], (value))

/* An Error(status, message) instance (a new reference), NULL with an exception on failure. */
PyObject *binding_error(binding_state *st, trical_status status);

/* ---- readings and reals (module.c) */
/* The buffer format of a native double ('d', '@d', '=d'). */
int binding_double_format(const char *format);
/* A copy of an (N, 3) buffer of doubles in memory of our own (PyMem_Malloc; free with PyMem_Free),
 * at least 3 doubles long; NULL with MemoryError. */
trical_real *binding_readings_copy(const Py_buffer *view);
/* An (N, 3) C-contiguous buffer of doubles, or a TypeError/ValueError naming what. -1 on failure. */
int binding_readings_buffer(PyObject *obj, Py_buffer *view, const char *what);
/* A tuple of n floats; a 3x3 matrix as a tuple of three row tuples. */
PyObject *binding_tuple_of_reals(const trical_real *x, Py_ssize_t n);
PyObject *binding_matrix_tuple(const trical_real m[3][3]);

/* ---- the settings of trical_calibrate (settings.c) */
/* The C core's table of the settings into the binding's (once, at import); -1 with an exception. */
int binding_load_settings(void);
/* Settings from a dict: the defaults of its sensor and method, then every key on top. -1 on failure. */
int binding_settings_from_dict(PyObject *dict, trical_settings *s);
/* The settings as a dict keyed by the trical_settings field names. */
PyObject *binding_settings_to_dict(binding_state *st, const trical_settings *s);
/* The settings table's names as a tuple of interned str (made at import). */
PyObject *binding_setting_keys(void);
/* default_settings(sensor, method) */
PyObject *binding_default_settings(PyObject *module, PyObject *sensor, PyObject *method);

/* ---- each file's functions, added to the module at import (NULL-terminated) */
extern PyMethodDef binding_calibrate_methods[]; /* calibrate.c */
extern PyMethodDef binding_names_methods[];     /* names.c */
extern PyMethodDef binding_settings_methods[];  /* settings.c */
extern PyMethodDef binding_coverage_methods[];  /* coverage.c */
extern PyMethodDef binding_stream_methods[];    /* stream.c */
extern PyMethodDef binding_static_methods[];    /* static.c */
extern PyMethodDef binding_scan_methods[];      /* scan.c */
extern PyMethodDef binding_align_methods[];     /* align.c */

/* ---- static-pose detection (static.c) */
/* The static detector's settings from a dict holding every field; -1 with an exception. */
int binding_static_settings_from_dict(PyObject *dict, trical_static_settings *s);

#endif /* TRICAL_BINDING_H */
