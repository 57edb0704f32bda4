/**
 * @file fit_unjudged.c
 * @brief trical_fit_unjudged (trical_fit.h): the scaled problem, the algebraic ellipsoid fit
 *        (ellipsoid.c) and the unscaling, the same steps trical_calibrate() takes for the method
 *        "ellipsoid" and the full model, without its judgment. Its own object: a firmware that
 *        calls only trical_calibrate() does not link it, and one that calls only it links none of
 *        the judgment.
 */
#include "config.h"
#include "problem.h"
#include "trical_fit.h"

trical_status trical_fit_unjudged(const trical_real *samples, size_t n, trical_real matrix[3][3],
                                  trical_real offset[3]) {
    if (!samples || !matrix || !offset) return TRICAL_ERROR_NULL_ARGUMENT;
    if (n < TRICAL_MIN_SAMPLES) return TRICAL_ERROR_TOO_FEW_SAMPLES;
    trical_problem p;
    trical_status st = trical_problem_init(&p, samples, n);
    if (st != TRICAL_OK) return st;
    if (p.unique < (size_t)trical_model_parameters(TRICAL_MODEL_FULL)) return TRICAL_ERROR_TOO_FEW_SAMPLES;
    trical_estimate e;
    st = trical_ellipsoid_fit(&p, TRICAL_MODEL_FULL, &e);
    if (st != TRICAL_OK) return st;
    return trical_problem_unscale(&p, &e, TRICAL_CANONICAL_SYMMETRIC, matrix, offset);
}
