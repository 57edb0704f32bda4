/**
 * @file consistency.c
 * @brief Does one calibration explain the whole log (DESIGN.md, reason `inconsistent`), and how
 *        correlated in time its residuals are (the standard errors' effective number of readings).
 *
 * A log of one sensor state is explained by one calibration everywhere in it. A hard-iron step (a
 * motor switched on), an offset drifting with temperature, a gain step, a ferrous object near the
 * sensor for a while, or two boards' logs in one file are not: each part of the log wants a
 * calibration of its own. The readings, in time order, are cut into S equal parts (settings
 * consistency_parts, fewer when a part would hold fewer than TRICAL_CONSISTENCY_PER_PART readings a
 * parameter of the correction). With the final calibration in the symmetric gauge,
 * u_k = H z_k - v (= M (y_k - b) of the symmetric form) and r_k = |u_k| - 1. A part's own calibration
 * differs from the whole log's by a small correction of the calibrated output,
 *
 *     u' = (I + diag(d)) u - c,      x = [d, c]    (d: a gain per calibrated axis; c: an offset, in
 *                                                   units of the field; the offset model: one gain),
 *
 * the changes a sensor's state makes. To first order r' = r + a_k . x with
 * a_k = [n_1 u_1, n_2 u_2, n_3 u_3, -n] (n = u / |u|). The whole log's own least-squares correction
 * x_0 = -(A + lambda I)^-1 g (A = sum a a^T, g = sum a r) is 0 where the solver converged; a part's
 * is x_0 + d_s, d_s = -(A_s + lambda_s I)^-1 g_s with the part's sums about x_0 (residuals
 * r + a . x_0), and it lowers the part's sum of squared residuals by Q_s = -g_s^T d_s (a solver
 * that stopped short of the minimum does not make every part disagree). The ridge
 * lambda_s = TRICAL_CONSISTENCY_RIDGE n_s leaves out what a part does not determine: where its
 * readings all point one way (a device at rest), a gain and an offset along that way trade against
 * each other through the readings' noise, and an unridged fit would explain that noise.
 *
 * Under one sensor state with white noise of variance sigma^2, Q_s / sigma^2 is about chi^2 with m
 * degrees of freedom (m the correction's parameters; fewer where the ridge shrinks); noise correlated
 * in time (lag-1 autocorrelation rho) inflates it by f = (1 + rho) / (1 - rho). A part disagrees when
 * Q_s / (sigma^2 f) exceeds the chi^2_m quantile at 1 - 1e-3 / S (Bonferroni over the parts), with
 * sigma^2 and rho those of the median part, measured on its residuals after its own correction (so
 * that the disagreement itself does not count as correlated noise, and a part that holds a change of
 * state, which no correction fits, does not pass its misfit off as noise; an estimate of rho below
 * 2.5 times white noise's 1 / sqrt(n) is taken as 0). Its size is sqrt(max(0, Q_s - m sigma^2 f) / n_s):
 * how much better (RMS of |calibrated| / field - 1) the part's own calibration fits it than the whole
 * log's, less what noise alone gives.
 *
 * A part is judged only where other parts visit most of the directions it visits (the coverage
 * cells, TRICAL_CONSISTENCY_OVERLAP of them): where it alone visits them, a misfit that depends on
 * the direction (a smaller model's, a nonlinearity) cannot be told from a change in time.
 *
 * Readings that repeat the reading before exactly (a logger faster than its sensor) count once, and
 * readings of zero robust weight (weights.c) not at all. Three passes over the readings: the count
 * and the log's sums (none at gn's minimum), the parts' sums (which also makes the coverage's sums,
 * coverage.c, when the caller asks: one pass and one cell lookup a reading for both), the residuals
 * after the parts' corrections. No memory per reading; the parts' corrections (S x 6 reals) are the
 * caller's (trical_parts).
 */
#include "config.h"
#include "linalg.h"
#include "problem.h"
#include "judge.h"

