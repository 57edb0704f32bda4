/**
 * @file trical_types.h
 * @brief The types every part of trical shares: trical_real, the lanes, statuses, sensors, methods, models, verdicts, reasons and the other codes, with their names.
 */
#ifndef TRICAL_TRICAL_TYPES_H
#define TRICAL_TRICAL_TYPES_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef TRICAL_REAL
#define TRICAL_REAL double
#endif

/* TRICAL_REAL is the one precision switch: float also makes every tolerance, threshold and the
 * square root float's (TRICAL_USE_FLOAT, derived here; defining it yourself is not needed). */
#define TRICAL_PRECISION_float 1
#define TRICAL_PRECISION_double 2
#define TRICAL_CAT_(a, b) a##b
#define TRICAL_CAT(a, b) TRICAL_CAT_(a, b)
#if TRICAL_CAT(TRICAL_PRECISION_, TRICAL_REAL) == 1
#ifndef TRICAL_USE_FLOAT
#define TRICAL_USE_FLOAT 1
#endif
#elif TRICAL_CAT(TRICAL_PRECISION_, TRICAL_REAL) != 2
#error "TRICAL_REAL must be float or double"
#elif defined(TRICAL_USE_FLOAT)
#error "TRICAL_USE_FLOAT is for TRICAL_REAL=float only (and follows from it)"
#endif

/** The scalar type of every computation and every buffer. */
typedef TRICAL_REAL trical_real;

/**
 * Sums over the readings run in TRICAL_LANES interleaved lanes (reading k in lane
 * k mod TRICAL_LANES), the lanes added in order at the end: a fixed order, so results
 * are deterministic, and one compilers turn into vector instructions. The value changes
 * results only by rounding. gn's pass (its normal equations and two blocks of readings) then
 * takes about 80 TRICAL_LANES + 60 reals of stack. The default is 8 where the target has vector
 * instructions for floating point (x86 SSE2/AVX, Arm NEON or MVE, WebAssembly SIMD) and 1
 * elsewhere (a Cortex-M0/M3/M4/M7: a lane then buys nothing and costs 80 reals of stack);
 * define it to override.
 */
#ifndef TRICAL_LANES
#if defined(__SSE2__) || defined(_M_X64) || defined(_M_AMD64) || defined(__AVX__) || defined(__ARM_NEON) || \
    defined(__ARM_FEATURE_MVE) || defined(__wasm_simd128__) || defined(__ALTIVEC__) || defined(__VSX__) ||   \
    defined(__riscv_vector)
#define TRICAL_LANES 8
#else
#define TRICAL_LANES 1
#endif
#endif

/** Library version. */
#define TRICAL_VERSION_MAJOR 0
#define TRICAL_VERSION_MINOR 1
#define TRICAL_VERSION_PATCH 0

/** Fewest readings any calibration accepts: the offset model's 4 parameters (the full model needs 9,
 *  the diagonal 6; a model asked for needs its own count, exact repeats of the reading before counted
 *  once). */
#define TRICAL_MIN_SAMPLES 4

/** Status returned by every function that can fail. */
typedef enum {
    TRICAL_OK = 0,
    TRICAL_ERROR_NULL_ARGUMENT,       /**< a required pointer was NULL */
    TRICAL_ERROR_INVALID_SETTINGS,    /**< a setting is out of its documented range */
    TRICAL_ERROR_TOO_FEW_SAMPLES,     /**< fewer readings than the model's parameters (trical_model_parameters; exact repeats count once) */
    TRICAL_ERROR_NONFINITE_INPUT,     /**< a reading is NaN or infinite */
    TRICAL_ERROR_WORKSPACE_TOO_SMALL, /**< workspace smaller than trical_workspace_size() */
    TRICAL_ERROR_WORKSPACE_MISALIGNED, /**< workspace not aligned for trical_real */
    TRICAL_ERROR_DEGENERATE_INPUT,    /**< readings lie in a plane or on a line (a sphere fit is undetermined) */
    TRICAL_ERROR_NOT_ELLIPSOID,       /**< the algebraic fit is not an ellipsoid (not positive definite) */
    TRICAL_ERROR_COLLAPSED,           /**< not returned (a collapse is the refusing reason TRICAL_REASON_COLLAPSED); the code keeps its number */
    TRICAL_ERROR_SINGULAR,            /**< a matrix the solver must invert became singular */
    TRICAL_ERROR_NUMERICAL,           /**< the solver produced a non-finite value */
    TRICAL_ERROR_REFUSED,             /**< a calibration was computed, but the data do not support it: the
                                           result is filled in, verdict TRICAL_VERDICT_REFUSED, reasons say why */
    TRICAL_ERROR_CANCELLED,           /**< the settings' progress callback returned non-zero: no calibration */
    TRICAL_ERROR_OUT_OF_RANGE,        /**< the readings' largest value is beyond TRICAL_RANGE_EXP binary orders of
                                           magnitude from 1 (2^1000, about 1e301 units and 1e-301, in double): their
                                           calibration would not be representable; give them in other units */
    TRICAL_ERROR_FAR_READINGS         /**< a few readings lie so far from the rest (a spike, a corrupted line) that
                                           the others look flat: the sphere fit is undetermined because of them, not
                                           of the readings' directions (problem.c) */
} trical_status;

