/**
 * @file uncertainty.c
 * @brief One standard error of every entry of M and b (DESIGN.md, "Judging a
 *        calibration"), from the Jacobian at the solution and the residual variance.
 *
 * Whatever the solver, the estimate is judged on gn's residuals r_k = |H z_k - v| - 1
 * (eq. 10 with n_k eliminated; the radial part of eq. 6's residual), linearised at the
 * solution in the model's parameters q = P p (model.c):
 *
 *     Cov(q) = sigma^2 P (P^T J^T J P)^-1 P^T,   sigma^2 = F / (N - p),   F = sum r_k^2,
 *
 * on the scaled data, then carried to (M, b) in input units through the Jacobian G of
 * the map q -> (canonical M, b) (central differences of trical_problem_unscale):
 * se = sqrt(diag(G Cov(q) G^T)). With Cov(q) = sigma^2 S S^T (S = P R^-1, P^T J^T J P = R^T R:
 * one factorisation) only G's derivatives along S's columns are needed, one pair of
 * trical_problem_unscale() calls per parameter, and no 9x9 or 12x9 matrix.
 */
#include "trical_internal.h"

#include <string.h>

/* (canonical M, b) of q as 12 numbers; TRICAL_OK or the reason it has none. */
static trical_status outputs(const trical_problem *p, trical_canonical canonical, const trical_real q[9],
                             trical_real out[12]) {
    trical_estimate e;
    trical_real M[3][3];
    trical_estimate_from_q(q, &e);
    trical_status st = trical_problem_unscale(p, &e, canonical, M, out + 9);
    memcpy(out, M, sizeof M);
    return st;
}

trical_status trical_uncertainty(const trical_problem *p, const trical_estimate *e, trical_model model,
                                 trical_canonical canonical, trical_real JtJ[TRICAL_NORMAL_TRI],
                                 trical_real F, trical_real se_matrix[3][3], trical_real se_offset[3]) {
    enum { P = TRICAL_NORMAL_P };
    trical_real q[P];
    trical_estimate_to_q(e, q);
    const int params = trical_model_parameters(model);
    /* Weighted (weights.c): F and J^T J carry the weights, and the kept readings are the data. */
    const size_t kept = p->kept > (size_t)params ? p->kept : (size_t)params + 1;
    const trical_real sigma2 = F / (trical_real)(kept - (size_t)params);
    trical_model_factor f;
    trical_status st = trical_model_factorize(model, JtJ, &f);
    if (st != TRICAL_OK) return st;

    /* Cov(q) / sigma^2 = S S^T (model.c), so diag(G Cov(q) G^T) = sigma^2 sum over S's columns s
     * of (G s)^2: G s is the derivative of the outputs along s, a central difference with a step
     * of about sqrt(eps) of q. */
    trical_real qmax = 1, se2[12] = {0};
    for (int j = 0; j < P; j++) qmax = TRICAL_FABS(q[j]) > qmax ? TRICAL_FABS(q[j]) : qmax;
    for (int c = 0; c < f.m; c++) {
        trical_real s[P], qs[P], fp[12], fm[12], smax = 0;
        trical_model_root_column(&f, model, c, s);
        for (int j = 0; j < P; j++) smax = TRICAL_FABS(s[j]) > smax ? TRICAL_FABS(s[j]) : smax;
        if (!(smax > 0) || !isfinite(smax)) return TRICAL_ERROR_SINGULAR;
        const trical_real t = TRICAL_SQRT(TRICAL_EPS) * qmax / smax; /* q moves by sqrt(eps) qmax at most */
        for (int j = 0; j < P; j++) qs[j] = q[j] + t * s[j];
        st = outputs(p, canonical, qs, fp);
        for (int j = 0; j < P; j++) qs[j] = q[j] - t * s[j];
        if (st == TRICAL_OK) st = outputs(p, canonical, qs, fm);
        if (st != TRICAL_OK) return st;
        for (int k = 0; k < 12; k++) { /* in the scaled problem's units: M scale and b / scale are of order 1 */
            const trical_real g = (fp[k] - fm[k]) / (2 * t) * (k < 9 ? p->scale : p->inv_scale);
            se2[k] += g * g;
        }
    }
    for (int k = 0; k < 12; k++) {
        const trical_real se = TRICAL_SQRT(se2[k] * sigma2) * (k < 9 ? p->inv_scale : p->scale);
        if (k < 9)
            se_matrix[k / 3][k % 3] = se;
        else
            se_offset[k - 9] = se;
    }
    return TRICAL_OK;
}
