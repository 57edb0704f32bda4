/**
 * @file solver_ml.c
 * @brief Method `ml`: maximum likelihood for the model of eq. 5 with the noise on
 *        the (scaled) readings, i.e. problem (6) with the constraint kept exact:
 *
 *            min over T, h, n_1..n_N of  C = sum_k |z_k - T n_k - h|^2,  |n_k| = 1,
 *
 *        by Levenberg-Marquardt over the 9 calibration parameters and the N
 *        directions (2 degrees of freedom each, on the sphere), with the directions
 *        eliminated by the Schur complement so that an iteration costs O(N).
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
 * One iteration. With J_k = [J_qk (3x9), J_dk (3x2)], the damped normal
 * equations are [[A, B],[B^T, D]] [dq; d] = -[g_q; g_d], A = sum J_qk^T J_qk,
 * B_k = J_qk^T J_dk, D block-diagonal with D_k = J_dk^T J_dk, g = J^T r. Damping
 * is Marquardt's on the whole system: every diagonal entry, of A and of each
 * D_k, is multiplied by (1 + mu); it is exactly LM on the 9 + 2N parameters,
 * solved by block elimination. Pass 1 accumulates the 9x9 Schur complement
 *     S = A + mu diag(A) - sum_k B_k D_k^-1 B_k^T = sum_k J_qk^T W_k J_qk + mu diag(A),
 *     W_k = I - J_dk D_k^-1 J_dk^T      (D_k damped; 3x3 per sample),
 * and the reduced right-hand side -sum_k J_qk^T W_k r_k; trical_cholesky_solve
 * gives dq; pass 2 back-substitutes d_k = -D_k^-1 J_dk^T (r_k + J_qk dq),
 * retracts n_k into the trial buffer and sums the trial cost. Per-sample
 * quantities are recomputed in each pass, never stored. A rejected trial
 * (cost increased, or S not positive definite) multiplies mu by 10 and repeats
 * both passes; an accepted one divides it by 10 (floor 1e-9).
 *
 * Start. `gn` runs first on the same problem, settings and initial estimate
 * (trical_solver_gn.solve); then T = H^-1, h = H^-1 v, n_k = normalize(H z_k - v).
 * Exception: gn's cost has the degenerate minimum H -> 0 (NOTES.md) and C has not;
 * when gn collapsed toward it (sigma_min(H) below collapse_ratio times its value at
 * the initial estimate, the test calibrate.c applies afterwards), ml starts from the
 * initial estimate instead (gn's iterations still count). On poorly covered
 * magnetometer data (90-degree caps, strong soft iron) that turns a collapse into
 * a calibration. The result is H = T^-1, v = T^-1 h (symmetric H).
 *
 * Report. iterations = gn's iterations + ml's iterations, and the iteration cap
 * (settings max_iterations) applies to that total: ml gets what gn left. Stop
 * rules are gn's, applied to C: relative decrease of C <= relative_tolerance,
 * |grad C| <= gradient_tolerance * sqrt(N) with grad C = 2 J^T r over all
 * 9 + 2N parameters, the cap, or stalled when mu exceeds 1e12. stop_reason and
 * converged are those of the ml phase; final_cost is C (the ML cost).
 *
 * Trace. Entry k is still the point after iteration k of the total count:
 * entries 0 .. g-1 (g = gn's iterations) are gn's cost F = sum (|H z - v| - 1)^2,
 * entry g is C at the ml start (the gn solution, or the initial estimate after a
 * gn collapse; it replaces gn's last entry),
 * entries g+1 .. are C after each ml iteration; cost_other is NAN throughout.
 * The cost function therefore changes at entry g.
 *
 * Memory: 6 N reals of workspace (the directions n_k, 3N, and the trial
 * directions of pass 2, 3N; the two buffers swap on acceptance), or gn's
 * workspace if that is larger (gn runs before the buffers are used). Everything
 * else is O(1) on the stack.
 */
#include "trical_internal.h"

#include <string.h>

#define ML_P 9
#define ML_MU_START ((trical_real)1e-3)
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

