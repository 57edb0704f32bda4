/**
 * @file solver_ml.c
 * @brief Method `ml`: maximum likelihood for the model of eq. 5 with the noise on
 *        the (scaled) readings, i.e. problem (6) with the constraint kept exact:
 *
 *            min over T, h, n_1..n_N of  C = sum_k |z_k - T n_k - h|^2,  |n_k| = 1,
 *
 *        by Levenberg-Marquardt over the 9 calibration parameters and the N
 *        directions (2 degrees of freedom each, on the sphere), with the directions
 *        eliminated by the Schur complement so that an iteration costs one pass.
 *
 * Gauge. The data cannot see T -> T Q, n_k -> Q^T n_k for a rotation Q. Every
 * T is P Q with P = (T T^T)^(1/2) symmetric positive definite (left polar
 * decomposition), and T n_k = P (Q n_k): the rotation is absorbed into the
 * directions, so T is taken symmetric (6 parameters). It is the same gauge as
 * `gn`'s symmetric H: if H = R P then T = H^-1 = P^-1 R^T and T n = P^-1 (R^T n),
 * and for symmetric H, T = H^-1 is symmetric. The gauge is locally unique: a
 * symmetric T (I + W) with W skew needs T W + W T = 0, i.e. W = 0, for T
 * positive definite; so the Jacobian below has full column rank at the solution.
 *
 * Parameters q = [T11 T22 T33 T12 T13 T23 h1 h2 h3]. Each n_k is moved on the
 * sphere by n_k <- normalize(n_k + E_k d_k), d_k in R^2, E_k = [e1 e2] the
 * deterministic orthonormal tangent basis of trical_ml_retract(). With
 * r_k = z_k - T n_k - h:
 *     dr/dT_ii = -n_i e_i,  dr/dT_ij = -(n_j e_i + n_i e_j),  dr/dh = -I,
 *     dr/dd_k  = -T E_k     (the derivative of the retraction at d = 0 is E_k).
 *
 * One step. With J_k = [J_qk (3x9), J_dk (3x2)], the Gauss-Newton equations are
 * [[A, B],[B^T, D]] [dq; d] = -[g_q; g_d], A = sum J_qk^T J_qk, B_k = J_qk^T J_dk,
 * D block-diagonal with D_k = J_dk^T J_dk, g = J^T r. Eliminating d leaves
 *     S dq = -sum_k J_qk^T W_k r_k,   S = sum_k J_qk^T W_k J_qk,
 *     W_k = I - J_dk D_k^-1 J_dk^T,
 * and d_k = -D_k^-1 J_dk^T (r_k + J_qk dq). W_k is the orthogonal projector onto
 * the normal of the plane T E_k spans; for symmetric T that normal is
 * u_k = T^-1 n_k / |T^-1 n_k| ((T e)^T T^-1 n = e^T n = 0), so W_k = u_k u_k^T and
 * each reading adds one rank-one term c c^T, c = [N^T u_k; u_k] (N the 3x6 matrix
 * of columns N_a = -dr/dT_a), to S and c (u_k . r_k) to the right-hand side: the
 * 9x9 normal equations of gn's shape (trical_normal_add). Likewise the direction
 * step E_k d_k, the least-squares t in the tangent plane of |T t - x_k|^2 with
 * x_k = r_k + J_qk dq, is T^-1 (x_k - u_k (u_k . x_k)): no tangent basis in the
 * passes (only in the test hooks, which define the same steps in coordinates).
 * Levenberg-Marquardt damps the 9 parameters: S + mu diag(S) (Marquardt's scaling);
 * the directions are left undamped, so that S does not depend on mu and a rejected
 * step costs only a 9x9 solve and the trial pass. In a reduced model (the problem's
 * model, model.c) the step is solved in the model's subspace q = P p
 * (trical_model_solve in ml_step); T = H^-1 of gn's diagonal or scalar H is
 * diagonal or scalar too, so the start is in the subspace and every step stays in it.
 *
 * One pass (ml_pass). At (q, n_k) and the step dq it moves every direction by its
 * d_k (the step coupled to dq), then by one more Gauss-Newton step of its own at
 * the trial parameters q + dq (measured: the directions' error is what limits the
 * rate of the whole iteration; with the second step a step's decrease is 1e-4 to
 * 1e-8 of the previous one's at 1 % noise instead of about 1e-3, for about a third
 * more work per pass), writes the trial directions, sums the trial cost and, at
 * the trial point, the next S and right-hand side and the directions' own model
 * decrease sum |r_k|^2 - (u_k . r_k)^2. An accepted step therefore needs no second
 * pass. The extra direction step does not change the fixed point: every step
 * vanishes where grad C does. The model |r + J_q dq + J_d d|^2 minimised over d is
 * sum r^T W r + 2 dq^T b + dq^T S dq with b = sum J_q^T W r, so the decrease the
 * Gauss-Newton model predicts for the step is
 *     sum (|r_k|^2 - (u_k . r_k)^2) - 2 dq^T b - dq^T S dq.
 * The gradient stop uses an upper bound of |grad C| (over all 9 + 2N parameters,
 * grad C = 2 J^T r) from the same sums (ml_gradient_bound). Sums run in
 * TRICAL_LANES lanes in a fixed order, branch-free (the same bits in every
 * dispatched build).
 *
 * Start. `gn` runs first on the same problem, settings and initial estimate
 * (trical_solver_gn.solve); then T = H^-1, h = H^-1 v, and the first pass (with
 * dq = 0) takes n_k = normalize(H z_k - v) and moves it by two Gauss-Newton steps
 * for that (T, h). Exception: gn's cost has the degenerate minimum H -> 0
 * (NOTES.md) and C has not; when gn collapsed (the verdict's two-sided test,
 * trical_collapse_test: sigma_min(H) below collapse_ratio times its value at the
 * initial estimate, or sigma_max(H) above 1 / collapse_ratio times it), ml starts from the initial estimate instead (gn's
 * iterations still count), more damped (mu 1e-3 instead of 1e-6). On poorly
 * covered magnetometer data (90-degree caps, strong soft iron) that turns a
 * collapse into a calibration. The result is H = T^-1, v = T^-1 h (symmetric H).
 *
 * Report. iterations = gn's iterations + ml's iterations, and the iteration cap
 * (settings max_iterations) applies to that total: ml gets what gn left. Stop
 * rules are gn's, applied to C: |grad C| <= gradient_tolerance * sqrt(N) (on the
 * bound); the decrease the model predicts for the least damped step at most
 * relative_tolerance C (the pass that would confirm it is saved: the parameters
 * are at the minimum to working precision); a step's decrease at most
 * relative_tolerance C; the cap; or stalled when mu exceeds 1e12. (gn's "settled"
 * rule is not used: ml runs to working precision.) The last step is cheaper: the
 * decreases of consecutive steps fall by a ratio; when the predicted decrease p of
 * a step and the last step's decrease p_last give p^2 / p_last <= relative_tolerance
 * C, the step after this one would be rounding, so this step is the last and its
 * pass (ml_pass_cost) evaluates only C, with the directions moved as a trial pass
 * moves them, but no normal equations and nothing stored (if C did not decrease,
 * q stays). stop_reason and converged are those of the ml phase; final_cost is C
 * (the ML cost).
 *
 * Trace. Entry k is still the point after iteration k of the total count:
 * entries 0 .. g-1 (g = gn's iterations) are gn's cost F = sum (|H z - v| - 1)^2,
 * entry g is C at the ml start (after the first pass's direction steps; it
 * replaces gn's last entry), entries g+1 .. are C after each ml iteration;
 * cost_other is NAN throughout. The cost function therefore changes at entry g.
 *
 * Memory: 6 N reals of workspace (the directions n_k, 3N, and the trial
 * directions of the pass, 3N, each axis by axis; the two buffers swap on
 * acceptance), or gn's workspace if that is larger (gn runs before the buffers
 * are used). Everything else is O(1) on the stack (about 75 TRICAL_LANES reals
 * for the lanes of a pass).
 */
