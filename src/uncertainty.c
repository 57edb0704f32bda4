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
 * se = sqrt(diag(G Cov(q) G^T)).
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
                                 trical_canonical canonical, trical_real JtJ[TRICAL_NORMAL_P * TRICAL_NORMAL_P],
                                 int have, trical_real F, trical_real se_matrix[3][3], trical_real se_offset[3]) {
    enum { P = TRICAL_NORMAL_P };
    trical_real q[P], C[P * P];
    trical_estimate_to_q(e, q);
    if (!have) {
        trical_real Jtr[P];
        F = trical_gn_pass(p, q, JtJ, Jtr);
    }
    const int params = trical_model_parameters(model);
    /* Weighted (weights.c): F and J^T J carry the weights, and the kept readings are the data. */
    const size_t kept = p->kept > (size_t)params ? p->kept : (size_t)params + 1;
    const trical_real sigma2 = F / (trical_real)(kept - (size_t)params);
    trical_status st = trical_model_covariance(model, JtJ, C);
    if (st != TRICAL_OK) return st;

    /* G, column by column: d(outputs)/dq_j, with a step of about sqrt(eps) of q_j. */
    trical_real G[12][P];
    for (int j = 0; j < P; j++) {
        trical_real qp[P], qm[P], fp[12], fm[12];
        const trical_real h = TRICAL_SQRT(TRICAL_EPS) * (TRICAL_FABS(q[j]) > 1 ? TRICAL_FABS(q[j]) : 1);
        memcpy(qp, q, sizeof q);
        memcpy(qm, q, sizeof q);
        qp[j] += h;
        qm[j] -= h;
        st = outputs(p, canonical, qp, fp);
        if (st == TRICAL_OK) st = outputs(p, canonical, qm, fm);
        if (st != TRICAL_OK) return st;
        for (int k = 0; k < 12; k++) G[k][j] = (fp[k] - fm[k]) / (2 * h);
    }
    trical_real se[12];
    for (int k = 0; k < 12; k++) {
        trical_real v = 0;
        for (int i = 0; i < P; i++) {
            trical_real row = 0;
            for (int j = 0; j < P; j++) row += C[P * i + j] * G[k][j];
            v += G[k][i] * row;
        }
        se[k] = TRICAL_SQRT((v > 0 ? v : 0) * sigma2);
    }
    memcpy(se_matrix, se, 9 * sizeof *se);
    memcpy(se_offset, se + 9, 3 * sizeof *se);
    return TRICAL_OK;
}
