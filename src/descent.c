/**
 * @file descent.c
 * @brief Algorithm 1 of the paper: gradient descent with backtracking line
 *        search, shared by the `paper` (J, eq. 11) and `quartic` (J0, eq. 7)
 *        methods so that Fig. 3 compares the formulations, not two loops.
 *
 * Errata applied (NOTES.md 4, 5): the update is x + t dx with the step t
 * found by the line search on J itself; the search starts each iteration
 * from min(t0, t_last / beta); the loop stops on the relative decrease of J,
 * on the gradient norm, or at the iteration cap, and says which.
 */
#include "config.h"
#include "problem.h"
#include "model.h"
#include "solver.h"
#include "descent.h"

#include <string.h>

static trical_real dot(const trical_real *a, const trical_real *b, size_t m) {
    trical_real s = 0;
    for (size_t i = 0; i < m; i++) s += a[i] * b[i];
    return s;
}

/* Trace entry: the cost, and the other formulation at the same iterate (eq. 9 <-> eq. 5). */
static void record(const trical_problem *p, const trical_settings *s, trical_cost_fn other, const trical_real *x,
                   trical_real cost, trical_trace *trace) {
    if (!trace || trace->length >= trace->capacity) return;
    trical_real q[12], value = (trical_real)NAN;
    if (trace->cost_other && other && trical_params_invert(x, q) == TRICAL_OK)
        value = other(p, s->solver.lambda, q, x + 12, NULL);
    trical_trace_push(trace, cost, value);
}

void trical_descent(const trical_problem *p, const trical_settings *s, trical_cost_fn cost, trical_cost_fn other,
                    trical_real *x, trical_real *work, trical_trace *trace, trical_solver_report *report) {
    const size_t m = TRICAL_X_SIZE(p->n);
    trical_real *g = work, *x_trial = work + m, *g_trial = work + 2 * m;
    const trical_real gradient_limit = s->solver.gradient_tolerance * TRICAL_SQRT((trical_real)p->n);
    trical_real J = cost(p, s->solver.lambda, x, x + 12, g);
    trical_model_project_gradient(p->model, g); /* the matrix moves within the model (model.c) */
    trical_real t = s->solver.initial_step;
    if (trace) trace->length = 0;
    record(p, s, other, x, J, trace);

    report->stop_reason = TRICAL_STOP_MAX_ITERATIONS;
    report->iterations = 0;
    for (int it = 1; it <= s->solver.max_iterations; it++) {
        if (trical_cancelled(s, it)) { report->stop_reason = TRICAL_STOP_CANCELLED; break; }
        trical_real g2 = dot(g, g, m);
        if (TRICAL_SQRT(g2) <= gradient_limit) {
            report->stop_reason = TRICAL_STOP_GRADIENT;
            break;
        }
        /* Step 5: backtrack until the Armijo condition J(x - t g) <= J(x) - a t |g|^2 holds. */
        trical_real J_trial = 0;
        int accepted = 0;
        for (int b = 0; b <= s->solver.max_backtracks; b++) {
            for (size_t i = 0; i < m; i++) x_trial[i] = x[i] - t * g[i];
            J_trial = cost(p, s->solver.lambda, x_trial, x_trial + 12, g_trial);
            trical_model_project_gradient(p->model, g_trial);
            if (J_trial <= J - s->solver.armijo_alpha * t * g2) {
                accepted = 1;
                break;
            }
            t *= s->solver.backtrack_beta;
        }
        if (!accepted) {
            report->stop_reason = TRICAL_STOP_STALLED;
            break;
        }
        /* Step 6 (erratum 4): x = x + t dx; the trial point and its gradient become current. */
        memcpy(x, x_trial, m * sizeof *x);
        memcpy(g, g_trial, m * sizeof *g);
        trical_real J_prev = J;
        J = J_trial;
        report->iterations = it;
        record(p, s, other, x, J, trace);
        t = t / s->solver.backtrack_beta < s->solver.initial_step ? t / s->solver.backtrack_beta : s->solver.initial_step;
        if (J_prev - J <= s->solver.relative_tolerance * J_prev) {
            report->stop_reason = TRICAL_STOP_RELATIVE_DECREASE;
            break;
        }
    }
    report->final_cost = J;
    report->converged = trical_stop_converged(report->stop_reason);
}
