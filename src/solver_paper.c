/**
 * @file solver_paper.c
 * @brief Method `paper`: Algorithm 1 on J(x) of eq. 11 over
 *        x = [vec(H), v, n_1..n_N], n_k initialized to the scaled readings (step 2).
 */
#include "problem.h"
#include "solver.h"
#include "descent.h"

#include <string.h>

static size_t paper_workspace(size_t n) { return (TRICAL_X_SIZE(n) + TRICAL_DESCENT_WORK(n)) * sizeof(trical_real); }

static trical_status paper_solve(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                                 void *work, size_t work_bytes, trical_trace *trace, trical_solver_report *report) {
    (void)work_bytes;
    trical_real *x = work;
    memcpy(x, estimate->H, 9 * sizeof *x);
    memcpy(x + 9, estimate->v, 3 * sizeof *x);
    for (size_t k = 0; k < p->n; k++) trical_problem_scaled(p, k, x + 12 + 3 * k);
    trical_descent(p, s, trical_cost_j, trical_cost_j0, x, x + TRICAL_X_SIZE(p->n), trace, report);
    memcpy(estimate->H, x, 9 * sizeof *x);
    memcpy(estimate->v, x + 9, 3 * sizeof *x);
    return TRICAL_OK;
}

const trical_solver trical_solver_paper = {TRICAL_METHOD_PAPER, "paper", paper_workspace, paper_solve};
