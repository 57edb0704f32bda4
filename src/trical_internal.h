/**
 * @file trical_internal.h
 * @brief Shared pieces of the C core: the scaled problem, small linear algebra,
 *        the solver interface. Not installed; the C tests include it.
 */
#ifndef TRICAL_INTERNAL_H
#define TRICAL_INTERNAL_H

#include "trical.h"

#include <float.h>
#include <math.h>
#include <stdint.h>

#if defined(TRICAL_USE_FLOAT)
#define TRICAL_EPS FLT_EPSILON
#define TRICAL_SQRT sqrtf
#define TRICAL_FABS fabsf
#else
#define TRICAL_EPS DBL_EPSILON
#define TRICAL_SQRT sqrt
#define TRICAL_FABS fabs
#endif

/* ------------------------------------------------------- optional parts */

/* Parts of the pipeline a firmware may leave out (CMake options of the same names; 1 by default):
 *   TRICAL_WITH_ROBUST  robust estimation (weights.c); without it settings.robust = 1 is
 *                       TRICAL_ERROR_INVALID_SETTINGS, and no pass tests for weights
 *   TRICAL_WITH_MOTION  the accelerometer log's motion measure (static.c) in trical_calibrate;
 *                       without it result.motion is 0 and the reason `motion` is never given
 *                       (the static detector itself is still there for the firmware that calls it)
 * Each is tested as a constant, so the compiler drops what it guards and the linker the files
 * only it calls. */
#ifndef TRICAL_WITH_ROBUST
#define TRICAL_WITH_ROBUST 1
#endif
#ifndef TRICAL_WITH_MOTION
#define TRICAL_WITH_MOTION 1
#endif

/* ---------------------------------------------------------------- problem */

/**
 * Readings and the affine map to unit scale: z_k = (y_k - center) / scale.
 * The solvers see only z; nothing is copied.
 */
typedef struct {
    const trical_real *samples; /**< raw, row-major, n x 3 */
    size_t n;
    trical_real center[3];           /**< rough offset, input units */
    trical_real scale;               /**< input units per unit field */
    trical_real inv_scale;
    trical_real raw_magnitude_rms;   /**< RMS of |y| / mean|y| - 1, from the same passes */
    trical_real lo[3], hi[3];        /**< each axis' smallest and largest reading, input units */
    trical_real step[3];             /**< each axis' smallest nonzero change between consecutive readings
                                          (clipping.c: a quantised sensor's step); 0 when it never changes */
    /* Weights (weights.c): when robust_cut > 0, every pass through trical_problem_block() weighs
     * reading k by trical_weights_reading() at the reference (robust_H, robust_v); 0: weight 1. */
    trical_real robust_cut;          /**< cut of the weight function on |H z - v| - 1 (scaled units; 0: off) */
    int robust_trim;                 /**< 1: weight 1 within the cut, 0 beyond (the start's trimming); 0: biweight */
    trical_real robust_H[3][3], robust_v[3]; /**< the reference estimate the weights are computed at */
    size_t rail[3][2];               /**< readings piled up at lo[i] (rail[i][0]) or hi[i] (rail[i][1]): clipped
                                          (clipping.c); 0 where there is no pile */
    size_t kept;                     /**< readings of nonzero weight (n when robust_cut is 0) */
    trical_model model;              /**< the parameters the solvers estimate (model.c; never AUTO):
                                          calibrate.c sets it per model tried, FULL after init */
    size_t unique;                   /**< readings that are not an exact repeat of the reading before */
    trical_real mean[3];             /**< the readings' mean, input units (inside the ellipsoid they lie on) */
} trical_problem;

/** 1 when reading k repeats reading k - 1 exactly (a logger faster than its sensor): it counts once. */
static inline int trical_problem_repeat(const trical_problem *p, size_t k) {
    const trical_real *y = p->samples + 3 * k;
    return k > 0 && y[0] == y[-3] && y[1] == y[-2] && y[2] == y[-1];
}

