/**
 * @file trical_calibrate.h
 * @brief Calibration of a batch of readings: the settings, the result, trical_calibrate() and what goes with it.
 */
#ifndef TRICAL_TRICAL_CALIBRATE_H
#define TRICAL_TRICAL_CALIBRATE_H

#include "trical_types.h"

#ifdef __cplusplus
extern "C" {
#endif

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

/**
 * Marks the readings the robust solver gave zero weight (robust_cut > 0; else none): rejected[k] = 1
 * for reading k at a rail of the calibration (rail_value) or whose |M (y - b)| - 1 lies beyond
 * robust_cut, else 0. n readings, row-major; rejected holds n bytes.
 */
void trical_rejected(const trical_result *calibration, const trical_real *samples, size_t n,
                     unsigned char *rejected);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_CALIBRATE_H */
