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
 * q by P dp; the columns of P are 0/1 vectors, so P^T A P sums entries of A (A packed:
 * trical_tri(), linalg). The covariance P (P^T A P)^-1 P^T is (P R^-1)(P R^-1)^T with
 * P^T A P = R^T R: its square root's columns come one at a time, without a 9x9 inverse. The
 * descent solvers (paper, quartic) project their gradient onto the same subspace.
 */
#include "linalg.h"
#include "normal.h"
#include "problem.h"
#include "model.h"

#include <string.h>

int trical_model_parameters(trical_model model) {
    if (model == TRICAL_MODEL_YAW) return TRICAL_YAW_PARAMETERS; /* yaw.c, its own parameters */
    model = TRICAL_MODEL_HELD(model);
    return model == TRICAL_MODEL_DIAGONAL ? 6 : model == TRICAL_MODEL_OFFSET ? 4 : 9;
}

/* Column j of P (0/1 entries): the q entries parameter j moves, into idx; returns how many. */
static int model_column(trical_model model, int j, int idx[3]) {
    if (model == TRICAL_MODEL_DIAGONAL) {
        idx[0] = j < 3 ? j : j + 3; /* H11 H22 H33, then v */
        return 1;
    }
    if (model == TRICAL_MODEL_OFFSET && j == 0) { /* r on the diagonal */
        idx[0] = 0;
        idx[1] = 1;
        idx[2] = 2;
        return 3;
    }
    idx[0] = model == TRICAL_MODEL_OFFSET ? 5 + j : j; /* full (and AUTO, passed on as full): P = I */
    return 1;
}

/* (P^T x)_j. */
static trical_real model_reduce_vector(trical_model model, const trical_real x[TRICAL_NORMAL_P], int j) {
    int idx[3];
    trical_real sum = 0;
    for (int a = 0, na = model_column(model, j, idx); a < na; a++) sum += x[idx[a]];
    return sum;
}

/* dq = P dp. */
static void model_expand(trical_model model, const trical_real dp[], int m, trical_real dq[TRICAL_NORMAL_P]) {
    memset(dq, 0, TRICAL_NORMAL_P * sizeof *dq);
    for (int j = 0; j < m; j++) {
        int idx[3];
        for (int a = 0, na = model_column(model, j, idx); a < na; a++) dq[idx[a]] = dp[j];
    }
}

trical_status trical_model_factorize(trical_model model, trical_real A[TRICAL_NORMAL_TRI], trical_model_factor *f) {
    model = TRICAL_MODEL_HELD(model);
    const int m = f->m = trical_model_parameters(model);
    /* P^T A P, packed m x m, in place over A (full: P = I, A itself). Entry (i, j) sums entries
     * of A at packed indices no smaller than its own (every column of P starts at or after
     * its parameter's index, and the columns keep their order), so no entry is overwritten
     * before it is read. */
    if (m < TRICAL_NORMAL_P)
        for (int i = 0; i < m; i++)
            for (int j = i; j < m; j++) {
                int ia[3], jb[3];
                const int na = model_column(model, i, ia), nb = model_column(model, j, jb);
                trical_real sum = 0;
                for (int a = 0; a < na; a++)
                    for (int b = 0; b < nb; b++) {
                        const int r = ia[a] < jb[b] ? ia[a] : jb[b], c = ia[a] < jb[b] ? jb[b] : ia[a];
                        sum += A[trical_tri(TRICAL_NORMAL_P, r, c)];
                    }
                A[trical_tri(m, i, j)] = sum;
            }
    f->R = A;
    return trical_cholesky_factor(A, m, f->inv);
}

void trical_model_step(const trical_model_factor *f, trical_model model, const trical_real g[TRICAL_NORMAL_P],
                       trical_real dq[TRICAL_NORMAL_P]) {
    model = TRICAL_MODEL_HELD(model);
    trical_real dp[TRICAL_NORMAL_P];
    for (int j = 0; j < f->m; j++) dp[j] = model_reduce_vector(model, g, j);
    trical_cholesky_apply(f->R, f->inv, f->m, dp, dp);
    model_expand(model, dp, f->m, dq);
}

void trical_model_root_column(const trical_model_factor *f, trical_model model, int c, trical_real s[TRICAL_NORMAL_P]) {
    model = TRICAL_MODEL_HELD(model);
    trical_real e[TRICAL_NORMAL_P] = {0};
    e[c] = 1;
    trical_cholesky_upper_solve(f->R, f->inv, f->m, e, e);
    model_expand(model, e, f->m, s);
}

trical_status trical_model_solve(trical_model model, trical_real A[TRICAL_NORMAL_TRI], const trical_real g[TRICAL_NORMAL_P],
                                 trical_real dq[TRICAL_NORMAL_P]) {
    model = TRICAL_MODEL_HELD(model);
    trical_model_factor f;
    const trical_status st = trical_model_factorize(model, A, &f);
    if (st != TRICAL_OK) return st;
    trical_model_step(&f, model, g, dq);
    return TRICAL_OK;
}

void trical_model_project(trical_model model, trical_real q[TRICAL_NORMAL_P]) {
    model = TRICAL_MODEL_HELD(model);
    if (model == TRICAL_MODEL_DIAGONAL || model == TRICAL_MODEL_OFFSET) q[3] = q[4] = q[5] = 0;
    if (model == TRICAL_MODEL_OFFSET) q[0] = q[1] = q[2] = (q[0] + q[1] + q[2]) / 3;
}

trical_status trical_model_estimate(trical_model model, trical_estimate *e) {
    model = TRICAL_MODEL_HELD(model);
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
    model = TRICAL_MODEL_HELD(model);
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
    model = TRICAL_MODEL_HELD(model);
    trical_real sum = 0;
    for (int j = 0, m = trical_model_parameters(model); j < m; j++) {
        const trical_real gj = model_reduce_vector(model, g, j);
        sum += gj * gj;
    }
    return sum;
}