/**
 * The square root of reading y's weight (y raw, z = its scaled reading), for robust_cut > 0:
 * 0 at a rail; with r = |robust_H z - robust_v| - 1 and u = r / robust_cut, Tukey's biweight
 * w = (1 - u^2)^2 for |u| < 1 (else 0), whose root 1 - u^2 scales a residual so that its square
 * carries w (IRLS); robust_trim: 1 for |u| <= 1, else 0.
 */
static inline trical_real trical_weights_reading(const trical_problem *p, const trical_real y[3], const trical_real z[3]) {
    trical_real w[3];
    for (int i = 0; i < 3; i++)
        w[i] = p->robust_H[i][0] * z[0] + p->robust_H[i][1] * z[1] + p->robust_H[i][2] * z[2] - p->robust_v[i];
    const trical_real u = (TRICAL_SQRT(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) - 1) / p->robust_cut, u2 = u * u;
    trical_real f = p->robust_trim ? (u2 <= 1 ? 1 : 0) : (u2 < 1 ? 1 - u2 : 0);
    for (int i = 0; i < 3; i++)
        if ((p->rail[i][0] && y[i] == p->lo[i]) || (p->rail[i][1] && y[i] == p->hi[i])) f = 0;
    return f;
}

/** 1 when the passes over p weigh its readings (weights.c). */
#define TRICAL_WEIGHTED(p) (TRICAL_WITH_ROBUST && (p)->robust_cut > 0)

/** z = (y_k - center) / scale. */
static inline void trical_problem_scaled(const trical_problem *p, size_t k, trical_real z[3]) {
    const trical_real *y = p->samples + 3 * k;
    z[0] = (y[0] - p->center[0]) * p->inv_scale;
    z[1] = (y[1] - p->center[1]) * p->inv_scale;
    z[2] = (y[2] - p->center[2]) * p->inv_scale;
}

/**
 * Rough offset and scale, in two passes over the readings: the linear least-squares
 * sphere fit |y - c|^2 = r^2 (center c, scale r), for every sensor (NOTES.md, "Scale"
 * and "Small-bias starts": a raw ADC accelerometer's offset can be many times the field).
 * Fails with TRICAL_ERROR_NONFINITE_INPUT for a NaN or infinite reading, and with
 * TRICAL_ERROR_DEGENERATE_INPUT when the readings do not span three dimensions
 * (a plane, a line, one point).
 */
trical_status trical_problem_init(trical_problem *p, const trical_real *samples, size_t n);

/* Passes over the readings go in blocks of TRICAL_LANES (trical.h), reading k0 + l in lane l. */
#if TRICAL_LANES < 1
#error "TRICAL_LANES must be at least 1"
#endif

/* A pass over the readings: also compiled for AVX2 and AVX-512, the variant picked when the
 * library loads, where CMake found target_clones (TRICAL_DISPATCH). Same bits in every variant. */
#if defined(TRICAL_HAVE_TARGET_CLONES)
#define TRICAL_PASS __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define TRICAL_PASS
#endif

/* A function kept out of line, so that its stack frame is live only while it runs (calibrate.c:
 * the estimate's and the judgment's locals are not on the stack at once). */
#if defined(__GNUC__)
#define TRICAL_NOINLINE __attribute__((noinline))
#else
#define TRICAL_NOINLINE
#endif

/* A short loop of a pass, unrolled by GCC even at -Os: on a one-lane microcontroller build its
 * body then runs without loop overhead (measured under QEMU: a third fewer instructions for gn's
 * normal-equation update, and the blocks' and the coverage sums' three axes). A firmware short
 * of flash builds with -DTRICAL_UNROLL= (empty): 1.1 KB less, 40 % more instructions (README). */
#if !defined(TRICAL_UNROLL)
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 8
#define TRICAL_UNROLL _Pragma("GCC unroll 9")
#else
#define TRICAL_UNROLL
#endif
#endif

/* The body of a pass shared by several TRICAL_PASS functions: inlined into each (and so
 * compiled for each of their instruction sets), not called. */
#if defined(__GNUC__)
#define TRICAL_PASS_BODY static inline __attribute__((always_inline))
#else
#define TRICAL_PASS_BODY static inline
#endif