#include "config.h"
#include "linalg.h"
#include "normal.h"
#include "problem.h"
#include "model.h"
#include "judge.h"
#include "solver.h"
#include "test_hooks.h"
#include "lm.h"

#include <string.h>

#define ML_P 9
/* Nearly undamped from gn's solution (a close start), more from the initial estimate. */
#define ML_MU_START ((trical_real)1e-6)
#define ML_MU_FAR ((trical_real)1e-3)
#define ML_MU_MAX ((trical_real)1e12)
#define ML_MU_MIN (ML_MU_START * (trical_real)1e-6)

static void ml_matrix(const trical_real q[ML_P], trical_real T[3][3]) {
    T[0][0] = q[0];
    T[1][1] = q[1];
    T[2][2] = q[2];
    T[0][1] = T[1][0] = q[3];
    T[0][2] = T[2][0] = q[4];
    T[1][2] = T[2][1] = q[5];
}

/* The tangent basis at the unit vector n: e1 from the axis of smallest |n_i|
 * (lowest index on ties) made orthogonal to n, e2 = n x e1. |e_i - n_i n|^2 =
 * 1 - n_i^2 >= 2/3, so it never degenerates. */
static inline void ml_tangent(const trical_real n[3], trical_real e1[3], trical_real e2[3]) {
    int m = 0;
    if (TRICAL_FABS(n[1]) < TRICAL_FABS(n[m])) m = 1;
    if (TRICAL_FABS(n[2]) < TRICAL_FABS(n[m])) m = 2;
    const trical_real nm = n[m];
    trical_real t[3] = {-nm * n[0], -nm * n[1], -nm * n[2]};
    t[0] += (trical_real)(m == 0);
    t[1] += (trical_real)(m == 1);
    t[2] += (trical_real)(m == 2);
    const trical_real inv = 1 / TRICAL_SQRT(trical_vec3_dot(t, t));
    e1[0] = t[0] * inv;
    e1[1] = t[1] * inv;
    e1[2] = t[2] * inv;
    e2[0] = n[1] * e1[2] - n[2] * e1[1];
    e2[1] = n[2] * e1[0] - n[0] * e1[2];
    e2[2] = n[0] * e1[1] - n[1] * e1[0];
}

