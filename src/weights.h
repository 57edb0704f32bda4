/**
 * @file weights.h
 * @brief Robust estimation (weights.c): the trimmed start and iteratively reweighted least squares.
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_WEIGHTS_H
#define TRICAL_WEIGHTS_H

#include "solver.h"

/**
 * The robust start (weights.c): from the initial estimate e (on every reading), concentration
 * steps of the model's ellipsoid fit (magnetometer) or of gn (accelerometer) on the three
 * quarters of the readings (rails excluded) with the smallest |residual| at the previous step.
 * *p is calibrate.c's problem (its weights off on entry, reset per model tried); its weights
 * are off on return.
 */
void trical_weights_start(trical_problem *p, const trical_settings *s, trical_estimate *e);

/**
 * Iteratively reweighted least squares with the solver on *p (weights.c): weights at e,
 * solve, until the estimate moves by less than a hundredth of its noise. On return p's
 * weights are those at the solution (p->kept set). Report as the solver's (iterations summed).
 */
trical_status trical_weights_solve(trical_problem *p, const trical_settings *s, const trical_solver *solver,
                                   trical_estimate *e, void *work, size_t work_bytes, trical_trace *trace,
                                   trical_solver_report *report);

#endif /* TRICAL_WEIGHTS_H */
