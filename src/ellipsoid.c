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
 *
 * The quadric's form needs the origin inside the ellipsoid (its left side is 0 there, below the 1 of
 * the surface). The sphere fit's centre, where the problem is scaled about, can lie outside an
 * elongated ellipsoid (soft iron of condition number above about 5, or a cap of directions), and the
 * quadric then comes out indefinite; the readings' mean cannot (it lies in the hull of points on the
 * ellipsoid). The fit is then redone about the mean, and kept where the first centre lies outside
 * the ellipsoid it finds (the failure that explains an indefinite quadric).
 */
#include "config.h"
#include "linalg.h"
#include "normal.h"
#include "problem.h"
#include "model.h"
#include "solver.h"

#include <string.h>

/* The normal equations of the fit need only the 34 distinct sums of the monomials of z of
 * degree 1 to 4 (3 + 6 + 10 + 15), not the 54 products of its 9x9 matrix and right-hand side.
 * Solved for the row d = [x^2, y^2, w^2, xy, xw, yw, x, y, w] of a reading (the cross and linear
 * terms without their factor 2, which doubles those parameters: a power of 2, so the solve
 * gives the same bits as with the 2s; only the Cholesky's singularity threshold, relative to
 * the largest diagonal entry, can be up to 4x lower), sum d_i d_j is the sum of the monomial of degree
 * deg d_i + deg d_j and sum d_i (right-hand side 1) that of d_i. The sums, in this order: */
enum {
    M_X, M_Y, M_W, M_XX, M_XY, M_XW, M_YY, M_YW, M_WW,                                      /* degree 1, 2 */
    M_XXX, M_XXY, M_XXW, M_XYY, M_XYW, M_XWW, M_YYY, M_YYW, M_YWW, M_WWW,                    /* degree 3 */
    M_XXXX, M_XXXY, M_XXXW, M_XXYY, M_XXYW, M_XXWW, M_XYYY, M_XYYW, M_XYWW, M_XWWW, M_YYYY, /* degree 4 */
    M_YYYW, M_YYWW, M_YWWW, M_WWWW,
    MOMENTS
};

/* The monomial of d_i d_j (upper triangle, row by row: trical_tri) and that of d_i. */
static const unsigned char normal_moment[TRICAL_NORMAL_TRI] = {
    M_XXXX, M_XXYY, M_XXWW, M_XXXY, M_XXXW, M_XXYW, M_XXX, M_XXY, M_XXW,
            M_YYYY, M_YYWW, M_XYYY, M_XYYW, M_YYYW, M_XYY, M_YYY, M_YYW,
                    M_WWWW, M_XYWW, M_XWWW, M_YWWW, M_XWW, M_YWW, M_WWW,
                            M_XXYY, M_XXYW, M_XYYW, M_XXY, M_XYY, M_XYW,
                                    M_XXWW, M_XYWW, M_XXW, M_XYW, M_XWW,
                                            M_YYWW, M_XYW, M_YYW, M_YWW,
                                                    M_XX,  M_XY,  M_XW,
                                                           M_YY,  M_YW,
                                                                  M_WW,
};
static const unsigned char rhs_moment[TRICAL_NORMAL_P] = {M_XX, M_YY, M_WW, M_XY, M_XW, M_YW, M_X, M_Y, M_W};

/* Sums of the moments over the scaled readings, lane by lane (lanes past n hold z = 0, so they
 * add nothing to any moment). Each monomial of degree 3 or 4 is one product of two of lower
 * degree (3 = 2 + 1, 4 = 2 + 2), written out: a loop over a table of factors costs more
 * instructions on a microcontroller than the 54 products it replaces. weighted (weights.c, a
 * constant in each caller): each reading's moments times its weight, valid^2 (the weighted least
 * squares min sum w_k (d_k^T q - 1)^2). */
TRICAL_PASS_BODY void moment_body(const trical_problem *p, trical_real m[MOMENTS][TRICAL_LANES], int weighted) {
    enum { L = TRICAL_LANES };
    memset(m, 0, sizeof(trical_real) * MOMENTS * L);
    for (size_t k0 = 0; k0 < p->n; k0 += L) {
        trical_real z[3][L], valid[L];
        trical_problem_block(p, k0, z, valid);
        for (int l = 0; l < L; l++) {
            const trical_real x = z[0][l], y = z[1][l], w = z[2][l];
            const trical_real xx = x * x, xy = x * y, xw = x * w, yy = y * y, yw = y * w, ww = w * w;
            const trical_real wt = valid[l] * valid[l];
#define M(name, product) m[M_##name][l] += weighted ? wt * (product) : (product)
            M(X, x); M(Y, y); M(W, w); M(XX, xx); M(XY, xy); M(XW, xw); M(YY, yy); M(YW, yw); M(WW, ww);
            M(XXX, xx * x); M(XXY, xx * y); M(XXW, xx * w); M(XYY, xy * y); M(XYW, xy * w); M(XWW, xw * w);
            M(YYY, yy * y); M(YYW, yy * w); M(YWW, yw * w); M(WWW, ww * w); M(XXXX, xx * xx); M(XXXY, xx * xy);
            M(XXXW, xx * xw); M(XXYY, xx * yy); M(XXYW, xx * yw); M(XXWW, xx * ww); M(XYYY, xy * yy);
            M(XYYW, xy * yw); M(XYWW, xy * ww); M(XWWW, xw * ww); M(YYYY, yy * yy); M(YYYW, yy * yw);
            M(YYWW, yy * ww); M(YWWW, yw * ww); M(WWWW, ww * ww);
#undef M
        }
    }
    for (int i = 0; i < MOMENTS; i++) m[i][0] = trical_lanes_sum(m[i]); /* the sums, in lane 0 */
}

