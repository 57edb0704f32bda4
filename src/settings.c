/**
 * @file settings.c
 * @brief The settings' one table: defaults (trical_settings_default), the range of every value
 *        (trical_setting_info, which the Python binding reads at import), the check
 *        trical_calibrate() applies (trical_settings_check), and what each method can do
 *        (trical_default_method, trical_method_robust).
 */
#include "config.h"
#include "settings.h"
#include "solver.h"

#include <stddef.h>
#include <string.h>

/* The defaults but sensor and method (and the descent methods' iteration cap). */
static const trical_settings defaults = {
    .sensor = TRICAL_SENSOR_MAG,
    .method = TRICAL_METHOD_ML,
    .canonical = TRICAL_CANONICAL_SYMMETRIC,
    .model = TRICAL_MODEL_AUTO,
    .solver.lambda = 1,
    .solver.initial_step = 1,
    .solver.armijo_alpha = (trical_real)0.3,
    .solver.backtrack_beta = (trical_real)0.5,
    .solver.max_iterations = 200, /* paper and quartic: 100000 (trical_settings_default) */
    .solver.max_backtracks = 60,
    /* A decrease below ~100 ulps of J is rounding, not progress. */
    .solver.relative_tolerance = 100 * TRICAL_EPS,
    /* |grad| per sqrt(sample) at which the parameters are settled to ~1e-9 (double) / ~1e-4 (float). */
    .solver.gradient_tolerance = (trical_real)(TRICAL_EPS > (trical_real)1e-10 ? 1e-5 : 1e-10),
    /* A thousandth of a standard error: nothing the data can tell apart (1e-6 of the variance). */
    .solver.step_tolerance = (trical_real)1e-3,
    /* The judgment's thresholds: README, "Judging a calibration", has the evidence. */
    .judgment.collapse_ratio = (trical_real)0.25,
    .judgment.min_spread = (trical_real)0.05,
    .judgment.coverage_gap_deg = 70,
    .judgment.coverage_refuse_deg = 150,
    .judgment.planar_ratio = (trical_real)0.05,
    .judgment.max_relative_se = (trical_real)0.05,
    .judgment.max_reading_se = (trical_real)0.7,
    .judgment.max_residual = (trical_real)0.1,
    .judgment.max_misfit_ratio = (trical_real)1.1,
    .judgment.outlier_kurtosis = 10,
    .judgment.motion_window = 50, /* 0.5 s at 100 Hz; the CLI and Python set it from the sampling rate */
    .judgment.motion_threshold = 2,
    .judgment.motion_min = (trical_real)0.01,
    .judgment.field_min = 0,
    .judgment.field_max = 0,
    .judgment.consistency_parts = TRICAL_CONSISTENCY_MAX_PARTS,
    .judgment.consistency_flag = (trical_real)0.005,
    .judgment.consistency_refuse = (trical_real)0.05,
    .judgment.clipping_bias = (trical_real)0.005,
    /* The dip of mid-latitudes (Europe, North America, East Asia: 50-70 degrees); the heading's
     * error grows as 1 / cos(dip). A compass 5 degrees off (RMS) is a poor one: README "Heading". */
    .judgment.heading_dip_deg = 60,
    .judgment.max_heading_error_deg = 5,
    .judgment.heading_dip_source = TRICAL_DIP_ASSUMED,
    /* No place given: nothing expected (the CLI and Python set them from the Earth's field model). */
    .judgment.field_expected = 0,
    .judgment.field_tolerance = 0,
    .judgment.dip_expected_deg = 0,
    .judgment.dip_measured_deg = 0,
    .judgment.dip_tolerance_deg = 0,
    /* Robust estimation (weights.c) where the evidence asks for it: README "Robustness". */
    .robust.mode = TRICAL_WITH_ROBUST ? TRICAL_ROBUST_AUTO : TRICAL_ROBUST_OFF,
    .robust.constant = (trical_real)4.685,
    .progress = NULL,
    .progress_context = NULL,
};

trical_settings trical_settings_default(trical_sensor sensor, trical_method method) {
    trical_settings s = defaults;
    s.sensor = sensor;
    s.method = method;
    /* Gradient descent needs ~N iterations (NOTES.md); the second-order solvers converge in
     * a handful, so many more means a valley the data do not determine. */
    if (method == TRICAL_METHOD_PAPER || method == TRICAL_METHOD_QUARTIC) s.solver.max_iterations = 100000;
    return s;
}

trical_method trical_default_method(trical_sensor sensor) {
    /* Maximum likelihood for magnetometers (continuous rotation, often partial coverage, where it is
     * the most accurate); gn for accelerometers (a few static poses, where the ML estimate is poorly
     * determined): README, BENCHMARKS.md. */
    return sensor == TRICAL_SENSOR_ACCEL ? TRICAL_METHOD_GN : TRICAL_METHOD_ML;
}