/**
 * Readings k0 .. k0 + TRICAL_LANES - 1 of samples (n rows, k0 < n) as z[axis][lane] =
 * (y - center) * inv_scale; lanes past n get z = 0 and valid = 0, the others valid = 1.
 * With one lane every block is full (k0 < n): the compiler drops the partial one's code.
 */
TRICAL_PASS_BODY void trical_block(const trical_real *samples, size_t n, size_t k0, const trical_real center[3],
                                trical_real inv_scale, trical_real z[3][TRICAL_LANES],
                                trical_real valid[TRICAL_LANES]) {
    const trical_real *y = samples + 3 * k0;
    if (TRICAL_LANES == 1 || k0 + TRICAL_LANES <= n) { /* a full block: no test per lane */
        for (int l = 0; l < TRICAL_LANES; l++) {
            TRICAL_UNROLL
            for (int i = 0; i < 3; i++) z[i][l] = (y[3 * l + i] - center[i]) * inv_scale;
            valid[l] = 1;
        }
        return;
    }
    for (int l = 0; l < TRICAL_LANES; l++) {
        const int in = k0 + (size_t)l < n;
        for (int i = 0; i < 3; i++) z[i][l] = in ? (y[3 * l + i] - center[i]) * inv_scale : 0;
        valid[l] = in ? 1 : 0;
    }
}

/** The scaled readings of a block (trical_block with the problem's scaling). */
static inline void trical_problem_block(const trical_problem *p, size_t k0, trical_real z[3][TRICAL_LANES],
                                        trical_real valid[TRICAL_LANES]) {
    trical_block(p->samples, p->n, k0, p->center, p->inv_scale, z, valid);
    if (TRICAL_WEIGHTED(p)) /* weights.c: valid carries the root of each reading's weight */
        for (int l = 0; l < TRICAL_LANES && k0 + (size_t)l < p->n; l++) {
            const trical_real zl[3] = {z[0][l], z[1][l], z[2][l]};
            valid[l] = trical_weights_reading(p, p->samples + 3 * (k0 + (size_t)l), zl);
        }
}

/* ------------------------------------------------------ normal equations */

#define TRICAL_NORMAL_P 9 /* parameters of gn and of the ellipsoid fit */
#define TRICAL_NORMAL_TRI (TRICAL_NORMAL_P * (TRICAL_NORMAL_P + 1) / 2)

/** Sums of d d^T (upper triangle, row by row) and of d r, lane by lane. */
typedef struct {
    trical_real dd[TRICAL_NORMAL_TRI][TRICAL_LANES];
    trical_real dr[TRICAL_NORMAL_P][TRICAL_LANES];
} trical_normal;

/** Adds one block: rows d[.][l] with right-hand sides r[l] (zeros in unused lanes). */

static inline void trical_normal_add(trical_normal *ne, const trical_real d[TRICAL_NORMAL_P][TRICAL_LANES],
                                     const trical_real r[TRICAL_LANES]) {
    TRICAL_UNROLL
    for (int i = 0, t = 0; i < TRICAL_NORMAL_P; i++) {
        for (int l = 0; l < TRICAL_LANES; l++) ne->dr[i][l] += d[i][l] * r[l];
        TRICAL_UNROLL
        for (int j = i; j < TRICAL_NORMAL_P; j++, t++)
            for (int l = 0; l < TRICAL_LANES; l++) ne->dd[t][l] += d[i][l] * d[j][l];
    }
}

/**
 * Adds two blocks (rows d, right-hand sides r; then e, s) in one sweep over the sums: on a
 * one-lane microcontroller build each sum is loaded and stored once for two readings
 * (measured under QEMU: a fifth fewer instructions for gn's pass than two trical_normal_add()).
 */
static inline void trical_normal_add2(trical_normal *ne, const trical_real d[TRICAL_NORMAL_P][TRICAL_LANES],
                                      const trical_real r[TRICAL_LANES],
                                      const trical_real e[TRICAL_NORMAL_P][TRICAL_LANES],
                                      const trical_real s[TRICAL_LANES]) {
    TRICAL_UNROLL
    for (int i = 0, t = 0; i < TRICAL_NORMAL_P; i++) {
        for (int l = 0; l < TRICAL_LANES; l++) {
            const trical_real sum = ne->dr[i][l] + d[i][l] * r[l]; /* two multiply-adds, one load and store */
            ne->dr[i][l] = sum + e[i][l] * s[l];
        }
        TRICAL_UNROLL
        for (int j = i; j < TRICAL_NORMAL_P; j++, t++)
            for (int l = 0; l < TRICAL_LANES; l++) {
                const trical_real sum = ne->dd[t][l] + d[i][l] * d[j][l];
                ne->dd[t][l] = sum + e[i][l] * e[j][l];
            }
    }
}