TRICAL_PASS static TRICAL_NOINLINE void moment_sums(const trical_problem *p, trical_real m[MOMENTS][TRICAL_LANES]) {
    moment_body(p, m, 0);
}

TRICAL_PASS static TRICAL_NOINLINE void moment_sums_weighted(const trical_problem *p, trical_real m[MOMENTS][TRICAL_LANES]) {
    moment_body(p, m, 1);
}

/* The quadric's coefficients q: the model's least squares over the moments. Out of line, so
 * that the moments and the normal equations are off the stack for the rest of the fit. */
static TRICAL_NOINLINE trical_status ellipsoid_quadric(const trical_problem *p, trical_model model,
                                                      trical_real q[TRICAL_NORMAL_P]) {
    trical_real m[MOMENTS][TRICAL_LANES]; /* lanes, then the sums in m[.][0] */
    if (TRICAL_WEIGHTED(p))
        moment_sums_weighted(p, m);
    else
        moment_sums(p, m);
    trical_real N[TRICAL_NORMAL_TRI];
    for (int i = 0; i < TRICAL_NORMAL_P; i++) q[i] = m[rhs_moment[i]][0]; /* the right-hand side, solved in place */
    for (int t = 0; t < TRICAL_NORMAL_TRI; t++) N[t] = m[normal_moment[t]][0];
    return trical_model_solve(model, N, q, q); /* model.c */
}

static trical_status ellipsoid_about(const trical_problem *p, trical_model model, trical_estimate *e) {
    trical_real q[TRICAL_NORMAL_P];
    if (ellipsoid_quadric(p, model, q) != TRICAL_OK) return TRICAL_ERROR_DEGENERATE_INPUT;
    for (int i = 3; i < TRICAL_NORMAL_P; i++) q[i] *= (trical_real)0.5; /* the 2 of 2xy, ..., 2w */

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

/* The fit again about the readings' mean: z_mean = z - d, d = (mean - centre) / s, so n = H z_mean - v_mean
 * = H z - (v_mean + H d); robust weights' reference moves the same way. Out of line: its copy of the
 * problem is on the stack only when the first fit was no ellipsoid. */
static TRICAL_NOINLINE trical_status ellipsoid_about_mean(const trical_problem *p, trical_model model,
                                                          trical_estimate *e) {
    trical_problem about_mean = *p;
    trical_real d[3], Hd[3];
    for (int i = 0; i < 3; i++) {
        about_mean.center[i] = p->mean[i];
        d[i] = (p->mean[i] - p->center[i]) * p->inv_scale;
    }
    trical_mat3_vec(p->robust_H, d, Hd);
    for (int i = 0; i < 3; i++) about_mean.robust_v[i] = p->robust_v[i] - Hd[i];
    const trical_status again = ellipsoid_about(&about_mean, model, e);
    if (again != TRICAL_OK) return again == TRICAL_ERROR_DEGENERATE_INPUT ? TRICAL_ERROR_NOT_ELLIPSOID : again;
    /* Only the failure this cures: the first centre outside the ellipsoid (at z_mean = -d it maps to
     * |H (-d) - v| >= 1). Inside it, the readings themselves were no ellipsoid (a cap, a ring). */
    trical_mat3_vec(e->H, d, Hd);
    const trical_real w[3] = {-Hd[0] - e->v[0], -Hd[1] - e->v[1], -Hd[2] - e->v[2]};
    if (w[0] * w[0] + w[1] * w[1] + w[2] * w[2] < 1) return TRICAL_ERROR_NOT_ELLIPSOID;
    for (int i = 0; i < 3; i++) e->v[i] += Hd[i];
    return TRICAL_OK;
}

trical_status trical_ellipsoid_fit(const trical_problem *p, trical_model model, trical_estimate *e) {
    const trical_status st = ellipsoid_about(p, model, e);
    return st == TRICAL_ERROR_NOT_ELLIPSOID ? ellipsoid_about_mean(p, model, e) : st;
}

static size_t ellipsoid_workspace(size_t n) {
    (void)n;
    return 0;
}

static trical_status ellipsoid_solve(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                                     void *work, size_t work_bytes, trical_trace *trace,
                                     trical_solver_report *report) {
    (void)s;
    (void)work;
    (void)work_bytes;
    if (trace) trace->length = 0;
    report->iterations = 0;
    report->converged = 1;
    report->stop_reason = TRICAL_STOP_CLOSED_FORM;
    trical_status st = trical_ellipsoid_fit(p, p->model, estimate);
    if (st != TRICAL_OK) return st;
    /* Report the fit's cost as sum (|H z - v| - 1)^2, comparable with `gn`. */
    report->final_cost = trical_magnitude_cost(p, estimate);
    return TRICAL_OK;
}

const trical_solver trical_solver_ellipsoid = {TRICAL_METHOD_ELLIPSOID, "ellipsoid", ellipsoid_workspace,
                                               ellipsoid_solve};