/** Readings are calibrated when their largest |value| lies within 2^-TRICAL_RANGE_EXP .. 2^TRICAL_RANGE_EXP
 *  (double 1000, float 120): within that, M (about 1 / field) and b (about the field) and the sums of the
 *  passes, taken on readings scaled by a power of 4, stay finite and normal. */
#if defined(TRICAL_USE_FLOAT)
#define TRICAL_RANGE_EXP 120
#else
#define TRICAL_RANGE_EXP 1000
#endif

/** Which sensor the readings come from: selects the initial estimate. */
typedef enum {
    TRICAL_SENSOR_ACCEL = 0, /**< H = I, v = 0 on the scaled data (paper sec. III) */
    TRICAL_SENSOR_MAG = 1    /**< algebraic ellipsoid fit (paper sec. III, refs [4], [9]) */
} trical_sensor;

/** The solver. Method names (trical_method_name()) are part of the contract. */
typedef enum {
    TRICAL_METHOD_PAPER = 0,     /**< "paper": Algorithm 1, gradient descent on J, eq. 11 */
    TRICAL_METHOD_QUARTIC = 1,   /**< "quartic": the same descent on the baseline J0, eq. 7 */
    TRICAL_METHOD_ELLIPSOID = 2, /**< "ellipsoid": the closed-form algebraic ellipsoid fit */
    TRICAL_METHOD_GN = 3,        /**< "gn": Levenberg-Marquardt on sum (|H y - v| - 1)^2 */
    TRICAL_METHOD_ML = 4         /**< "ml": maximum likelihood for eq. 6, LM with Schur complement */
} trical_method;

/** Number of methods (for iterating over them). */
#define TRICAL_METHOD_COUNT 5

/**
 * Which parameters are estimated. The data of six static poses, or of a device turned about
 * few axes, determine fewer than the nine of the full model (DESIGN.md, "Judging a calibration").
 */
typedef enum {
    TRICAL_MODEL_FULL = 0,     /**< M symmetric (scale, cross-coupling, soft iron) and b: 9 parameters */
    TRICAL_MODEL_DIAGONAL = 1, /**< M diagonal (a scale per axis) and b: 6 parameters */
    TRICAL_MODEL_OFFSET = 2,   /**< M = I / r (one radius r) and b: 4 parameters */
    TRICAL_MODEL_AUTO = 3,     /**< the largest of full, diagonal, offset that the data determine (trical_calibrate_yaw():
                                    the yaw model for a yaw-only log) */
    TRICAL_MODEL_YAW = 4       /**< a vehicle turned about its vertical only (trical_yaw.h): M in the frame of the
                                    vertical (its horizontal block symmetric) and b, what tilts do not show held
                                    near a prior: 11 parameters */
} trical_model;

/** Number of models, AUTO and YAW included. */
#define TRICAL_MODEL_COUNT 5

/** The yaw model's parameters (trical_yaw.h): the 2 x 2 symmetric horizontal block (3), the vertical-horizontal
 *  coupling (2), b (3), the vertical row's departure from symmetry (2) and the vertical gain (1). */
#define TRICAL_YAW_PARAMETERS 11

