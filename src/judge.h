/**
 * @file judge.h
 * @brief Judging a calibration: coverage, uncertainty, clipping, consistency of the parts, motion, the
 *        collapse test and the verdict.
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_JUDGE_H
#define TRICAL_JUDGE_H

#include "normal.h"
#include "problem.h"
#include "model.h"

/* Static poses hit fewer cells than twice the parameters (verdict.c): up to 2 x 9. */
#define TRICAL_COVERAGE_POSES_MAX 18

/** What trical_coverage_measure() finds (coverage.c). */
typedef struct {
    uint32_t hit[(TRICAL_COVERAGE_CELLS + 31) / 32]; /**< bit j: cell j holds a calibrated direction */
    int cells_hit;
    int poses;                    /**< static poses: directions within 5 degrees of each other are one, counted
                                       when fewer than TRICAL_COVERAGE_POSES_MAX cells are hit, else cells_hit */
    trical_real gap_deg;          /**< from the emptiest cell's centre to the nearest hit cell's (degrees) */
    trical_real gap_direction[3]; /**< the emptiest cell's centre */
    trical_real planar_ratio;     /**< smallest / largest eigenvalue of the unit directions' scatter */
    trical_real planar_normal[3]; /**< the eigenvector of the smallest */
    trical_real direction_spread; /**< 1 - |mean unit direction| */
    trical_real residual_rms;     /**< RMS of |M (y - b)| - 1 */
    trical_real residual_kurtosis; /**< mean r^4 / (mean r^2)^2 */
} trical_coverage;

/** The result's coverage (trical_result.coverage) of what trical_coverage_measure() found. */
void trical_coverage_result(const trical_coverage *c, trical_result_coverage *out);

/** The cell (0 .. TRICAL_COVERAGE_CELLS - 1) of the equal-area partition holding the unit vector u. */
int trical_coverage_cell(const trical_real u[3]);

/** The centre of a cell, a unit vector. */
void trical_coverage_center(int cell, trical_real c[3]);

/** One pass with the final calibration n = M (y - b): cells, gap, flatness, residual moments. */
void trical_coverage_measure(const trical_real *samples, size_t n, const trical_real M[3][3],
                             const trical_real b[3], trical_coverage *c);

/** The sums of the coverage pass over the readings calibrated as M (y - b) (trical_coverage_begin). */
typedef struct {
    const trical_real (*M)[3], *b; /**< the calibration (the caller's, while the sums are made) */
    uint32_t hit[(TRICAL_COVERAGE_CELLS + 31) / 32]; /**< bit j: cell j holds a calibrated direction */
    int cell;                     /**< the cell of the last direction added */
    size_t used;                  /**< readings added */
    trical_real sum[3], S[6];     /**< sum u, sum u u^T (upper triangle, row by row) of the unit directions */
    trical_real r2, r4;           /**< sum r^2, sum r^4 of the residuals r = |M (y - b)| - 1 */
} trical_coverage_sums;

/** Empty coverage sums of the calibration M, b. */
void trical_coverage_begin(trical_coverage_sums *a, const trical_real M[3][3], const trical_real b[3]);

/**
 * Raw reading y into the coverage sums: its unit calibrated direction u = M (y - b) / |M (y - b)| and its
 * residual |M (y - b)| - 1. Returns u's cell (-1: M (y - b) = 0, no direction): the consistency test's
 * parts share it.
 */
int trical_coverage_reading(trical_coverage_sums *a, const trical_real y[3]);

/**
 * What the coverage sums of the readings (samples, readings of them) give: cells, gap, flatness,
 * residual moments, and the static poses (a pass of their own when fewer than
 * TRICAL_COVERAGE_POSES_MAX cells are hit; keep: NULL, or the problem whose readings of zero weight
 * are left out).
 */
void trical_coverage_finish(const trical_coverage_sums *a, const trical_real *samples, size_t readings,
                            const trical_problem *keep, trical_coverage *c);

/** The hit cells' count and the largest empty region (gap_deg 180 when no cell is hit). */
void trical_coverage_gap(const uint32_t hit[], int *cells_hit, trical_real *gap_deg, trical_real gap_direction[3]);

/**
 * How ring-like the unit directions are about the axis (the planar normal): mean(rho^2)^2 /
 * mean(rho^4), rho the distance from their mean within the plane normal to the axis
 * (1 on a circle, 3/4 on a filled disc). Two passes.
 */
trical_real trical_coverage_ring(const trical_real *samples, size_t n, const trical_real M[3][3],
                                 const trical_real b[3], const trical_real axis[3]);

/** acos(x) in degrees, |error| < 0.004 degrees, without libm's acos. */
trical_real trical_acos_deg(trical_real x);