/* Robust estimation needs a least-squares solver (weights.c): not the descent methods, and not a
 * library built without it. */
static int robust_capable(trical_method method) {
    return TRICAL_WITH_ROBUST && method != TRICAL_METHOD_PAPER && method != TRICAL_METHOD_QUARTIC;
}

int trical_method_robust(trical_method method) { return trical_solver_find(method) != NULL && robust_capable(method); }

/* The bounds of the ranges: V_x indexes x in bound_values. */
enum { V0, V_HALF, V1, V2, V3, V_METHODS, V_MODELS, V_PARTS, V90, V100, V180, V_TOL, V_INF, V_MINUS90, V_COUNT };
/* The canonical forms this build holds: the symmetric (0) only, without TRICAL_WITH_UPPER_TRIANGULAR. */
#define V_CANONICAL (TRICAL_WITH_UPPER_TRIANGULAR ? V1 : V0)
static const trical_real bound_values[V_COUNT] = {
    0, (trical_real)0.5, 1, 2, 3, TRICAL_METHOD_COUNT - 1, TRICAL_MODEL_COUNT - 1, TRICAL_CONSISTENCY_MAX_PARTS,
    90, 100, 180, (trical_real)1e-2, (trical_real)INFINITY, -90};
typedef char trical_codes_from_0[TRICAL_SENSOR_ACCEL == 0 && TRICAL_SENSOR_MAG == 1 && TRICAL_CANONICAL_SYMMETRIC == 0 &&
                                         TRICAL_CANONICAL_UPPER_TRIANGULAR == 1 && TRICAL_ROBUST_OFF == 0 &&
                                         TRICAL_ROBUST_AUTO == 2 && V_COUNT <= 16
                                     ? 1
                                     : -1];

/* Every setting with a value, in the order of the Python keys (the binding's dict, the JSON):
 * X(name, field, kind, bounds, lo, hi, rule), name the flat key, field the member of
 * trical_settings (solver.lambda: offsetof takes the nested member). The range is lo < x (or lo <= x)
 * and x < hi (or x <= hi); an open upper bound of INFINITY asks for a finite value (NaN fails every
 * comparison). rule: a further condition trical_settings_check() tests, in words. The tolerances
 * have upper bounds: a stop rule that loose would call any point converged. */