static trical_real dot3(const trical_real a[3], const trical_real b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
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
    const trical_real inv = 1 / TRICAL_SQRT(dot3(t, t));
    e1[0] = t[0] * inv;
    e1[1] = t[1] * inv;
    e1[2] = t[2] * inv;
    e2[0] = n[1] * e1[2] - n[2] * e1[1];
    e2[1] = n[2] * e1[0] - n[0] * e1[2];
    e2[2] = n[0] * e1[1] - n[1] * e1[0];
}

static void ml_normalize(trical_real x[3]) {
    trical_real len = TRICAL_SQRT(dot3(x, x));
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

/* The damped inverse of D_k = G^T G (diagonal times 1 + mu): inv = [i00 i01; i01 i11]. */
static int ml_block_inverse(const ml_sample *s, trical_real mu, trical_real inv[3]) {
    trical_real a = dot3(s->g1, s->g1) * (1 + mu);
    trical_real b = dot3(s->g1, s->g2);
    trical_real c = dot3(s->g2, s->g2) * (1 + mu);
    trical_real det = a * c - b * b;
    if (!(det > 0)) return 0;
    trical_real f = 1 / det;
    inv[0] = c * f;
    inv[1] = -b * f;
    inv[2] = a * f;
    return 1;
}

/* Pass 1 at (q, dirs) with damping mu: the Schur complement S (9x9, row-major)
 * and the reduced right-hand side rhs. When grad2 is not NULL it receives
 * |grad C|^2 (independent of mu).
 *
 * With J_q = -[N | I] (N the 3x6 matrix of columns N_a), the contribution
 * J_q^T W J_q is [[N^T W N, N^T W], [W N, W]] and -J_q^T W r = [N^T W r; W r];
 * N's columns have one or two non-zeros, which the products below exploit
 * (trical_ml_residual_jacobian() builds J_q from the same trical_sym_gradient()).
 * diag(A) = diag(J_q^T J_q) needs only the sums of n_i^2. */
static trical_status ml_normal(const trical_problem *p, trical_model model, const trical_real q[ML_P],
                               const trical_real *dirs, trical_real mu, trical_real S[ML_P * ML_P],
                               trical_real rhs[ML_P], trical_real *grad2) {
    trical_real T[3][3], gq[ML_P], nn[3] = {0, 0, 0}, gd2 = 0;
    ml_matrix(q, T);
    memset(S, 0, ML_P * ML_P * sizeof *S);
    memset(rhs, 0, ML_P * sizeof *rhs);
    memset(gq, 0, sizeof gq);
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3], inv[3], W[3][3], wr[3], WN[6][3], t[6];
        const trical_real *n = dirs + 3 * k;
        ml_sample s;
        trical_problem_scaled(p, k, z);
        ml_eval(T, q + 6, z, n, &s);
        if (!ml_block_inverse(&s, mu, inv)) return TRICAL_ERROR_SINGULAR;
        /* g_d = J_d^T r = -G^T r. */
        trical_real t1 = dot3(s.g1, s.r), t2 = dot3(s.g2, s.r);
        gd2 += t1 * t1 + t2 * t2;
        /* W = I - G D^-1 G^T. */
        for (int i = 0; i < 3; i++)
            for (int j = i; j < 3; j++) {
                trical_real a = inv[0] * s.g1[j] + inv[1] * s.g2[j];
                trical_real b = inv[1] * s.g1[j] + inv[2] * s.g2[j];
                W[i][j] = W[j][i] = (trical_real)(i == j) - (s.g1[i] * a + s.g2[i] * b);
            }
        /* W N: (W N_b)_i = N_b . W[i] (W symmetric: W[i] is row and column i). */
        for (int i = 0; i < 3; i++) {
            trical_sym_gradient(n, W[i], t);
            for (int b = 0; b < 6; b++) WN[b][i] = t[b];
        }
        for (int b = 0; b < 6; b++) {
            trical_sym_gradient(n, WN[b], t); /* t[a] = N_a . W N_b */
            for (int a = 0; a <= b; a++) S[ML_P * a + b] += t[a];
            for (int i = 0; i < 3; i++) S[ML_P * b + 6 + i] += WN[b][i];
        }
        for (int i = 0; i < 3; i++)
            for (int j = i; j < 3; j++) S[ML_P * (6 + i) + 6 + j] += W[i][j];
        trical_mat3_vec(W, s.r, wr);
        trical_sym_gradient(n, wr, t);
        for (int a = 0; a < 6; a++) rhs[a] += t[a];
        for (int i = 0; i < 3; i++) rhs[6 + i] += wr[i];
        for (int i = 0; i < 3; i++) nn[i] += n[i] * n[i];
        if (grad2) {
            trical_sym_gradient(n, s.r, t);
            for (int a = 0; a < 6; a++) gq[a] += t[a];
            for (int i = 0; i < 3; i++) gq[6 + i] += s.r[i];
        }
    }
    /* Marquardt damping of A's diagonal: |N_a|^2 summed, and N for the offset. */
    const trical_real diagA[ML_P] = {nn[0], nn[1], nn[2], nn[0] + nn[1], nn[0] + nn[2], nn[1] + nn[2],
                                     (trical_real)p->n, (trical_real)p->n, (trical_real)p->n};
    for (int a = 0; a < ML_P; a++) {
        S[ML_P * a + a] += mu * diagA[a];
        for (int b = 0; b < a; b++) S[ML_P * a + b] = S[ML_P * b + a];
    }
    if (grad2) {
        *grad2 = 4 * (gd2 + trical_model_gradient2(model, gq)); /* grad C = 2 J^T r (gq is -J_q^T r: one sign) */
    }
    return TRICAL_OK;
}