/** The lanes added: A = sum d d^T (9x9, packed) and b = sum d r. */
void trical_normal_sum(const trical_normal *ne, trical_real A[TRICAL_NORMAL_TRI], trical_real b[TRICAL_NORMAL_P]);

/** Sum of the lanes of x. */
static inline trical_real trical_lanes_sum(const trical_real x[TRICAL_LANES]) {
    trical_real s = 0;
    for (int l = 0; l < TRICAL_LANES; l++) s += x[l];
    return s;
}

/* ------------------------------------------------------------- estimates */

typedef struct trical_estimate_s trical_estimate;

/**
 * The calibration in input units of the scaled estimate e, in canonical form:
 * n = H (y - c) / s - v = M (y - b), M = canonical(H / s), b = c + s H^-1 v.
 */
trical_status trical_problem_unscale(const trical_problem *p, const trical_estimate *e, trical_canonical canonical,
                                     trical_real M[3][3], trical_real b[3]);

/** A calibration on the scaled data: n_hat = H z - v (paper eq. 9). */
struct trical_estimate_s {
    trical_real H[3][3];
    trical_real v[3];
};

/** H = I, v = 0. */
void trical_estimate_identity(trical_estimate *e);

/**
 * The same calibration with a symmetric H (the gauge of `gn` and `ml`):
 * H = R P gives R^T n = P z - R^T v, so H <- P, v <- R^T v.
 */
trical_status trical_estimate_symmetrize(trical_estimate *e);

/** The algebraic ellipsoid fit (sec. III, refs [4], [9]): unconstrained in the model's
 *  parameters (9 for full; an axis-aligned ellipsoid for diagonal, a sphere for offset). */
trical_status trical_ellipsoid_fit(const trical_problem *p, trical_model model, trical_estimate *e);

/* ---------------------------------------------------------------- models */

/** q = [H11 H22 H33 H12 H13 H23 v1 v2 v3] (symmetric H) to an estimate and back. */
void trical_estimate_from_q(const trical_real q[TRICAL_NORMAL_P], trical_estimate *e);
void trical_estimate_to_q(const trical_estimate *e, trical_real q[TRICAL_NORMAL_P]);


/** The Cholesky factor P^T A P = R^T R of a model's normal equations (model.c). */
typedef struct {
    int m;                            /**< the model's parameters */
    const trical_real *R;             /**< R (m x m, packed), in the storage of the A factored */
    trical_real inv[TRICAL_NORMAL_P]; /**< 1 / R_jj */
} trical_model_factor;

/**
 * Factors P^T A P for the 9x9 symmetric A (packed), in place: A is destroyed, and holds R
 * for as long as f is used. TRICAL_ERROR_SINGULAR when P^T A P is not positive definite at
 * working precision.
 */
trical_status trical_model_factorize(trical_model model, trical_real A[TRICAL_NORMAL_TRI], trical_model_factor *f);

/** The step dq = P (P^T A P)^-1 P^T g of a factored model (g, dq in q's layout; dq may alias g). */
void trical_model_step(const trical_model_factor *f, trical_model model, const trical_real g[TRICAL_NORMAL_P],
                       trical_real dq[TRICAL_NORMAL_P]);

/** Column c (< f->m) of S = P R^-1, so that P (P^T A P)^-1 P^T = S S^T: with A = J^T J, the
 *  covariance of q per unit residual variance is the sum of s s^T over the columns. */
void trical_model_root_column(const trical_model_factor *f, trical_model model, int c, trical_real s[TRICAL_NORMAL_P]);

