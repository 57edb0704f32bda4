/**
 * @file status.c
 * @brief Names and messages: status codes, method names, stop reasons.
 */
#include "trical.h"

#include <string.h>

const char *trical_status_str(trical_status status) {
    switch (status) {
    case TRICAL_OK: return "success";
    case TRICAL_ERROR_NULL_ARGUMENT: return "a required pointer argument is NULL";
    case TRICAL_ERROR_INVALID_SETTINGS: return "a setting is out of its documented range";
    case TRICAL_ERROR_TOO_FEW_SAMPLES: return "too few readings (fewer than the model's parameters; exact repeats count once)";
    case TRICAL_ERROR_NONFINITE_INPUT: return "a reading is NaN or infinite";
    case TRICAL_ERROR_WORKSPACE_TOO_SMALL: return "the workspace is smaller than trical_workspace_size()";
    case TRICAL_ERROR_WORKSPACE_MISALIGNED: return "the workspace is not aligned for trical_real";
    case TRICAL_ERROR_DEGENERATE_INPUT:
        return "the readings lie in a plane or on a line: a sphere fit is undetermined";
    case TRICAL_ERROR_NOT_ELLIPSOID: return "the fitted quadric is not an ellipsoid (poor orientation coverage?)";
    case TRICAL_ERROR_COLLAPSED:
        return "the solution collapsed toward the degenerate minimum (poor orientation coverage)";
    case TRICAL_ERROR_SINGULAR: return "a matrix became singular during the solve";
    case TRICAL_ERROR_NUMERICAL: return "the solver produced a non-finite value";
    case TRICAL_ERROR_REFUSED: return "the readings do not support this calibration (see the result's reasons)";
    case TRICAL_ERROR_CANCELLED: return "cancelled by the progress callback";
    case TRICAL_ERROR_FAR_READINGS:
        return "a few readings lie so far from the rest that the others look flat (spikes or corrupted lines)";
    case TRICAL_ERROR_OUT_OF_RANGE:
#if defined(TRICAL_USE_FLOAT)
        return "the readings' largest value is above 2^120 or below 2^-120 units: their calibration is not representable";
#else
        return "the readings' largest value is above 2^1000 or below 2^-1000 units: their calibration is not representable";
#endif
    }
    return "unknown status";
}

static const char *const method_names[TRICAL_METHOD_COUNT] = {"paper", "quartic", "ellipsoid", "gn", "ml"};

const char *trical_method_name(trical_method method) {
    /* unsigned: a negative value is out of range too, whatever integer type the enum has (a
     * byte with -fshort-enums, the default of arm-none-eabi). */
    if ((unsigned)method >= (unsigned)TRICAL_METHOD_COUNT) return NULL;
    return method_names[method];
}

trical_status trical_method_from_name(const char *name, trical_method *method) {
    if (!name || !method) return TRICAL_ERROR_NULL_ARGUMENT;
    for (int i = 0; i < TRICAL_METHOD_COUNT; i++)
        if (strcmp(name, method_names[i]) == 0) {
            *method = (trical_method)i;
            return TRICAL_OK;
        }
    return TRICAL_ERROR_INVALID_SETTINGS;
}

const char *trical_stop_reason_name(trical_stop_reason reason) {
    switch (reason) {
    case TRICAL_STOP_CLOSED_FORM: return "closed_form";
    case TRICAL_STOP_RELATIVE_DECREASE: return "relative_decrease";
    case TRICAL_STOP_GRADIENT: return "gradient";
    case TRICAL_STOP_MAX_ITERATIONS: return "max_iterations";
    case TRICAL_STOP_STALLED: return "stalled";
    case TRICAL_STOP_SETTLED: return "settled";
    case TRICAL_STOP_CANCELLED: return "cancelled";
    }
    return "unknown";
}

static const char *const model_names[TRICAL_MODEL_COUNT] = {"full", "diagonal", "offset", "auto", "yaw"};

const char *trical_model_name(trical_model model) {
    if ((unsigned)model >= (unsigned)TRICAL_MODEL_COUNT) return NULL; /* one-byte enums too */
    return model_names[model];
}

trical_status trical_model_from_name(const char *name, trical_model *model) {
    if (!name || !model) return TRICAL_ERROR_NULL_ARGUMENT;
    for (int i = 0; i < TRICAL_MODEL_COUNT; i++)
        if (strcmp(name, model_names[i]) == 0) {
            *model = (trical_model)i;
            return TRICAL_OK;
        }
    return TRICAL_ERROR_INVALID_SETTINGS;
}

static const char *const reason_names[TRICAL_REASON_COUNT] = {
    "coverage", "planar", "undetermined", "worse_than_raw", "not_converged",
    "collapsed", "field_implausible", "outliers", "clipping", "motion", "inconsistent", "unchecked",
    "heading", "field_mismatch", "yaw_only"};

static const char *const cause_names[TRICAL_CAUSE_COUNT] = {
    "none", "spread", "gap_refuse", "gap", "ring", "shrank", "grew", "exact", "relative_se", "reading_se",
    "poses", "misfit", "few_readings", "worse_than_before", "residual_limit", "stopped", "field_low",
    "field_high", "kurtosis", "rejected", "pile", "inward", "motion", "parts",
    "heading_calibration", "heading_misfit", "heading_unbounded", "field_strength", "dip", "yaw_arc",
    "yaw_tilt"};

const char *trical_cause_name(trical_cause cause) {
    if ((unsigned)cause >= (unsigned)TRICAL_CAUSE_COUNT) return NULL;
    return cause_names[cause];
}

const char *trical_reason_name(trical_reason reason) {
    for (int i = 0; i < TRICAL_REASON_COUNT; i++)
        if ((unsigned)reason == 1u << i) return reason_names[i];
    return NULL;
}

const char *trical_verdict_name(trical_verdict verdict) {
    switch (verdict) {
    case TRICAL_VERDICT_GOOD: return "good";
    case TRICAL_VERDICT_USABLE: return "usable";
    case TRICAL_VERDICT_REFUSED: return "refused";
    }
    return NULL;
}
