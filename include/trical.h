/**
 * @file trical.h
 * @brief trical: calibration of 3-axis accelerometers and magnetometers.
 *
 * Model (Papafotis & Sotiriadis 2019, eq. 5):  y = T n + h + e,  |n| = 1.
 * trical estimates the correction that undoes it (eq. 9):
 *
 *     n_hat = M (y - b),   M = H = T^-1,   b = h,
 *
 * and a calibrated reading is field * M (y - b). b is in the input's units and
 * M maps input units to units of the field (|n_hat| = 1 on the sphere).
 *
 * C99, no heap, no global state, no I/O. Every buffer belongs to the caller:
 * ask trical_workspace_size() how many bytes a calibration needs, then pass a
 * buffer that big (aligned for trical_real) to trical_calibrate().
 *
 * The scalar type trical_real is chosen at build time with TRICAL_REAL
 * (double by default, float for microcontrollers). Define it identically when
 * building the library and when including this header.
 */
#ifndef TRICAL_H
#define TRICAL_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef TRICAL_REAL
#define TRICAL_REAL double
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
    TRICAL_ERROR_COLLAPSED,           /**< no longer returned: a collapse is now the refusing reason TRICAL_REASON_COLLAPSED */
    TRICAL_ERROR_SINGULAR,            /**< a matrix the solver must invert became singular */
    TRICAL_ERROR_NUMERICAL,           /**< the solver produced a non-finite value */
    TRICAL_ERROR_REFUSED,             /**< a calibration was computed, but the data do not support it: the
                                           result is filled in, verdict TRICAL_VERDICT_REFUSED, reasons say why */
    TRICAL_ERROR_CANCELLED,           /**< the settings' progress callback returned non-zero: no calibration */
    TRICAL_ERROR_OUT_OF_RANGE         /**< the readings' largest value is beyond TRICAL_RANGE_EXP binary orders of
                                           magnitude from 1 (2^1000, about 1e301 units and 1e-301, in double): their
                                           calibration would not be representable; give them in other units */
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
    TRICAL_MODEL_AUTO = 3      /**< the largest of full, diagonal, offset that the data determine */
} trical_model;

/** Number of models, AUTO included. */
#define TRICAL_MODEL_COUNT 4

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
    TRICAL_REASON_UNCHECKED = 1 << 11        /**< no reading beyond the model's parameters: nothing redundant can check the
                                                  result (six pose means for the diagonal model) */
} trical_reason;

/** Number of reasons (bits 0 .. TRICAL_REASON_COUNT - 1). */
#define TRICAL_REASON_COUNT 12

/** settings.robust: the robust fit never (0), always (1), or when the evidence asks for it (the default). */
#define TRICAL_ROBUST_OFF 0
#define TRICAL_ROBUST_ON 1
#define TRICAL_ROBUST_AUTO 2

/** Most parts the consistency test cuts a log into (settings consistency_parts). */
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
 * iterative solver, before the iteration, with its number (1-based, counted as result.iterations
 * counts) and the cap (settings max_iterations). Return 0 to go on, non-zero to cancel: the
 * calibration then stops with TRICAL_ERROR_CANCELLED. It must not change the readings or the
 * workspace; it does not change results (a callback that returns 0 gives the same bits as none).
 */
typedef int (*trical_progress_fn)(void *context, int iteration, int max_iterations);

/**
 * Settings of a calibration. Start from trical_settings_default() and change
 * what you need. All quantities refer to the data after scaling to unit field
 * magnitude, so they mean the same for counts, g or uT.
 */
