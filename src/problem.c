/**
 * @file problem.c
 * @brief Scaling the readings to unit field magnitude (NOTES.md, "Scale"):
 *        a rough offset and a scale, so that lambda and the step sizes of the
 *        solvers mean the same whatever the input units.
 */
#include "trical_internal.h"

#include <string.h>

/* Readings whose spread about their mean is flatter than this (smallest over largest
 * eigenvalue of the covariance) lie in a plane: a sphere fit is undetermined. */
#define TRICAL_PLANAR_RATIO ((trical_real)1e-3)

trical_status trical_problem_init(trical_problem *p, const trical_real *samples, size_t n, trical_sensor sensor) {
    p->samples = samples;
    p->n = n;
    /* Mean and covariance (two passes: the one-pass form loses digits on raw counts). */
    trical_real mean[3] = {0, 0, 0};
    for (size_t k = 0; k < n; k++)
        for (int i = 0; i < 3; i++) mean[i] += samples[3 * k + i];
    for (int i = 0; i < 3; i++) mean[i] /= (trical_real)n;
    trical_real cov[3][3] = {{0}};
    for (size_t k = 0; k < n; k++) {
        trical_real d[3] = {samples[3 * k] - mean[0], samples[3 * k + 1] - mean[1], samples[3 * k + 2] - mean[2]};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) cov[i][j] += d[i] * d[j];
    }
    trical_real w[3], V[3][3];
    trical_sym3_eigen(cov, w, V);
    if (!(w[0] > TRICAL_PLANAR_RATIO * w[2])) return TRICAL_ERROR_DEGENERATE_INPUT;

    if (sensor == TRICAL_SENSOR_ACCEL) {
        trical_real sum = 0;
        for (size_t k = 0; k < n; k++) {
            const trical_real *y = samples + 3 * k;
            sum += y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
        }
        p->center[0] = p->center[1] = p->center[2] = 0;
        p->scale = TRICAL_SQRT(sum / (trical_real)n);
    } else {
        /* Sphere fit in coordinates u = (y - mean) / spread: |u|^2 = 2 c.u + k, linear in (c, k). */
        trical_real spread = TRICAL_SQRT((cov[0][0] + cov[1][1] + cov[2][2]) / (trical_real)n);
        trical_real inv = 1 / spread;
        trical_real A[16] = {0}, rhs[4] = {0}, sol[4];
        for (size_t k = 0; k < n; k++) {
            trical_real u[4] = {(samples[3 * k] - mean[0]) * inv, (samples[3 * k + 1] - mean[1]) * inv,
                                (samples[3 * k + 2] - mean[2]) * inv, 1};
            trical_real t = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
            u[0] *= 2;
            u[1] *= 2;
            u[2] *= 2;
            for (int i = 0; i < 4; i++) {
                rhs[i] += u[i] * t;
                for (int j = 0; j < 4; j++) A[4 * i + j] += u[i] * u[j];
            }
        }
        if (trical_cholesky_solve(A, 4, rhs, sol) != TRICAL_OK) return TRICAL_ERROR_DEGENERATE_INPUT;
        trical_real r2 = sol[3] + sol[0] * sol[0] + sol[1] * sol[1] + sol[2] * sol[2];
        if (!(r2 > 0)) return TRICAL_ERROR_DEGENERATE_INPUT;
        for (int i = 0; i < 3; i++) p->center[i] = mean[i] + spread * sol[i];
        p->scale = spread * TRICAL_SQRT(r2);
    }
    if (!(p->scale > 0) || !isfinite(p->scale)) return TRICAL_ERROR_DEGENERATE_INPUT;
    p->inv_scale = 1 / p->scale;
    return TRICAL_OK;
}

void trical_estimate_identity(trical_estimate *e) {
    trical_mat3_identity(e->H);
    e->v[0] = e->v[1] = e->v[2] = 0;
}

trical_status trical_estimate_symmetrize(trical_estimate *e) {
    trical_real P[3][3], Hinv[3][3], Rt[3][3];
    trical_status st = trical_mat3_inverse(e->H, Hinv);
    if (st != TRICAL_OK) return st;
    trical_mat3_polar(e->H, P);
    trical_mat3_mul(P, Hinv, Rt); /* H = R P, so R^T = P H^-1 */
    trical_mat3_vec(Rt, e->v, e->v);
    memcpy(e->H, P, sizeof P);
    return TRICAL_OK;
}