/** Factor and step: dq = P (P^T A P)^-1 P^T g (A destroyed). */
trical_status trical_model_solve(trical_model model, trical_real A[TRICAL_NORMAL_TRI], const trical_real g[TRICAL_NORMAL_P],
                                 trical_real dq[TRICAL_NORMAL_P]);

/** |P^T g|^2: the squared length of a gradient g (q's layout) within the model. */
trical_real trical_model_gradient2(trical_model model, const trical_real g[TRICAL_NORMAL_P]);

/** Projects q onto the model's subspace (off-diagonals 0; for offset, the diagonal's mean). */
void trical_model_project(trical_model model, trical_real q[TRICAL_NORMAL_P]);

/** e in the symmetric gauge and the model's subspace, with the centre H^-1 v kept. */
trical_status trical_model_estimate(trical_model model, trical_estimate *e);

/** Projects the gradient of a row-major 3x3 matrix (paper, quartic) onto the model's subspace. */
void trical_model_project_gradient(trical_model model, trical_real g[9]);

/* ----------------------------------------------------- judging (verdict) */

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

/** The cell (0 .. TRICAL_COVERAGE_CELLS - 1) of the equal-area partition holding the unit vector u. */
int trical_coverage_cell(const trical_real u[3]);

/** The centre of a cell, a unit vector. */
void trical_coverage_center(int cell, trical_real c[3]);

/** One pass with the final calibration n = M (y - b): cells, gap, flatness, residual moments. */
void trical_coverage_measure(const trical_real *samples, size_t n, const trical_real M[3][3],
                             const trical_real b[3], trical_coverage *c);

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
 * Standard errors of M and b (input units) of the symmetric scaled estimate e (uncertainty.c),
 * from gn's normal equations JtJ (packed; destroyed) and cost F at e.
 */
trical_status trical_uncertainty(const trical_problem *p, const trical_estimate *e, trical_model model,
                                 trical_canonical canonical, trical_real JtJ[TRICAL_NORMAL_TRI], trical_real F,
                                 trical_real se_matrix[3][3], trical_real se_offset[3]);

/** F = sum (|H z_k - v| - 1)^2 of the scaled estimate e: gn's cost, for any estimate (problem.c). */
trical_real trical_magnitude_cost(const trical_problem *p, const trical_estimate *e);

/**
 * Readings piled up at an axis' extreme value (clipping.c; one pass, with p's ranges); 0 when none
 * pile up. rail[i][0] (rail[i][1]) is set to the readings of axis i's minimum (maximum) when it is
 * such a pile, else 0.
 */
size_t trical_clipping_rails(const trical_problem *p, size_t rail[3][2]);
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
 * saves a pass.
 */
void trical_consistency_measure(const trical_problem *p, const trical_estimate *e, const trical_settings *s,
                                int at_minimum, trical_result *r, trical_parts *parts);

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

/** The collapse test (the degenerate minimum), two-sided: 1 when the smallest singular value of H
 *  shrank below collapse_ratio times its value at the start (singular_ratio), or the largest grew
 *  beyond 1 / collapse_ratio times its value there (growth_ratio). */
int trical_collapse_test(const trical_settings *s, trical_real singular_ratio, trical_real growth_ratio);

/** trical_collapse_test() on r's singular_ratio and growth_ratio. */
int trical_collapsed(const trical_settings *s, const trical_result *r);

/** Sets r->reasons, r->refusing and r->verdict from r's measurements and s's thresholds (verdict.c);
 *  (M, b) the calibration r's directions were measured with (the start's, for a collapsed fit). */
void trical_verdict_judge(const trical_settings *s, const trical_problem *p, const trical_real M[3][3],
                          const trical_real b[3], trical_result *r);

/** 1 when a stop reason is convergence: a tolerance stopped the solver (not the cap, not a stall). */
static inline int trical_stop_converged(trical_stop_reason reason) {
    return reason != TRICAL_STOP_MAX_ITERATIONS && reason != TRICAL_STOP_STALLED && reason != TRICAL_STOP_CANCELLED;
}

/** The per-iteration hook of every iterative solver (settings progress, trical.h): 1 when the
 *  caller cancels. A solver's loop calls it first thing in an iteration and, on 1, stops with
 *  stop reason TRICAL_STOP_CANCELLED (calibrate.c turns that into TRICAL_ERROR_CANCELLED). */