/**
 * The standard errors of r (uncertainty.c): one of each entry of M and b (r->uncertainty.matrix,
 * .offset; input units) of the symmetric scaled estimate e in p->model, from gn's normal equations
 * JtJ (packed; destroyed) and cost F at e, widened for exact repeats (r->uncertainty.unique_samples
 * of p->kept readings count) and for residuals correlated in time (r->uncertainty.autocorrelation);
 * then their summary relative_se and reading_se (from r->matrix and r->field_magnitude; INFINITY
 * when the standard errors fail, with that status); for a magnetometer (s->sensor) also r->heading
 * at s->judgment.heading_dip_deg, assumed (heading.c; zeroed when the standard errors fail or
 * TRICAL_WITH_HEADING is 0). s->canonical is the form of r->matrix.
 */
trical_status trical_uncertainty(const trical_problem *p, const trical_estimate *e, const trical_settings *s,
                                 trical_real JtJ[TRICAL_NORMAL_TRI], trical_real F, trical_result *r);

/**
 * The expected tilt-compensated heading error (heading.c) of the scaled symmetric estimate e whose
 * model's normal equations f factors: calibration_variance the estimate's residual variance (widened
 * as its standard errors are) that scales S S^T, misfit_variance one reading's (both per field
 * squared), at the dip dip_deg (degrees) from dip_source. Fills h (zeroed first); H singular: its status.
 * A joint accelerometer-magnetometer calibration passes its measured dip (TRICAL_DIP_MEASURED).
 */
trical_status trical_heading_measure(const trical_model_factor *f, trical_model model, const trical_estimate *e,
                                     trical_real calibration_variance, trical_real misfit_variance,
                                     trical_real dip_deg, trical_dip_source dip_source, trical_result_heading *h);

/**
 * Readings piled up at an axis' extreme value (clipping.c; one pass, with p's ranges); 0 when none
 * pile up. rail[i][0] (rail[i][1]) is set to the readings of axis i's minimum (maximum) when it is
 * such a pile, else 0.
 */
size_t trical_clipping_rails(const trical_problem *p, size_t rail[3][2]);
/** result.clipping.rail_value of p->rail: each pile's value, INFINITY where there is none (weights.c). */
static inline void trical_clipping_rail_values(const trical_problem *p, trical_result *r) {
    for (int i = 0; i < 3; i++) {
        r->clipping.rail_value[i][0] = p->rail[i][0] ? p->lo[i] : (trical_real)INFINITY;
        r->clipping.rail_value[i][1] = p->rail[i][1] ? p->hi[i] : (trical_real)INFINITY;
    }
}
/** Of p->rail's readings, those at a rail the calibration r (matrix, offset, residual_rms) reaches beyond. */
size_t trical_clipping_confirmed(const trical_problem *p, const trical_result *r);

/** trical_coverage_measure() over the readings of nonzero weight in p (weights.c) only. */
void trical_coverage_measure_kept(const trical_problem *p, const trical_real M[3][3], const trical_real b[3],
                                  trical_coverage *c);

/* The consistency test (consistency.c): readings a parameter of the correction a part needs, the ridge
 * per reading (below), and the largest autocorrelation the standard errors are widened for. */
#define TRICAL_CONSISTENCY_PER_PART 10
#define TRICAL_CONSISTENCY_RIDGE 1e-2
#define TRICAL_CONSISTENCY_RHO_MAX 0.95
/* A part is judged where other parts visit at least this share of the cells it visits. */
#define TRICAL_CONSISTENCY_OVERLAP 0.5

/** The RMS of |M (y - b)| - 1 that the quantisation step alone gives (calibrate.c): a uniform error of a
 *  step on each axis i (variance step_i^2 / 12; p->step, at most 2 % of the axis' range), mapped by column
 *  i of M, and a third of it radial on average over the directions. */
trical_real trical_quantization_rms(const trical_problem *p, const trical_real M[3][3]);

/** 1 when at least TRICAL_CONSISTENCY_OVERLAP of the cells part hits are hit by other parts too
 *  (consistency.c): only then can a part's disagreement be told from a misfit by direction. visits[j]:
 *  bit q set when part q's directions hit cell j. */
int trical_parts_revisited(const uint8_t visits[TRICAL_COVERAGE_CELLS], int part);

/** The median of n values (n <= TRICAL_CONSISTENCY_MAX_PARTS; x is reordered). */
trical_real trical_median(trical_real *x, int n);

/** The corrections each part of the log wants (consistency.c): x_s = [gains, offset], m of them. */
typedef struct {
    int parts;       /**< parts (1: the whole log, and no correction) */
    int m;           /**< the correction's parameters (6; the offset model 4) */
    size_t end[TRICAL_CONSISTENCY_MAX_PARTS]; /**< each part's end: readings that count before it ends */
    trical_real x[TRICAL_CONSISTENCY_MAX_PARTS][6];
} trical_parts;