static void ml_normalize(trical_real x[3]) {
    trical_real len = TRICAL_SQRT(trical_vec3_dot(x, x));
    if (len > 0) {
        trical_real inv = 1 / len;
        x[0] *= inv;
        x[1] *= inv;
        x[2] *= inv;
    } else {
        x[0] = 1;
        x[1] = x[2] = 0;
    }
}

void trical_ml_retract(const trical_real n[3], const trical_real d[2], trical_real out[3]) {
    trical_real e1[3], e2[3], t[3];
    ml_tangent(n, e1, e2);
    for (int i = 0; i < 3; i++) t[i] = n[i] + d[0] * e1[i] + d[1] * e2[i];
    ml_normalize(t);
    memcpy(out, t, sizeof t);
}

/* What one sample contributes at (T, h, n): the residual, the tangent basis and
 * G = [T e1, T e2] = -dr/dd. */
typedef struct {
    trical_real r[3];
    trical_real e1[3], e2[3];
    trical_real g1[3], g2[3];
} ml_sample;

static inline void ml_eval(const trical_real T[3][3], const trical_real h[3], const trical_real z[3],
                           const trical_real n[3], ml_sample *s) {
    trical_real Tn[3];
    trical_mat3_vec(T, n, Tn);
    for (int i = 0; i < 3; i++) s->r[i] = z[i] - Tn[i] - h[i];
    ml_tangent(n, s->e1, s->e2);
    trical_mat3_vec(T, s->e1, s->g1);
    trical_mat3_vec(T, s->e2, s->g2);
}

/* N_a . x for the 6 matrix columns N_a = -dr/dT_a at direction n (N_ii = n_i e_i,
 * N_ij = n_j e_i + n_i e_j) is the derivative of x^T T n in the symmetric gauge:
 * trical_sym_gradient(n, x, .), the same as gn's. */

void trical_ml_residual_jacobian(const trical_real q[9], const trical_real z[3], const trical_real n[3],
                                 trical_real r[3], trical_real Jq[3][9], trical_real Jd[3][2]) {
    trical_real T[3][3];
    ml_sample s;
    ml_matrix(q, T);
    ml_eval(T, q + 6, z, n, &s);
    memcpy(r, s.r, sizeof s.r);
    for (int i = 0; i < 3; i++) {
        /* Row i of J_q = -[N | I]: N_a . e_i through the same trical_sym_gradient() the passes use. */
        trical_real ei[3] = {0, 0, 0}, t[6];
        ei[i] = 1;
        trical_sym_gradient(n, ei, t);
        for (int a = 0; a < 6; a++) Jq[i][a] = -t[a];
        for (int j = 0; j < 3; j++) Jq[i][6 + j] = -(trical_real)(i == j);
        Jd[i][0] = -s.g1[i];
        Jd[i][1] = -s.g2[i];
    }
}

