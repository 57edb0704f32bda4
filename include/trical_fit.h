/**
 * @file trical_fit.h
 * @brief The closed-form ellipsoid fit alone, unjudged: for a firmware with no room for the judgment.
 */
#ifndef TRICAL_TRICAL_FIT_H
#define TRICAL_TRICAL_FIT_H

#include "trical_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ================================================================ the fit alone (src/fit_unjudged.c)
 * The algebraic ellipsoid fit of trical_calibrate()'s method "ellipsoid" with the full model, in the
 * symmetric form, and nothing else: no solver refinement, no coverage, no standard errors, no verdict.
 * NOTHING SAYS WHETHER THE READINGS SUPPORT IT: a 10-degree cone of readings gets an answer as
 * confident as a full sphere's. Use it only where the readings are known to cover the sphere (a
 * device whose calibration procedure is fixed and was validated with trical_calibrate()); otherwise
 * use trical_calibrate(), whose verdict says when not to trust the result. Its flash is what the
 * firmware page's "fit only" line measures (run-qemu.sh). */

/**
 * The unjudged ellipsoid fit of n readings (row-major, n x 3, input units): matrix M (field per
 * input unit, symmetric) and offset b (input units), calibrated = M (y - b).
 * @return TRICAL_OK; TRICAL_ERROR_NULL_ARGUMENT; TRICAL_ERROR_TOO_FEW_SAMPLES (fewer than 9 readings,
 *         exact repeats counted once); TRICAL_ERROR_NONFINITE_INPUT; TRICAL_ERROR_OUT_OF_RANGE;
 *         TRICAL_ERROR_DEGENERATE_INPUT (the readings lie in a plane or on a line);
 *         TRICAL_ERROR_NOT_ELLIPSOID (the quadric through them is no ellipsoid).
 */
trical_status trical_fit_unjudged(const trical_real *samples, size_t n, trical_real matrix[3][3],
                                  trical_real offset[3]);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_FIT_H */