typedef struct {
    trical_sensor sensor;
    trical_method method;
    trical_canonical canonical;
    trical_model model;             /**< which parameters are estimated (default TRICAL_MODEL_AUTO) */
    trical_real lambda;             /**< penalty weight lambda of eqs. 7 and 11 (dimensionless, > 0) */
    trical_real initial_step;       /**< t of Algorithm 1, step 3: first trial step (dimensionless, > 0) */
    trical_real armijo_alpha;       /**< a of Algorithm 1, step 5, in (0, 0.5) */
    trical_real backtrack_beta;     /**< b of Algorithm 1, step 5, in (0, 1) */
    int max_iterations;             /**< iteration cap (>= 1) */
    int max_backtracks;             /**< line-search halvings before declaring a stall (>= 1) */
    trical_real relative_tolerance; /**< stop when the cost decreases (gn: would decrease, by its model) by less than this fraction (>= 0) */
    trical_real gradient_tolerance; /**< stop when |grad| <= this * sqrt(N) (>= 0) */
    trical_real step_tolerance;     /**< gn: stop when the next step would move the parameters by less than this many standard errors (>= 0; 0: off) */
    trical_real collapse_ratio;     /**< reason collapsed (refuses) when sigma_min(M) falls below this times its start,
                                         or sigma_max(M) rises above its start over this, in [0, 1) */
    trical_real min_spread;         /**< reason coverage (refuses) when the calibrated unit directions' mean is longer
                                         than 1 - min_spread (they point one way), in [0, 1) */
    /* Judging the calibration (verdict.c); the README gives the evidence for each default. */
    trical_real coverage_gap_deg;   /**< reason coverage when the largest empty cap of directions has a radius above
                                         this (degrees, in (0, 180]) */
    trical_real coverage_refuse_deg; /**< reason coverage refuses when that radius is above this (degrees, in
                                          (0, 180]): the readings lie within a small cap */
    trical_real planar_ratio;       /**< reason planar (refuses) when the smallest over the largest eigenvalue of the
                                         calibrated directions' scatter is below this, in [0, 1) */
    trical_real max_relative_se;    /**< reason undetermined (refuses) when a standard error of M (per |M|) or of b
                                         (per field_magnitude) is above this (dimensionless, > 0) */
    trical_real max_reading_se;     /**< reason undetermined (refuses) when that largest standard error times sqrt(N)
                                         (what one reading determines; pure noise gives about 1) is above this (> 0),
                                         for directions in fewer than two cells a parameter (static poses) */
    trical_real max_residual;       /**< reason worse_than_raw (refuses) when the RMS of |M (y - b)| - 1 is above this
                                         (dimensionless, > 0): worse than a raw MEMS sensor's own error; or above
                                         3 times result.quantization, for a sensor coarser than that */
    trical_real max_misfit_ratio;   /**< reason undetermined for a smaller model whose residual RMS is above this times
                                         the full model's (>= 1): the data need the parameters it lacks. Refuses under
                                         AUTO; a model asked for is usable at best */
    trical_real outlier_kurtosis;   /**< reason outliers when the residuals' kurtosis is above this (normal: 3; > 3) */
    size_t motion_window;           /**< accelerometer: readings per block of the noise estimate of the motion
                                         measure (0.5 s of readings; 0: no motion measure) */
    trical_real motion_threshold;   /**< reason motion when the calibrated magnitude's spread among readings of one
                                         direction is above this times the sensor's noise (> 1) ... */
    trical_real motion_min;         /**< ... and that spread beyond the noise is above this (fraction of the field,
                                         >= 0) */
    trical_real field_min;          /**< reason field_implausible when field_magnitude < field_min (input units; 0: off) */
    trical_real field_max;          /**< reason field_implausible when field_magnitude > field_max (input units; 0: off) */
    trical_progress_fn progress;    /**< called per iteration, non-zero cancels (NULL by default: none) */
    void *progress_context;         /**< passed to progress unchanged (NULL by default) */
    /* Robust estimation (weights.c; DESIGN.md, README "Robustness"). */
    int robust;                     /**< TRICAL_ROBUST_ON: a weight per reading, by iteratively reweighted least
                                         squares with Tukey's biweight on the magnitude residual |M (y - b)| - 1, from
                                         a trimmed start; readings at the ADC rails get weight 0. TRICAL_ROBUST_OFF:
                                         every reading weighs 1. TRICAL_ROBUST_AUTO (default): the plain fit, then
                                         the robust one where the judgment sees outliers, a collapse, rails or a
                                         refusal, kept unless its verdict is worse (result.robust says which). Paper
                                         and quartic, and a library built with TRICAL_WITH_ROBUST=0, refuse ON and
                                         take AUTO as OFF. The trace then holds the last reweighting round's solve;
                                         iterations and the cap count every round's */
    trical_real robust_constant;    /**< the biweight's cut: weight 0 beyond this many robust standard deviations
                                         (1.4826 times the median |residual|), dimensionless, in [2, 100]; 4.685 gives
                                         95 % efficiency on normal residuals */
    /* The whole log (consistency.c): one calibration must explain every part of it. */
    int consistency_parts;          /**< parts in time order the log is cut into (0: not checked, for readings with
                                         no time order such as pose means; 2 .. TRICAL_CONSISTENCY_MAX_PARTS) */
    trical_real consistency_flag;   /**< reason inconsistent when a part's own calibration fits it better, beyond
                                         its noise, by more than this (RMS of |M (y - b)| - 1, fraction of the field,
                                         > 0) */
    trical_real consistency_refuse; /**< reason inconsistent refuses above this (fraction of the field,
                                         >= consistency_flag) */
    trical_real clipping_bias;      /**< reason clipping when the readings near an axis' extreme lie inside the
                                         fitted ellipsoid by more than this on average (fraction of the field, > 0):
                                         an analog stage at its rail, or compressing */
} trical_settings;