/* ------------------------------------------------------------------ passes */

/* The points a pass works at: the current (T, h) with T^-1, and the trial (T + dT, h + dh)
 * with its inverse. */
typedef struct {
    trical_real T[3][3], Ti[3][3], h[3];
    trical_real Tt[3][3], Tti[3][3], ht[3];
} ml_points;

/* What a pass sums at the trial point: S (9x9, packed: trical_tri) and the right-hand
 * side rhs = -sum J_q^T W r of S dq = rhs, the cost C, and the directions' model decrease
 * sum |r|^2 - (u . r)^2 = sum |P r|^2 (P = I - u u^T). */
typedef struct {
    trical_real S[TRICAL_NORMAL_TRI], rhs[ML_P];
    trical_real cost, direction_decrease;
} ml_sums;

/* x / |x|, or 0 for x = 0 (the unused lanes of a block), branch-free. */
static inline void ml_unit(trical_real x[3]) {
    const trical_real len = TRICAL_SQRT(trical_vec3_dot(x, x));
    const trical_real inv = len > 0 ? 1 / len : 0;
    x[0] *= inv;
    x[1] *= inv;
    x[2] *= inv;
}

/* The direction's Gauss-Newton step for the residual x at the unit n, with m = M n and M the
 * inverse of the matrix of the point: n + t with t = M (x - m (m . x) / |m|^2), the
 * least-squares tangent step (file comment), times |m|^2 > 0 (which the normalisation
 * that follows removes): out = |m|^2 n + M (|m|^2 x - (m . x) m), not unit. */
static inline void ml_direction_step(const trical_real M[3][3], const trical_real n[3], const trical_real m[3],
                                     const trical_real x[3], trical_real out[3]) {
    const trical_real mm = trical_vec3_dot(m, m), mx = trical_vec3_dot(m, x);
    trical_real w[3], t[3];
    for (int i = 0; i < 3; i++) w[i] = mm * x[i] - mx * m[i];
    trical_mat3_vec(M, w, t);
    for (int i = 0; i < 3; i++) out[i] = mm * n[i] + t[i];
}

/* What a pass does: the start (directions from (T, h), not read), a trial step, or the last
 * step's trial (its cost only: no normal equations, nothing stored). */
enum { ML_START, ML_TRIAL, ML_COST };

/* One pass (see the file comment). dirs and out hold the directions axis by axis
 * (n_k's axis i at i N + k: whole lanes load and store at once). ML_START: the directions
 * are taken as normalize(T^-1 (z - h)) = normalize(H z - v), and pt's trial point is its
 * current one. The moved directions go to out; ML_COST returns the cost alone. */
