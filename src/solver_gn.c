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
 *        9x9 normal equations (packed) at the trial point; no memory beyond the readings.
 *        It stops when a step decreases F by at most relative_tolerance F, or
 *        when the model |r + J delta|^2 promises no more than that for the next
 *        step, or ("settled") when that step would move q by less than
 *        step_tolerance of its standard errors: the pass to take it is saved.
 *
 * Parameters q = [H11 H22 H33 H12 H13 H23 v1 v2 v3]. With w = H z - v and
 * u = w / |w|: dr/dHii = u_i z_i, dr/dHij = u_i z_j + u_j z_i, dr/dv = -u.
 */
#include "config.h"
#include "linalg.h"
#include "normal.h"
#include "problem.h"
#include "model.h"
#include "solver.h"
#include "test_hooks.h"
#include "lm.h"

#include <string.h>

#define GN_P TRICAL_NORMAL_P
/* Nearly undamped at first (Nielsen's tau = 1e-6 for a good start): the initial estimates are
 * close, and a step damped by mu leaves about mu times the initial error behind, which at 1e-3
 * cost large data sets one more pass. */
#define GN_MU_START ((trical_real)1e-6)
#define GN_MU_MAX ((trical_real)1e12)

/* One sample at e: returns r = |H z - v| - 1 and puts dr/dq into d (zeros where H z = v,
 * where r is not differentiable). weight scales both (0 for the unused lanes of a block).
 * Branch-free, so that a block of them vectorises. */