static inline int trical_cancelled(const trical_settings *s, int iteration) {
    return s->progress != NULL && s->progress(s->progress_context, iteration, s->max_iterations) != 0;
}

/** Most readings trical_workspace_size() sizes a workspace for: every solver's workspace is at
 *  most 16 n + 64 reals (paper and quartic 12 n + 48, ml 6 n), which then fits in a size_t. */
#define TRICAL_WORKSPACE_MAX_READINGS ((SIZE_MAX / sizeof(trical_real) - 64) / 16)

/* --------------------------------------------------------------- solvers */

/** What an iterative solver reports besides its estimate. */
typedef struct {
    int iterations;
    int converged;
    trical_stop_reason stop_reason;
    trical_real final_cost;
    /* gn's normal equations J^T J and F at its solution (has_normal 1), so that the uncertainty
     * does not repeat the pass; 0 from every other solver (ml resets what its gn phase left). */
    int has_normal;
    trical_real normal_cost;
    trical_real normal[TRICAL_NORMAL_TRI]; /* packed */
} trical_solver_report;

/**
 * One solver: improves *estimate in place (it holds the initial estimate on
 * entry). work has at least workspace_size(n) bytes, aligned for trical_real.
 */
typedef struct {
    trical_method method;
    const char *name;
    size_t (*workspace_size)(size_t n);
    trical_status (*solve)(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                           void *work, size_t work_bytes, trical_trace *trace, trical_solver_report *report);
} trical_solver;

/**
 * d(a^T S b)/dS for a symmetric S in the gauge of `gn` and `ml`, parameters
 * [S11 S22 S33 S12 S13 S23]: a_i b_i on the diagonal, a_i b_j + a_j b_i off it.
 */
static inline void trical_sym_gradient(const trical_real a[3], const trical_real b[3], trical_real out[6]) {
    out[0] = a[0] * b[0];
    out[1] = a[1] * b[1];
    out[2] = a[2] * b[2];
    out[3] = a[0] * b[1] + a[1] * b[0];
    out[4] = a[0] * b[2] + a[2] * b[0];
    out[5] = a[1] * b[2] + a[2] * b[1];
}

/** Append one entry (cost, and other for cost_other) to an optional trace; no-op when full or NULL. */
static inline void trical_trace_push(trical_trace *trace, trical_real cost, trical_real other) {
    if (!trace || trace->length >= trace->capacity) return;
    if (trace->cost) trace->cost[trace->length] = cost;
    if (trace->cost_other) trace->cost_other[trace->length] = other;
    trace->length++;
}

/** TRICAL_OK when every setting is in its range and meets its rule (settings.c), else
 *  TRICAL_ERROR_INVALID_SETTINGS. */
trical_status trical_settings_check(const trical_settings *s);

/** The solver of a method, or NULL. */
const trical_solver *trical_solver_find(trical_method method);

extern const trical_solver trical_solver_paper;
extern const trical_solver trical_solver_quartic;
extern const trical_solver trical_solver_ellipsoid;
extern const trical_solver trical_solver_gn;
extern const trical_solver trical_solver_ml;

/* ---------------------------------------------------------------- weights */

/**
 * The robust start (weights.c): from the initial estimate e (on every reading), concentration
 * steps of the model's ellipsoid fit (magnetometer) or of gn (accelerometer) on the half of
 * the readings (rails excluded) with the smallest |residual| at the previous step.
 * *p is calibrate.c's problem (its weights off on entry, reset per model tried); its weights
 * are off on return.
 */
void trical_weights_start(trical_problem *p, const trical_settings *s, trical_estimate *e);

/**
 * Iteratively reweighted least squares with the solver on *p (weights.c): weights at e,
 * solve, until the estimate moves by less than a hundredth of its noise. On return p's
 * weights are those at the solution (p->kept set). Report as the solver's (iterations summed).
 */
trical_status trical_weights_solve(trical_problem *p, const trical_settings *s, const trical_solver *solver,
                                   trical_estimate *e, void *work, size_t work_bytes, trical_trace *trace,
                                   trical_solver_report *report);