/* Pass 2: back-substitute the direction steps for the parameter step dq at
 * damping mu, write the trial directions and return the trial cost. */
static trical_real ml_trial(const trical_problem *p, const trical_real q[ML_P], const trical_real dq[ML_P],
                            const trical_real *dirs, trical_real mu, trical_real *dirs_out) {
    trical_real T[3][3], dT[3][3], Tt[3][3], qt[ML_P], cost = 0;
    for (int a = 0; a < ML_P; a++) qt[a] = q[a] + dq[a];
    ml_matrix(q, T);
    ml_matrix(dq, dT);
    ml_matrix(qt, Tt);
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3], inv[3], x[3], dTn[3], nt[3], Tnt[3];
        const trical_real *n = dirs + 3 * k;
        ml_sample s;
        trical_problem_scaled(p, k, z);
        ml_eval(T, q + 6, z, n, &s);
        if (!ml_block_inverse(&s, mu, inv)) return (trical_real)NAN; /* pass 1 would have failed */
        /* x = r + J_q dq = r - dT n - dh;  d = -D^-1 J_d^T x = D^-1 G^T x. */
        trical_mat3_vec(dT, n, dTn);
        for (int i = 0; i < 3; i++) x[i] = s.r[i] - dTn[i] - dq[6 + i];
        trical_real t1 = dot3(s.g1, x), t2 = dot3(s.g2, x);
        trical_real d1 = inv[0] * t1 + inv[1] * t2, d2 = inv[1] * t1 + inv[2] * t2;
        for (int i = 0; i < 3; i++) nt[i] = n[i] + d1 * s.e1[i] + d2 * s.e2[i];
        ml_normalize(nt);
        memcpy(dirs_out + 3 * k, nt, sizeof nt);
        trical_mat3_vec(Tt, nt, Tnt);
        for (int i = 0; i < 3; i++) {
            trical_real e = z[i] - Tnt[i] - qt[6 + i];
            cost += e * e;
        }
    }
    return cost;
}