TRICAL_PASS_BODY trical_real ml_pass_body(const trical_problem *p, const ml_points *pt, const trical_real *dirs,
                                          int mode, trical_real *out, ml_sums *res) {
    enum { L = TRICAL_LANES };
    const size_t N = p->n;
    trical_normal ne = {{{0}}, {{0}}};
    trical_real cost[L] = {0}, dec[L] = {0};
    for (size_t k0 = 0; k0 < N; k0 += L) {
        trical_real z[3][L], valid[L], nb[3][L], d[ML_P][L], s[L];
        trical_problem_block(p, k0, z, valid);
        const int full = k0 + L <= N;
        if (mode != ML_START && full) { /* whole lanes: vector loads */
            for (int i = 0; i < 3; i++)
                for (int l = 0; l < L; l++) nb[i][l] = dirs[i * N + k0 + l];
        } else if (mode != ML_START) {
            for (int i = 0; i < 3; i++)
                for (int l = 0; l < L; l++) nb[i][l] = k0 + (size_t)l < N ? dirs[i * N + k0 + l] : (i == 0);
        }
        for (int l = 0; l < L; l++) {
            const trical_real zl[3] = {z[0][l], z[1][l], z[2][l]};
            trical_real n[3], m[3], x[3], t[3], nt[3], e[3], u[3], c[ML_P];
            if (mode == ML_START) {
                const trical_real w[3] = {zl[0] - pt->h[0], zl[1] - pt->h[1], zl[2] - pt->h[2]};
                trical_mat3_vec(pt->Ti, w, n);
                ml_unit(n);
            } else {
                n[0] = nb[0][l];
                n[1] = nb[1][l];
                n[2] = nb[2][l];
            }
            /* The direction's step coupled to dq: at (T, h) for the trial parameters, with
             * x = z - Tt n - ht = r + J_q dq (ml_direction_step), then unit. */
            trical_mat3_vec(pt->Ti, n, m);
            trical_mat3_vec(pt->Tt, n, t);
            for (int i = 0; i < 3; i++) x[i] = zl[i] - t[i] - pt->ht[i];
            ml_direction_step(pt->Ti, n, m, x, nt);
            ml_unit(nt);
            /* Its own step at the trial parameters (a second Gauss-Newton step for the direction
             * alone: the directions' error is what limits the rate of the whole iteration). */
            trical_mat3_vec(pt->Tti, nt, m);
            trical_mat3_vec(pt->Tt, nt, t);
            for (int i = 0; i < 3; i++) x[i] = zl[i] - t[i] - pt->ht[i];
            ml_direction_step(pt->Tti, nt, m, x, n);
            /* n / |n| and u = Tt^-1 n / |Tt^-1 n| (the normal at the trial point), with one
             * division for both. */
            trical_mat3_vec(pt->Tti, n, u);
            const trical_real a = TRICAL_SQRT(trical_vec3_dot(n, n)), b = TRICAL_SQRT(trical_vec3_dot(u, u));
            const trical_real ab = a * b, inv = ab > 0 ? 1 / ab : 0;
            const trical_real inv_a = inv * b, inv_b = inv * a * valid[l];
            for (int i = 0; i < 3; i++) {
                nt[i] = n[i] * inv_a;
                u[i] *= inv_b;
            }
            /* At the trial point: e = z - Tt nt - ht, the rank-one term c c^T with c = [N^T u; u],
             * c (u . e) on the right-hand side. */
            trical_mat3_vec(pt->Tt, nt, t);
            for (int i = 0; i < 3; i++) e[i] = (zl[i] - t[i] - pt->ht[i]) * valid[l];
            trical_sym_gradient(nt, u, c);
            c[6] = u[0];
            c[7] = u[1];
            c[8] = u[2];
            const trical_real ue = trical_vec3_dot(u, e), e2 = trical_vec3_dot(e, e);
            cost[l] += e2;
            if (mode == ML_COST) continue;
            dec[l] += e2 - ue * ue;
            for (int k = 0; k < ML_P; k++) d[k][l] = c[k];
            s[l] = ue;
            for (int i = 0; i < 3; i++) nb[i][l] = nt[i];
        }
        if (mode == ML_COST) continue;
        trical_normal_add(&ne, d, s);
        if (full) {
            for (int i = 0; i < 3; i++)
                for (int l = 0; l < L; l++) out[i * N + k0 + l] = nb[i][l];
        } else {
            for (int i = 0; i < 3; i++)
                for (int l = 0; k0 + (size_t)l < N; l++) out[i * N + k0 + l] = nb[i][l];
        }
    }
    if (mode == ML_COST) return trical_lanes_sum(cost);
    trical_normal_sum(&ne, res->S, res->rhs);
    res->cost = trical_lanes_sum(cost);
    res->direction_decrease = trical_lanes_sum(dec);
    return res->cost;
}

/* The start pass: directions from (T, h), moved by two steps at dq = 0. */
TRICAL_PASS static void ml_pass_start(const trical_problem *p, const ml_points *pt, trical_real *out,
                                      ml_sums *res) {
    ml_pass_body(p, pt, NULL, ML_START, out, res);
}

/* A trial pass: the directions dirs moved for the step to pt's trial point. */
TRICAL_PASS static void ml_pass(const trical_problem *p, const ml_points *pt, const trical_real *dirs,
                                trical_real *out, ml_sums *res) {
    ml_pass_body(p, pt, dirs, ML_TRIAL, out, res);
}

/* The last step's pass: C at pt's trial point, the directions moved as by a trial pass. */
TRICAL_PASS static trical_real ml_pass_cost(const trical_problem *p, const ml_points *pt, const trical_real *dirs) {
    return ml_pass_body(p, pt, dirs, ML_COST, NULL, NULL);
}