#define TRICAL_SETTINGS_TABLE(X)                                                                                       \
    X(sensor, sensor, ENUM, CLOSED, V0, V1, NULL)                                                                      \
    X(method, method, ENUM, CLOSED, V0, V_METHODS, "a method this build holds")                                        \
    X(canonical, canonical, ENUM, CLOSED, V0, V_CANONICAL, "a canonical form this build holds")                        \
    X(model, model, ENUM, CLOSED, V0, V_MODELS, "a model this build holds")                                            \
    X(lambda, solver.lambda, REAL, OPEN, V0, V_INF, NULL)                                                              \
    X(initial_step, solver.initial_step, REAL, OPEN, V0, V_INF, NULL)                                                  \
    X(armijo_alpha, solver.armijo_alpha, REAL, OPEN, V0, V_HALF, NULL)                                                 \
    X(backtrack_beta, solver.backtrack_beta, REAL, OPEN, V0, V1, NULL)                                                 \
    X(max_iterations, solver.max_iterations, INT, HI_OPEN, V1, V_INF, "below 2147483647 (INT_MAX)")                    \
    X(max_backtracks, solver.max_backtracks, INT, HI_OPEN, V1, V_INF, NULL)                                            \
    X(relative_tolerance, solver.relative_tolerance, REAL, CLOSED, V0, V_TOL, NULL)                                    \
    X(gradient_tolerance, solver.gradient_tolerance, REAL, CLOSED, V0, V_TOL, NULL)                                    \
    X(step_tolerance, solver.step_tolerance, REAL, CLOSED, V0, V1, NULL)                                               \
    X(collapse_ratio, judgment.collapse_ratio, REAL, HI_OPEN, V0, V1, NULL)                                            \
    X(min_spread, judgment.min_spread, REAL, HI_OPEN, V0, V1, NULL)                                                    \
    X(coverage_gap_deg, judgment.coverage_gap_deg, REAL, LO_OPEN, V0, V180, NULL)                                      \
    X(coverage_refuse_deg, judgment.coverage_refuse_deg, REAL, LO_OPEN, V0, V180, NULL)                                \
    X(planar_ratio, judgment.planar_ratio, REAL, HI_OPEN, V0, V1, NULL)                                                \
    X(max_relative_se, judgment.max_relative_se, REAL, OPEN, V0, V_INF, NULL)                                          \
    X(max_reading_se, judgment.max_reading_se, REAL, OPEN, V0, V_INF, NULL)                                            \
    X(max_residual, judgment.max_residual, REAL, OPEN, V0, V_INF, NULL)                                                \
    X(max_misfit_ratio, judgment.max_misfit_ratio, REAL, HI_OPEN, V1, V_INF, NULL)                                     \
    X(outlier_kurtosis, judgment.outlier_kurtosis, REAL, OPEN, V3, V_INF, NULL)                                        \
    X(motion_window, judgment.motion_window, SIZE, HI_OPEN, V0, V_INF, NULL)                                           \
    X(motion_threshold, judgment.motion_threshold, REAL, OPEN, V1, V_INF, NULL)                                        \
    X(motion_min, judgment.motion_min, REAL, HI_OPEN, V0, V_INF, NULL)                                                 \
    X(field_min, judgment.field_min, REAL, HI_OPEN, V0, V_INF, NULL)                                                   \
    X(field_max, judgment.field_max, REAL, HI_OPEN, V0, V_INF, "0 or at least field_min")                              \
    X(robust, robust.mode, ENUM, CLOSED, V0, V2, "0 off, 1 on (least-squares methods only: ellipsoid, gn, ml), 2 auto") \
    X(robust_constant, robust.constant, REAL, CLOSED, V2, V100, NULL)                                                  \
    X(consistency_parts, judgment.consistency_parts, INT, CLOSED, V0, V_PARTS, "0 or at least 2")                      \
    X(consistency_flag, judgment.consistency_flag, REAL, OPEN, V0, V_INF, NULL)                                        \
    X(consistency_refuse, judgment.consistency_refuse, REAL, OPEN, V0, V_INF, "at least consistency_flag")             \
    X(clipping_bias, judgment.clipping_bias, REAL, OPEN, V0, V_INF, NULL)                                              \
    X(heading_dip_deg, judgment.heading_dip_deg, REAL, HI_OPEN, V0, V90, NULL)                                         \
    X(max_heading_error_deg, judgment.max_heading_error_deg, REAL, OPEN, V0, V_INF, NULL)                             \
    X(heading_dip_source, judgment.heading_dip_source, ENUM, CLOSED, V1, V3, "1 assumed, 2 measured (trical_align), 3 the field model") \
    X(field_expected, judgment.field_expected, REAL, HI_OPEN, V0, V_INF, "0 off")                                     \
    X(field_tolerance, judgment.field_tolerance, REAL, HI_OPEN, V0, V_INF, "above 0 where field_expected is")         \
    X(dip_expected_deg, judgment.dip_expected_deg, REAL, CLOSED, V_MINUS90, V90, NULL)                                \
    X(dip_measured_deg, judgment.dip_measured_deg, REAL, CLOSED, V_MINUS90, V90, NULL)                                \
    X(dip_tolerance_deg, judgment.dip_tolerance_deg, REAL, HI_OPEN, V0, V_INF, "0 off")

enum { CLOSED = 0, LO_OPEN = TRICAL_SETTING_LO_OPEN, HI_OPEN = TRICAL_SETTING_HI_OPEN, OPEN = LO_OPEN | HI_OPEN };
enum { REAL = TRICAL_SETTING_REAL, INT = TRICAL_SETTING_INT, SIZE = TRICAL_SETTING_SIZE, ENUM = TRICAL_SETTING_ENUM };

/* What the check needs, apart from the names and rules (trical_setting_info only: a firmware that
 * does not call it links neither), in four bytes a setting: form = kind | bounds << 2 | (1 for a
 * one-byte enum, -fshort-enums) << 4, range = lo | hi << 4. */
static const struct {
    unsigned short offset;
    unsigned char form, range;
} ranges[] = {
#define RANGE(name, field, kind, bounds, lo, hi, rule)                                                             \
    {offsetof(trical_settings, field), (unsigned char)(kind | bounds << 2 | (sizeof(((trical_settings *)0)->field) == 1) << 4), \
     (unsigned char)(lo | hi << 4)},
    TRICAL_SETTINGS_TABLE(RANGE)
#undef RANGE
};
typedef char trical_settings_offsets_fit[sizeof(trical_settings) <= 65535 ? 1 : -1];

#define SETTINGS_COUNT (sizeof ranges / sizeof ranges[0])
#define KIND(i) (ranges[i].form & 3u)
#define BOUNDS(i) ((ranges[i].form >> 2) & 3u)
#define BYTE_SIZED(i) ((ranges[i].form >> 4) & 1u)
#define LO(i) bound_values[ranges[i].range & 15u]
#define HI(i) bound_values[ranges[i].range >> 4]

