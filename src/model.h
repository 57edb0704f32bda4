/**
 * @file model.h
 * @brief The models (full, diagonal, offset): their parameters q, subspace and the factored normal
 *        equations in it (model.c).
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_MODEL_H
#define TRICAL_MODEL_H

#include "normal.h"
#include "problem.h"

/** q = [H11 H22 H33 H12 H13 H23 v1 v2 v3] (symmetric H) to an estimate and back. */
void trical_estimate_from_q(const trical_real q[TRICAL_NORMAL_P], trical_estimate *e);
void trical_estimate_to_q(const trical_estimate *e, trical_real q[TRICAL_NORMAL_P]);


/** The Cholesky factor P^T A P = R^T R of a model's normal equations (model.c). */
typedef struct {
    int m;                            /**< the model's parameters */
    const trical_real *R;             /**< R (m x m, packed), in the storage of the A factored */
    trical_real inv[TRICAL_NORMAL_P]; /**< 1 / R_jj */
} trical_model_factor;

/**
 * Factors P^T A P for the 9x9 symmetric A (packed), in place: A is destroyed, and holds R
 * for as long as f is used. TRICAL_ERROR_SINGULAR when P^T A P is not positive definite at
 * working precision.
 */
trical_status trical_model_factorize(trical_model model, trical_real A[TRICAL_NORMAL_TRI], trical_model_factor *f);

/** The step dq = P (P^T A P)^-1 P^T g of a factored model (g, dq in q's layout; dq may alias g). */
void trical_model_step(const trical_model_factor *f, trical_model model, const trical_real g[TRICAL_NORMAL_P],
                       trical_real dq[TRICAL_NORMAL_P]);

/** Column c (< f->m) of S = P R^-1, so that P (P^T A P)^-1 P^T = S S^T: with A = J^T J, the
 *  covariance of q per unit residual variance is the sum of s s^T over the columns. */
void trical_model_root_column(const trical_model_factor *f, trical_model model, int c, trical_real s[TRICAL_NORMAL_P]);

/** Factor and step: dq = P (P^T A P)^-1 P^T g (A destroyed). */
trical_status trical_model_solve(trical_model model, trical_real A[TRICAL_NORMAL_TRI], const trical_real g[TRICAL_NORMAL_P],
                                 trical_real dq[TRICAL_NORMAL_P]);

/** |P^T g|^2: the squared length of a gradient g (q's layout) within the model. */
trical_real trical_model_gradient2(trical_model model, const trical_real g[TRICAL_NORMAL_P]);

/** Projects q onto the model's subspace (off-diagonals 0; for offset, the diagonal's mean). */
void trical_model_project(trical_model model, trical_real q[TRICAL_NORMAL_P]);

/** e in the symmetric gauge and the model's subspace, with the centre H^-1 v kept. */
trical_status trical_model_estimate(trical_model model, trical_estimate *e);

/** Projects the gradient of a row-major 3x3 matrix (paper, quartic) onto the model's subspace. */
void trical_model_project_gradient(trical_model model, trical_real g[9]);

#endif /* TRICAL_MODEL_H */
