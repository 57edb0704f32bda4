/**
 * @file problem.c
 * @brief Scaling the readings to unit field magnitude (NOTES.md, "Scale"):
 *        a rough offset and a scale, so that lambda and the step sizes of the
 *        solvers mean the same whatever the input units. Three passes over the
 *        readings (the largest coordinate, the sums, the central sums) give the scaling,
 *        the planarity check and the "before" metric.
 */
#include "config.h"
#include "linalg.h"
#include "normal.h"
#include "problem.h"

#include <string.h>

/* Readings whose spread about their mean is flatter than this (smallest over largest
 * eigenvalue of the covariance) lie in a plane: a sphere fit is undetermined. */
#define TRICAL_PLANAR_RATIO ((trical_real)1e-3)

/* Sums in float keep their accuracy over millions of readings: the lanes' partial sums are
 * flushed into totals every TRICAL_FLUSH blocks (blocked summation: the error grows with
 * TRICAL_FLUSH + n / TRICAL_FLUSH instead of n), and the readings are shifted by the first one
 * (so that a raw ADC's offset many times the field does not eat the digits of the mean). */
#define TRICAL_FLUSH 512

static void flush(trical_real *acc, trical_real *total, int count) {
    for (int i = 0; i < count; i++) {
        total[i] += acc[i];
        acc[i] = 0;
    }
}

/* Each axis' range (p->lo, p->hi) and its step, the smallest nonzero change between consecutive
 * readings (p->step): clipping.c uses them. A quantised sensor changes by whole steps, and a log's
 * consecutive readings are close, so the smallest change is one step (a continuous value's is
 * tiny). And a power of 4 near the largest |coordinate|: the sums run on y / s, which a power of 4
 * makes exact (and sqrt exact), so that readings of 1e150 or 1e-150 neither overflow nor underflow
 * in the third moments. 0 for a non-finite reading. */
static trical_real axis_ranges(trical_problem *p, const trical_real *samples, size_t n) {
    trical_real step[3] = {(trical_real)INFINITY, (trical_real)INFINITY, (trical_real)INFINITY};
    for (int i = 0; i < 3; i++) p->lo[i] = p->hi[i] = samples[i];
    p->unique = 0;
    for (size_t k = 0; k < n; k++) {
        int changed = k == 0;
        TRICAL_UNROLL
        for (int i = 0; i < 3; i++) {
            const trical_real y = samples[3 * k + i];
            if (y != y) return 0; /* NaN */
            p->lo[i] = y < p->lo[i] ? y : p->lo[i];
            p->hi[i] = y > p->hi[i] ? y : p->hi[i];
            const trical_real d = k > 0 ? TRICAL_FABS(y - samples[3 * (k - 1) + i]) : 0;
            step[i] = d > 0 && d < step[i] ? d : step[i];
            changed |= d > 0;
        }
        p->unique += (size_t)changed;
    }
    trical_real m = 0;
    for (int i = 0; i < 3; i++) {
        p->step[i] = isfinite(step[i]) ? step[i] : 0;
        m = TRICAL_FABS(p->lo[i]) > m ? TRICAL_FABS(p->lo[i]) : m;
        m = TRICAL_FABS(p->hi[i]) > m ? TRICAL_FABS(p->hi[i]) : m;
    }
    if (!isfinite(m)) return 0;
    trical_real s = 1;
    if (m > 0) {
        while (s < m) s *= 4;
        while (s > 4 * m) s /= 4;
    }
    return s;
}

/* 1 when the largest |coordinate| m lies within 2^-TRICAL_RANGE_EXP .. 2^TRICAL_RANGE_EXP (trical.h). */
static int in_range(const trical_problem *p) {
    trical_real m = 0, lo = 1, hi = 1;
    for (int i = 0; i < 3; i++) {
        m = TRICAL_FABS(p->lo[i]) > m ? TRICAL_FABS(p->lo[i]) : m;
        m = TRICAL_FABS(p->hi[i]) > m ? TRICAL_FABS(p->hi[i]) : m;
    }
    for (int k = 0; k < TRICAL_RANGE_EXP; k++) {
        lo /= 2;
        hi *= 2;
    }
    return m >= lo && m <= hi;
}