/**
 * Optional per-iteration record, for convergence plots (paper Figs. 1-3).
 * Entry 0 is the initial point, entry k the point after iteration k.
 */
typedef struct {
    trical_real *cost;       /**< the solver's own cost (J for paper, J0 for quartic), or NULL */
    trical_real *cost_other; /**< the other penalty (J0 for paper, J for quartic) at the same iterate, or NULL */
    size_t capacity;         /**< entries available in each non-NULL array */
    size_t length;           /**< set by the solver: entries written */
} trical_trace;

/** The calibration and what a user needs to judge it. */
typedef struct {
    trical_real matrix[3][3];       /**< M, row-major: calibrated = field * M (y - b); (field units)/(input units) per field */
    trical_real offset[3];          /**< b, in input units */
    trical_method method;
    trical_canonical canonical;
    trical_init initial_estimate;
    trical_stop_reason stop_reason;
    int converged;                  /**< 1 when a tolerance stopped the solver (not the cap, not a stall) */
    int iterations;                 /**< iterations taken (0 for the closed form) */
    trical_real final_cost;         /**< the solver's cost at the solution, on scaled data (dimensionless) */
    trical_real scale;              /**< input units per unit field used for scaling */
    trical_real center[3];          /**< rough offset removed before scaling, input units */
    size_t samples;                 /**< N */
    trical_real magnitude_rms_before; /**< RMS of |y| / mean|y| - 1 (dimensionless) */
    int before_comparable;            /**< 1 when magnitude_rms_before says how wrong the raw readings are (their
                                           offset at most twice the field); 0 for a raw ADC's offset many times
                                           the field, whose |y| hardly varies however the sensor turns (the
                                           verdict then does not compare after with before) */
    trical_real magnitude_rms_after;  /**< RMS of |M (y - b)| - 1 (dimensionless; robust: over the readings kept) */
    trical_real condition_number;     /**< sigma_max(M) / sigma_min(M) */
    trical_real singular_ratio;       /**< sigma_min(H) at the solution over sigma_min(H) at the start */
    trical_real growth_ratio;         /**< sigma_max(H) at the solution over sigma_max(H) at the start */
    trical_real direction_spread;     /**< 1 - |mean of unit calibrated directions|: 0 = one direction, 1 = balanced */

    /* Judging it (DESIGN.md "Judging a calibration"): computed from the final calibration. */
    trical_model model;               /**< the model estimated (never AUTO: what AUTO chose) */
    trical_verdict verdict;
    unsigned reasons;                 /**< trical_reason bits that apply */
    unsigned refusing;                /**< the subset of reasons that refuse (verdict REFUSED when not 0) */
    trical_real field_magnitude;      /**< the fitted field: mean semi-axis of the ellipsoid M^-1 (input units) */
    trical_real uncertainty_matrix[3][3]; /**< one standard error of each entry of matrix (its units) */
    trical_real uncertainty_offset[3];    /**< one standard error of each entry of offset (input units) */
    trical_real relative_se;          /**< the largest of |se(M)|/|M| (Frobenius) and se(b_i)/field_magnitude */
    trical_real reading_se;           /**< relative_se * sqrt(N): what one reading determines (pure noise: ~1) */
    trical_real residual_rms;         /**< RMS of |M (y - b)| - 1 (= magnitude_rms_after) */
    trical_real residual_kurtosis;    /**< mean r^4 / (mean r^2)^2 of those residuals (normal: 3) */
    trical_real misfit_ratio;         /**< residual_rms over the full model's (1 for the full model, or when the
                                           full model collapsed or failed) */
    trical_real motion;               /**< accelerometer: the spread (standard deviation) of the calibrated magnitude
                                           among readings of one direction (a coverage cell) over the sensor's noise
                                           (dimensionless; about 1 for a sensor that only turned; 0: not measured,
                                           also in a library built with TRICAL_WITH_MOTION=0) */
    int coverage_cells_hit;           /**< cells of the TRICAL_COVERAGE_CELLS equal-area cells hit */
    int coverage_poses;               /**< static poses: groups of calibrated directions within 5 degrees
                                           (counted below 18 cells hit, else coverage_cells_hit) */
    trical_real coverage_fraction;    /**< coverage_cells_hit / TRICAL_COVERAGE_CELLS */
    trical_real coverage_gap_deg;     /**< the largest empty region: from the emptiest cell's centre to the nearest hit
                                           cell's centre (degrees, in steps of about 20: the cells' size) */
    trical_real coverage_gap_direction[3]; /**< its centre, a unit vector in the calibrated frame (the sensor's axes
                                                after calibration) */
    trical_real planar_ratio;         /**< smallest over largest eigenvalue of the unit directions' scatter */
    trical_real planar_normal[3];     /**< the eigenvector of the smallest: the axis the device was not turned about */
    size_t clipped;                   /**< readings at a rail: an axis' extreme value where they pile up (on a
                                           coarse axis: and which the fitted ellipsoid reaches beyond, or a
                                           marker beyond it; the piles alone when no model could be fitted) */
    size_t rejected;                  /**< readings given zero weight by the robust solver (0: every reading was used);
                                           robust, coverage and the residuals' statistics are over the others */
    trical_real robust_cut;           /**< robust: weight 0 where |M (y - b)| - 1 is beyond this (dimensionless; 0:
                                           not robust); trical_rejected() marks those readings */
    int robust;                       /**< 1: the robust fit was used (settings robust 1, or auto and the evidence
                                           asked for it), else 0 */
    size_t unique_samples;            /**< readings that count: not an exact repeat of the reading before, and of
                                           nonzero weight (the standard errors' and the verdict's N) */
    trical_real autocorrelation;      /**< lag-1 autocorrelation of the residuals in time order, after each part's
                                           own correction (consistency.c): the standard errors are widened by
                                           sqrt((1 + rho) / (1 - rho)), in [0, 0.95] */
    trical_real consistency;          /**< how much better, beyond its noise, the part that disagrees most fits a
                                           calibration of its own (RMS of |M (y - b)| - 1, fraction of the field;
                                           0: no part disagrees) */
    int consistency_part;             /**< that part, 0-based in time order (readings part * N / parts on) */
    int consistency_parts;            /**< parts compared (0: not checked: too few readings, or settings 0) */
    trical_real consistency_offset[3]; /**< that part's own offset minus the whole log's (input units) */
    trical_real consistency_gain[3];  /**< that part's own gain per calibrated axis over the whole log's, minus 1 */
    trical_real noise;                /**< accelerometer: the sensor's noise, the standard deviation of the
                                           calibrated magnitude in the quietest block (fraction of the field) */
    trical_real motion_rms;           /**< accelerometer: the calibrated magnitude's spread among readings of one
                                           direction beyond that noise (fraction of the field) */
    trical_real quantization;         /**< RMS of |M (y - b)| - 1 the sensor's quantisation step alone gives (fraction
                                           of the field; 0 for a fine sensor) */
    trical_real clipping_bias;        /**< the largest significant inward bias of the readings near an axis' extreme
                                           (fraction of the field; 0: none) */
    int clipping_axis;                /**< that extreme: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z */
    trical_real rail_value[3][2];     /**< each axis' extremes (lowest, highest reading) where readings pile up,
                                           input units; INFINITY where there is none (robust: weight 0 there) */
} trical_result;