size_t trical_setting_count(void) { return SETTINGS_COUNT; }

int trical_setting_info(size_t index, trical_setting *info) {
    static const char *const names[] = {
#define NAME(name, field, kind, bounds, lo, hi, rule) #name,
        TRICAL_SETTINGS_TABLE(NAME)
#undef NAME
    };
    static const char *const rules[] = {
#define RULE(name, field, kind, bounds, lo, hi, rule) rule,
        TRICAL_SETTINGS_TABLE(RULE)
#undef RULE
    };
    if (index >= SETTINGS_COUNT || !info) return 0;
    info->name = names[index];
    info->offset = ranges[index].offset;
    info->kind = (trical_setting_kind)KIND(index);
    info->size = BYTE_SIZED(index) ? 1 : KIND(index) == REAL ? sizeof(trical_real)
                                       : KIND(index) == SIZE ? sizeof(size_t) : sizeof(int);
    info->bounds = BOUNDS(index);
    info->lo = LO(index);
    info->hi = HI(index);
    info->rule = rules[index];
    return 1;
}

/* The value of setting i as a real (enums and ints exactly: they are small or tested against a
 * bound that rounds the same way). The field is read as its own type (the offset is its own):
 * an enum is int-sized, or one byte with -fshort-enums. */
typedef char trical_enums_fit[sizeof(trical_sensor) == sizeof(int) || sizeof(trical_sensor) == 1 ? 1 : -1];
static trical_real setting_value(const trical_settings *s, size_t i) {
    const void *at = (const unsigned char *)s + ranges[i].offset;
    if (KIND(i) == REAL) return *(const trical_real *)at;
    if (KIND(i) == SIZE) return (trical_real)(*(const size_t *)at);
    if (BYTE_SIZED(i)) return *(const unsigned char *)at;
    return (trical_real)(*(const int *)at);
}

/* The models this build holds: all, or (TRICAL_WITH_SMALL_MODELS 0) the full one, auto (= full) and yaw (its own). */
static int model_held(trical_model model) {
    return TRICAL_WITH_SMALL_MODELS || model == TRICAL_MODEL_FULL || model == TRICAL_MODEL_AUTO || model == TRICAL_MODEL_YAW;
}

/* What memory safety needs of the settings (TRICAL_WITH_SETTINGS_CHECK 0): the enumerations that
 * index tables, a method this build holds, the parts' arrays, robust.mode. */
static int memory_safe(const trical_settings *s) {
    return (unsigned)s->sensor <= TRICAL_SENSOR_MAG && trical_solver_find(s->method) != NULL &&
           (unsigned)s->canonical <= (TRICAL_WITH_UPPER_TRIANGULAR ? 1u : 0u) && (unsigned)s->model < TRICAL_MODEL_COUNT &&
           model_held(s->model) && (unsigned)s->robust.mode <= TRICAL_ROBUST_AUTO &&
           (s->robust.mode != TRICAL_ROBUST_ON || robust_capable(s->method)) && s->judgment.consistency_parts >= 0 &&
           s->judgment.consistency_parts <= TRICAL_CONSISTENCY_MAX_PARTS && s->judgment.consistency_parts != 1;
}

trical_status trical_settings_check(const trical_settings *s) {
    if (!TRICAL_WITH_SETTINGS_CHECK) return memory_safe(s) ? TRICAL_OK : TRICAL_ERROR_INVALID_SETTINGS;
    for (size_t i = 0; i < SETTINGS_COUNT; i++) {
        const trical_real x = setting_value(s, i), lo = LO(i), hi = HI(i);
        const unsigned bounds = BOUNDS(i);
        const int inside = ((bounds & LO_OPEN) ? x > lo : x >= lo) && ((bounds & HI_OPEN) ? x < hi : x <= hi);
        if (!inside) return TRICAL_ERROR_INVALID_SETTINGS;
    }
    /* The rules. */
    const trical_judgment_settings *j = &s->judgment;
    const int ok = s->solver.max_iterations < 0x7fffffff && trical_solver_find(s->method) != NULL && model_held(s->model) &&
                   (j->field_max == 0 || j->field_max >= j->field_min) &&
                   (s->robust.mode != TRICAL_ROBUST_ON || robust_capable(s->method)) && j->consistency_parts != 1 &&
                   j->consistency_refuse >= j->consistency_flag && (j->field_expected == 0 || j->field_tolerance > 0);
    return ok ? TRICAL_OK : TRICAL_ERROR_INVALID_SETTINGS;
}