/* First pass: sum d and sum |y| / s, d = (y - y0) / s (y0 the first reading; y / s = d + y0 / s,
 * to rounding: the "before" metric needs no more). */
TRICAL_PASS static void raw_sums(const trical_real *samples, size_t n, trical_real inv_s, trical_real sum[3],
                                 trical_real *norm) {
    enum { L = TRICAL_LANES };
    const trical_real y0[3] = {samples[0] * inv_s, samples[1] * inv_s, samples[2] * inv_s}; /* exact: a power of 4 */
    trical_real acc[4][L] = {{0}}, total[4][L] = {{0}};
    size_t blocks = 0;
    for (size_t k0 = 0; k0 < n; k0 += L) {
        trical_real d[3][L], valid[L];
        trical_block(samples, n, k0, samples, inv_s, d, valid);
        for (int l = 0; l < L; l++) {
            const trical_real y[3] = {d[0][l] + y0[0], d[1][l] + y0[1], d[2][l] + y0[2]}; /* y / s */
            TRICAL_UNROLL
            for (int i = 0; i < 3; i++) acc[i][l] += d[i][l];
            acc[3][l] += TRICAL_SQRT(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]) * valid[l];
        }
        if (++blocks % TRICAL_FLUSH == 0) flush(&acc[0][0], &total[0][0], 4 * L);
    }
    flush(&acc[0][0], &total[0][0], 4 * L);
    for (int i = 0; i < 3; i++) sum[i] = trical_lanes_sum(total[i]);
    *norm = trical_lanes_sum(total[3]);
}

/* Second pass, about the mean (the one-pass forms lose digits on raw counts): the scatter
 * C = sum d d^T, the third moments m3 = sum d |d|^2 (d = (y - mean) / s), and
 * sum (|y| / mean_norm - 1)^2 (mean_norm of |y| / s). */
TRICAL_PASS static void central_sums(const trical_real *samples, size_t n, const trical_real mean[3],
                                     trical_real inv_s, trical_real mean_norm, trical_real C[3][3],
                                     trical_real m3[3], trical_real *deviation2) {
    enum { L = TRICAL_LANES };
    const trical_real inv_mean_norm = 1 / mean_norm;
    const trical_real ms[3] = {mean[0] * inv_s, mean[1] * inv_s, mean[2] * inv_s}; /* exact: a power of 4 */
    trical_real acc[10][L] = {{0}}, total[10][L] = {{0}};
    size_t blocks = 0;
    for (size_t k0 = 0; k0 < n; k0 += L) {
        trical_real d[3][L], valid[L];
        trical_block(samples, n, k0, mean, inv_s, d, valid);
        for (int l = 0; l < L; l++) {
            const trical_real y[3] = {d[0][l] + ms[0], d[1][l] + ms[1], d[2][l] + ms[2]}; /* y / s */
            const trical_real d2 = d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l];
            const trical_real r = TRICAL_SQRT(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
            const trical_real e = (r * inv_mean_norm - 1) * valid[l];
            acc[0][l] += d[0][l] * d[0][l];
            acc[1][l] += d[1][l] * d[1][l];
            acc[2][l] += d[2][l] * d[2][l];
            acc[3][l] += d[0][l] * d[1][l];
            acc[4][l] += d[0][l] * d[2][l];
            acc[5][l] += d[1][l] * d[2][l];
            TRICAL_UNROLL
            for (int i = 0; i < 3; i++) acc[6 + i][l] += d[i][l] * d2;
            acc[9][l] += e * e;
        }
        if (++blocks % TRICAL_FLUSH == 0) flush(&acc[0][0], &total[0][0], 10 * L);
    }
    flush(&acc[0][0], &total[0][0], 10 * L);
    C[0][0] = trical_lanes_sum(total[0]);
    C[1][1] = trical_lanes_sum(total[1]);
    C[2][2] = trical_lanes_sum(total[2]);
    C[0][1] = C[1][0] = trical_lanes_sum(total[3]);
    C[0][2] = C[2][0] = trical_lanes_sum(total[4]);
    C[1][2] = C[2][1] = trical_lanes_sum(total[5]);
    for (int i = 0; i < 3; i++) m3[i] = trical_lanes_sum(total[6 + i]);
    *deviation2 = trical_lanes_sum(total[9]);
}