/**
 * Defaults: canonical symmetric, lambda 1, t 1, a 0.3, b 0.5, tolerances for trical_real,
 * and an iteration cap of 100000 for paper/quartic, 200 for gn/ml.
 */
trical_settings trical_settings_default(trical_sensor sensor, trical_method method);

/** The method trical_calibrate() and the bindings use when none is given: TRICAL_METHOD_ML for
 *  TRICAL_SENSOR_MAG, TRICAL_METHOD_GN for TRICAL_SENSOR_ACCEL. */
trical_method trical_default_method(trical_sensor sensor);

/** 1 when settings.robust = TRICAL_ROBUST_ON is allowed with this method in this build (a
 *  least-squares solver: ellipsoid, gn, ml; robust estimation built in); else 0. */
int trical_method_robust(trical_method method);

/** How a setting is stored (trical_setting.kind). */
typedef enum {
    TRICAL_SETTING_REAL = 0, /**< trical_real */
    TRICAL_SETTING_INT = 1,  /**< int */
    TRICAL_SETTING_SIZE = 2, /**< size_t */
    TRICAL_SETTING_ENUM = 3  /**< an enum or code (sensor, method, canonical, model; robust, an int) */
} trical_setting_kind;

#define TRICAL_SETTING_LO_OPEN 1u /**< trical_setting.bounds: lo < x (else lo <= x) */
#define TRICAL_SETTING_HI_OPEN 2u /**< trical_setting.bounds: x < hi (else x <= hi) */