#include <stdint.h>
#include <string.h>

#define CONSISTENCY_M 6 /* gains and offsets (the offset model: 4) */
#define CONSISTENCY_TRI (CONSISTENCY_M * (CONSISTENCY_M + 1) / 2)

/* chi^2 quantiles at 1 - 1e-3 / S, S = 1 .. 8, for 4 and 6 degrees of freedom (scipy.stats.chi2.isf). */
static const trical_real chi2_4[TRICAL_CONSISTENCY_MAX_PARTS] = {
    (trical_real)18.467, (trical_real)19.997, (trical_real)20.888, (trical_real)21.517,
    (trical_real)22.005, (trical_real)22.402, (trical_real)22.738, (trical_real)23.028};
static const trical_real chi2_6[TRICAL_CONSISTENCY_MAX_PARTS] = {
    (trical_real)22.458, (trical_real)24.103, (trical_real)25.056, (trical_real)25.730,
    (trical_real)26.250, (trical_real)26.674, (trical_real)27.031, (trical_real)27.341};

/* Reading k's residual r = |H z - v| - 1, its derivatives a (m of them) for the correction x and, when
 * dir is not NULL, its calibrated direction u / |u|. Returns its weight (the robust weight: valid^2),
 * 0 for a reading of zero weight (r, a and dir set all the same), and -1 for one that says nothing
 * (an exact repeat of the reading before, or u = 0). Only readings of nonzero weight count. */
TRICAL_PASS_BODY trical_real consistency_reading(const trical_problem *p, const trical_estimate *e, int m, size_t k,
                                                trical_real *r, trical_real a[CONSISTENCY_M], trical_real dir[3]) {
    if (trical_problem_repeat(p, k)) return -1;
    trical_real z[3], u[3];
    trical_problem_scaled(p, k, z);
    const trical_real root = TRICAL_WEIGHTED(p) ? trical_weights_reading(p, p->samples + 3 * k, z) : 1;
    trical_mat3_vec(e->H, z, u);
    for (int i = 0; i < 3; i++) u[i] -= e->v[i];
    const trical_real norm = TRICAL_SQRT(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (!(norm > 0)) return -1;
    *r = norm - 1;
    const trical_real inv = 1 / norm;
    if (m == CONSISTENCY_M) {
        for (int i = 0; i < 3; i++) a[i] = u[i] * u[i] * inv; /* n_i u_i */
    } else {
        a[0] = norm; /* one gain: n . u */
    }
    for (int i = 0; i < 3; i++) a[m - 3 + i] = -u[i] * inv;
    if (dir)
        for (int i = 0; i < 3; i++) dir[i] = u[i] * inv;
    return root * root;
}

/* The least-squares correction x = -(A + lambda I)^-1 g of readings whose sums are A (packed, destroyed)
 * and g, lambda = TRICAL_CONSISTENCY_RIDGE times their weight: 0 where A is singular. */
static void correction(trical_real A[CONSISTENCY_TRI], const trical_real g[CONSISTENCY_M], int m, trical_real weight,
                       trical_real x[CONSISTENCY_M]) {
    const trical_real lambda = (trical_real)TRICAL_CONSISTENCY_RIDGE * weight;
    for (int i = 0; i < m; i++) A[trical_tri(m, i, i)] += lambda;
    if (trical_cholesky_solve(A, m, g, x) != TRICAL_OK) memset(x, 0, CONSISTENCY_M * sizeof *x);
    for (int i = 0; i < m; i++) x[i] = -x[i];
}

/* A += w a a^T (packed), g += w a r: a reading's part of a least-squares correction's sums. */
static inline void accumulate(trical_real A[CONSISTENCY_TRI], trical_real g[CONSISTENCY_M], const trical_real a[CONSISTENCY_M],
                              trical_real w, trical_real r, int m) {
    TRICAL_UNROLL
    for (int i = 0, t = 0; i < m; i++) {
        const trical_real wa = w * a[i];
        g[i] += wa * r;
        TRICAL_UNROLL
        for (int c = i; c < m; c++, t++) A[t] += wa * a[c];
    }
}

/* 1 when at least TRICAL_CONSISTENCY_OVERLAP of the cells part's directions hit are hit by other
 * parts too: a part that alone visits its directions (one turn of a yaw-only log, each part an arc)
 * differs from the others by direction as much as by time, and a misfit that depends on the
 * direction (a smaller model's, a nonlinearity) would pass for a change of state. visits[j]: bit q
 * set when part q's directions hit cell j. */
int trical_parts_revisited(const uint8_t visits[TRICAL_COVERAGE_CELLS], int part) {
    int own = 0, shared = 0;
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++) {
        if (!(visits[j] >> part & 1)) continue;
        own++;
        shared += visits[j] != (uint8_t)(1u << part);
    }
    return own > 0 && (trical_real)shared >= (trical_real)TRICAL_CONSISTENCY_OVERLAP * (trical_real)own;
}

