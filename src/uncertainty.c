/**
 * @file uncertainty.c
 * @brief One standard error of every entry of M and b (DESIGN.md, "Judging a
 *        calibration"), from the Jacobian at the solution and the residual variance, and their
 *        summary (the effective number of readings, relative_se, reading_se).
 *
 * Whatever the solver, the estimate is judged on gn's residuals r_k = |H z_k - v| - 1
 * (eq. 10 with n_k eliminated; the radial part of eq. 6's residual), linearised at the
 * solution in the model's parameters q = P p (model.c):
 *
 *     Cov(q) = sigma^2 P (P^T J^T J P)^-1 P^T,   sigma^2 = F / (N - p),   F = sum r_k^2,
 *
 * on the scaled data, then carried to (M, b) in input units through the Jacobian G of
 * the map q -> (canonical M, b): se = sqrt(diag(G Cov(q) G^T)). With Cov(q) = sigma^2 S S^T
 * (S = P R^-1, P^T J^T J P = R^T R: one factorisation, model.c) only G's derivatives along S's
 * columns are needed, in closed form. For a step (dH, dv) of q (dH symmetric):
 *
 *     b = c + s H^-1 v              db = s H^-1 (dv - dH o),   o = H^-1 v
 *     M = H / s (symmetric)         dM = dH / s
 *     M = R / s (H = Q R, R upper)  dM = U R / s,  X = Q^T dH R^-1, U = X on the diagonal,
 *                                   X_ij + X_ji above it, 0 below (Q^T dQ is skew)
 *
 * (s the problem's scale, c its centre). Accumulated in the scaled problem's units (M s and
 * b / s are of order 1), so that float does not overflow on readings of 1e30.
 */
#include "config.h"
#include "linalg.h"
#include "normal.h"
#include "problem.h"
#include "model.h"
#include "judge.h"

#include <string.h>

/* dR = U R of H = Q R for the step dH (above; that is s dM), X = Q^T dH R^-1. Out of line: its
 * matrices are on the stack only for the upper-triangular form. */
static TRICAL_NOINLINE void upper_step(const trical_real Q[3][3], const trical_real R[3][3],
                                       const trical_real Rinv[3][3], const trical_real dH[3][3],
                                       trical_real dM[3][3]) {
    trical_real Qt[3][3], QtdH[3][3], X[3][3], U[3][3] = {{0}};
    trical_mat3_transpose(Q, Qt);
    trical_mat3_mul(Qt, dH, QtdH);
    trical_mat3_mul(QtdH, Rinv, X);
    for (int i = 0; i < 3; i++) {
        U[i][i] = X[i][i];
        for (int j = i + 1; j < 3; j++) U[i][j] = X[i][j] + X[j][i];
    }
    trical_mat3_mul(U, R, dM);
}

/* How much the standard errors widen for exact repeats and residuals correlated in time: the
 * effective number of readings. Exact repeats count once (trical_uncertainty took the residual
 * variance over kept - p degrees of freedom of repeated readings: unique - p of them carry it),
 * and residuals correlated in time (lag-1 autocorrelation rho, a filtered sensor) carry
 * (1 - rho) / (1 + rho) of a reading's information each (AR(1): the directions change slowly
 * along a log). Returns the factor (a ratio of standard errors); *n_eff the effective readings. */
static trical_real widening(const trical_problem *p, const trical_result *r, trical_real *n_eff) {
    const int params = trical_model_parameters(p->model);
    const size_t unique = r->uncertainty.unique_samples > (size_t)params ? r->uncertainty.unique_samples : (size_t)params + 1;
    const size_t kept = p->kept > (size_t)params ? p->kept : (size_t)params + 1;
    const trical_real rho = r->uncertainty.autocorrelation, inflation = (1 + rho) / (1 - rho);
    *n_eff = (trical_real)unique / inflation;
    return TRICAL_SQRT((trical_real)(kept - (size_t)params) / (trical_real)(unique - (size_t)params) * inflation);
}

/* The summary, after the standard errors (below): widened (widening), then relative_se and
 * reading_se. */
static void summary(const trical_problem *p, trical_result *r) {
    trical_real n_eff;
    const trical_real widen = widening(p, r, &n_eff);
    /* |se of M| / |M| from scale M and scale se: entries near 1 (M's own squares underflow for
     * readings of 1e154 units, and overflow below 1e-154). */
    trical_real m2 = 0, se2 = 0, b_se = 0;
    for (int i = 0; i < 3; i++) {
        r->uncertainty.offset[i] *= widen;
        for (int j = 0; j < 3; j++) {
            r->uncertainty.matrix[i][j] *= widen;
            const trical_real m = r->matrix[i][j] * p->scale, se = r->uncertainty.matrix[i][j] * p->scale;
            m2 += m * m;
            se2 += se * se;
        }
        b_se = r->uncertainty.offset[i] > b_se ? r->uncertainty.offset[i] : b_se;
    }
    const trical_real m_rel = TRICAL_SQRT(se2 / m2), b_rel = b_se / r->field_magnitude;
    r->uncertainty.relative_se = m_rel > b_rel ? m_rel : b_rel;
    r->uncertainty.reading_se = r->uncertainty.relative_se * TRICAL_SQRT(n_eff);
}