/** One field of trical_settings and the range trical_calibrate() accepts for it. */
typedef struct {
    const char *name;         /**< the field's name */
    size_t offset;            /**< offsetof(trical_settings, name) */
    trical_setting_kind kind; /**< how it is stored */
    size_t size;              /**< sizeof the field (an enum: sizeof(int), or 1 with -fshort-enums) */
    unsigned bounds;          /**< TRICAL_SETTING_LO_OPEN, TRICAL_SETTING_HI_OPEN */
    trical_real lo, hi;       /**< the range; hi INFINITY with an open bound: any finite value */
    const char *rule;         /**< a further condition, in words (NULL: none) */
} trical_setting;

/** The settings with a value (every field but progress and progress_context), in field order. */
size_t trical_setting_count(void);

/** Setting index (< trical_setting_count()) into *info: 1, or 0 for an index beyond the last. */
int trical_setting_info(size_t index, trical_setting *info);

/**
 * Bytes of workspace trical_calibrate() needs for n readings with this method
 * (0 when none is needed). Returns 0 also for n == 0, and SIZE_MAX when the size does not
 * fit in a size_t (no buffer is that large: trical_calibrate() then refuses with
 * TRICAL_ERROR_WORKSPACE_TOO_SMALL).
 */
size_t trical_workspace_size(size_t n, trical_method method);

/**
 * Calibrate from n raw readings.
 *
 * @param samples   n readings, row-major (x0 y0 z0 x1 y1 z1 ...), input units
 * @param n         number of readings (>= TRICAL_MIN_SAMPLES)
 * @param settings  settings; NULL means trical_settings_default(TRICAL_SENSOR_MAG, trical_default_method(TRICAL_SENSOR_MAG))
 * @param workspace at least trical_workspace_size(n, method) bytes, aligned for trical_real (NULL if 0)
 * @param workspace_bytes size of workspace
 * @param trace     optional per-iteration costs (NULL for none)
 * @param result    receives the calibration; on failure its metrics describe the start point
 * @return TRICAL_OK or the reason it failed
 */
trical_status trical_calibrate(const trical_real *samples, size_t n, const trical_settings *settings,
                               void *workspace, size_t workspace_bytes, trical_trace *trace,
                               trical_result *result);

/** out = field * M (raw - b), for one reading (out may alias raw). */
void trical_apply(const trical_result *calibration, trical_real field, const trical_real raw[3],
                  trical_real out[3]);

/** A one-line English description of a status. Never NULL. */
const char *trical_status_str(trical_status status);

/** The contract name of a method ("paper", ...), or NULL when out of range. */
const char *trical_method_name(trical_method method);

/** Parse a method name; returns TRICAL_OK or TRICAL_ERROR_INVALID_SETTINGS. */
trical_status trical_method_from_name(const char *name, trical_method *method);

/**
 * Marks the readings the robust solver gave zero weight (robust_cut > 0; else none): rejected[k] = 1
 * for reading k at a rail of the calibration (rail_value) or whose |M (y - b)| - 1 lies beyond
 * robust_cut, else 0. n readings, row-major; rejected holds n bytes.
 */