trical_real trical_median(trical_real *x, int n) {
    for (int i = 1; i < n; i++)
        for (int k = i; k > 0 && x[k - 1] > x[k]; k--) {
            const trical_real t = x[k];
            x[k] = x[k - 1];
            x[k - 1] = t;
        }
    return n % 2 ? x[n / 2] : (x[n / 2 - 1] + x[n / 2]) / 2;
}

/* The worst part's own offset against the log's, in input units (u' = u - c moves b by s H^-1 c), and
 * its gains 1 + d against the log's (d = x - x0). Out of line: its matrices are on the stack only
 * while it runs. */
static TRICAL_NOINLINE void part_change(const trical_problem *p, const trical_estimate *e,
                                        const trical_real x[CONSISTENCY_M], const trical_real x0[CONSISTENCY_M], int m,
                                        trical_result *r) {
    trical_real d[CONSISTENCY_M];
    for (int i = 0; i < m; i++) d[i] = x[i] - x0[i];
    trical_real Hinv[3][3], c[3] = {d[m - 3], d[m - 2], d[m - 1]};
    if (trical_mat3_inverse(e->H, Hinv) == TRICAL_OK) {
        trical_mat3_vec(Hinv, c, r->consistency.offset);
        for (int i = 0; i < 3; i++) r->consistency.offset[i] *= p->scale;
    }
    for (int i = 0; i < 3; i++) r->consistency.gain[i] = m == CONSISTENCY_M ? d[i] : d[0];
}

trical_real trical_parts_residual(const trical_problem *p, const trical_estimate *e, const trical_parts *parts,
                                  size_t k, trical_parts_cursor *at, trical_real *residual, trical_real direction[3]) {
    trical_real a[CONSISTENCY_M], res;
    const trical_real w = consistency_reading(p, e, parts->m, k, &res, a, direction);
    if (w < 0) return w;
    const trical_real *x = parts->x[at->part]; /* a reading of zero weight: the part of the next that counts */
    for (int i = 0; i < parts->m; i++) res += a[i] * x[i];
    *residual = res;
    if (w > 0 && ++at->counted == parts->end[at->part] && at->part + 1 < parts->parts) at->part++;
    return w;
}

