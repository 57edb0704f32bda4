/**
 * @file lm.h
 * @brief The Levenberg-Marquardt driver of `gn` and `ml`: damping, acceptance and stop rules
 *        in one place; each solver gives its pass through a small table of functions.
 *
 * An iteration: the gradient stop; then damped steps (mu, times 10 on each rejected try) until a
 * trial point's cost does not exceed the current one. The least damped try of an iteration
 * (attempt 0) may stop first, its trial pass saved: when the model's decrease is at most
 * relative_tolerance F (rounding: TRICAL_STOP_RELATIVE_DECREASE); with `settled`, when it is at
 * most settled_limit F (the step a small fraction of a standard error: TRICAL_STOP_SETTLED);
 * with `last`, when the step after this one would decrease F by rounding only (p <= p_last and
 * p^2 <= relative_tolerance F p_last): that step is taken with a cost-only pass and ends the run.
 * A trial whose cost rose by at most relative_tolerance F ends the damping (F is at its minimum
 * to working precision). An accepted step divides mu by 10 (down to mu_min) and stops the run
 * when it decreased F by at most relative_tolerance F. mu beyond mu_max: TRICAL_STOP_STALLED.
 *
 * The driver is inlined into each solver, so that a build holding only `gn` (firmware) carries
 * none of the rules it does not use, and the calls through the table become direct calls.
 */
#ifndef TRICAL_LM_H
#define TRICAL_LM_H

#include "config.h"
#include "linalg.h"
#include "normal.h"
#include "problem.h"
#include "model.h"
#include "solver.h"

#include <string.h>

/** A solver's pass for the driver; ctx is the solver's state (its point, sums and trial). */
typedef struct {
    trical_real mu_min, mu_max; /**< the damping's floor and its limit (beyond it: stalled) */
    int settled;                /**< 1: the settled rule (gn) */
    /** |grad F| at the current point, from its sums. */
    trical_real (*gradient)(void *ctx);
    /** The step damped by mu at the current point; not TRICAL_OK: damp more. */
    trical_status (*step)(void *ctx, trical_real mu, trical_real delta[TRICAL_NORMAL_P]);
    /** The decrease of F the Gauss-Newton model predicts for the step. */
    trical_real (*decrease)(void *ctx, const trical_real delta[TRICAL_NORMAL_P]);
    /** The pass at the current point + delta: its cost; its sums kept for accept. Not TRICAL_OK:
     *  damp more. */
    trical_status (*trial)(void *ctx, const trical_real delta[TRICAL_NORMAL_P], trical_real *cost);
    /** The trial point becomes the current one, with its sums. */
    void (*accept)(void *ctx, const trical_real delta[TRICAL_NORMAL_P]);
    /** The last-step rule (ml; NULL: off): the cost at the current point + delta alone. */
    trical_status (*last)(void *ctx, const trical_real delta[TRICAL_NORMAL_P], trical_real *cost);
    /** With last: the current point moves by delta (no sums: the run ends). */
    void (*move)(void *ctx, const trical_real delta[TRICAL_NORMAL_P]);
} trical_lm_pass;

#if defined(__GNUC__)
#define TRICAL_LM_INLINE static inline __attribute__((always_inline))
#else
#define TRICAL_LM_INLINE static inline
#endif

/**
 * Runs iterations first .. s->solver.max_iterations from the current point of ctx (cost F, damping mu).
 * Sets report's iterations (first - 1 when none is accepted), stop_reason, final_cost and
 * converged; pushes F after each accepted step onto trace.
 */