/* ------------------------------------------ residuals of gn and ml (tests) */

/** gn's pass: F(q) = sum (|H z - v| - 1)^2, and into ne the lanes of its normal equations
 *  J^T J, J^T r at q (trical_normal_sum adds them). */
trical_real trical_gn_pass(const trical_problem *p, const trical_real q[TRICAL_NORMAL_P], trical_normal *ne);

/** gn's cost F at e, returned, and J^T J (packed) there: the pass and the lanes added. */
trical_real trical_gn_normal(const trical_problem *p, const trical_estimate *e, trical_real JtJ[TRICAL_NORMAL_TRI]);

/**
 * gn's residual for one scaled reading z, q = [H11 H22 H33 H12 H13 H23 v1 v2 v3]
 * (symmetric H): returns r = |H z - v| - 1 and, when dr_dq is not NULL, its 9
 * derivatives (zeros where H z - v = 0). The code gn's normal equations use.
 */
trical_real trical_gn_residual(const trical_real q[9], const trical_real z[3], trical_real dr_dq[9]);

/** ml's move on the sphere: out = normalize(n + d[0] e1 + d[1] e2), [e1 e2] its tangent basis at the unit n. */
void trical_ml_retract(const trical_real n[3], const trical_real d[2], trical_real out[3]);

/**
 * ml's residual for one scaled reading z at the unit direction n,
 * q = [T11 T22 T33 T12 T13 T23 h1 h2 h3] (symmetric T): r = z - T n - h, its
 * Jacobian Jq = dr/dq and Jd = dr/dd at d = 0 for the direction moved by
 * trical_ml_retract(n, d). The code ml's passes use.
 */
void trical_ml_residual_jacobian(const trical_real q[9], const trical_real z[3], const trical_real n[3],
                                 trical_real r[3], trical_real Jq[3][9], trical_real Jd[3][2]);

/* ------------------------------------------------- penalty functions (7, 11) */

/**
 * x layout for both penalty functions: 9 matrix entries (row-major), 3 vector
 * entries, then n_1..n_N (3 each). For J (eq. 11) the matrix is H and the
 * vector v; for J0 (eq. 7) they are T and h.
 */
#define TRICAL_X_SIZE(n) (12 + 3 * (n))

/**
 * A penalty function of x = [params (12), n_1..n_N] with the params and the
 * directions passed apart, so that the other formulation can be evaluated at
 * the same n_k. grad (if not NULL) receives the TRICAL_X_SIZE(n) derivatives.
 */
typedef trical_real (*trical_cost_fn)(const trical_problem *p, trical_real lambda, const trical_real params[12],
                                       const trical_real *n_dirs, trical_real *grad);

/** J of eq. 11, params = [vec(H) row-major, v]; gradient with NOTES.md errata 1 and 3. */
trical_real trical_cost_j(const trical_problem *p, trical_real lambda, const trical_real params[12],
                          const trical_real *n_dirs, trical_real *grad);

/** J0 of eq. 7, params = [vec(T) row-major, h]; gradient with NOTES.md erratum 2. */
trical_real trical_cost_j0(const trical_problem *p, trical_real lambda, const trical_real params[12],
                           const trical_real *n_dirs, trical_real *grad);

/**
 * (H, v) <-> (T, h): out matrix = in matrix^-1, out vector = in matrix^-1 in vector.
 * The same map takes eq. 9's parameters to eq. 5's and back.
 */
trical_status trical_params_invert(const trical_real in[12], trical_real out[12]);

/** Reals of work memory trical_descent() needs. */
#define TRICAL_DESCENT_WORK(n) (3 * TRICAL_X_SIZE(n))

/**
 * Gradient descent with backtracking (Armijo) line search: Algorithm 1 with
 * NOTES.md errata 4 and 5, on cost over x (TRICAL_X_SIZE(n) entries, updated
 * in place). Each line search starts from min(t0, t_last / beta). When other
 * is not NULL, it is evaluated at every iterate (after trical_params_invert)
 * into trace->cost_other. work holds TRICAL_DESCENT_WORK(n) reals.
 */