/** What the data say of a calibration (DESIGN.md, "Judging a calibration"). */
typedef enum {
    TRICAL_VERDICT_GOOD = 0,   /**< no reason applies */
    TRICAL_VERDICT_USABLE = 1, /**< only reasons that do not refuse apply: use it, and read them */
    TRICAL_VERDICT_REFUSED = 2 /**< a refusing reason applies: the data do not support this calibration */
} trical_verdict;

/**
 * Reasons, as bits of trical_result.reasons (trical_reason_name() gives the stable code).
 * The thresholds are settings; the README gives the evidence for their defaults.
 */
typedef enum {
    TRICAL_REASON_COVERAGE = 1 << 0,         /**< a large part of the sphere has no calibrated direction */
    TRICAL_REASON_PLANAR = 1 << 1,           /**< the directions lie near one plane (a device turned about one axis) */
    TRICAL_REASON_UNDETERMINED = 1 << 2,     /**< a parameter's standard error is too large */
    TRICAL_REASON_WORSE_THAN_RAW = 1 << 3,   /**< the magnitude error after is larger than before, or than max_residual */
    TRICAL_REASON_NOT_CONVERGED = 1 << 4,    /**< no tolerance stopped the solver (cap reached, or stalled) */
    TRICAL_REASON_COLLAPSED = 1 << 5,        /**< M shrank or grew far from its start (a degenerate minimum) */
    TRICAL_REASON_FIELD_IMPLAUSIBLE = 1 << 6, /**< field_magnitude is outside [field_min, field_max] */
    TRICAL_REASON_OUTLIERS = 1 << 7,         /**< the residuals are heavy-tailed (kurtosis above outlier_kurtosis) */
    TRICAL_REASON_CLIPPING = 1 << 8,         /**< readings pile up at an axis' extreme value (ADC rails) */
    TRICAL_REASON_MOTION = 1 << 9,           /**< an accelerometer log that moved (its calibrated magnitude varies beyond
                                                  its noise): use static-pose detection */
    TRICAL_REASON_INCONSISTENT = 1 << 10,    /**< parts of the log (in time order) want calibrations of their own: the
                                                  readings are not one sensor state (consistency.c) */
    TRICAL_REASON_UNCHECKED = 1 << 11,       /**< no reading beyond the model's parameters: nothing redundant can check the
                                                  result (six pose means for the diagonal model) */
    TRICAL_REASON_HEADING = 1 << 12,         /**< magnetometer: the expected tilt-compensated heading error (result.heading.rms_deg)
                                                  is above max_heading_error_deg (heading.c) */
    TRICAL_REASON_FIELD_MISMATCH = 1 << 13,  /**< the fitted field, or the measured dip, disagrees with the field expected at the
                                                  place (settings field_expected, dip_expected_deg: the Earth's field model) */
    TRICAL_REASON_YAW_ONLY = 1 << 14         /**< the yaw model (trical_yaw.h): calibrated for attitudes near the log's, not
                                                  for the device tumbled (the vertical gain is the horizontal's) */
} trical_reason;

/** Number of reasons (bits 0 .. TRICAL_REASON_COUNT - 1). */
#define TRICAL_REASON_COUNT 15

/**
 * Which test of a reason fired (trical_result.cause[k] for reason bit k; trical_cause_name() gives
 * the stable code). cause_value[k] is the number the test compared, cause_limit[k] what it was
 * compared with (units in each line).
 */
