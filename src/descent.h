/**
 * @file descent.h
 * @brief The penalty functions J (eq. 11) and J0 (eq. 7) and the gradient descent of Algorithm 1 (paper,
 *        quartic).
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_DESCENT_H
#define TRICAL_DESCENT_H

#include "problem.h"
#include "solver.h"

/**
 * x layout for both penalty functions: 9 matrix entries (row-major), 3 vector
 * entries, then n_1..n_N (3 each). For J (eq. 11) the matrix is H and the
 * vector v; for J0 (eq. 7) they are T and h.
 */
#define TRICAL_X_SIZE(n) (12 + 3 * (n))

/**
 * A penalty function of x = [params (12), n_1..n_N] with the params and the
 * directions passed apart, so that the other formulation can be evaluated at
 * the same n_k. grad (if not NULL) receives the TRICAL_X_SIZE(n) derivatives.
 */
typedef trical_real (*trical_cost_fn)(const trical_problem *p, trical_real lambda, const trical_real params[12],
                                       const trical_real *n_dirs, trical_real *grad);

/** J of eq. 11, params = [vec(H) row-major, v]; gradient with NOTES.md errata 1 and 3. */
trical_real trical_cost_j(const trical_problem *p, trical_real lambda, const trical_real params[12],
                          const trical_real *n_dirs, trical_real *grad);

/** J0 of eq. 7, params = [vec(T) row-major, h]; gradient with NOTES.md erratum 2. */
trical_real trical_cost_j0(const trical_problem *p, trical_real lambda, const trical_real params[12],
                           const trical_real *n_dirs, trical_real *grad);

/**
 * (H, v) <-> (T, h): out matrix = in matrix^-1, out vector = in matrix^-1 in vector.
 * The same map takes eq. 9's parameters to eq. 5's and back.
 */
trical_status trical_params_invert(const trical_real in[12], trical_real out[12]);

/** Reals of work memory trical_descent() needs. */
#define TRICAL_DESCENT_WORK(n) (3 * TRICAL_X_SIZE(n))

/**
 * Gradient descent with backtracking (Armijo) line search: Algorithm 1 with
 * NOTES.md errata 4 and 5, on cost over x (TRICAL_X_SIZE(n) entries, updated
 * in place). Each line search starts from min(t0, t_last / beta). When other
 * is not NULL, it is evaluated at every iterate (after trical_params_invert)
 * into trace->cost_other. work holds TRICAL_DESCENT_WORK(n) reals.
 */
void trical_descent(const trical_problem *p, const trical_settings *s, trical_cost_fn cost, trical_cost_fn other,
                    trical_real *x, trical_real *work, trical_trace *trace, trical_solver_report *report);

#endif /* TRICAL_DESCENT_H */