trical_status trical_uncertainty(const trical_problem *p, const trical_estimate *e, const trical_settings *settings,
                                 trical_real JtJ[TRICAL_NORMAL_TRI], trical_real F, trical_result *r) {
    enum { P = TRICAL_NORMAL_P };
    const trical_canonical canonical = settings->canonical;
    memset(&r->heading, 0, sizeof r->heading); /* no estimate (TRICAL_DIP_NONE) unless one is made below */
    const trical_model model = p->model;
    r->uncertainty.relative_se = r->uncertainty.reading_se = (trical_real)INFINITY;
    const int params = trical_model_parameters(model);
    /* Weighted (weights.c): F and J^T J carry the weights, and the kept readings are the data. */
    const size_t kept = p->kept > (size_t)params ? p->kept : (size_t)params + 1;
    const trical_real sigma2 = F / (trical_real)(kept - (size_t)params);
    trical_model_factor f;
    trical_status st = trical_model_factorize(model, JtJ, &f);
    if (st != TRICAL_OK) return st;

    /* The derivatives' constant parts (above): H^-1 and o; for the upper-triangular form Q, R, R^-1.
     * The symmetric form is H itself only where H is positive definite (else its polar factor:
     * not a calibration's, and no closed form here). */
    trical_real Hinv[3][3], o[3], Q[3][3], R[3][3], Rinv[3][3];
    st = trical_mat3_inverse(e->H, Hinv);
    if (st != TRICAL_OK) return st;
    trical_mat3_vec(Hinv, e->v, o);
    if (TRICAL_WITH_UPPER_TRIANGULAR && canonical == TRICAL_CANONICAL_UPPER_TRIANGULAR) {
        trical_mat3_upper(e->H, R);
        st = trical_mat3_inverse(R, Rinv);
        if (st != TRICAL_OK) return st;
        trical_mat3_mul(e->H, Rinv, Q);
    } else if (!trical_mat3_is_spd(e->H)) {
        return TRICAL_ERROR_NOT_ELLIPSOID;
    }
    trical_real se2[12] = {0}; /* M s, then b / s */
    for (int c = 0; c < f.m; c++) {
        trical_real s[P];
        trical_estimate d; /* the step along S's column c: dH, dv */
        trical_model_root_column(&f, model, c, s);
        trical_estimate_from_q(s, &d);
        trical_real dM[3][3], w[3], dHo[3];
        trical_mat3_vec(d.H, o, dHo);
        for (int i = 0; i < 3; i++) w[i] = d.v[i] - dHo[i];
        trical_mat3_vec(Hinv, w, w); /* db / s */
        if (TRICAL_WITH_UPPER_TRIANGULAR && canonical == TRICAL_CANONICAL_UPPER_TRIANGULAR)
            upper_step(Q, R, Rinv, d.H, dM);
        else
            memcpy(dM, d.H, sizeof dM);
        for (int k = 0; k < 9; k++) se2[k] += dM[k / 3][k % 3] * dM[k / 3][k % 3];
        for (int i = 0; i < 3; i++) se2[9 + i] += w[i] * w[i];
    }
    for (int k = 0; k < 12; k++) {
        const trical_real se = TRICAL_SQRT(se2[k] * sigma2) * (k < 9 ? p->inv_scale : p->scale);
        if (k < 9)
            r->uncertainty.matrix[k / 3][k % 3] = se;
        else
            r->uncertainty.offset[k - 9] = se;
    }
    summary(p, r);
    /* The heading's error (heading.c) from the same factor: the covariance widened as the standard
     * errors are, and one reading's residual variance. */
    /* Not for a smaller model that auto fell back to: the full model was undetermined, so the soft
     * iron it lacks is what the readings cannot bound, and no standard error holds its share (on a
     * 60-degree cap at 3 % noise the estimate was a third of the true error). Asked for by name, the
     * smaller model is the user's claim about the sensor, and its own errors are estimated. */
    if (TRICAL_WITH_HEADING && settings->sensor == TRICAL_SENSOR_MAG) {
        if (model != TRICAL_MODEL_FULL && settings->model != model) {
            r->heading.unbounded = 1;
        } else {
            trical_real n_eff;
            const trical_real widen = widening(p, r, &n_eff);
            trical_heading_measure(&f, model, e, sigma2 * widen * widen, sigma2, settings->judgment.heading_dip_deg,
                                   settings->judgment.heading_dip_source, &r->heading);
        }
    }
    return TRICAL_OK;
}