/** Where a pass over the readings is among the parts: the readings that counted so far, and their part. */
typedef struct {
    size_t counted;
    int part;
} trical_parts_cursor;

/**
 * Whether one calibration explains every part of the log in time order, and the residuals'
 * autocorrelation (consistency.c), for the scaled estimate e in the symmetric gauge: sets
 * r->consistency, _part, _parts, _offset, _gain, r->autocorrelation and r->unique_samples, and
 * into parts the corrections each part wants (none when the log was not cut into parts).
 * at_minimum: e minimises sum (|H z - v| - 1)^2 over unweighted readings (gn converged), which
 * saves a pass. coverage (NULL: none; begun by the caller; for unweighted readings, and a calibration
 * M, b of e's symmetric form, M = H / s, whose directions are e's): every reading added to the coverage
 * sums in the parts' pass, each direction's cell found once for both; returns 1 when it did (a log cut
 * into parts: their pass is then the coverage's), else 0.
 */
int trical_consistency_measure(const trical_problem *p, const trical_estimate *e, const trical_settings *s,
                               int at_minimum, trical_result *r, trical_parts *parts, trical_coverage_sums *coverage);

/**
 * Reading k's residual |H z - v| - 1 after its part's own correction, and its calibrated direction
 * (NULL: not wanted), for the measures that should not take a change of the sensor's state between
 * parts for motion or a rail. Returns the reading's weight (> 0: it counts), 0 for a reading of
 * zero robust weight (residual and direction set all the same), -1 for one that says nothing (an
 * exact repeat of the reading before). The cursor (zeroed before the first reading) must run over
 * the readings in order.
 */
trical_real trical_parts_residual(const trical_problem *p, const trical_estimate *e, const trical_parts *parts,
                                  size_t k, trical_parts_cursor *at, trical_real *residual, trical_real direction[3]);

/**
 * The accelerometer's motion (motion.c): the spread of the calibrated magnitude among readings of one
 * direction against the sensor's noise in the quietest block of window readings; sets r->motion,
 * r->motion_rms and r->noise.
 */
void trical_motion_measure(const trical_problem *p, const trical_estimate *e, const trical_parts *parts,
                           size_t window, trical_result *r);

/**
 * Rails without a pile (clipping.c): the mean residual of the readings whose calibrated direction lies
 * within 25 degrees of each axis' extreme; sets r->clipping_bias and r->clipping_axis to the largest
 * significant inward bias (r->autocorrelation widens its standard error).
 */
void trical_clipping_inward(const trical_problem *p, const trical_estimate *e, const trical_parts *parts,
                            trical_result *r);

/**
 * Both clipping tests on a yaw log (clipping.c), calibrated in r (matrix, offset, residual_rms, and
 * report.scale: a ring of readings leaves p's unset; yaw.c),
 * the readings' up directions up (n x 3) about their mean u0 (unit), the field at dip (sin_dip, cos_dip
 * signed as the yaw model's: the calibrated field's part along up is -sin_dip): the piles of p's rails
 * (set here) that the noise-free readings reach beyond (a rail) or that lie well beyond them (a marker),
 * into r->clipping.clipped and .rail_value; the inward bias of the readings whose heading points where an
 * axis' reading is largest or smallest, into .bias and .axis.
 */
void trical_clipping_yaw(trical_problem *p, const trical_real *up, const trical_real u0[3], trical_real sin_dip,
                         trical_real cos_dip, trical_result *r);

/** The collapse test (the degenerate minimum), two-sided: 1 when the smallest singular value of H
 *  shrank below collapse_ratio times its value at the start (singular_ratio), or the largest grew
 *  beyond 1 / collapse_ratio times its value there (growth_ratio). */
int trical_collapse_test(const trical_settings *s, trical_real singular_ratio, trical_real growth_ratio);

/** trical_collapse_test() on r's singular_ratio and growth_ratio. */
int trical_collapsed(const trical_settings *s, const trical_result *r);

/** No reason applies, and none refuses: reasons, refusing and every reason's cause record zeroed. */
void trical_verdict_clear(trical_result *r);

/** Reason `reason` applies (refusing when refuses) because test `cause` compared value with limit. */
void trical_verdict_add(trical_result *r, trical_reason reason, int refuses, trical_cause cause, trical_real value,
                        trical_real limit);

/** Sets r->reasons, r->refusing and r->verdict from r's measurements and s's thresholds (verdict.c);
 *  (M, b) the calibration r's directions were measured with (the start's, for a collapsed fit). The yaw
 *  model (r->model, yaw.c) is judged by its headings (result.yaw) instead of the sphere's coverage and
 *  flatness: p, which only those use, may then be NULL. */
void trical_verdict_judge(const trical_settings *s, const trical_problem *p, const trical_real M[3][3],
                          const trical_real b[3], trical_result *r);

#endif /* TRICAL_JUDGE_H */