void trical_rejected(const trical_result *calibration, const trical_real *samples, size_t n,
                     unsigned char *rejected);

/** The contract name of a model ("full", "diagonal", "offset", "auto"), or NULL when out of range. */
const char *trical_model_name(trical_model model);

/** Parse a model name; returns TRICAL_OK or TRICAL_ERROR_INVALID_SETTINGS. */
trical_status trical_model_from_name(const char *name, trical_model *model);

/** The parameters a model estimates (full 9, diagonal 6, offset 4; AUTO counts as full): also the
 *  fewest readings it takes (exact repeats of the reading before counted once). */
int trical_model_parameters(trical_model model);

/** The contract code of one reason bit ("coverage", ...), or NULL when not exactly one known bit. */
const char *trical_reason_name(trical_reason reason);

/** The name of a verdict ("good", "usable", "refused"), or NULL when out of range. */
const char *trical_verdict_name(trical_verdict verdict);

/** The name of a stop reason ("relative_decrease", ...). Never NULL. */
const char *trical_stop_reason_name(trical_stop_reason reason);

/* ------------------------------------------------------------ stream calibrator */

/**
 * The stream calibrator (stream.c): readings go in one at a time, a fixed buffer in the
 * caller's memory keeps a subset spread over the directions (even over the equal-area cells)
 * and over the whole recording in time (each cell a uniform sample of all it saw), in the order
 * the readings came; coverage is known at every step, and trical_stream_calibrate() calibrates
 * the subset on demand, with its verdict. Memory does not grow with the recording.
 */
typedef struct trical_stream trical_stream;

/** The memory a firmware gives a magnetometer's stream by default: 4 KiB. */
#define TRICAL_STREAM_DEFAULT_BYTES 4096

/** Most readings a stream holds (its per-cell counts are 16 bits). */
#define TRICAL_STREAM_MAX_CAPACITY 65535u

/** Fewest readings a stream holds (its memory must take this many). */
#define TRICAL_STREAM_MIN_CAPACITY 20

/** Bytes of the stream's state at the start of its memory (an upper bound, checked at build time). */
#define TRICAL_STREAM_STATE_BYTES 512

/** Bytes of memory for a stream of capacity readings, as a constant expression (for static arrays):
 *  the state, then per reading its 3 values, its cell (a byte) and its key (two bytes). */
#define TRICAL_STREAM_BYTES(capacity) (TRICAL_STREAM_STATE_BYTES + (capacity) * (3 * sizeof(trical_real) + 3))

/** TRICAL_STREAM_BYTES(capacity), or 0 above TRICAL_STREAM_MAX_CAPACITY. */
size_t trical_stream_bytes(size_t capacity);

/** Readings a stream in bytes of memory holds (at most TRICAL_STREAM_MAX_CAPACITY). */
size_t trical_stream_capacity(size_t bytes);

/**
 * Lay a stream out in the caller's memory (aligned for trical_real and size_t; at least
 * trical_stream_bytes(TRICAL_STREAM_MIN_CAPACITY) bytes); *stream points into it.
 */
trical_status trical_stream_init(void *memory, size_t bytes, trical_stream **stream);

/** Add one reading (input units); TRICAL_ERROR_NONFINITE_INPUT leaves the stream as it was. */
trical_status trical_stream_add(trical_stream *stream, const trical_real reading[3]);

/** Readings held (at most the capacity), and readings added so far. */
size_t trical_stream_count(const trical_stream *stream);
size_t trical_stream_seen(const trical_stream *stream);

/** The readings held, trical_stream_count() rows of x, y, z. */
const trical_real *trical_stream_readings(const trical_stream *stream);

/**
 * Coverage of the held readings' directions about the current sphere-fit centre: the fraction
 * of the TRICAL_COVERAGE_CELLS cells hit, the largest empty region's radius (degrees) and centre.
 * Any output may be NULL.
 */
void trical_stream_coverage(const trical_stream *stream, trical_real *fraction, trical_real *gap_deg,
                            trical_real gap_direction[3]);

/** trical_calibrate() on the held readings (workspace as trical_workspace_size(count, method)). */
trical_status trical_stream_calibrate(const trical_stream *stream, const trical_settings *settings,
                                      void *workspace, size_t workspace_bytes, trical_result *result);