int trical_consistency_measure(const trical_problem *p, const trical_estimate *e, const trical_settings *s,
                               int at_minimum, trical_result *r, trical_parts *out, trical_coverage_sums *coverage) {
    const int m = TRICAL_MODEL_HELD(p->model) == TRICAL_MODEL_OFFSET ? 4 : CONSISTENCY_M;
    trical_real a[CONSISTENCY_M], res;
    out->parts = 1; /* until the parts' corrections are known: none */
    out->m = m;
    out->end[0] = (size_t)-1;
    memset(out->x, 0, sizeof out->x);
    r->consistency.misfit = 0;
    r->consistency.part = 0;
    r->consistency.parts = 0;
    memset(r->consistency.offset, 0, sizeof r->consistency.offset);
    memset(r->consistency.gain, 0, sizeof r->consistency.gain);
    r->uncertainty.autocorrelation = 0;

    /* Pass 1: the readings that count, and the whole log's own correction x_0. At the minimum of
     * sum r^2 (gn converged, every reading weighing 1) x_0 is 0 and the count is the readings that
     * are no repeat: no pass. Elsewhere (ml's minimum is another cost's, a descent stopped short of
     * it, robust weights) the parts are judged against the log's best fit, not against a point the
     * solver stopped at. */
    size_t count = p->unique;
    trical_real A[CONSISTENCY_TRI], g[CONSISTENCY_M], wsum = 0, x0[CONSISTENCY_M];
    memset(x0, 0, sizeof x0);
    if (!at_minimum) {
        count = 0;
        memset(A, 0, sizeof A);
        memset(g, 0, sizeof g);
        for (size_t k = 0; k < p->n; k++) {
            const trical_real w = consistency_reading(p, e, m, k, &res, a, NULL);
            if (!(w > 0)) continue;
            count++;
            wsum += w;
            accumulate(A, g, a, w, res, m);
        }
        if (count >= 3) correction(A, g, m, wsum, x0);
    }
    r->uncertainty.unique_samples = count;
    int parts = s->judgment.consistency_parts;
    const size_t per_part = (size_t)TRICAL_CONSISTENCY_PER_PART * (size_t)m;
    if ((size_t)parts > count / per_part) parts = (int)(count / per_part);
    if (count < 3) return 0;
    const int checked = parts >= 2;
    if (!checked) parts = 1; /* the autocorrelation alone, about the log's own correction */
    for (int part = 0; part < parts; part++) out->end[part] = (size_t)(part + 1) * count / (size_t)parts;
    if (!checked) coverage = NULL; /* no pass 2: the coverage's own pass costs less than this one */

    /* Pass 2: each part's sums about x_0, and at its end its own correction x_s = x_0 + d_s; with
     * coverage, also every reading's direction and residual into the coverage sums (the same pass:
     * each reading's cell found once, for the coverage and for its part). */
    trical_real (*x)[CONSISTENCY_M] = out->x, Q[TRICAL_CONSISTENCY_MAX_PARTS];
    trical_real noise[TRICAL_CONSISTENCY_MAX_PARTS]; /* each part's residual variance after its correction */
    uint8_t visits[TRICAL_COVERAGE_CELLS]; /* bit q of cell j: part q's directions hit it (8 parts at most) */
    memset(visits, 0, sizeof visits);
    memcpy(x[0], x0, sizeof x0);
    {
        size_t in_part = 0;
        int part = 0;
        trical_real ssr = 0;
        memset(A, 0, sizeof A);
        memset(g, 0, sizeof g);
        wsum = 0;
        for (size_t k = 0; k < p->n && checked; k++) {
            trical_real dir[3];
            int cell = coverage ? trical_coverage_reading(coverage, p->samples + 3 * k) : -1;
            const trical_real w = consistency_reading(p, e, m, k, &res, a, dir);
            if (!(w > 0)) continue;
            if (cell < 0) cell = trical_coverage_cell(dir); /* no coverage sums (or, to rounding, no direction there) */
            visits[cell] |= (uint8_t)(1u << part);
            for (int i = 0; i < m; i++) res += a[i] * x0[i]; /* after the log's own correction */
            ssr += w * res * res;
            accumulate(A, g, a, w, res, m);
            wsum += w;
            if (++in_part < out->end[part] - (part > 0 ? out->end[part - 1] : 0)) continue;
            /* The part ends: d_s = -(A + lambda I)^-1 g, Q_s = -g^T d_s. */
            trical_real d[CONSISTENCY_M];
            correction(A, g, m, wsum, d);
            Q[part] = 0;
            for (int i = 0; i < m; i++) {
                Q[part] -= g[i] * d[i];
                x[part][i] = x0[i] + d[i];
            }
            noise[part] = (ssr - Q[part] > 0 ? ssr - Q[part] : 0) /
                          (trical_real)(in_part > (size_t)m ? in_part - (size_t)m : 1);
            memset(A, 0, sizeof A);
            memset(g, 0, sizeof g);
            wsum = ssr = 0;
            in_part = 0;
            part++;
        }
    }
    out->parts = parts;
    /* The noise is the median part's (a part that holds a change of state, and so still misfits
     * after its correction, would otherwise pass its misfit off as correlated noise and hide every
     * disagreement). Residuals below sqrt(eps) are rounding (weights.c's floor): noise-free readings
     * agree. */
    trical_real sigma2 = checked ? trical_median(noise, parts) : 0;
    sigma2 = sigma2 > TRICAL_EPS ? sigma2 : TRICAL_EPS;

    /* Pass 3: each part's lag-1 autocorrelation of the residuals after its own correction,
     * lag_s = sum resid_k resid_(k-1) / sum resid_k^2 over the part's readings (the parts come in
     * order: each part's sum of squares is finished where the next begins). */
    trical_real *lag = noise, sq = 0, prev = 0; /* noise's storage: free once sigma2 is known */
    memset(lag, 0, (size_t)parts * sizeof *lag);
    trical_parts_cursor at = {0, 0};
    int sq_part = 0; /* the part whose readings sq sums */
    for (size_t k = 0; k < p->n; k++) {
        trical_real resid;
        const int part = at.part, first = at.counted == (part > 0 ? out->end[part - 1] : 0);
        if (!(trical_parts_residual(p, e, out, k, &at, &resid, NULL) > 0)) continue;
        if (part != sq_part) {
            lag[sq_part] = sq > 0 ? lag[sq_part] / sq : 0;
            sq = 0;
            sq_part = part;
        }
        if (!first) lag[part] += resid * prev; /* pairs within a part */
        sq += resid * resid;
        prev = resid;
    }
    lag[sq_part] = sq > 0 ? lag[sq_part] / sq : 0;
    /* White noise gives rho about 0 +- 1 / sqrt(count): an estimate below 2.5 times that is taken as
     * 0 (a few dozen readings in random order would otherwise widen their errors by chance). */
    trical_real rho = trical_median(lag, parts);
    rho = rho > (trical_real)2.5 / TRICAL_SQRT((trical_real)count) ? rho : 0;
    rho = rho < (trical_real)TRICAL_CONSISTENCY_RHO_MAX ? rho : (trical_real)TRICAL_CONSISTENCY_RHO_MAX;
    r->uncertainty.autocorrelation = rho;
    if (!checked) return 0;
    r->consistency.parts = parts;

    const trical_real inflation = (1 + rho) / (1 - rho);
    const trical_real critical = (m == CONSISTENCY_M ? chi2_6 : chi2_4)[parts - 1];
    trical_real worst = 0;
    int worst_part = -1;
    for (int part = 0; part < parts; part++) {
        const trical_real floor = sigma2 * inflation;
        if (!(Q[part] > critical * floor)) continue; /* within what noise gives */
        if (!trical_parts_revisited(visits, part)) continue; /* time and direction cannot be told apart */
        const trical_real excess = Q[part] - (trical_real)m * floor;
        const size_t part_n = out->end[part] - (part > 0 ? out->end[part - 1] : 0); /* the part's readings */
        const trical_real size = TRICAL_SQRT((excess > 0 ? excess : 0) / (trical_real)part_n);
        if (size > worst) {
            worst = size;
            worst_part = part;
        }
    }
    if (worst_part < 0) return coverage != NULL;
    r->consistency.misfit = worst;
    r->consistency.part = worst_part;
    part_change(p, e, x[worst_part], x0, m, r);
    return coverage != NULL;
}