static trical_real ml_cost(const trical_problem *p, const trical_real q[ML_P], const trical_real *dirs) {
    trical_real T[3][3], cost = 0;
    ml_matrix(q, T);
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3], Tn[3];
        trical_problem_scaled(p, k, z);
        trical_mat3_vec(T, dirs + 3 * k, Tn);
        for (int i = 0; i < 3; i++) {
            trical_real e = z[i] - Tn[i] - q[6 + i];
            cost += e * e;
        }
    }
    return cost;
}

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
    if (st != TRICAL_OK) return st;
    const int gn_iterations = report->iterations;
    /* gn's cost has the degenerate minimum H -> 0 (NOTES.md), C has not: when gn
     * collapsed (calibrate.c's test), ml starts from the initial estimate instead,
     * in the symmetric gauge. */
    trical_real sv_start[3], sv_gn[3];
    trical_mat3_singular_values(start.H, sv_start);
    trical_mat3_singular_values(estimate->H, sv_gn);
    if (!(sv_gn[0] >= s->collapse_ratio * sv_start[0])) {
        *estimate = start;
        st = trical_model_estimate(s->model, estimate);
        if (st != TRICAL_OK) return st;
    }

    /* Phase 2 start: T = H^-1 (symmetric, gn's gauge), h = H^-1 v, n_k = normalize(H z_k - v). */
    trical_real H[3][3], T[3][3], hv[3], q[ML_P];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) H[i][j] = (trical_real)0.5 * (estimate->H[i][j] + estimate->H[j][i]);
    st = trical_mat3_inverse(H, T);
    if (st != TRICAL_OK) return st;
    trical_mat3_vec(T, estimate->v, hv);
    const trical_real q0[ML_P] = {T[0][0], T[1][1], T[2][2], T[0][1], T[0][2], T[1][2], hv[0], hv[1], hv[2]};
    memcpy(q, q0, sizeof q);
    trical_real *dirs = work, *trial = dirs + 3 * p->n;
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3], w[3];
        trical_problem_scaled(p, k, z);
        trical_mat3_vec(H, z, w);
        for (int i = 0; i < 3; i++) w[i] -= estimate->v[i];
        ml_normalize(w);
        memcpy(dirs + 3 * k, w, sizeof w);
    }
    trical_real C = ml_cost(p, q, dirs);
    if (trace && trace->length == (size_t)gn_iterations + 1) {
        trace->length--; /* entry g: C at the ml start instead of gn's F there */
        trical_trace_push(trace, C, (trical_real)NAN);
    }

    const trical_real gradient_limit = s->gradient_tolerance * TRICAL_SQRT((trical_real)p->n);
    trical_real mu = ML_MU_START;
    report->iterations = gn_iterations;
    report->stop_reason = TRICAL_STOP_MAX_ITERATIONS;
    for (int it = gn_iterations + 1; it <= s->max_iterations; it++) {
        trical_real S[ML_P * ML_P], rhs[ML_P], grad2;
        st = ml_normal(p, s->model, q, dirs, mu, S, rhs, &grad2);
        if (st != TRICAL_OK) return st;
        if (TRICAL_SQRT(grad2) <= gradient_limit) {
            report->stop_reason = TRICAL_STOP_GRADIENT;
            break;
        }
        /* Damp until a step decreases C. */
        int accepted = 0;
        trical_real dq[ML_P], C_trial = C;
        for (;;) {
            if (trical_model_solve(s->model, S, rhs, dq) == TRICAL_OK) {
                C_trial = ml_trial(p, q, dq, dirs, mu, trial);
                if (C_trial <= C) {
                    accepted = 1;
                    break;
                }
                /* C rose by rounding only: at its minimum to working precision (as in gn). */
                if (C_trial - C <= s->relative_tolerance * C) break;
            }
            mu *= 10;
            if (mu > ML_MU_MAX) break;
            st = ml_normal(p, s->model, q, dirs, mu, S, rhs, NULL);
            if (st != TRICAL_OK) return st;
        }
        if (!accepted) {
            report->stop_reason = mu <= ML_MU_MAX ? TRICAL_STOP_RELATIVE_DECREASE : TRICAL_STOP_STALLED;
            break;
        }
        mu = mu / 10 > ML_MU_MIN ? mu / 10 : ML_MU_MIN;
        trical_real C_prev = C, *swap = dirs;
        for (int a = 0; a < ML_P; a++) q[a] += dq[a];
        dirs = trial;
        trial = swap;
        C = C_trial;
        report->iterations = it;
        trical_trace_push(trace, C, (trical_real)NAN);
        if (C_prev - C <= s->relative_tolerance * C_prev) {
            report->stop_reason = TRICAL_STOP_RELATIVE_DECREASE;
            break;
        }
    }
    report->final_cost = C;
    report->converged = trical_stop_converged(report->stop_reason);

    /* H = T^-1, v = T^-1 h. */
    ml_matrix(q, T);
    st = trical_mat3_inverse(T, H);
    if (st != TRICAL_OK) return st;
    memcpy(estimate->H, H, sizeof H);
    trical_mat3_vec(H, q + 6, estimate->v);
    return TRICAL_OK;
}

const trical_solver trical_solver_ml = {TRICAL_METHOD_ML, "ml", ml_workspace, ml_solve};