/* Readings holding more than this share of the scatter each are far from the rest. */
#define TRICAL_FAR_SHARE 10
/* Why the readings' scatter is flat or their sphere fit undetermined: TRICAL_ERROR_FAR_READINGS when
 * at most 1 % of them (and 3 at least) each hold more than 1 / TRICAL_FAR_SHARE of the scatter's trace
 * and together most of it (a spike of 1e6 among readings of 300, or a corrupted line of 1e300: the
 * rest then look like a point), TRICAL_ERROR_DEGENERATE_INPUT otherwise (the directions are flat).
 * One pass, on the failure path only. */
static trical_status degenerate_cause(const trical_real *samples, size_t n, const trical_real mean[3], trical_real inv_s,
                                      const trical_real C[3][3]) {
    const trical_real trace = C[0][0] + C[1][1] + C[2][2];
    if (!(trace > 0)) return TRICAL_ERROR_DEGENERATE_INPUT;
    size_t far = 0;
    trical_real held = 0;
    for (size_t k = 0; k < n; k++) {
        trical_real d2 = 0;
        for (int i = 0; i < 3; i++) {
            const trical_real d = (samples[3 * k + i] - mean[i]) * inv_s;
            d2 += d * d;
        }
        if (TRICAL_FAR_SHARE * d2 > trace) {
            far++;
            held += d2;
        }
    }
    const size_t few = n / 100 > 3 ? n / 100 : 3;
    return far > 0 && far <= few && 2 * held > trace ? TRICAL_ERROR_FAR_READINGS : TRICAL_ERROR_DEGENERATE_INPUT;
}

trical_status trical_problem_init(trical_problem *p, const trical_real *samples, size_t n) {
    p->samples = samples;
    p->n = n;
    p->robust_cut = 0; /* weights off (weights.c) */
    p->robust_trim = 0;
    memset(p->robust_H, 0, sizeof p->robust_H);
    memset(p->robust_v, 0, sizeof p->robust_v);
    memset(p->rail, 0, sizeof p->rail);
    p->kept = n;
    p->model = TRICAL_MODEL_FULL;
    const trical_real s = axis_ranges(p, samples, n);
    if (!(s > 0)) return TRICAL_ERROR_NONFINITE_INPUT;
    if (!in_range(p)) return TRICAL_ERROR_OUT_OF_RANGE; /* 1 / s or M would overflow, b or the sums lose digits */
    const trical_real inv_s = 1 / s, inv_n = 1 / (trical_real)n;
    trical_real sum[3], norm;
    raw_sums(samples, n, inv_s, sum, &norm);
    const trical_real mean[3] = {samples[0] + s * (sum[0] * inv_n), samples[1] + s * (sum[1] * inv_n),
                                 samples[2] + s * (sum[2] * inv_n)};
    const trical_real mean_norm = norm * inv_n; /* of |y| / s */

    trical_real C[3][3], m3[3], deviation2 = 0;
    central_sums(samples, n, mean, inv_s, mean_norm > 0 ? mean_norm : 1, C, m3, &deviation2);
    p->raw_magnitude_rms = mean_norm > 0 ? TRICAL_SQRT(deviation2 * inv_n) : 0;
    trical_real w[3], V[3][3];
    trical_sym3_eigen(C, w, V);
    if (!(w[0] > TRICAL_PLANAR_RATIO * w[2])) return degenerate_cause(samples, n, mean, inv_s, C);

    /* Sphere fit |d|^2 = 2 a.d + k in d = y - mean, linear in (a, k), for every sensor: raw ADC
     * accelerometers have offsets many times the field (NOTES.md, "Small-bias starts"), and the
     * fit makes every result translation invariant. About the mean sum d = 0, so its normal
     * equations split: C a = m3 / 2, and k = trace(C) / n. */
    trical_real A[6] = {C[0][0], C[0][1], C[0][2], C[1][1], C[1][2], C[2][2]}; /* packed (linalg) */
    const trical_real rhs[3] = {m3[0] / 2, m3[1] / 2, m3[2] / 2};
    trical_real a[3];
    if (trical_cholesky_solve(A, 3, rhs, a) != TRICAL_OK) return degenerate_cause(samples, n, mean, inv_s, C);
    const trical_real r2 = (C[0][0] + C[1][1] + C[2][2]) * inv_n + a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    if (!(r2 > 0)) return degenerate_cause(samples, n, mean, inv_s, C);
    for (int i = 0; i < 3; i++) p->center[i] = mean[i] + s * a[i];
    memcpy(p->mean, mean, sizeof p->mean);
    p->scale = s * TRICAL_SQRT(r2);
    if (!(p->scale > 0) || !isfinite(p->scale)) return TRICAL_ERROR_DEGENERATE_INPUT;
    p->inv_scale = 1 / p->scale;
    return TRICAL_OK;
}