void trical_descent(const trical_problem *p, const trical_settings *s, trical_cost_fn cost, trical_cost_fn other,
                    trical_real *x, trical_real *work, trical_trace *trace, trical_solver_report *report);

/* ---------------------------------------------------------- linear algebra */

void trical_mat3_identity(trical_real a[3][3]);
void trical_mat3_mul(const trical_real a[3][3], const trical_real b[3][3], trical_real out[3][3]);
/** out = a x (out may alias x). Inline: the passes over the readings call it per reading. */
static inline void trical_mat3_vec(const trical_real a[3][3], const trical_real x[3], trical_real out[3]) {
    trical_real t0 = a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2];
    trical_real t1 = a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2];
    trical_real t2 = a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2];
    out[0] = t0;
    out[1] = t1;
    out[2] = t2;
}
void trical_mat3_transpose(const trical_real a[3][3], trical_real out[3][3]);
trical_real trical_mat3_det(const trical_real a[3][3]);
/** Inverse; returns TRICAL_ERROR_SINGULAR when |det| is negligible against the entries. */
trical_status trical_mat3_inverse(const trical_real a[3][3], trical_real out[3][3]);
/** Eigen-decomposition of a symmetric matrix (cyclic Jacobi): a = V diag(w) V^T, w ascending, V columns. */
void trical_sym3_eigen(const trical_real a[3][3], trical_real w[3], trical_real V[3][3]);
/** Singular values of a, ascending. */
void trical_mat3_singular_values(const trical_real a[3][3], trical_real s[3]);
/** 1 when a is exactly symmetric and positive definite at working precision (its own polar factor). */
int trical_mat3_is_spd(const trical_real a[3][3]);
/** Symmetric positive definite polar factor P = sqrt(a^T a), so that a = R P. */
void trical_mat3_polar(const trical_real a[3][3], trical_real P[3][3]);
/** Upper-triangular R with positive diagonal, R = Q^T a (Householder-free Gram-Schmidt on a's columns). */
void trical_mat3_upper(const trical_real a[3][3], trical_real R[3][3]);
/** Symmetric square root of a symmetric positive definite matrix; TRICAL_ERROR_NOT_ELLIPSOID if not PD. */
trical_status trical_sym3_sqrt(const trical_real a[3][3], trical_real out[3][3]);

/* Symmetric matrices are stored as their upper triangle, row by row ("packed"): m (m + 1) / 2
 * reals, entry (i, j), i <= j, at trical_tri(m, i, j). Normal equations keep half the memory. */
#define TRICAL_CHOLESKY_MAX 12 /* the largest m the Cholesky functions take */
#if defined(__GNUC__)
__attribute__((always_inline)) /* an index: inlined even at -Os, where a call per entry costs more */
#endif
static inline int trical_tri(int m, int i, int j) { return i * m - i * (i - 1) / 2 + (j - i); }

/**
 * Cholesky factor A = R^T R of the m x m symmetric positive definite A (packed, m <= 12),
 * in place: A receives the upper-triangular R, inv[j] = 1 / R_jj. TRICAL_ERROR_SINGULAR when
 * A is not positive definite at working precision (a pivot below 16 eps of the largest diagonal).
 */
trical_status trical_cholesky_factor(trical_real *A, int m, trical_real inv[]);

/** x = (R^T R)^-1 b for the factor of trical_cholesky_factor(); x may alias b. */
void trical_cholesky_apply(const trical_real *R, const trical_real inv[], int m, const trical_real *b,
                           trical_real *x);

/** x = R^-1 y (back substitution) for the factor of trical_cholesky_factor(); x may alias y. */
void trical_cholesky_upper_solve(const trical_real *R, const trical_real inv[], int m, const trical_real *y,
                                 trical_real *x);

/** Factor and apply: solves A x = b (A packed, destroyed: it receives R). x may alias b. */
trical_status trical_cholesky_solve(trical_real *A, int m, const trical_real *b, trical_real *x);

/** x^T A x of the packed symmetric m x m A. */
trical_real trical_tri_quadratic(const trical_real *A, int m, const trical_real *x);

/** 1 when every entry of the n-vector is finite. */
int trical_all_finite(const trical_real *x, size_t n);

#endif /* TRICAL_INTERNAL_H */