typedef enum {
    TRICAL_CAUSE_NONE = 0,            /**< the reason does not apply */
    TRICAL_CAUSE_SPREAD,              /**< coverage: direction_spread below min_spread (refuses) */
    TRICAL_CAUSE_GAP_REFUSE,          /**< coverage: coverage.gap_deg above judgment.coverage_refuse_deg, degrees (refuses) */
    TRICAL_CAUSE_GAP,                 /**< coverage: coverage.gap_deg above judgment.coverage_gap_deg, degrees */
    TRICAL_CAUSE_RING,                /**< planar: planar_ratio below the setting planar_ratio, the directions a ring */
    TRICAL_CAUSE_SHRANK,              /**< collapsed: singular_ratio below collapse_ratio */
    TRICAL_CAUSE_GREW,                /**< collapsed: growth_ratio above 1 / collapse_ratio */
    TRICAL_CAUSE_EXACT,               /**< unchecked: readings (unique) at most the model's parameters */
    TRICAL_CAUSE_RELATIVE_SE,         /**< undetermined: relative_se above max_relative_se (infinite: singular) */
    TRICAL_CAUSE_READING_SE,          /**< undetermined: reading_se above its limit (max_reading_se where the
                                           directions are clustered, 1 otherwise) */
    TRICAL_CAUSE_POSES,               /**< undetermined: fewer static poses (coverage_poses) than parameters */
    TRICAL_CAUSE_MISFIT,              /**< undetermined: misfit_ratio above max_misfit_ratio (refuses under AUTO:
                                           the full model was undetermined) */
    TRICAL_CAUSE_FEW_READINGS,        /**< undetermined: fewer than 2 readings (unique) a parameter */
    TRICAL_CAUSE_WORSE_THAN_BEFORE,   /**< worse_than_raw: magnitude_rms_after above magnitude_rms_before */
    TRICAL_CAUSE_RESIDUAL_LIMIT,      /**< worse_than_raw: magnitude_rms_after above max_residual (or 3 quantisation
                                           steps, the larger) */
    TRICAL_CAUSE_STOPPED,             /**< not_converged: iterations taken, against max_iterations */
    TRICAL_CAUSE_FIELD_LOW,           /**< field_implausible: field_magnitude below field_min, input units */
    TRICAL_CAUSE_FIELD_HIGH,          /**< field_implausible: field_magnitude above field_max, input units */
    TRICAL_CAUSE_KURTOSIS,            /**< outliers: residual_kurtosis above outlier_kurtosis */
    TRICAL_CAUSE_REJECTED,            /**< outliers: readings the robust fit gave weight 0, against none */
    TRICAL_CAUSE_PILE,                /**< clipping: readings at a rail (clipped), against none */
    TRICAL_CAUSE_INWARD,              /**< clipping: clipping_bias above the setting clipping_bias, fraction of the field */
    TRICAL_CAUSE_MOTION,              /**< motion: motion above motion_threshold (and motion_rms above motion_min) */
    TRICAL_CAUSE_PARTS,               /**< inconsistent: consistency above consistency_flag (refuses above
                                           consistency_refuse, then the limit), fraction of the field */
    TRICAL_CAUSE_HEADING_CALIBRATION, /**< heading: heading.rms_deg above max_heading_error_deg, degrees; the
                                           calibration's standard errors are the larger share */
    TRICAL_CAUSE_HEADING_MISFIT,      /**< heading: the same, the residual misfit (noise, what the model lacks)
                                           the larger share */
    TRICAL_CAUSE_HEADING_UNBOUNDED,   /**< heading: no estimate (heading.unbounded): the smaller model auto fell
                                           back to leaves out parameters the readings do not bound */
    TRICAL_CAUSE_FIELD_STRENGTH,      /**< field_mismatch: field_magnitude minus field_expected (input units), beyond
                                           +- field_tolerance (the limit, input units) */
    TRICAL_CAUSE_DIP,                 /**< field_mismatch: the measured dip (heading_dip_deg) minus |dip_expected_deg|,
                                           degrees, beyond +- dip_tolerance_deg (the limit) */
    TRICAL_CAUSE_YAW_ARC,             /**< coverage, the yaw model: result.yaw.arc_gap_deg (headings of no reading) above
                                           coverage_gap_deg (refuses above coverage_refuse_deg, then the limit), degrees */
    TRICAL_CAUSE_YAW_TILT,            /**< yaw_only: the yaw model, valid near the log's attitudes: result.yaw.tilt_deg (the
                                           value, degrees) against TRICAL_YAW_MAX_TILT_DEG (the limit, an RMS) */
    TRICAL_CAUSE_COUNT
} trical_cause;

/** Where result.heading's dip angle comes from (trical_result_heading.dip_source). */
typedef enum {
    TRICAL_DIP_NONE = 0,     /**< no heading estimate (an accelerometer, or built without TRICAL_WITH_HEADING) */
    TRICAL_DIP_ASSUMED = 1,  /**< the setting judgment.heading_dip_deg (no accelerometer measured it) */
    TRICAL_DIP_MEASURED = 2, /**< measured by a joint accelerometer-magnetometer calibration */
    TRICAL_DIP_MODEL = 3     /**< the Earth's field model's inclination at the place and date (WMM) */
} trical_dip_source;

