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

/** The solver's settings (trical_settings.solver): its step, line search and stop rules. */
typedef struct {
    trical_real lambda;             /**< paper, quartic: penalty weight of eqs. 7 and 11; > 0 */
    trical_real initial_step;       /**< paper, quartic: first trial step t (Algorithm 1, step 3); > 0 */
    trical_real armijo_alpha;       /**< paper, quartic: Armijo constant a (Algorithm 1, step 5); in (0, 0.5) */
    trical_real backtrack_beta;     /**< paper, quartic: backtracking factor b (Algorithm 1, step 5); in (0, 1) */
    int max_iterations;             /**< iteration cap, all phases and rounds; in [1, INT_MAX) */
    int max_backtracks;             /**< paper, quartic: halvings of a line search before a stall; >= 1 */
    trical_real relative_tolerance; /**< stop when the cost decreases (or its model would) by at most this fraction; in [0, 0.01] */
    trical_real gradient_tolerance; /**< stop when |grad| <= this * sqrt(N); in [0, 0.01] */
    trical_real step_tolerance;     /**< gn: stop when the next step is below this many standard errors; in [0, 1], 0 off */
} trical_solver_settings;

/** The judgment's thresholds (trical_settings.judgment; verdict.c): each names the reason it gives. */
typedef struct {
    trical_real collapse_ratio;     /**< collapsed: sigma_min(M) below this times its start, or sigma_max above its start over this; in [0, 1) */
    trical_real min_spread;         /**< coverage refuses: |mean unit direction| above 1 - this; in [0, 1) */
    trical_real coverage_gap_deg;   /**< coverage: largest empty cap's radius above this; degrees, in (0, 180] */
    trical_real coverage_refuse_deg; /**< coverage refuses: that radius above this; degrees, in (0, 180] */
    trical_real planar_ratio;       /**< planar refuses: smallest / largest eigenvalue of the directions' scatter below this; in [0, 1) */
    trical_real max_relative_se;    /**< undetermined refuses: a standard error of M (per |M|) or b (per field) above this; > 0 */
    trical_real max_reading_se;     /**< undetermined refuses, directions in fewer than two cells a parameter: that se * sqrt(N) above this; > 0 */
    trical_real max_residual;       /**< worse_than_raw refuses: RMS of |M (y - b)| - 1 above this, and above 3 result.residuals.quantization; > 0 */
    trical_real max_misfit_ratio;   /**< undetermined, a smaller model: its residual RMS above this times the full model's (refuses under AUTO); >= 1 */
    trical_real outlier_kurtosis;   /**< outliers: the residuals' kurtosis above this (normal: 3); > 3 */
    size_t motion_window;           /**< accelerometer: readings a block of the motion measure's noise estimate (0.5 s); 0 off */
    trical_real motion_threshold;   /**< motion: the magnitude's spread within a direction above this times the noise; > 1 */
    trical_real motion_min;         /**< motion: and that spread beyond the noise above this; fraction of the field, >= 0 */
    trical_real field_min;          /**< field_implausible: field_magnitude below this; input units, >= 0, 0 off */
    trical_real field_max;          /**< field_implausible: field_magnitude above this; input units, 0 off or >= field_min */
    int consistency_parts;          /**< parts in time order the log is cut into; 0 off, or 2 .. TRICAL_CONSISTENCY_MAX_PARTS */
    trical_real consistency_flag;   /**< inconsistent: a part's own calibration fits better by above this; fraction of the field, > 0 */
    trical_real consistency_refuse; /**< inconsistent refuses above this; fraction of the field, >= consistency_flag */
    trical_real clipping_bias;      /**< clipping: readings near an axis' extreme inside the ellipsoid by above this; fraction of the field, > 0 */
    trical_real heading_dip_deg;    /**< magnetometer: the field's dip (inclination) assumed for result.heading, no accelerometer
                                         measuring it; degrees, in [0, 90) (60: mid-latitudes) */
    trical_real max_heading_error_deg; /**< heading (usable at best): result.heading.rms_deg above this; degrees, > 0 */
    trical_dip_source heading_dip_source; /**< where heading_dip_deg comes from: TRICAL_DIP_ASSUMED (default), _MEASURED
                                         (trical_align's |dip_deg|) or _MODEL (the Earth's field model at the place) */
    trical_real field_expected;     /**< field_mismatch: the field expected at the place (the Earth's field model's strength),
                                         input units; 0 off (readings in counts: no physical unit to compare in) */
    trical_real field_tolerance;    /**< field_mismatch: field_magnitude further than this from field_expected; input units,
                                         > 0 where field_expected is */
    trical_real dip_expected_deg;   /**< field_mismatch: the dip (inclination) expected at the place, degrees in [-90, 90]
                                         (positive: the field points down), compared with dip_measured_deg only */
    trical_real dip_measured_deg;   /**< field_mismatch: the dip trical_align measured, signed, degrees in [-90, 90] (compared
                                         where heading_dip_source is measured: a dip of the other sign is the other
                                         hemisphere's, or an inverted sensor axis) */
    trical_real dip_tolerance_deg;  /**< field_mismatch: dip_measured_deg further than this from dip_expected_deg; degrees,
                                         0 off */
} trical_judgment_settings;