/* The points of a pass from q and the step dq: T, T^-1, h and the same at q + dq. */
static trical_status ml_points_at(const trical_real q[ML_P], const trical_real dq[ML_P], ml_points *pt) {
    trical_real qt[ML_P];
    for (int a = 0; a < ML_P; a++) qt[a] = q[a] + dq[a];
    ml_matrix(q, pt->T);
    ml_matrix(qt, pt->Tt);
    memcpy(pt->h, q + 6, sizeof pt->h);
    memcpy(pt->ht, qt + 6, sizeof pt->ht);
    trical_status st = trical_mat3_inverse(pt->T, pt->Ti);
    if (st != TRICAL_OK) return st;
    return trical_mat3_inverse(pt->Tt, pt->Tti);
}

/* An upper bound of |grad C| at the point of the sums (T its matrix, n readings), from the
 * sums alone, over the model's parameters p (q = B p) and the directions. grad C = 2 J^T r;
 * with r = u (u . r) + P r: over q, sum J_q^T r = -rhs + sum J_q^T P r, and
 * |sum J_q^T P r| <= (sum |J_q|_F^2)^(1/2) (sum |P r|^2)^(1/2) with |J_q|_F^2 = 6 for every
 * unit n (|N|_F^2 = 3, |I|_F^2 = 3); B^T (the model's 0/1 basis, model.c) lengthens a vector
 * by at most the square root of the most entries one parameter moves (3 for the offset
 * model's scale, else 1). Over d_k, J_d^T r = -E^T T r = -E^T T P r (T u is along n, which
 * E^T annihilates), so sum |J_d^T r|^2 <= |T|_F^2 sum |P r|^2. */
static trical_real ml_gradient_bound(const ml_sums *at, trical_model model, const trical_real T[3][3], size_t n) {
    trical_real T2 = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) T2 += T[i][j] * T[i][j];
    const trical_real dec = at->direction_decrease > 0 ? at->direction_decrease : 0;
    const trical_real widen = model == TRICAL_MODEL_OFFSET ? 3 : 1;
    const trical_real gq = TRICAL_SQRT(trical_model_gradient2(model, at->rhs)) +
                           TRICAL_SQRT(widen * 6 * (trical_real)n * dec);
    return 2 * TRICAL_SQRT(gq * gq + T2 * dec);
}

/* ml's state for the driver (lm.h): the point q with its directions dirs and sums at, the trial's
 * directions trial and sums next (the direction buffers swap on acceptance), and pt, the points
 * of the last pass. */
typedef struct {
    const trical_problem *p;
    trical_real q[ML_P], *dirs, *trial;
    ml_points pt;
    ml_sums at, next;
} ml_state;

static trical_real ml_gradient(void *ctx) {
    const ml_state *m = ctx;
    trical_real T[3][3];
    ml_matrix(m->q, T);
    return ml_gradient_bound(&m->at, m->p->model, T, m->p->n);
}

/* The damped 9x9 Schur system (S + mu diag(S)) dq = rhs; S and rhs do not depend on mu, so a
 * try is a 9x9 solve and a pass. */
static trical_status ml_step(void *ctx, trical_real mu, trical_real dq[ML_P]) {
    const ml_state *m = ctx;
    trical_real A[TRICAL_NORMAL_TRI];
    return trical_lm_step(m->p->model, m->at.S, m->at.rhs, mu, A, dq);
}

/* The decrease of C the Gauss-Newton model predicts for the step dq (directions moved by
 * their d_k): sum (|r|^2 - (u . r)^2) + 2 dq^T rhs - dq^T S dq. */
static trical_real ml_decrease(void *ctx, const trical_real dq[ML_P]) {
    const ml_state *m = ctx;
    return trical_lm_decrease(m->at.S, m->at.rhs, m->at.direction_decrease, dq);
}

static trical_status ml_trial(void *ctx, const trical_real dq[ML_P], trical_real *cost) {
    ml_state *m = ctx;
    const trical_status st = ml_points_at(m->q, dq, &m->pt);
    if (st != TRICAL_OK) return st;
    ml_pass(m->p, &m->pt, m->dirs, m->trial, &m->next);
    *cost = m->next.cost;
    return TRICAL_OK;
}

static void ml_move(void *ctx, const trical_real dq[ML_P]) {
    ml_state *m = ctx;
    for (int a = 0; a < ML_P; a++) m->q[a] += dq[a];
}

