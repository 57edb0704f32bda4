/**
 * @file model.c
 * @brief Reduced models (DESIGN.md, "Judging a calibration"): which of the nine
 *        parameters of the symmetric gauge are estimated.
 *
 * Every solver works in the parameters q = [H11 H22 H33 H12 H13 H23 v1 v2 v3] of a
 * symmetric H (gn, the ellipsoid fit in its own quadric coordinates of the same layout,
 * and ml with T in place of H). A model is the linear subspace q = P p:
 *
 *     full      p = q                                   9 parameters
 *     diagonal  p = [H11 H22 H33 v1 v2 v3]              6 (H12 = H13 = H23 = 0)
 *     offset    p = [r v1 v2 v3], H11 = H22 = H33 = r   4 (H = r I)
 *
 * A Newton or Gauss-Newton step in the subspace solves (P^T A P) dp = P^T g and moves
 * q by P dp; the columns of P are 0/1 vectors, so P^T A P sums entries of A. The
 * descent solvers (paper, quartic) project their gradient onto the same subspace.
 */
#include "trical_internal.h"

#include <string.h>

int trical_model_parameters(trical_model model) {
    return model == TRICAL_MODEL_DIAGONAL ? 6 : model == TRICAL_MODEL_OFFSET ? 4 : 9;
}

/* P (9 x m, 0/1 entries): column j holds the q entries that parameter j moves. */
static int model_basis(trical_model model, trical_real B[TRICAL_NORMAL_P][TRICAL_NORMAL_P]) {
    memset(B, 0, sizeof(trical_real) * TRICAL_NORMAL_P * TRICAL_NORMAL_P);
    const int m = trical_model_parameters(model);
    for (int j = 0; j < m; j++) {
        if (model != TRICAL_MODEL_DIAGONAL && model != TRICAL_MODEL_OFFSET)
            B[j][j] = 1; /* full (and AUTO, which the pipeline never passes on, as full) */
        else if (model == TRICAL_MODEL_DIAGONAL)
            B[j < 3 ? j : j + 3][j] = 1; /* H11 H22 H33, then v */
        else if (j == 0)
            B[0][0] = B[1][0] = B[2][0] = 1; /* offset: r on the diagonal */
        else
            B[5 + j][j] = 1;
    }
    return m;
}

trical_status trical_model_solve(trical_model model, const trical_real A[TRICAL_NORMAL_P * TRICAL_NORMAL_P],
                                 const trical_real g[TRICAL_NORMAL_P], trical_real dq[TRICAL_NORMAL_P]) {
    enum { P = TRICAL_NORMAL_P };
    trical_real R[P * P], rhs[P], dp[P], B[P][P];
    if (model != TRICAL_MODEL_DIAGONAL && model != TRICAL_MODEL_OFFSET) { /* full: P = I */
        memcpy(R, A, sizeof R);
        return trical_cholesky_solve(R, P, g, dq);
    }
    const int m = model_basis(model, B);
    for (int i = 0; i < m; i++) {
        rhs[i] = 0;
        for (int a = 0; a < P; a++) rhs[i] += B[a][i] * g[a];
        for (int j = 0; j < m; j++) {
            trical_real sum = 0;
            for (int a = 0; a < P; a++)
                for (int b = 0; b < P; b++) sum += B[a][i] * A[P * a + b] * B[b][j];
            R[m * i + j] = sum;
        }
    }
    trical_status st = trical_cholesky_solve(R, m, rhs, dp);
    if (st != TRICAL_OK) return st;
    for (int a = 0; a < P; a++) {
        dq[a] = 0;
        for (int j = 0; j < m; j++) dq[a] += B[a][j] * dp[j];
    }
    return TRICAL_OK;
}

trical_status trical_model_covariance(trical_model model, const trical_real A[TRICAL_NORMAL_P * TRICAL_NORMAL_P],
                                      trical_real C[TRICAL_NORMAL_P * TRICAL_NORMAL_P]) {
    enum { P = TRICAL_NORMAL_P };
    memset(C, 0, P * P * sizeof *C);
    for (int k = 0; k < P; k++) {
        /* Column k of P (P^T A P)^-1 P^T: the step for the unit gradient e_k. */
        trical_real e[P] = {0}, col[P];
        e[k] = 1;
        trical_status st = trical_model_solve(model, A, e, col);
        if (st != TRICAL_OK) return st;
        for (int i = 0; i < P; i++) C[P * i + k] = col[i];
    }
    return TRICAL_OK;
}

void trical_model_project(trical_model model, trical_real q[TRICAL_NORMAL_P]) {
    if (model == TRICAL_MODEL_DIAGONAL || model == TRICAL_MODEL_OFFSET) q[3] = q[4] = q[5] = 0;
    if (model == TRICAL_MODEL_OFFSET) q[0] = q[1] = q[2] = (q[0] + q[1] + q[2]) / 3;
}

trical_status trical_model_estimate(trical_model model, trical_estimate *e) {
    trical_status st = trical_estimate_symmetrize(e);
    if (st != TRICAL_OK || (model != TRICAL_MODEL_DIAGONAL && model != TRICAL_MODEL_OFFSET)) return st;
    /* Keep the centre o = H^-1 v of the start: v = H' o for the projected H'. */
    trical_real Hinv[3][3], o[3];
    st = trical_mat3_inverse(e->H, Hinv);
    if (st != TRICAL_OK) return st;
    trical_mat3_vec(Hinv, e->v, o);
    trical_real q[TRICAL_NORMAL_P];
    trical_estimate_to_q(e, q);
    trical_model_project(model, q); /* v is set from o below */
    trical_estimate_from_q(q, e);
    trical_mat3_vec(e->H, o, e->v);
    return TRICAL_OK;
}

void trical_model_project_gradient(trical_model model, trical_real g[9]) {
    if (model != TRICAL_MODEL_DIAGONAL && model != TRICAL_MODEL_OFFSET) return;
    /* Row-major 3x3: the off-diagonal entries 1, 2, 3, 5, 6, 7. */
    g[1] = g[2] = g[3] = g[5] = g[6] = g[7] = 0;
    if (model == TRICAL_MODEL_OFFSET) g[0] = g[4] = g[8] = (g[0] + g[4] + g[8]) / 3;
}

void trical_estimate_from_q(const trical_real q[TRICAL_NORMAL_P], trical_estimate *e) {
    e->H[0][0] = q[0];
    e->H[1][1] = q[1];
    e->H[2][2] = q[2];
    e->H[0][1] = e->H[1][0] = q[3];
    e->H[0][2] = e->H[2][0] = q[4];
    e->H[1][2] = e->H[2][1] = q[5];
    e->v[0] = q[6];
    e->v[1] = q[7];
    e->v[2] = q[8];
}

void trical_estimate_to_q(const trical_estimate *e, trical_real q[TRICAL_NORMAL_P]) {
    const trical_real init[TRICAL_NORMAL_P] = {e->H[0][0], e->H[1][1], e->H[2][2], e->H[0][1], e->H[0][2],
                                               e->H[1][2], e->v[0],    e->v[1],    e->v[2]};
    memcpy(q, init, sizeof init);
}

trical_real trical_model_gradient2(trical_model model, const trical_real g[TRICAL_NORMAL_P]) {
    trical_real B[TRICAL_NORMAL_P][TRICAL_NORMAL_P], sum = 0;
    const int m = model_basis(model, B);
    for (int j = 0; j < m; j++) {
        trical_real gj = 0;
        for (int a = 0; a < TRICAL_NORMAL_P; a++) gj += B[a][j] * g[a];
        sum += gj * gj;
    }
    return sum;
}