/** settings.robust.mode: the robust fit never (0), always (1), or when the evidence asks for it (the default). */
#define TRICAL_ROBUST_OFF 0
#define TRICAL_ROBUST_ON 1
#define TRICAL_ROBUST_AUTO 2

/** Most parts the consistency test cuts a log into (settings judgment.consistency_parts). */
#define TRICAL_CONSISTENCY_MAX_PARTS 8

/** Cells of the equal-area partition of the sphere that coverage is measured on. */
#define TRICAL_COVERAGE_CELLS 106

/** Which of the equally good matrices R M (R a rotation) is returned. */
typedef enum {
    TRICAL_CANONICAL_SYMMETRIC = 0,       /**< symmetric positive definite (polar factor) */
    TRICAL_CANONICAL_UPPER_TRIANGULAR = 1 /**< upper triangular, positive diagonal */
} trical_canonical;

/** Why an iterative solver stopped. */
typedef enum {
    TRICAL_STOP_CLOSED_FORM = 0,       /**< not iterative (ellipsoid fit) */
    TRICAL_STOP_RELATIVE_DECREASE = 1, /**< (J_prev - J) <= relative_tolerance * J_prev; for gn also the model's decrease for the next step */
    TRICAL_STOP_GRADIENT = 2,          /**< |grad J| <= gradient_tolerance * sqrt(N) */
    TRICAL_STOP_MAX_ITERATIONS = 3,    /**< max_iterations reached (not converged) */
    TRICAL_STOP_STALLED = 4,           /**< no step decreases J at working precision */
    TRICAL_STOP_SETTLED = 5,           /**< gn: the next step would move the parameters by less than step_tolerance standard errors */
    TRICAL_STOP_CANCELLED = 6          /**< the progress callback returned non-zero (trical_calibrate: TRICAL_ERROR_CANCELLED) */
} trical_stop_reason;

/** Which initial estimate the iterative solver started from. */
typedef enum {
    TRICAL_INIT_IDENTITY = 0,  /**< H = I, v = 0 on the scaled data */
    TRICAL_INIT_ELLIPSOID = 1, /**< the algebraic ellipsoid fit */
    TRICAL_INIT_SPHERE = 2     /**< ellipsoid fit was not an ellipsoid: H = I, v = 0 about the sphere-fit center */
} trical_init;

/**
 * Progress and cancel callback (trical_settings.progress): called once per iteration of every
 * iterative solver, before the iteration, with its number (1-based, counted as result.report.iterations
 * counts) and the cap (settings max_iterations). Return 0 to go on, non-zero to cancel: the
 * calibration then stops with TRICAL_ERROR_CANCELLED. It must not change the readings or the
 * workspace; it does not change results (a callback that returns 0 gives the same bits as none).
 */
typedef int (*trical_progress_fn)(void *context, int iteration, int max_iterations);

const char *trical_status_str(trical_status status);

/** The contract name of a method ("paper", ...), or NULL when out of range. */
const char *trical_method_name(trical_method method);

/** Parse a method name; returns TRICAL_OK or TRICAL_ERROR_INVALID_SETTINGS. */
trical_status trical_method_from_name(const char *name, trical_method *method);

const char *trical_model_name(trical_model model);

/** Parse a model name; returns TRICAL_OK or TRICAL_ERROR_INVALID_SETTINGS. */
trical_status trical_model_from_name(const char *name, trical_model *model);

/** The parameters a model estimates (full 9, diagonal 6, offset 4; AUTO counts as full): also the
 *  fewest readings it takes (exact repeats of the reading before counted once). */
int trical_model_parameters(trical_model model);

/** The contract code of one reason bit ("coverage", ...), or NULL when not exactly one known bit. */
const char *trical_reason_name(trical_reason reason);

/** The stable code of a cause ("gap", "poses", ...), or NULL when out of range. */
const char *trical_cause_name(trical_cause cause);

/** The name of a verdict ("good", "usable", "refused"), or NULL when out of range. */
const char *trical_verdict_name(trical_verdict verdict);

/** The name of a stop reason ("relative_decrease", ...). Never NULL. */
const char *trical_stop_reason_name(trical_stop_reason reason);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_TYPES_H */
