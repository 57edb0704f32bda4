/**
 * @file solver_quartic.c
 * @brief Method `quartic`: the paper's baseline, Algorithm 1 on J0(x) of eq. 7
 *        over x = [vec(T), h, n_1..n_N], returning H = T^-1, v = T^-1 h.
 */
#include "problem.h"
#include "solver.h"
#include "descent.h"

#include <string.h>

static size_t quartic_workspace(size_t n) {
    return (TRICAL_X_SIZE(n) + TRICAL_DESCENT_WORK(n)) * sizeof(trical_real);
}

static trical_status quartic_solve(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                                   void *work, size_t work_bytes, trical_trace *trace,
                                   trical_solver_report *report) {
    (void)work_bytes;
    trical_real *x = work, hv[12];
    memcpy(hv, estimate->H, 9 * sizeof *hv);
    memcpy(hv + 9, estimate->v, 3 * sizeof *hv);
    trical_status st = trical_params_invert(hv, x); /* T = H^-1, h = H^-1 v */
    if (st != TRICAL_OK) return st;
    for (size_t k = 0; k < p->n; k++) trical_problem_scaled(p, k, x + 12 + 3 * k);
    trical_descent(p, s, trical_cost_j0, trical_cost_j, x, x + TRICAL_X_SIZE(p->n), trace, report);
    st = trical_params_invert(x, hv);
    if (st != TRICAL_OK) return st;
    memcpy(estimate->H, hv, 9 * sizeof *hv);
    memcpy(estimate->v, hv + 9, 3 * sizeof *hv);
    return TRICAL_OK;
}

const trical_solver trical_solver_quartic = {TRICAL_METHOD_QUARTIC, "quartic", quartic_workspace, quartic_solve};
