/**
 * @file solver_gn.c
 * @brief Method `gn`: the paper's quadratic formulation (10) with the unit-norm
 *        constraint kept exact. For fixed (H, v) the best n_k is
 *        (H z_k - v) / |H z_k - v|, which leaves
 *
 *            min over (H, v) of  F = sum_k (|H z_k - v| - 1)^2,
 *
 *        solved by Levenberg-Marquardt over a symmetric H (6 parameters, the
 *        gauge that fixes the unobservable rotation: every H is R P with P
 *        symmetric) and v (3). One pass over the data per iteration builds the
 *        9x9 normal equations at the trial point; no memory beyond the readings.
 *
 * Parameters q = [H11 H22 H33 H12 H13 H23 v1 v2 v3]. With w = H z - v and
 * u = w / |w|: dr/dHii = u_i z_i, dr/dHij = u_i z_j + u_j z_i, dr/dv = -u.
 */
#include "trical_internal.h"

#include <string.h>

#define GN_P 9
#define GN_MU_START ((trical_real)1e-3)
#define GN_MU_MAX ((trical_real)1e12)

static void gn_to_estimate(const trical_real q[GN_P], trical_estimate *e) {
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

/* One sample at e: the residual r = |H z - v| - 1 and, when d is not NULL, dr/dq
 * into d. Returns 0 (d untouched) when H z - v = 0, where r is not differentiable. */
static int gn_residual(const trical_estimate *e, const trical_real z[3], trical_real *r, trical_real d[GN_P]) {
    trical_real w[3];
    trical_mat3_vec(e->H, z, w);
    for (int i = 0; i < 3; i++) w[i] -= e->v[i];
    trical_real norm = TRICAL_SQRT(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    *r = norm - 1;
    if (!d || norm == 0) return 0;
    const trical_real inv = 1 / norm;
    trical_real u[3] = {w[0] * inv, w[1] * inv, w[2] * inv};
    trical_sym_gradient(u, z, d); /* dr/dH: r depends on H through u^T H z */
    d[6] = -u[0];
    d[7] = -u[1];
    d[8] = -u[2];
    return 1;
}

trical_real trical_gn_residual(const trical_real q[9], const trical_real z[3], trical_real dr_dq[9]) {
    trical_estimate e;
    trical_real r;
    gn_to_estimate(q, &e);
    if (!gn_residual(&e, z, &r, dr_dq) && dr_dq) memset(dr_dq, 0, GN_P * sizeof *dr_dq);
    return r;
}

/* Readings are summed in TRICAL_GN_LANES interleaved lanes (reading k into lane k mod L),
 * the lanes added at the end: a fixed order, so still deterministic, and a layout compilers
 * map to vector instructions (about 1.7x faster than one lane at L = 8 on x86-64 SSE2).
 * The accumulators take 65 L reals of stack; define it to 1 on a small-stack MCU. */
#ifndef TRICAL_GN_LANES
#define TRICAL_GN_LANES 8
#endif
#define GN_TRI (GN_P * (GN_P + 1) / 2) /* upper triangle of J^T J, row by row */

/* F(q), and when JtJ is not NULL the normal equations JtJ (9x9) and Jtr (9). */
static trical_real gn_pass(const trical_problem *p, const trical_real q[GN_P], trical_real *JtJ, trical_real *Jtr) {
    enum { L = TRICAL_GN_LANES };
    trical_estimate e;
    gn_to_estimate(q, &e);
    trical_real cost[L] = {0}, A[GN_TRI][L] = {{0}}, g[GN_P][L] = {{0}};
    for (size_t k0 = 0; k0 < p->n; k0 += L) {
        trical_real d[GN_P][L] = {{0}}, r[L] = {0};
        for (int l = 0; l < L && k0 + (size_t)l < p->n; l++) {
            trical_real z[3], dl[GN_P];
            trical_problem_scaled(p, k0 + (size_t)l, z);
            int differentiable = gn_residual(&e, z, &r[l], JtJ ? dl : NULL);
            cost[l] += r[l] * r[l];
            if (!differentiable) {
                r[l] = 0; /* a reading at H z = v contributes to F only */
                continue;
            }
            for (int i = 0; i < GN_P; i++) d[i][l] = dl[i];
        }
        if (!JtJ) continue;
        for (int i = 0, t = 0; i < GN_P; i++) {
            for (int l = 0; l < L; l++) g[i][l] += d[i][l] * r[l];
            for (int j = i; j < GN_P; j++, t++)
                for (int l = 0; l < L; l++) A[t][l] += d[i][l] * d[j][l];
        }
    }
    trical_real F = 0;
    for (int l = 0; l < L; l++) F += cost[l];
    if (JtJ) {
        for (int i = 0, t = 0; i < GN_P; i++) {
            Jtr[i] = 0;
            for (int l = 0; l < L; l++) Jtr[i] += g[i][l];
            for (int j = i; j < GN_P; j++, t++) {
                trical_real sum = 0;
                for (int l = 0; l < L; l++) sum += A[t][l];
                JtJ[GN_P * i + j] = JtJ[GN_P * j + i] = sum;
            }
        }
    }
    return F;
}

/* q of the symmetric gauge of any initial estimate. */
static trical_status gn_from_estimate(const trical_estimate *e_in, trical_real q[GN_P]) {
    trical_estimate e = *e_in;
    trical_status st = trical_estimate_symmetrize(&e);
    if (st != TRICAL_OK) return st;
    const trical_real init[GN_P] = {e.H[0][0], e.H[1][1], e.H[2][2], e.H[0][1], e.H[0][2],
                                    e.H[1][2], e.v[0],    e.v[1],    e.v[2]};
    memcpy(q, init, sizeof init);
    return TRICAL_OK;
}

static size_t gn_workspace(size_t n) {
    (void)n;
    return 0;
}

static trical_status gn_solve(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                              void *work, size_t work_bytes, trical_trace *trace, trical_solver_report *report) {
    (void)work;
    (void)work_bytes;
    trical_real q[GN_P], JtJ[GN_P * GN_P], Jtr[GN_P];
    trical_status st = gn_from_estimate(estimate, q);
    if (st != TRICAL_OK) return st;
    const trical_real gradient_limit = s->gradient_tolerance * TRICAL_SQRT((trical_real)p->n);
    trical_real F = gn_pass(p, q, JtJ, Jtr);
    trical_real mu = GN_MU_START;
    if (trace) trace->length = 0;
    trical_trace_push(trace, F, (trical_real)NAN);
    report->iterations = 0;
    report->stop_reason = TRICAL_STOP_MAX_ITERATIONS;
    for (int it = 1; it <= s->max_iterations; it++) {
        trical_real g2 = 0;
        for (int i = 0; i < GN_P; i++) g2 += 4 * Jtr[i] * Jtr[i]; /* grad F = 2 J^T r */
        if (TRICAL_SQRT(g2) <= gradient_limit) {
            report->stop_reason = TRICAL_STOP_GRADIENT;
            break;
        }
        /* Damp until a step decreases F (Marquardt's scaling by diag(J^T J)). */
        int accepted = 0;
        trical_real q_trial[GN_P], JtJ_trial[GN_P * GN_P], Jtr_trial[GN_P], F_trial = F;
        while (mu <= GN_MU_MAX) {
            trical_real A[GN_P * GN_P], delta[GN_P], rhs[GN_P];
            memcpy(A, JtJ, sizeof A);
            for (int i = 0; i < GN_P; i++) {
                A[GN_P * i + i] += mu * JtJ[GN_P * i + i];
                rhs[i] = -Jtr[i];
            }
            if (trical_cholesky_solve(A, GN_P, rhs, delta) == TRICAL_OK) {
                for (int i = 0; i < GN_P; i++) q_trial[i] = q[i] + delta[i];
                F_trial = gn_pass(p, q_trial, JtJ_trial, Jtr_trial);
                if (F_trial <= F) {
                    accepted = 1;
                    break;
                }
                /* F rose by rounding only: it is at its minimum to working precision, and
                 * more damping would only spend passes to confirm it. */
                if (F_trial - F <= s->relative_tolerance * F) break;
            }
            mu *= 10;
        }
        if (!accepted) {
            report->stop_reason = mu <= GN_MU_MAX ? TRICAL_STOP_RELATIVE_DECREASE : TRICAL_STOP_STALLED;
            break;
        }
        mu = mu / 10 > GN_MU_START * (trical_real)1e-6 ? mu / 10 : GN_MU_START * (trical_real)1e-6;
        trical_real F_prev = F;
        memcpy(q, q_trial, sizeof q);
        memcpy(JtJ, JtJ_trial, sizeof JtJ);
        memcpy(Jtr, Jtr_trial, sizeof Jtr);
        F = F_trial;
        report->iterations = it;
        trical_trace_push(trace, F, (trical_real)NAN);
        if (F_prev - F <= s->relative_tolerance * F_prev) {
            report->stop_reason = TRICAL_STOP_RELATIVE_DECREASE;
            break;
        }
    }
    report->final_cost = F;
    report->converged = report->stop_reason != TRICAL_STOP_MAX_ITERATIONS;
    gn_to_estimate(q, estimate);
    return TRICAL_OK;
}

const trical_solver trical_solver_gn = {TRICAL_METHOD_GN, "gn", gn_workspace, gn_solve};
