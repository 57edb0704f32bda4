/**
 * @file solver.h
 * @brief The solver interface: the report, the table of solvers, the stop and trace helpers, and gn's
 *        pass that the pipeline reuses.
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_SOLVER_H
#define TRICAL_SOLVER_H

#include "normal.h"
#include "problem.h"

/** 1 when a stop reason is convergence: a tolerance stopped the solver (not the cap, not a stall). */
static inline int trical_stop_converged(trical_stop_reason reason) {
    return reason != TRICAL_STOP_MAX_ITERATIONS && reason != TRICAL_STOP_STALLED && reason != TRICAL_STOP_CANCELLED;
}

/** The per-iteration hook of every iterative solver (settings progress, trical.h): 1 when the
 *  caller cancels. A solver's loop calls it first thing in an iteration and, on 1, stops with
 *  stop reason TRICAL_STOP_CANCELLED (calibrate.c turns that into TRICAL_ERROR_CANCELLED). */
static inline int trical_cancelled(const trical_settings *s, int iteration) {
    return s->progress != NULL && s->progress(s->progress_context, iteration, s->solver.max_iterations) != 0;
}

/** Most readings trical_workspace_size() sizes a workspace for: every solver's workspace is at
 *  most 16 n + 64 reals (paper and quartic 12 n + 48, ml 6 n), which then fits in a size_t. */
#define TRICAL_WORKSPACE_MAX_READINGS ((SIZE_MAX / sizeof(trical_real) - 64) / 16)

/* --------------------------------------------------------------- solvers */

/** What an iterative solver reports besides its estimate. */
typedef struct {
    int iterations;
    int converged;
    trical_stop_reason stop_reason;
    trical_real final_cost;
    /* gn's normal equations J^T J and F at its solution (has_normal 1), so that the uncertainty
     * does not repeat the pass; 0 from every other solver (ml resets what its gn phase left). */
    int has_normal;
    trical_real normal_cost;
    trical_real normal[TRICAL_NORMAL_TRI]; /* packed */
} trical_solver_report;

/**
 * One solver: improves *estimate in place (it holds the initial estimate on
 * entry). work has at least workspace_size(n) bytes, aligned for trical_real.
 */
typedef struct {
    trical_method method;
    const char *name;
    size_t (*workspace_size)(size_t n);
    trical_status (*solve)(const trical_problem *p, const trical_settings *s, trical_estimate *estimate,
                           void *work, size_t work_bytes, trical_trace *trace, trical_solver_report *report);
} trical_solver;

/**
 * d(a^T S b)/dS for a symmetric S in the gauge of `gn` and `ml`, parameters
 * [S11 S22 S33 S12 S13 S23]: a_i b_i on the diagonal, a_i b_j + a_j b_i off it.
 */
static inline void trical_sym_gradient(const trical_real a[3], const trical_real b[3], trical_real out[6]) {
    out[0] = a[0] * b[0];
    out[1] = a[1] * b[1];
    out[2] = a[2] * b[2];
    out[3] = a[0] * b[1] + a[1] * b[0];
    out[4] = a[0] * b[2] + a[2] * b[0];
    out[5] = a[1] * b[2] + a[2] * b[1];
}

/** Append one entry (cost, and other for cost_other) to an optional trace; no-op when full or NULL. */
static inline void trical_trace_push(trical_trace *trace, trical_real cost, trical_real other) {
    if (!TRICAL_WITH_TRACE || !trace || trace->length >= trace->capacity) return;
    if (trace->cost) trace->cost[trace->length] = cost;
    if (trace->cost_other) trace->cost_other[trace->length] = other;
    trace->length++;
}

/** The solver of a method, or NULL. */
const trical_solver *trical_solver_find(trical_method method);

extern const trical_solver trical_solver_paper;
extern const trical_solver trical_solver_quartic;
extern const trical_solver trical_solver_ellipsoid;
extern const trical_solver trical_solver_gn;
extern const trical_solver trical_solver_ml;

/** gn's pass: F(q) = sum (|H z - v| - 1)^2, and into ne the lanes of its normal equations
 *  J^T J, J^T r at q (trical_normal_sum adds them). */
trical_real trical_gn_pass(const trical_problem *p, const trical_real q[TRICAL_NORMAL_P], trical_normal *ne);

/** gn's cost F at e, returned, and J^T J (packed) there: the pass and the lanes added. */
trical_real trical_gn_normal(const trical_problem *p, const trical_estimate *e, trical_real JtJ[TRICAL_NORMAL_TRI]);

#endif /* TRICAL_SOLVER_H */