/**
 * The stream's settle rule (trical capture --until good, the browser page): 1 when the later
 * calibration differs from the earlier one (say, of the readings held some seconds before) by at
 * most tolerance of the later one's standard errors in every entry of the matrix and the offset,
 * both are calibrations (verdict not refused) of one model, and the later one's coverage leaves
 * no part of the sphere empty beyond its settings' coverage_gap_deg; else 0. NULL: 0.
 */
int trical_stream_settled(const trical_result *earlier, const trical_result *later, const trical_settings *settings,
                          trical_real tolerance);

/* ================================================================ static-pose detection
 * (src/static.c) Find the intervals of a continuous log in which the sensor was still, and
 * average each into one reading: a static-pose calibration from a log recorded by hand.
 *
 * The log is cut into consecutive blocks of `window` readings. A block is still when the
 * summed per-axis variance of its readings (and, when there is a gyroscope, of its gyro
 * readings) is at most `*_factor` times the noise floor: the variance of the quietest block
 * (the data's own noise, learned as the log goes by) or a floor the caller gives. A run of
 * still blocks, less `edge_blocks` at each end, that spans at least `min_samples` readings
 * is one still interval. A block noisier than max_noise of its own magnitude is never still
 * (a log that never rests has no quiet block to learn from). A still block whose mean moved from the previous still block's by more
 * than the still threshold's standard deviation, sqrt(accel_factor * floor), starts a new
 * interval (another pose reached between two blocks). Memory: one trical_static_state (no heap, no buffer of readings),
 * so a device can run it reading by reading (trical_static_push); trical_static_detect is
 * the batch form, which first learns the floors from the whole log.
 */

/** Most blocks trical_static_settings.edge_blocks may drop at each end of a run. */
#define TRICAL_STATIC_MAX_EDGE 4

/** Settings of the static-pose detector. Start from trical_static_settings_default(). */
typedef struct {
    size_t window;              /**< readings per block (>= 2); 0.5 s of readings is a good choice */
    size_t min_samples;         /**< shortest still interval reported, in readings (>= 1) */
    size_t edge_blocks;         /**< still blocks dropped at each end of a run: they may hold the start or end of a motion (<= TRICAL_STATIC_MAX_EDGE) */
    trical_real accel_factor;   /**< still: block variance <= accel_factor * accel floor (> 1, dimensionless) */
    trical_real gyro_factor;    /**< still: gyro block variance <= gyro_factor * gyro floor (> 1, dimensionless) */
    trical_real accel_floor;    /**< noise floor, summed per-axis variance of a still block, (input units)^2; 0: learned */
    trical_real gyro_floor;     /**< the same for the gyroscope, (gyro units)^2; 0: learned */
    trical_real motion_threshold; /**< trical_static_motion() above this: the log holds motion, calibrate from its still intervals (> 1) */
    trical_real max_noise;      /**< a block whose per-axis RMS standard deviation exceeds this fraction of |its mean| is never still, nor the floor (in (0, 1]) */
} trical_static_settings;

/** One still interval: readings start .. start + count - 1, averaged. */
typedef struct {
    size_t start;               /**< index of its first reading (0-based, in readings pushed) */
    size_t count;               /**< readings averaged */
    trical_real mean[3];        /**< mean reading, input units */
    trical_real spread[3];      /**< per-axis standard deviation of its readings, input units */
} trical_static_interval;

/** What the batch detector measured over the whole log. */
typedef struct {
    size_t intervals;           /**< still intervals found (also those beyond the caller's capacity) */
    size_t still_samples;       /**< readings in them */
    size_t blocks;              /**< blocks judged */
    trical_real accel_floor;    /**< the accelerometer noise floor used, (input units)^2 (infinite where the
                                     square is beyond trical_real's range: a noise of 1e155 units and more) */
    trical_real gyro_floor;     /**< the gyro noise floor used, (gyro units)^2 (0 without gyro; infinite likewise) */
    trical_real motion;         /**< trical_static_motion() of the whole log (dimensionless) */
} trical_static_report;

/**
 * The detector's state: every field is private, but the struct is public so that a caller
 * can own it (a static variable on a device). Initialise with trical_static_init().
 */