static void ml_accept(void *ctx, const trical_real dq[ML_P]) {
    ml_state *m = ctx;
    trical_real *swap = m->dirs;
    ml_move(ctx, dq);
    m->dirs = m->trial;
    m->trial = swap;
    m->at = m->next;
}

/* The last step's pass: C alone (ml_pass_cost). */
static trical_status ml_last(void *ctx, const trical_real dq[ML_P], trical_real *cost) {
    ml_state *m = ctx;
    const trical_status st = ml_points_at(m->q, dq, &m->pt);
    if (st != TRICAL_OK) return st;
    *cost = ml_pass_cost(m->p, &m->pt, m->dirs);
    return TRICAL_OK;
}

static const trical_lm_pass ml_lm = {ML_MU_MIN, ML_MU_MAX, 0, ml_gradient, ml_step, ml_decrease,
                                     ml_trial, ml_accept, ml_last, ml_move};

static size_t ml_workspace(size_t n) {
    size_t own = 6 * n * sizeof(trical_real);
    size_t gn = trical_solver_gn.workspace_size(n);
    return own > gn ? own : gn;
}

static trical_status ml_solve(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                              void *work, size_t work_bytes, trical_trace *trace, trical_solver_report *report) {
    /* Phase 1: gn, on the same problem and settings (its iterations count against the cap). */
    const trical_estimate start = *estimate;
    trical_status st = trical_solver_gn.solve(p, s, estimate, work, work_bytes, trace, report);
    if (st != TRICAL_OK || report->stop_reason == TRICAL_STOP_CANCELLED) return st;
    const int gn_iterations = report->iterations;
    report->has_normal = 0; /* gn's normal equations are not those of ml's solution */
    /* gn's cost has the degenerate minimum H -> 0 (NOTES.md), C has not: when gn
     * collapsed (verdict.c's test), ml starts from the initial estimate instead,
     * in the symmetric gauge. */
    trical_real sv_start[3], sv_gn[3];
    trical_mat3_singular_values(start.H, sv_start);
    trical_mat3_singular_values(estimate->H, sv_gn);
    const int collapsed = trical_collapse_test(s, sv_gn[0] / sv_start[0], sv_gn[2] / sv_start[2]);
    if (collapsed) {
        *estimate = start;
        st = trical_model_estimate(p->model, estimate);
        if (st != TRICAL_OK) return st;
    }

    /* Phase 2 start: T = H^-1 (symmetric, gn's gauge), h = H^-1 v; the start pass takes the
     * directions normalize(H z_k - v) and moves them by two steps for that (T, h). */
    trical_real H[3][3], T[3][3], hv[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) H[i][j] = (trical_real)0.5 * (estimate->H[i][j] + estimate->H[j][i]);
    st = trical_mat3_inverse(H, T);
    if (st != TRICAL_OK) return st;
    trical_mat3_vec(T, estimate->v, hv);
    const trical_real q0[ML_P] = {T[0][0], T[1][1], T[2][2], T[0][1], T[0][2], T[1][2], hv[0], hv[1], hv[2]};
    static const trical_real no_step[ML_P] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    ml_state m;
    m.p = p;
    m.dirs = work;
    m.trial = m.dirs + 3 * p->n;
    memcpy(m.q, q0, sizeof m.q);
    st = ml_points_at(m.q, no_step, &m.pt);
    if (st != TRICAL_OK) return st;
    ml_pass_start(p, &m.pt, m.dirs, &m.at);
    const trical_real C = m.at.cost;
    if (trace && trace->length == (size_t)gn_iterations + 1) {
        trace->length--; /* entry g: C at the ml start instead of gn's F there */
        trical_trace_push(trace, C, (trical_real)NAN);
    }
    trical_lm_run(&ml_lm, &m, p, s, C, collapsed ? ML_MU_FAR : ML_MU_START, 0, gn_iterations + 1, trace, report);

    /* H = T^-1, v = T^-1 h. */
    ml_matrix(m.q, T);
    st = trical_mat3_inverse(T, H);
    if (st != TRICAL_OK) return st;
    memcpy(estimate->H, H, sizeof H);
    trical_mat3_vec(H, m.q + 6, estimate->v);
    return TRICAL_OK;
}

const trical_solver trical_solver_ml = {TRICAL_METHOD_ML, "ml", ml_workspace, ml_solve};