/**
 * Robust estimation (trical_settings.robust; weights.c). mode TRICAL_ROBUST_ON weighs each reading
 * by iteratively reweighted least squares with Tukey's biweight on |M (y - b)| - 1, from a trimmed
 * start, readings at the ADC rails weighing 0; TRICAL_ROBUST_OFF weighs every reading 1;
 * TRICAL_ROBUST_AUTO fits plainly, then robustly where the judgment sees outliers, a collapse,
 * rails or a refusal, and keeps the robust fit unless its verdict is worse (result.robust.used says
 * which). ON needs trical_method_robust(); AUTO is OFF where that is 0. The trace then holds the
 * last reweighting round's solve; iterations and the cap count every round's.
 */
typedef struct {
    int mode;             /**< TRICAL_ROBUST_OFF, _ON or _AUTO (default; see above) */
    trical_real constant; /**< the biweight's cut in robust standard deviations (4.685: 95 % efficiency); in [2, 100] */
} trical_robust_settings;

/**
 * Settings of a calibration. Start from trical_settings_default() and change what you need; the
 * range of each is also in trical_setting_info() (under its flat name, the Python key: solver.lambda
 * is "lambda", robust.mode "robust", robust.constant "robust_constant"). Quantities refer to the data
 * scaled to unit field magnitude unless a unit is given, so they mean the same for counts, g or uT.
 * What the calibration is (sensor, method, canonical, model) is at the top; then three groups: how
 * the solver runs, how its result is judged (the README, "Judging a calibration", gives the evidence
 * for each default), and robust estimation.
 */
