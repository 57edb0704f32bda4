/**
 * @file ellipsoid.c
 * @brief The closed-form algebraic ellipsoid fit (paper sec. III, refs [4], [9]):
 *        the magnetometer's initial estimate and the `ellipsoid` method.
 *
 * On the scaled data z (centered near the origin, so the origin is inside),
 * fit the 9-parameter quadric z^T A z + 2 g^T z = 1 by linear least squares.
 * It is an ellipsoid when A is positive definite; then with center
 * o = -A^-1 g and r = 1 + o^T A o, (z - o)^T (A / r) (z - o) = 1, so that
 * H = (A / r)^(1/2) and v = H o map it to the unit sphere: n = H z - v.
 * Unconstrained, unlike the k = 4 "ellipsoid-specific" fit, which is biased for
 * elongated ellipsoids (NOTES.md, "Which ellipsoid fit").
 */
#include "trical_internal.h"

TRICAL_PASS trical_status trical_ellipsoid_fit(const trical_problem *p, trical_model model, trical_estimate *e) {
    enum { L = TRICAL_LANES };
    trical_normal ne = {{{0}}, {{0}}};
    for (size_t k0 = 0; k0 < p->n; k0 += L) {
        trical_real z[3][L], valid[L], d[TRICAL_NORMAL_P][L];
        trical_problem_block(p, k0, z, valid);
        for (int l = 0; l < L; l++) {
            const trical_real x = z[0][l], y = z[1][l], w = z[2][l];
            const trical_real dl[TRICAL_NORMAL_P] = {x * x, y * y, w * w, 2 * x * y, 2 * x * w, 2 * y * w,
                                                     2 * x, 2 * y, 2 * w};
            for (int i = 0; i < TRICAL_NORMAL_P; i++) d[i][l] = dl[i];
        }
        trical_normal_add(&ne, d, valid); /* right-hand side 1 per reading */
    }
    trical_real N[TRICAL_NORMAL_P * TRICAL_NORMAL_P], rhs[TRICAL_NORMAL_P], q[TRICAL_NORMAL_P];
    trical_normal_sum(&ne, N, rhs);
    if (trical_model_solve(model, N, rhs, q) != TRICAL_OK) return TRICAL_ERROR_DEGENERATE_INPUT; /* model.c */

    trical_real A[3][3] = {{q[0], q[3], q[4]}, {q[3], q[1], q[5]}, {q[4], q[5], q[2]}};
    trical_real g[3] = {q[6], q[7], q[8]};
    trical_real w[3], V[3][3];
    trical_sym3_eigen(A, w, V);
    if (!(w[0] > 0)) return TRICAL_ERROR_NOT_ELLIPSOID;
    trical_real Ainv[3][3], o[3];
    if (trical_mat3_inverse(A, Ainv) != TRICAL_OK) return TRICAL_ERROR_NOT_ELLIPSOID;
    trical_mat3_vec(Ainv, g, o);
    o[0] = -o[0];
    o[1] = -o[1];
    o[2] = -o[2];
    trical_real Ao[3];
    trical_mat3_vec(A, o, Ao);
    trical_real r = 1 + o[0] * Ao[0] + o[1] * Ao[1] + o[2] * Ao[2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) A[i][j] /= r;
    if (trical_sym3_sqrt(A, e->H) != TRICAL_OK) return TRICAL_ERROR_NOT_ELLIPSOID;
    trical_mat3_vec(e->H, o, e->v);
    if (!trical_all_finite(&e->H[0][0], 9) || !trical_all_finite(e->v, 3)) return TRICAL_ERROR_NOT_ELLIPSOID;
    return TRICAL_OK;
}

static size_t ellipsoid_workspace(size_t n) {
    (void)n;
    return 0;
}

static trical_status ellipsoid_solve(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                                     void *work, size_t work_bytes, trical_trace *trace,
                                     trical_solver_report *report) {
    (void)work;
    (void)work_bytes;
    if (trace) trace->length = 0;
    report->iterations = 0;
    report->converged = 1;
    report->stop_reason = TRICAL_STOP_CLOSED_FORM;
    trical_status st = trical_ellipsoid_fit(p, s->model, estimate);
    if (st != TRICAL_OK) return st;
    /* Report the fit's cost as sum (|H z - v| - 1)^2, comparable with `gn`. */
    trical_real cost;
    trical_spread(p->samples, p->n, estimate->H, p->center, p->inv_scale, estimate->v, &cost);
    report->final_cost = cost;
    return TRICAL_OK;
}

const trical_solver trical_solver_ellipsoid = {TRICAL_METHOD_ELLIPSOID, "ellipsoid", ellipsoid_workspace,
                                               ellipsoid_solve};