TRICAL_PASS trical_real trical_magnitude_cost(const trical_problem *p, const trical_estimate *e) {
    enum { L = TRICAL_LANES };
    trical_real dev[L] = {0};
    for (size_t k0 = 0; k0 < p->n; k0 += L) {
        trical_real z[3][L], valid[L];
        trical_problem_block(p, k0, z, valid);
        for (int l = 0; l < L; l++) {
            const trical_real zl[3] = {z[0][l], z[1][l], z[2][l]};
            trical_real m[3];
            trical_mat3_vec(e->H, zl, m);
            for (int i = 0; i < 3; i++) m[i] -= e->v[i];
            const trical_real e_l = (TRICAL_SQRT(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) - 1) * valid[l];
            dev[l] += e_l * e_l;
        }
    }
    return trical_lanes_sum(dev);
}

void trical_estimate_identity(trical_estimate *e) {
    trical_mat3_identity(e->H);
    e->v[0] = e->v[1] = e->v[2] = 0;
}

trical_status trical_estimate_symmetrize(trical_estimate *e) {
    /* A symmetric positive definite H is its own polar factor, as the initial estimates are
     * (the identity, and the ellipsoid fit's (A / r)^(1/2)): nothing to do. */
    if (trical_mat3_is_spd(e->H)) return TRICAL_OK;
    trical_real P[3][3], Hinv[3][3], Rt[3][3];
    trical_status st = trical_mat3_inverse(e->H, Hinv);
    if (st != TRICAL_OK) return st;
    trical_mat3_polar(e->H, P);
    trical_mat3_mul(P, Hinv, Rt); /* H = R P, so R^T = P H^-1 */
    trical_mat3_vec(Rt, e->v, e->v);
    memcpy(e->H, P, sizeof P);
    return TRICAL_OK;
}

trical_status trical_problem_unscale(const trical_problem *p, const trical_estimate *e, trical_canonical canonical,
                                     trical_real M[3][3], trical_real b[3]) {
    trical_real Hinv[3][3], w[3];
    trical_status st = trical_mat3_inverse(e->H, Hinv);
    if (st != TRICAL_OK) return st;
    trical_mat3_vec(Hinv, e->v, w);
    /* Canonical form: the data cannot see a rotation R M (NOTES.md). It is taken on H (entries
     * near 1) and then scaled: on M itself, readings of 1e150 units make M^T M and det M underflow.
     * A symmetric positive definite H (gn's and ml's gauge) is its own polar factor. */
    trical_real C[3][3];
    if (TRICAL_WITH_UPPER_TRIANGULAR && canonical == TRICAL_CANONICAL_UPPER_TRIANGULAR)
        trical_mat3_upper(e->H, C);
    else if (trical_mat3_is_spd(e->H))
        memcpy(C, e->H, sizeof C);
    else
        trical_mat3_polar(e->H, C);
    for (int i = 0; i < 3; i++) {
        b[i] = p->center[i] + p->scale * w[i];
        for (int j = 0; j < 3; j++) M[i][j] = C[i][j] * p->inv_scale;
    }
    /* An ellipsoid far beyond the readings (wild readings near the range's edge): b overflows. */
    return trical_all_finite(&M[0][0], 9) && trical_all_finite(b, 3) ? TRICAL_OK : TRICAL_ERROR_NUMERICAL;
}