typedef struct {
    trical_sensor sensor;             /**< the sensor: the initial estimate and the default method */
    trical_method method;             /**< the solver; one this build holds (trical_solver_find) */
    trical_canonical canonical;       /**< the form of M: symmetric or upper triangular */
    trical_model model;               /**< the parameters estimated; default TRICAL_MODEL_AUTO */
    trical_solver_settings solver;    /**< the solver's step, line search and stop rules */
    trical_judgment_settings judgment; /**< the verdict's thresholds */
    trical_robust_settings robust;    /**< robust estimation: mode and the biweight's constant */
    trical_progress_fn progress;      /**< called per iteration, non-zero cancels; NULL: none */
    void *progress_context;           /**< passed to progress unchanged */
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

/** How the solver ran (trical_result.report). */
typedef struct {
    trical_method method;           /**< the solver used */
    trical_canonical canonical;     /**< the form of matrix */
    trical_init initial_estimate;   /**< where the solver started */
    trical_stop_reason stop_reason; /**< what stopped the solver */
    int converged;                  /**< 1 when a tolerance stopped the solver (not the cap, not a stall) */
    int iterations;                 /**< iterations taken (0 for the closed form) */
    trical_real final_cost;         /**< the solver's cost at the solution, on scaled data (dimensionless) */
    trical_real scale;              /**< input units per unit field used for scaling */
    trical_real center[3];          /**< rough offset removed before scaling, input units */
    trical_real condition_number;   /**< sigma_max(M) / sigma_min(M) */
    trical_real singular_ratio;     /**< sigma_min(H) at the solution over sigma_min(H) at the start */
    trical_real growth_ratio;       /**< sigma_max(H) at the solution over sigma_max(H) at the start */
} trical_result_report;

/** How well the calibration fits the readings (trical_result.residuals): r = |M (y - b)| - 1. */
typedef struct {
    trical_real magnitude_rms_before; /**< RMS of |y| / mean|y| - 1 (dimensionless) */
    int before_comparable;            /**< 1 when magnitude_rms_before measures the raw error (offset at most twice the field), else 0 */
    trical_real magnitude_rms_after;  /**< RMS of r (dimensionless; robust: over the readings kept) */
    trical_real rms;                  /**< RMS of r (= magnitude_rms_after); fraction of the field */
    trical_real kurtosis;             /**< mean r^4 / (mean r^2)^2 (normal: 3) */
    trical_real misfit_ratio;         /**< rms over the full model's; 1 for the full model, or when it collapsed or failed */
    trical_real quantization;         /**< RMS of r the quantisation step alone gives; fraction of the field, 0 for a fine sensor */
} trical_result_residuals;

/** Where the calibrated directions point (trical_result.coverage). */
typedef struct {
    int cells_hit;                 /**< cells of the TRICAL_COVERAGE_CELLS equal-area cells hit; in [0, TRICAL_COVERAGE_CELLS] */
    int poses;                     /**< static poses: groups of directions within 5 degrees (below 18 cells hit), else cells_hit */
    trical_real fraction;          /**< cells_hit / TRICAL_COVERAGE_CELLS; in [0, 1] */
    trical_real gap_deg;           /**< the largest empty region, emptiest cell's centre to the nearest hit cell's; degrees, steps of about 20 */
    trical_real gap_direction[3];  /**< its centre, a unit vector in the calibrated frame */
    trical_real planar_ratio;      /**< smallest over largest eigenvalue of the unit directions' scatter; in [0, 1] */
    trical_real planar_normal[3];  /**< the eigenvector of the smallest: the axis the device was not turned about */
    trical_real direction_spread;  /**< 1 - |mean unit calibrated direction|: 0 one direction, 1 balanced */
} trical_result_coverage;

/** How well the readings determine the calibration (trical_result.uncertainty; uncertainty.c). */
typedef struct {
    trical_real matrix[3][3];    /**< one standard error of each entry of M (its units) */
    trical_real offset[3];       /**< one standard error of each entry of b (input units) */
    trical_real relative_se;     /**< the largest of |se(M)|/|M| (Frobenius) and se(b_i)/field_magnitude */
    trical_real reading_se;      /**< relative_se * sqrt(N): what one reading determines (pure noise: ~1) */
    trical_real autocorrelation; /**< lag-1 autocorrelation of the residuals in time order; widens the se by sqrt((1 + rho) / (1 - rho)); in [0, 0.95] */
    size_t unique_samples;       /**< readings that count (no exact repeat of the one before, nonzero weight): the N of the se and verdict */
} trical_result_uncertainty;

/** Robust estimation (trical_result.robust; weights.c). */
typedef struct {
    int used;         /**< 1 when the robust fit was used (settings robust.mode ON, or AUTO and the evidence asked), else 0 */
    size_t rejected;  /**< readings the robust solver gave zero weight; coverage and the residuals' statistics are over the others */
    trical_real cut;  /**< weight 0 where r is beyond this (trical_rejected() marks them); fraction of the field, 0 not robust */
} trical_result_robust;

/** Readings at the ADC's rails (trical_result.clipping; clipping.c). */
typedef struct {
    size_t clipped;             /**< readings at a rail: piled at an axis' extreme (a coarse axis: that the fitted ellipsoid reaches beyond) */
    trical_real bias;           /**< the largest significant inward bias near an axis' extreme; fraction of the field, 0 none */
    int axis;                   /**< that extreme: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z */
    trical_real rail_value[3][2]; /**< each axis' lowest and highest reading where readings pile up; input units, INFINITY where none */
} trical_result_clipping;

/** An accelerometer moved while it was read (trical_result.motion; motion.c); 0 not measured. */
typedef struct {
    trical_real ratio; /**< the magnitude's spread within a direction over the noise; about 1 when only turned */
    trical_real noise; /**< the calibrated magnitude's standard deviation in the quietest block; fraction of the field */
    trical_real rms;   /**< the magnitude's spread within a direction beyond the noise; fraction of the field */
} trical_result_motion;

/** The log's parts in time order against the whole (trical_result.consistency; consistency.c). */
typedef struct {
    trical_real misfit;   /**< how much better the most disagreeing part fits a calibration of its own; fraction of the field, 0 none */
    int part;             /**< that part, 0-based in time order (readings part * N / parts on) */
    int parts;            /**< parts compared (0: not checked: too few readings, or settings 0) */
    trical_real offset[3]; /**< that part's own offset minus the whole log's (input units) */
    trical_real gain[3];  /**< that part's own gain per calibrated axis over the whole log's, minus 1 */
} trical_result_consistency;

/**
 * The expected tilt-compensated heading error of a magnetometer calibration (trical_result.heading;
 * heading.c), over attitudes uniform over every orientation, at the dip dip_deg; 0 with dip_source
 * TRICAL_DIP_NONE for an accelerometer (no heading) or a build without TRICAL_WITH_HEADING. The
 * rotation between the magnetometer and the attitude reference (misalignment) is not included.
 */
typedef struct {
    trical_real rms_deg;         /**< RMS over attitudes of one reading's heading error; degrees */
    trical_real worst_deg;       /**< the largest RMS heading error at one attitude (a grid of 106 field directions, the
                                      worst heading at each); degrees */
    trical_real calibration_deg; /**< rms_deg's share from the calibration's standard errors (M and b); degrees */
    trical_real misfit_deg;      /**< rms_deg's share from the residual misfit (a reading's noise); degrees */
    trical_real dip_deg;         /**< the dip the errors were divided by the horizontal field at; degrees */
    trical_dip_source dip_source; /**< where dip_deg comes from: assumed (the setting) or measured */
    int unbounded;               /**< 1: no estimate (dip_source TRICAL_DIP_NONE) for a magnetometer: auto fell back to a
                                      smaller model, whose missing parameters (soft iron) the readings do not bound */
} trical_result_heading;

/** The yaw model's own measures (trical_result.yaw; yaw.c, trical_yaw.h); all 0 for the other models. */
typedef struct {
    trical_real dip_deg;     /**< the field's dip the model was fitted with, signed (positive: the field points down); degrees */
    trical_real tilt_deg;    /**< the largest angle between a reading's up direction and their mean (up); degrees */
    trical_real tilt_rms_deg; /**< the RMS of that angle less the accelerometer's noise (from successive readings); degrees */
    int vertical_calibrated; /**< 1: the log's tilts show the vertical axis' gain and coupling (tilt_rms_deg at least
                                  TRICAL_YAW_TILTED_DEG and a significant fit), fitted; 0: taken from the horizontal block */
    trical_real arc_gap_deg; /**< the widest range of headings no reading has (36 sectors of 10 degrees); degrees, 0 .. 360 */
    trical_real up[3];       /**< the readings' mean up direction, a unit vector in the magnetometer's frame: the vertical */
} trical_result_yaw;

/**
 * The calibration and what a user needs to judge it. At the top what a user applies and the
 * verdict with its reasons; then one group per measurement the judgment takes (DESIGN.md "Judging
 * a calibration"; computed from the final calibration) and how the solver ran; last, for each
 * reason, the test that fired and the numbers it compared. The Python dict and the JSON have the
 * flat names (docs/c-api-changes.md lists them).
 */
typedef struct {
    trical_real matrix[3][3];    /**< M, row-major: calibrated = field * M (y - b); (field units)/(input units) per field */
    trical_real offset[3];       /**< b, in input units */
    trical_real field_magnitude; /**< the fitted field: mean semi-axis of the ellipsoid M^-1 (input units) */
    size_t samples;              /**< N */
    trical_model model;          /**< the model estimated (never AUTO: what AUTO chose) */
    trical_verdict verdict;      /**< good, usable or refused */
    unsigned reasons;            /**< trical_reason bits that apply */
    unsigned refusing;           /**< the subset of reasons that refuse (verdict REFUSED when not 0) */
    trical_result_residuals residuals;     /**< how well it fits the readings */
    trical_result_coverage coverage;       /**< where the calibrated directions point */
    trical_result_uncertainty uncertainty; /**< the standard errors */
    trical_result_report report;           /**< how the solver ran */
    trical_result_robust robust;           /**< robust estimation */
    trical_result_clipping clipping;       /**< readings at the rails */
    trical_result_motion motion;           /**< accelerometer: movement while read */
    trical_result_consistency consistency; /**< the log's parts against the whole */
    trical_result_heading heading;         /**< magnetometer: the expected heading error */
    trical_result_yaw yaw;                 /**< the yaw model: the dip, the tilts and the headings of its log */
    /* Per reason bit k (below the groups: the firmware's code reads the groups at short offsets). */
    trical_cause cause[TRICAL_REASON_COUNT];      /**< reason bit k: the test that fired (NONE: k does not apply) */
    trical_real cause_value[TRICAL_REASON_COUNT]; /**< the number that test compared (unit: trical_cause) */
    trical_real cause_limit[TRICAL_REASON_COUNT]; /**< the limit it was compared with (same unit) */
} trical_result;

/**
 * Defaults: canonical symmetric, lambda 1, t 1, a 0.3, b 0.5, tolerances for trical_real,
 * and an iteration cap of 100000 for paper/quartic, 200 for gn/ml.
 */
trical_settings trical_settings_default(trical_sensor sensor, trical_method method);

/** The method trical_calibrate() and the bindings use when none is given: TRICAL_METHOD_ML for
 *  TRICAL_SENSOR_MAG, TRICAL_METHOD_GN for TRICAL_SENSOR_ACCEL. */
trical_method trical_default_method(trical_sensor sensor);

/** 1 when settings.robust.mode = TRICAL_ROBUST_ON is allowed with this method in this build (a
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
    const char *name;         /**< the setting's name, the Python key: its member's (robust.mode: "robust", robust.constant: "robust_constant") */
    size_t offset;            /**< offsetof(trical_settings, its member), e.g. judgment.max_residual */
    trical_setting_kind kind; /**< how it is stored */
    size_t size;              /**< sizeof the field (an enum: sizeof(int), or 1 with -fshort-enums) */
    unsigned bounds;          /**< TRICAL_SETTING_LO_OPEN, TRICAL_SETTING_HI_OPEN */
    trical_real lo, hi;       /**< the range; hi INFINITY with an open bound: any finite value */
    const char *rule;         /**< a further condition, in words (NULL: none) */
} trical_setting;

/** The settings with a value (every field but progress and progress_context), in the Python keys' order. */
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
 * Marks the readings the robust solver gave zero weight (robust.cut > 0; else none): rejected[k] = 1
 * for reading k at a rail of the calibration (clipping.rail_value) or whose |M (y - b)| - 1 lies beyond
 * robust.cut, else 0. n readings, row-major; rejected holds n bytes.
 */
void trical_rejected(const trical_result *calibration, const trical_real *samples, size_t n,
                     unsigned char *rejected);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_CALIBRATE_H */