TRICAL_LM_INLINE void trical_lm_run(const trical_lm_pass *pass, void *ctx, const trical_problem *p,
                                    const trical_settings *s, trical_real F, trical_real mu,
                                    trical_real settled_limit, int first, trical_trace *trace,
                                    trical_solver_report *report) {
    const trical_real gradient_limit = s->solver.gradient_tolerance * TRICAL_SQRT((trical_real)p->n);
    const trical_real rel = s->solver.relative_tolerance;
    trical_real last_decrease = 0; /* F's decrease in the last accepted step */
    report->iterations = first - 1;
    report->stop_reason = TRICAL_STOP_MAX_ITERATIONS;
    for (int it = first; it <= s->solver.max_iterations; it++) {
        if (trical_cancelled(s, it)) { report->stop_reason = TRICAL_STOP_CANCELLED; break; }
        if (pass->gradient(ctx) <= gradient_limit) {
            report->stop_reason = TRICAL_STOP_GRADIENT;
            break;
        }
        int accepted = 0, last_step = 0;
        trical_stop_reason settled = TRICAL_STOP_MAX_ITERATIONS; /* not settled */
        trical_real delta[TRICAL_NORMAL_P], F_trial = F;
        for (int attempt = 0; mu <= pass->mu_max; attempt++) {
            if (pass->step(ctx, mu, delta) == TRICAL_OK) {
                if (attempt == 0) {
                    const trical_real predicted = pass->decrease(ctx, delta);
                    if (predicted <= rel * F) {
                        settled = TRICAL_STOP_RELATIVE_DECREASE;
                        break;
                    }
                    if (pass->settled && predicted <= settled_limit * F) {
                        settled = TRICAL_STOP_SETTLED;
                        break;
                    }
                    if (pass->last && predicted <= last_decrease && predicted * predicted <= rel * F * last_decrease) {
                        last_step = 1;
                        break;
                    }
                }
                if (pass->trial(ctx, delta, &F_trial) == TRICAL_OK) {
                    if (F_trial <= F) {
                        accepted = 1;
                        break;
                    }
                    if (F_trial - F <= rel * F) break; /* rose by rounding only */
                }
            }
            mu *= 10;
        }
        if (last_step) {
            report->stop_reason = TRICAL_STOP_RELATIVE_DECREASE;
            trical_real F_last;
            if (pass->last(ctx, delta, &F_last) != TRICAL_OK || !(F_last <= F)) break; /* the point stays */
            pass->move(ctx, delta);
            F = F_last;
            report->iterations = it;
            trical_trace_push(trace, F, (trical_real)NAN);
            break;
        }
        if (!accepted) {
            if (settled != TRICAL_STOP_MAX_ITERATIONS)
                report->stop_reason = settled;
            else
                report->stop_reason = mu <= pass->mu_max ? TRICAL_STOP_RELATIVE_DECREASE : TRICAL_STOP_STALLED;
            break;
        }
        mu = mu / 10 > pass->mu_min ? mu / 10 : pass->mu_min;
        const trical_real F_prev = F;
        pass->accept(ctx, delta);
        F = F_trial;
        last_decrease = F_prev - F;
        report->iterations = it;
        trical_trace_push(trace, F, (trical_real)NAN);
        if (last_decrease <= rel * F_prev) {
            report->stop_reason = TRICAL_STOP_RELATIVE_DECREASE;
            break;
        }
    }
    report->final_cost = F;
    report->converged = trical_stop_converged(report->stop_reason);
}

/** The model's decrease of F for the step delta of S delta = rhs: extra + 2 delta^T rhs - delta^T S delta
 *  (extra: what the eliminated unknowns add, 0 for gn). */
static inline trical_real trical_lm_decrease(const trical_real S[TRICAL_NORMAL_TRI], const trical_real rhs[TRICAL_NORMAL_P],
                                             trical_real extra, const trical_real delta[TRICAL_NORMAL_P]) {
    trical_real sum = 0;
    for (int i = 0; i < TRICAL_NORMAL_P; i++) sum += delta[i] * rhs[i];
    return extra + 2 * sum - trical_tri_quadratic(S, TRICAL_NORMAL_P, delta);
}

/** The damped step (S + mu diag(S)) delta = rhs in the model's subspace, A the scratch for the
 *  damped system (factored in place). */
static inline trical_status trical_lm_step(trical_model model, const trical_real S[TRICAL_NORMAL_TRI],
                                           const trical_real rhs[TRICAL_NORMAL_P], trical_real mu,
                                           trical_real A[TRICAL_NORMAL_TRI], trical_real delta[TRICAL_NORMAL_P]) {
    memcpy(A, S, TRICAL_NORMAL_TRI * sizeof A[0]);
    for (int i = 0; i < TRICAL_NORMAL_P; i++) A[trical_tri(TRICAL_NORMAL_P, i, i)] += mu * S[trical_tri(TRICAL_NORMAL_P, i, i)];
    return trical_model_solve(model, A, rhs, delta);
}

#endif /* TRICAL_LM_H */