typedef struct {
    size_t count;                         /* readings in the block */
    size_t start;                         /* index of its first reading */
    int nonfinite;                        /* the block holds a NaN or infinite reading */
    trical_real shift[3], sum[3], sq[3];  /* readings minus the block's first, their squares */
    trical_real gshift[3], gsum[3], gsq[3]; /* the same for the gyro */
    trical_real mshift, msum, msq;        /* |reading|, the same */
} trical_static_block;

typedef struct {
    trical_static_settings settings;
    int has_gyro;
    size_t index;                         /* readings pushed */
    trical_static_block block;            /* the block being filled */
    trical_static_block pending[TRICAL_STATIC_MAX_EDGE + 1]; /* the run's last still blocks, held back */
    size_t pending_count;
    size_t run_blocks;                    /* still blocks in the current run, the dropped ones counted */
    size_t run_start, run_count;          /* the run's readings kept so far */
    trical_real run_shift[3], run_sum[3], run_sq[3];
    trical_real run_max, run_gmax;        /* largest block variances in the run (pending included) */
    trical_real last_mean[3];             /* mean of the last still block, scaled */
    trical_real floor, gfloor, mfloor;    /* noise floors, scaled: fixed, or the quietest block so far (0: none yet) */
    int learn, glearn;
    trical_real scale, gscale;            /* powers of 2 the readings and the gyro readings are summed in */
    int scaled;                           /* bit 0: scale known, bit 1: gscale known (the first nonzero value) */
    size_t blocks;                        /* blocks judged */
    trical_real mvar_sum;                 /* sum of the blocks' variances of |reading| */
} trical_static_state;

/**
 * Defaults for blocks of `window` readings: min_samples 2 windows, edge_blocks 0,
 * accel_factor 4 (the quietest block's variance sits about 30 % below a typical still
 * block's for 0.5 s of readings; a block must be more than twice as noisy, in standard
 * deviation, to count as moving), gyro_factor 1000 (the quietest gyro block is the sensor at
 * rest; a hand holding a pose moves the gyro's variance up to about 400 times that while the
 * accelerometer stays at its noise, and motion moves it 10^4 to 10^5 times: MPU-6050 recording),
 * floors learned, motion_threshold 4.5, max_noise 0.1 (a still accelerometer's noise is 0.1-1 %
 * of 1 g, a noisy magnetometer's about 6 % of the field; a log that never rests, whose blocks
 * then all look alike, must not be taken for still).
 */
trical_static_settings trical_static_settings_default(size_t window);

/** Start a detection. has_gyro: 1 when gyro readings come with every reading, else 0. */
trical_status trical_static_init(trical_static_state *state, const trical_static_settings *settings, int has_gyro);

/**
 * Push one reading (3 values, input units) and, with has_gyro, its gyro reading (3 values;
 * NULL otherwise). Returns 1 when a still interval ended and was written to `out`, else 0.
 * A NaN or infinite value makes its block moving.
 */
int trical_static_push(trical_static_state *state, const trical_real reading[3], const trical_real *gyro,
                       trical_static_interval *out);

/** End of the log: returns 1 when the still interval in progress was long enough (written to out). */
int trical_static_finish(trical_static_state *state, trical_static_interval *out);

/**
 * How much the magnitude |reading| moves within a block, over the log so far: the RMS over the
 * blocks of the standard deviation of |reading| within each block, in units of that of the
 * quietest block (dimensionless; 1 for a log of still poses, large when the sensor is shaken or
 * carried: an accelerometer then measures motion on top of gravity). Poses that disagree with
 * each other (a miscalibrated sensor) do not raise it: it looks inside blocks only.
 * 0 before the first full block.
 */
trical_real trical_static_motion(const trical_static_state *state);

/**
 * Batch form: the still intervals of n readings (row-major, n x 3; gyro likewise or NULL).
 * Floors that are 0 in the settings are first learned from the whole log (the quietest
 * block), then every block is judged against them. Writes at most `capacity` intervals;
 * report (optional) says how many there were and what was measured.
 * A NaN or infinite value makes its block moving (as trical_static_push).
 */
trical_status trical_static_detect(const trical_real *readings, const trical_real *gyro, size_t n,
                                   const trical_static_settings *settings, trical_static_interval *intervals,
                                   size_t capacity, trical_static_report *report);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_H */
