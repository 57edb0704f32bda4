/**
 * @file problem.h
 * @brief The scaled problem (readings and their map to unit scale, robust weights), the blocks of a pass
 *        over it, and the estimate on the scaled data.
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_PROBLEM_H
#define TRICAL_PROBLEM_H

#include "config.h"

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
 * (a plane, a line, one point): lo, hi, step and raw_magnitude_rms are then set all the same (the
 * yaw model, yaw.c, whose ring of readings is such a plane, uses them).
 */
trical_status trical_problem_init(trical_problem *p, const trical_real *samples, size_t n);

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

/** F = sum (|H z_k - v| - 1)^2 of the scaled estimate e: gn's cost, for any estimate (problem.c). */
trical_real trical_magnitude_cost(const trical_problem *p, const trical_estimate *e);

#endif /* TRICAL_PROBLEM_H */