static inline trical_real gn_residual(const trical_estimate *e, const trical_real z[3], trical_real weight,
                                      trical_real d[GN_P][TRICAL_LANES], int lane) {
    trical_real w[3];
    trical_mat3_vec(e->H, z, w);
    TRICAL_UNROLL
    for (int i = 0; i < 3; i++) w[i] -= e->v[i];
    trical_real norm = TRICAL_SQRT(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    const trical_real inv = norm > 0 ? weight / norm : 0;
    trical_real u[3] = {w[0] * inv, w[1] * inv, w[2] * inv}, g[6];
    trical_sym_gradient(u, z, g); /* dr/dH: r depends on H through u^T H z */
    TRICAL_UNROLL
    for (int i = 0; i < 6; i++) d[i][lane] = g[i];
    d[6][lane] = -u[0];
    d[7][lane] = -u[1];
    d[8][lane] = -u[2];
    return (norm - 1) * weight;
}

trical_real trical_gn_residual(const trical_real q[9], const trical_real z[3], trical_real dr_dq[9]) {
    trical_estimate e;
    trical_real d[GN_P][TRICAL_LANES];
    trical_estimate_from_q(q, &e);
    trical_real r = gn_residual(&e, z, 1, d, 0);
    if (dr_dq)
        for (int i = 0; i < GN_P; i++) dr_dq[i] = d[i][0];
    return r;
}

/* F(q), and into ne the lanes of the normal equations at q (trical_normal_sum adds them). */
TRICAL_PASS trical_real trical_gn_pass(const trical_problem *p, const trical_real q[GN_P], trical_normal *ne) {
    enum { L = TRICAL_LANES };
    trical_estimate e;
    trical_estimate_from_q(q, &e);
    memset(ne, 0, sizeof *ne);
    trical_real cost[L] = {0};
    for (size_t k0 = 0; k0 < p->n; k0 += 2 * L) { /* two blocks a sweep over the sums */
        trical_real d[2][GN_P][L], r[2][L];
        for (int h = 0; h < 2; h++) {
            const size_t kb = k0 + (size_t)h * L;
            if (kb >= p->n) { /* past the readings: a block that adds nothing */
                memset(d[h], 0, sizeof d[h]);
                memset(r[h], 0, sizeof r[h]);
                continue;
            }
            trical_real z[3][L], valid[L];
            trical_problem_block(p, kb, z, valid);
            for (int l = 0; l < L; l++) {
                const trical_real zl[3] = {z[0][l], z[1][l], z[2][l]};
                r[h][l] = gn_residual(&e, zl, valid[l], d[h], l);
                cost[l] += r[h][l] * r[h][l];
            }
        }
        trical_normal_add2(ne, d[0], r[0], d[1], r[1]);
    }
    return trical_lanes_sum(cost);
}

trical_real trical_gn_normal(const trical_problem *p, const trical_estimate *e, trical_real JtJ[TRICAL_NORMAL_TRI]) {
    trical_real q[GN_P], Jtr[GN_P];
    trical_normal ne;
    trical_estimate_to_q(e, q);
    const trical_real F = trical_gn_pass(p, q, &ne);
    trical_normal_sum(&ne, JtJ, Jtr);
    return F;
}

/* q of the symmetric gauge of any initial estimate, in the model's subspace. */
static trical_status gn_from_estimate(const trical_estimate *e_in, trical_model model, trical_real q[GN_P]) {
    trical_estimate e = *e_in;
    trical_status st = trical_model_estimate(model, &e);
    if (st != TRICAL_OK) return st;
    trical_estimate_to_q(&e, q);
    return TRICAL_OK;
}

static size_t gn_workspace(size_t n) {
    (void)n;
    return 0;
}

/* gn's state for the driver (lm.h): the point q, J^T J (in the report: at the solution the
 * uncertainty takes it from there), rhs = -J^T r, and the trial point. */
typedef struct {
    const trical_problem *p;
    trical_real q[GN_P], *JtJ, rhs[GN_P], trial[GN_P];
    /* The lanes of a pass's normal equations, and (while no pass runs) the damped system,
     * factored in place: one buffer for both. */
    union {
        trical_normal ne;
        trical_real A[TRICAL_NORMAL_TRI];
    } pass;
} gn_state;

/* The sums of the pass in g->pass.ne, added into J^T J and rhs. */
static void gn_sums(gn_state *g) {
    trical_normal_sum(&g->pass.ne, g->JtJ, g->rhs);
    for (int i = 0; i < GN_P; i++) g->rhs[i] = -g->rhs[i];
}

static trical_real gn_gradient(void *ctx) {
    const gn_state *g = ctx;
    return TRICAL_SQRT(4 * trical_model_gradient2(g->p->model, g->rhs)); /* grad F = 2 J^T r, in the model */
}

/* Marquardt's scaling by diag(J^T J). */
static trical_status gn_step(void *ctx, trical_real mu, trical_real delta[GN_P]) {
    gn_state *g = ctx;
    return trical_lm_step(g->p->model, g->JtJ, g->rhs, mu, g->pass.A, delta);
}

/* F(q) - |r + J delta|^2 = -(2 delta^T J^T r + delta^T J^T J delta). */
static trical_real gn_decrease(void *ctx, const trical_real delta[GN_P]) {
    const gn_state *g = ctx;
    return trical_lm_decrease(g->JtJ, g->rhs, 0, delta);
}

static trical_status gn_trial(void *ctx, const trical_real delta[GN_P], trical_real *cost) {
    gn_state *g = ctx;
    for (int i = 0; i < GN_P; i++) g->trial[i] = g->q[i] + delta[i];
    *cost = trical_gn_pass(g->p, g->trial, &g->pass.ne);
    return TRICAL_OK;
}

static void gn_accept(void *ctx, const trical_real delta[GN_P]) {
    gn_state *g = ctx;
    (void)delta;
    memcpy(g->q, g->trial, sizeof g->q);
    gn_sums(g);
}

static const trical_lm_pass gn_lm = {GN_MU_START * (trical_real)1e-6, GN_MU_MAX, 1, gn_gradient, gn_step,
                                     gn_decrease, gn_trial, gn_accept, NULL, NULL};

static trical_status gn_solve(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                              void *work, size_t work_bytes, trical_trace *trace, trical_solver_report *report) {
    (void)work;
    (void)work_bytes;
    gn_state g;
    g.p = p;
    g.JtJ = report->normal;
    trical_status st = gn_from_estimate(estimate, p->model, g.q);
    if (st != TRICAL_OK) return st;
    /* The settled rule: the length of a Gauss-Newton step delta in standard errors, with
     * Cov(q) = sigma^2 (J^T J)^-1 and sigma^2 estimated by F / (N - p) (p the model's parameters),
     * is (delta^T J^T J delta / sigma^2)^(1/2), where delta^T J^T J delta is the step's model
     * decrease. Noise-free data (sigma -> 0) still run to working precision. No readings beyond
     * the parameters (six pose means for the diagonal model): no noise to measure a step
     * against, and the fit is exact: the rule is off. */
    const int params = trical_model_parameters(p->model);
    const trical_real settled_limit =
        p->n > (size_t)params ? s->solver.step_tolerance * s->solver.step_tolerance / (trical_real)(p->n - (size_t)params) : 0; /* x F */
    const trical_real F = trical_gn_pass(p, g.q, &g.pass.ne);
    gn_sums(&g);
    if (trace) trace->length = 0;
    trical_trace_push(trace, F, (trical_real)NAN);
    trical_lm_run(&gn_lm, &g, p, s, F, GN_MU_START, settled_limit, 1, trace, report);
    report->has_normal = 1; /* J^T J and F are those of q: the uncertainty needs no pass of its own */
    report->normal_cost = report->final_cost;
    trical_estimate_from_q(g.q, estimate);
    return TRICAL_OK;
}

const trical_solver trical_solver_gn = {TRICAL_METHOD_GN, "gn", gn_workspace, gn_solve};
