/**
 * @file test_ml.c
 * @brief Method `ml` (maximum likelihood for eq. 6, LM with the Schur complement):
 *        its residual's Jacobian and its move on the sphere against central finite
 *        differences; noise-free recovery; on noisy data that it reaches the maximum
 *        likelihood point (the gradient of the profile cost vanishes, final_cost is
 *        that cost, and it is below the cost at gn's solution and at the truth);
 *        that it is more accurate than `gn` on a 90-degree cap, and calibrates where
 *        gn collapses; and its report:
 *        iterations = gn's + ml's, the trace, the iteration cap, the workspace. One ml
 *        step against the same step computed densely from the test hooks (the passes' rank-one
 *        Schur terms and basis-free direction steps), and final_cost against the profile cost.
 *
 * Noisy data here follow the model ml is the maximum-likelihood estimator for (eq. 5):
 * y = units (T n + h + sigma g), g standard normal, noise on the raw readings.
 *
 * Jacobian error budget. r = z - T n - h is linear in q = (T, h) for fixed n, so the
 * central difference in q has no truncation error; each evaluation is off by about
 * 10 eps (|z| + |T| + |h|), the difference quotient by that over h. Along a tangent
 * direction e, n(t) = (n + t e) / sqrt(1 + t^2), whose third derivative at 0 is -3 e,
 * so the truncation error is <= h^2 / 6 * 3 |T e| = h^2 |T e| / 2. The tolerance is
 * 4 times the sum of the bounds. Steps: 1e-3 (q; any step is exact but rounding) and
 * cbrt(eps) (d): about 1e-9 (double), 1e-3 (float) on O(1) derivatives.
 */
#include "testkit.h"
#include "config.h"
#include "linalg.h"
#include "test_hooks.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TK_PI 3.14159265358979323846

/* ------------------------------------------------------------ helpers */

/* n readings y = units (T n + h + sigma g), directions uniform on the cap (half-angle >= pi: sphere). */
static void raw_readings(tk_rng *r, const tk_sensor *s, double half_angle, double sigma, size_t n, trical_real *out) {
    const double axis[3] = {0, 0, 1};
    for (size_t k = 0; k < n; k++) {
        double d[3], y[3];
        tk_unit_cap(r, axis, half_angle, d);
        tk_mat_vec(s->T, d, y);
        for (int i = 0; i < 3; i++)
            out[3 * k + i] = (trical_real)(s->units * (y[i] + s->h[i] + (sigma > 0 ? sigma * tk_gauss(r) : 0)));
    }
}

/* The calibration error invariant to the unobservable rotation: max |sigma_i(M T units) - 1|,
 * and |b - b_true| per field. */
static void calibration_error(const trical_result *res, const tk_sensor *s, double *err_M, double *err_b) {
    double M[3][3], MT[3][3], Tu[3][3];
    trical_real MTr[3][3], sv[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            M[i][j] = (double)res->matrix[i][j];
            Tu[i][j] = s->T[i][j] * s->units;
        }
    tk_mat_mul(M, Tu, MT);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) MTr[i][j] = (trical_real)MT[i][j];
    trical_mat3_singular_values(MTr, sv);
    *err_M = 0;
    for (int i = 0; i < 3; i++) *err_M = fmax(*err_M, fabs((double)sv[i] - 1));
    double d[3];
    for (int i = 0; i < 3; i++) d[i] = ((double)res->offset[i] - s->units * s->h[i]) / s->units;
    *err_b = tk_norm3(d);
}

/* q = (T, h) of a symmetric calibration matrix M and offset b: T = M^-1, h = b (raw units). */
static void ml_params(const trical_result *res, trical_real q[9]) {
    trical_real T[3][3];
    TK_CHECK_STATUS(trical_mat3_inverse(res->matrix, T), TRICAL_OK);
    const trical_real p[9] = {T[0][0], T[1][1], T[2][2], T[0][1], T[0][2], T[1][2],
                              res->offset[0], res->offset[1], res->offset[2]};
    memcpy(q, p, sizeof p);
}

/* The profile ML cost min over n_k of sum |y_k - T n_k - h|^2 (Gauss-Newton per sample on
 * the sphere from n = normalize(T^-1 (y - h))), and its gradient in q (envelope theorem:
 * sum J_q^T r at the optimal n_k) with sum |J_q^T r_k| per coordinate for scale. */
static double profile_cost(const trical_real q[9], const trical_real *y, size_t n, double grad[9], double gabs[9]) {
    trical_real T[3][3] = {{q[0], q[3], q[4]}, {q[3], q[1], q[5]}, {q[4], q[5], q[2]}}, Ti[3][3];
    TK_CHECK_STATUS(trical_mat3_inverse(T, Ti), TRICAL_OK);
    double cost = 0;
    for (int a = 0; a < 9; a++) grad[a] = gabs[a] = 0;
    for (size_t k = 0; k < n; k++) {
        trical_real d0[3] = {y[3 * k] - q[6], y[3 * k + 1] - q[7], y[3 * k + 2] - q[8]};
        trical_real nk[3], r[3], Jq[3][9], Jd[3][2];
        trical_mat3_vec(Ti, d0, nk);
        double len = sqrt((double)nk[0] * nk[0] + (double)nk[1] * nk[1] + (double)nk[2] * nk[2]);
        for (int i = 0; i < 3; i++) nk[i] = (trical_real)(nk[i] / len);
        for (int it = 0; it < 8; it++) {
            trical_ml_residual_jacobian(q, y + 3 * k, nk, r, Jq, Jd);
            double A = 0, B = 0, C = 0, g0 = 0, g1 = 0;
            for (int i = 0; i < 3; i++) {
                A += (double)Jd[i][0] * Jd[i][0];
                B += (double)Jd[i][0] * Jd[i][1];
                C += (double)Jd[i][1] * Jd[i][1];
                g0 += (double)Jd[i][0] * r[i];
                g1 += (double)Jd[i][1] * r[i];
            }
            double det = A * C - B * B;
            trical_real step[2] = {(trical_real)(-(C * g0 - B * g1) / det), (trical_real)(-(A * g1 - B * g0) / det)};
            trical_ml_retract(nk, step, nk);
        }
        trical_ml_residual_jacobian(q, y + 3 * k, nk, r, Jq, Jd);
        for (int i = 0; i < 3; i++) cost += (double)r[i] * r[i];
        for (int a = 0; a < 9; a++) {
            double t = (double)Jq[0][a] * r[0] + (double)Jq[1][a] * r[1] + (double)Jq[2][a] * r[2];
            grad[a] += t;
            gabs[a] += fabs(t);
        }
    }
    return cost;
}

/* ------------------------------------------------------------ tests */

static void test_jacobian(void) {
    const double eps = (double)TRICAL_EPS, hq = 1e-3, hd = cbrt(eps);
    tk_rng r;
    tk_rng_seed(&r, 31337);
    double worst = 0;
    for (int c = 0; c < 50; c++) {
        /* Symmetric T with axis ratio 2, offset ~2, direction n, reading off the ellipsoid. */
        double R[3][3], D[3] = {0.7, 1.0, 1.4}, T[3][3], h[3], n[3], m[3], y[3];
        tk_rotation(&r, R);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                T[i][j] = 0;
                for (int k = 0; k < 3; k++) T[i][j] += R[i][k] * D[k] * R[j][k];
            }
        for (int i = 0; i < 3; i++) h[i] = tk_gauss(&r);
        tk_unit(&r, n);
        tk_unit(&r, m);
        for (int i = 0; i < 3; i++) m[i] = n[i] + 0.2 * m[i];
        tk_mat_vec(T, m, y);
        trical_real q[9] = {(trical_real)T[0][0], (trical_real)T[1][1], (trical_real)T[2][2],
                            (trical_real)T[0][1], (trical_real)T[0][2], (trical_real)T[1][2],
                            (trical_real)h[0],    (trical_real)h[1],    (trical_real)h[2]};
        trical_real z[3], nr[3], rr[3], Jq[3][9], Jd[3][2];
        for (int i = 0; i < 3; i++) {
            z[i] = (trical_real)(y[i] + h[i]);
            nr[i] = (trical_real)n[i];
        }
        trical_ml_retract(nr, (trical_real[2]){0, 0}, nr); /* unit at working precision */
        trical_ml_residual_jacobian(q, z, nr, rr, Jq, Jd);
        const double scale = tk_norm3(y) + 2.0 + tk_norm3(h) + 1.4;
        /* In q. */
        for (int a = 0; a < 9; a++) {
            trical_real qa = q[a], qp = (trical_real)(qa + hq), qm = (trical_real)(qa - hq);
            trical_real rp[3], rm[3], J1[3][9], J2[3][2];
            double step = (double)qp - (double)qm;
            q[a] = qp;
            trical_ml_residual_jacobian(q, z, nr, rp, J1, J2);
            q[a] = qm;
            trical_ml_residual_jacobian(q, z, nr, rm, J1, J2);
            q[a] = qa;
            double tol = 4 * 10 * eps * scale / (step / 2);
            for (int i = 0; i < 3; i++) {
                double fd = ((double)rp[i] - (double)rm[i]) / step, err = fabs(fd - (double)Jq[i][a]);
                if (err / tol > worst) worst = err / tol;
                TK_CHECK_MSG(err <= tol, "ml dr%d/dq[%d]: analytic %.12g, central %.12g, |diff| %.3g > tol %.3g", i, a,
                             (double)Jq[i][a], fd, err, tol);
            }
        }
        /* In d, through the retraction. */
        for (int j = 0; j < 2; j++) {
            trical_real dp[2] = {0, 0}, dm[2] = {0, 0}, np[3], nm[3], rp[3], rm[3], J1[3][9], J2[3][2];
            dp[j] = (trical_real)hd;
            dm[j] = (trical_real)-hd;
            trical_ml_retract(nr, dp, np);
            trical_ml_retract(nr, dm, nm);
            trical_ml_residual_jacobian(q, z, np, rp, J1, J2);
            trical_ml_residual_jacobian(q, z, nm, rm, J1, J2);
            double step = (double)dp[j] - (double)dm[j], hh = step / 2;
            double Te = sqrt((double)Jd[0][j] * Jd[0][j] + (double)Jd[1][j] * Jd[1][j] + (double)Jd[2][j] * Jd[2][j]);
            double tol = 4 * (hh * hh * Te / 2 + 10 * eps * scale / hh);
            for (int i = 0; i < 3; i++) {
                double fd = ((double)rp[i] - (double)rm[i]) / step, err = fabs(fd - (double)Jd[i][j]);
                if (err / tol > worst) worst = err / tol;
                TK_CHECK_MSG(err <= tol, "ml dr%d/dd[%d]: analytic %.12g, central %.12g, |diff| %.3g > tol %.3g", i, j,
                             (double)Jd[i][j], fd, err, tol);
            }
        }
        /* With T = I, dr/dd = -[e1 e2]: an orthonormal basis of the tangent plane; the move stays on the sphere. */
        trical_real qi[9] = {1, 1, 1, 0, 0, 0, 0, 0, 0};
        trical_ml_residual_jacobian(qi, z, nr, rr, Jq, Jd);
        double e11 = 0, e22 = 0, e12 = 0, e1n = 0, e2n = 0;
        for (int i = 0; i < 3; i++) {
            e11 += (double)Jd[i][0] * Jd[i][0];
            e22 += (double)Jd[i][1] * Jd[i][1];
            e12 += (double)Jd[i][0] * Jd[i][1];
            e1n += (double)Jd[i][0] * nr[i];
            e2n += (double)Jd[i][1] * nr[i];
        }
        const double ortho = 16 * eps;
        TK_CHECK_CLOSE(e11, 1, ortho);
        TK_CHECK_CLOSE(e22, 1, ortho);
        TK_CHECK_CLOSE(e12, 0, ortho);
        TK_CHECK_CLOSE(e1n, 0, ortho);
        TK_CHECK_CLOSE(e2n, 0, ortho);
        trical_real big[2] = {(trical_real)(3 * tk_gauss(&r)), (trical_real)(3 * tk_gauss(&r))}, moved[3];
        trical_ml_retract(nr, big, moved);
        TK_CHECK_CLOSE(sqrt((double)moved[0] * moved[0] + (double)moved[1] * moved[1] + (double)moved[2] * moved[2]), 1,
                       ortho);
    }
    printf("  ml Jacobian (q and d): worst |analytic - central| / tolerance = %.3g\n", worst);
}

/* The passes against the test hooks. One ml iteration (max_iterations = gn's + 1) from gn's
 * solution, recomputed here densely from trical_ml_residual_jacobian() and trical_ml_retract():
 * the start directions normalize(H z - v), each moved by two Gauss-Newton steps
 * d = -(J_d^T J_d)^-1 J_d^T r (the start pass's); at those, S = sum J_q^T W J_q and b = sum J_q^T W r with
 * W = I - J_d (J_d^T J_d)^-1 J_d^T (the 3x3 projector, no rank-one shortcut); then
 * (S + mu diag(S)) dq = -b with ml's first damping mu = 1e-6, by Gaussian elimination in
 * double. The library takes the same step with W = u u^T and basis-free direction steps.
 *
 * Tolerance. Both start from gn's result as the library returns it (H / scale through the
 * polar factor, offset through H^-1 v) and hold q in trical_real: a few eps of |q|, which the
 * step contracts (Gauss-Newton: q1 - q* is a small multiple of q0 - q*), hence 64 eps |q|.
 * The sums of N = 400 terms lose up to about 100 eps each, which the solve amplifies by the
 * condition number of S (below 1e3 on the full sphere): 1e5 eps of |dq|. The step itself is
 * 3.5e-4 of |q|, so a damping off by 1e-6 or a wrong projector would show. */
static void test_one_step(void) {
    tk_rng r;
    tk_rng_seed(&r, 4242);
    tk_sensor sen;
    tk_sensor_mag(&r, 48.0, 2.0, &sen);
    const size_t n = 400;
    trical_real *y = malloc(3 * n * sizeof *y), *work = malloc(6 * n * sizeof *work);
    raw_readings(&r, &sen, 4 * TK_PI, 0.01, n, y);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result gn, ml;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, NULL, &gn), TRICAL_OK);
    st.method = TRICAL_METHOD_ML;
    st.solver.max_iterations = gn.report.iterations + 1;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, 6 * n * sizeof *work, NULL, &ml), TRICAL_OK);
    TK_CHECK_INT(ml.report.iterations, gn.report.iterations + 1);
    /* gn's solution on the scaled data: H = matrix * scale, H^-1 v = (offset - center) / scale. */
    const double sc = (double)gn.report.scale;
    double H[3][3], T[3][3], h[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) H[i][j] = 0.5 * ((double)gn.matrix[i][j] + (double)gn.matrix[j][i]) * sc;
    tk_mat_inverse(H, T);
    for (int i = 0; i < 3; i++) h[i] = ((double)gn.offset[i] - (double)gn.report.center[i]) / sc;
    trical_real q[9] = {(trical_real)T[0][0], (trical_real)T[1][1], (trical_real)T[2][2],
                        (trical_real)T[0][1], (trical_real)T[0][2], (trical_real)T[1][2],
                        (trical_real)h[0],    (trical_real)h[1],    (trical_real)h[2]};
    double S[9][10] = {{0}}; /* [S | -b] */
    for (size_t k = 0; k < n; k++) {
        trical_real z[3], nk[3], rr[3], Jq[3][9], Jd[3][2];
        double w[3], zd[3];
        for (int i = 0; i < 3; i++) {
            z[i] = (trical_real)(((double)y[3 * k + i] - (double)gn.report.center[i]) / sc);
            zd[i] = (double)z[i] - h[i];
        }
        tk_mat_vec(H, zd, w); /* H z - v = H (z - h) */
        const double len = tk_norm3(w);
        for (int i = 0; i < 3; i++) nk[i] = (trical_real)(w[i] / len);
        for (int pass = 0; pass < 3; pass++) {
            trical_ml_residual_jacobian(q, z, nk, rr, Jq, Jd);
            double D[2][2] = {{0, 0}, {0, 0}}, g[2] = {0, 0};
            for (int i = 0; i < 3; i++)
                for (int a = 0; a < 2; a++) {
                    g[a] += (double)Jd[i][a] * (double)rr[i];
                    for (int c = 0; c < 2; c++) D[a][c] += (double)Jd[i][a] * (double)Jd[i][c];
                }
            const double det = D[0][0] * D[1][1] - D[0][1] * D[1][0];
            const double Di[2][2] = {{D[1][1] / det, -D[0][1] / det}, {-D[1][0] / det, D[0][0] / det}};
            if (pass < 2) { /* the start pass: the direction's own steps */
                trical_real d[2] = {(trical_real)-(Di[0][0] * g[0] + Di[0][1] * g[1]),
                                    (trical_real)-(Di[1][0] * g[0] + Di[1][1] * g[1])};
                trical_ml_retract(nk, d, nk);
                continue;
            }
            double W[3][3], WJ[3][9];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    double p = 0;
                    for (int a = 0; a < 2; a++)
                        for (int c = 0; c < 2; c++) p += (double)Jd[i][a] * Di[a][c] * (double)Jd[j][c];
                    W[i][j] = (i == j) - p;
                }
            for (int i = 0; i < 3; i++)
                for (int a = 0; a < 9; a++)
                    WJ[i][a] = W[i][0] * (double)Jq[0][a] + W[i][1] * (double)Jq[1][a] + W[i][2] * (double)Jq[2][a];
            for (int a = 0; a < 9; a++) {
                for (int c = 0; c < 9; c++)
                    for (int i = 0; i < 3; i++) S[a][c] += (double)Jq[i][a] * WJ[i][c];
                for (int i = 0; i < 3; i++) S[a][9] -= WJ[i][a] * (double)rr[i];
            }
        }
    }
    for (int a = 0; a < 9; a++) S[a][a] *= 1 + 1e-6;
    for (int c = 0; c < 9; c++) /* Gaussian elimination (S is symmetric positive definite: no pivoting) */
        for (int a = c + 1; a < 9; a++) {
            const double f = S[a][c] / S[c][c];
            for (int j = c; j < 10; j++) S[a][j] -= f * S[c][j];
        }
    double dq[9], q1[9], q_ml[9];
    for (int a = 8; a >= 0; a--) {
        double t = S[a][9];
        for (int j = a + 1; j < 9; j++) t -= S[a][j] * dq[j];
        dq[a] = t / S[a][a];
    }
    for (int a = 0; a < 9; a++) q1[a] = (double)q[a] + dq[a];
    /* ml's result on the scaled data: T = (matrix * scale)^-1, h = (offset - center) / scale. */
    double M[3][3], Tm[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) M[i][j] = (double)ml.matrix[i][j] * sc;
    tk_mat_inverse(M, Tm);
    const double qm[9] = {Tm[0][0], Tm[1][1], Tm[2][2], Tm[0][1], Tm[0][2], Tm[1][2],
                          ((double)ml.offset[0] - (double)ml.report.center[0]) / sc,
                          ((double)ml.offset[1] - (double)ml.report.center[1]) / sc,
                          ((double)ml.offset[2] - (double)ml.report.center[2]) / sc};
    memcpy(q_ml, qm, sizeof qm);
    double diff = 0, size = 0, step = 0;
    for (int a = 0; a < 9; a++) {
        diff = fmax(diff, fabs(q_ml[a] - q1[a]));
        size = fmax(size, fabs(q1[a]));
        step = fmax(step, fabs(dq[a]));
    }
    const double tol = 64 * (double)TRICAL_EPS + 1e5 * (double)TRICAL_EPS * step / size;
    printf("  one ml step against the hooks (N %zu, full sphere, 1%%): |q_ml - q_dense| / |q| = %.3g (step |dq| / |q| "
           "= %.3g)\n",
           n, diff / size, step / size);
    TK_CHECK_LE(diff / size, tol);
    TK_CHECK(step / size > 10 * tol); /* the step is not lost in the tolerance */
    free(y);
    free(work);
}

/* Noise-free readings: ml recovers the calibration to working precision. */
static void test_noise_free(void) {
    const double tol = TK_DOUBLE_BUILD ? 1e-9 : 1e-4;
    for (int sensor = 0; sensor < 2; sensor++)
        for (int cover = 0; cover < 2; cover++) {
            tk_rng r;
            tk_rng_seed(&r, (uint64_t)(200 + 10 * sensor + cover));
            tk_sensor s;
            if (sensor == 0)
                tk_sensor_accel(&r, 16384.0, &s);
            else
                tk_sensor_mag(&r, 48.0, 3.0, &s);
            const size_t n = 300;
            trical_real y[3 * 300];
            raw_readings(&r, &s, cover ? TK_PI / 2 : 4 * TK_PI, 0, n, y);
            for (int canonical = 0; canonical < 2; canonical++) {
                trical_settings st =
                    trical_settings_default(sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL, TRICAL_METHOD_ML);
                st.canonical = canonical ? TRICAL_CANONICAL_UPPER_TRIANGULAR : TRICAL_CANONICAL_SYMMETRIC;
                static trical_real work[6 * 300];
                trical_result res;
                TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, sizeof work, NULL, &res), TRICAL_OK);
                double M[3][3], b[3];
                tk_sensor_truth(&s, st.canonical, M, b);
                double em = tk_mat_rel_err(res.matrix, M), d[3];
                for (int i = 0; i < 3; i++) d[i] = ((double)res.offset[i] - b[i]) / s.units;
                double eb = tk_norm3(d);
                printf("  ml noise-free %s, %s, %s: |M - M_true| / |M_true| = %.3g, |b - b_true| / field = %.3g, "
                       "%d iterations (%s)\n",
                       sensor ? "mag (axis ratio 2, hard iron 3)" : "accel", cover ? "90-degree cap" : "full sphere",
                       canonical ? "upper" : "symmetric", em, eb, res.report.iterations,
                       trical_stop_reason_name(res.report.stop_reason));
                TK_CHECK_LE(em, tol);
                TK_CHECK_LE(eb, tol);
                TK_CHECK(res.report.converged);
                TK_CHECK_INT(res.model, TRICAL_MODEL_FULL); /* exact data determine all 9 parameters */
                TK_CHECK_LE(res.report.final_cost, TK_DOUBLE_BUILD ? 1e-20 : 1e-8);
            }
        }
}

/* Noisy data (1 %, 120-degree cap, strong soft and hard iron): ml stops at the maximum-
 * likelihood point. The profile cost (the n_k re-optimized by the test, not by the solver)
 * has a vanishing gradient there, equals final_cost (times scale^2, it is on scaled data),
 * and is lower than at gn's solution and at the truth. */
static void test_optimality(void) {
    tk_rng r;
    tk_rng_seed(&r, 2024);
    tk_sensor s;
    tk_sensor_mag(&r, 48.0, 2.0, &s);
    const size_t n = 500;
    trical_real *y = malloc(3 * n * sizeof *y), *work = malloc(6 * n * sizeof *work);
    raw_readings(&r, &s, 2 * TK_PI / 3, 0.01, n, y);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_result ml, gn;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, 6 * n * sizeof *work, NULL, &ml), TRICAL_OK);
    st.method = TRICAL_METHOD_GN;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, NULL, &gn), TRICAL_OK);
    TK_CHECK(ml.report.converged);
    trical_real q[9];
    double g[9], gabs[9], worst = 0;
    ml_params(&ml, q);
    double C_ml = profile_cost(q, y, n, g, gabs);
    for (int a = 0; a < 9; a++) worst = fmax(worst, fabs(g[a]) / gabs[a]);
    ml_params(&gn, q);
    double C_gn = profile_cost(q, y, n, g, gabs);
    /* The truth in the symmetric gauge: T = (T T^T)^(1/2), the polar factor of T^T. */
    double Tt[3][3], P[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) Tt[i][j] = s.T[j][i] * s.units;
    tk_mat_polar(Tt, P);
    const trical_real qt[9] = {(trical_real)P[0][0], (trical_real)P[1][1], (trical_real)P[2][2],
                               (trical_real)P[0][1], (trical_real)P[0][2], (trical_real)P[1][2],
                               (trical_real)(s.units * s.h[0]), (trical_real)(s.units * s.h[1]),
                               (trical_real)(s.units * s.h[2])};
    double C_true = profile_cost(qt, y, n, g, gabs);
    double C_final = (double)ml.report.final_cost * (double)ml.report.scale * (double)ml.report.scale;
    printf("  ml noisy (N %zu, 1%%, 120-degree cap): profile cost %.8g (final_cost * scale^2 %.8g), at gn %.8g, at "
           "truth %.8g; |grad| / sum |terms| <= %.3g; %d iterations\n",
           n, C_ml, C_final, C_gn, C_true, worst, ml.report.iterations);
    TK_CHECK_LE(worst, TK_DOUBLE_BUILD ? 1e-7 : 1e-2);
    TK_CHECK_CLOSE(C_final, C_ml, (TK_DOUBLE_BUILD ? 1e-9 : 1e-3) * C_ml);
    TK_CHECK_LE(C_ml, C_gn);
    TK_CHECK_LE(C_ml, C_true);
    free(y);
    free(work);
}

/* final_cost is C at the returned calibration, also when the last step was taken without its
 * pass (the model's C - p): against the profile cost the test computes (directions re-optimised
 * in double, 8 Gauss-Newton steps each), full sphere and 90-degree cap, N = 3000, 1 %.
 * Tolerance: the library's sum of 3000 terms in trical_real loses up to N eps relative; the
 * model's error at a step without its pass is below relative_tolerance C; and the library's
 * directions sit above the profile's optimum by a fraction of their last step's decrease
 * (below relative_tolerance C too): N eps + 2 * 100 eps, about 7e-13 (double), 4e-4 (float). */
static void test_final_cost(void) {
    const size_t n = 3000;
    trical_real *y = malloc(3 * n * sizeof *y), *work = malloc(6 * n * sizeof *work);
    for (int cover = 0; cover < 2; cover++) {
        tk_rng r;
        tk_rng_seed(&r, (uint64_t)(77 + cover));
        tk_sensor s;
        tk_sensor_mag(&r, 48.0, 2.0, &s);
        raw_readings(&r, &s, cover ? TK_PI / 2 : 4 * TK_PI, 0.01, n, y);
        trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
        trical_result ml;
        TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, 6 * n * sizeof *work, NULL, &ml), TRICAL_OK);
        TK_CHECK(ml.report.converged);
        trical_real q[9];
        double g[9], gabs[9];
        ml_params(&ml, q);
        const double C = profile_cost(q, y, n, g, gabs);
        const double C_final = (double)ml.report.final_cost * (double)ml.report.scale * (double)ml.report.scale;
        const double tol = ((double)n + 200) * (double)TRICAL_EPS;
        printf("  final_cost, %s: %.15g, profile cost at the result %.15g (relative difference %.3g, %d iterations, "
               "%s)\n",
               cover ? "90-degree cap" : "full sphere", C_final, C, fabs(C_final - C) / C, ml.report.iterations,
               trical_stop_reason_name(ml.report.stop_reason));
        TK_CHECK_CLOSE(C_final, C, tol * C);
    }
    free(y);
    free(work);
}

/* ml is more accurate than gn on a 90-degree cap (1 % noise on the raw readings).
 *
 * Margin. Measured over 100 seeds (N = 2000, this generator, both sensors) the ratio of
 * ml's to gn's error, averaged over 5 consecutive seeds, was 0.14..0.45 for the matrix
 * error and 0.13..0.44 for the offset (medians 0.26 and 0.25; 20 groups per sensor, double
 * build): gn is biased here (its cost, measured on calibrated readings, rewards a smaller
 * H), ml is not, and gn's bias does not shrink with N while ml's error does. Single seeds
 * scatter more (ml worse in ~5 % of them, where gn's bias and its noise happen to cancel),
 * hence the average over 5 fixed seeds, and a bound of 0.6: above every group measured,
 * and still far below 1. */
static void test_cap90_better(void) {
    const size_t n = 2000;
    trical_real *y = malloc(3 * n * sizeof *y), *work = malloc(6 * n * sizeof *work);
    for (int sensor = 0; sensor < 2; sensor++) {
        double sum[2][2] = {{0, 0}, {0, 0}};
        for (int seed = 1; seed <= 5; seed++) {
            tk_rng r;
            tk_rng_seed(&r, (uint64_t)seed);
            tk_sensor s;
            if (sensor)
                tk_sensor_mag(&r, 50.0, 2.0, &s);
            else
                tk_sensor_accel(&r, 1000.0, &s);
            raw_readings(&r, &s, TK_PI / 2, 0.01, n, y);
            for (int m = 0; m < 2; m++) {
                trical_settings st = trical_settings_default(sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL,
                                                             m ? TRICAL_METHOD_ML : TRICAL_METHOD_GN);
                trical_result res;
                TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, 6 * n * sizeof *work, NULL, &res), TRICAL_OK);
                double em, eb;
                calibration_error(&res, &s, &em, &eb);
                sum[m][0] += em / 5;
                sum[m][1] += eb / 5;
            }
        }
        printf("  90-degree cap, %s, N %zu, 1%% raw noise, mean of 5 seeds: matrix error gn %.3g ml %.3g (ratio %.3f), "
               "offset error gn %.3g ml %.3g (ratio %.3f)\n",
               sensor ? "mag" : "accel", n, sum[0][0], sum[1][0], sum[1][0] / sum[0][0], sum[0][1], sum[1][1],
               sum[1][1] / sum[0][1]);
        TK_CHECK_LE(sum[1][0], 0.6 * sum[0][0]);
        TK_CHECK_LE(sum[1][1], 0.6 * sum[0][1]);
    }
    free(y);
    free(work);
}

/* gn's cost has the degenerate minimum H -> 0 and ml's has not: where gn collapses (a
 * magnetometer on a 90-degree cap with a sphere-fit start; 3 of 100 seeds of this generator
 * at N = 300 and at N = 2000), ml starts from the initial estimate and calibrates. Seed 32
 * is one of them; the bound 0.03 is about twice the worst error measured over those cases
 * (0.014 matrix, 0.0075 offset at N = 300). gn's collapse is refused (reason collapsed, in
 * the full model and in every smaller one AUTO then tries); ml, with the default AUTO,
 * keeps the full model. */
static void test_gn_collapse(void) {
    const size_t n = 300;
    trical_real *y = malloc(3 * n * sizeof *y), *work = malloc(6 * n * sizeof *work);
    tk_rng r;
    tk_rng_seed(&r, 32);
    tk_sensor s;
    tk_sensor_mag(&r, 50.0, 2.0, &s);
    raw_readings(&r, &s, TK_PI / 2, 0.01, n, y);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    st.robust.mode = TRICAL_ROBUST_OFF; /* gn's own collapse (robust auto refits it, and counts its rounds) */
    trical_result gn, ml;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, NULL, &gn), TRICAL_ERROR_REFUSED);
    TK_CHECK(gn.refusing & TRICAL_REASON_COLLAPSED);
    st.model = TRICAL_MODEL_FULL;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, NULL, &gn), TRICAL_ERROR_REFUSED);
    TK_CHECK(gn.refusing & TRICAL_REASON_COLLAPSED);
    st.model = TRICAL_MODEL_AUTO;
    st.method = TRICAL_METHOD_ML;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, 6 * n * sizeof *work, NULL, &ml), TRICAL_OK);
    TK_CHECK_INT(ml.model, TRICAL_MODEL_FULL);
    TK_CHECK(!(ml.reasons & TRICAL_REASON_COLLAPSED));
    TK_CHECK(ml.report.converged);
    TK_CHECK(ml.report.iterations > gn.report.iterations);
    double em, eb;
    calibration_error(&ml, &s, &em, &eb);
    printf("  gn collapsed (%d iterations); ml from the initial estimate: %d iterations in total, matrix error %.3g, "
           "offset error %.3g\n",
           gn.report.iterations, ml.report.iterations, em, eb);
    TK_CHECK_LE(em, 0.03);
    TK_CHECK_LE(eb, 0.03);
    free(y);
    free(work);
}

/* The report: iterations = gn's + ml's, the trace (gn's entries, then ml's cost from entry g),
 * the iteration cap on the total, determinism, and the workspace contract (6 N reals). */
static void test_report(void) {
    tk_rng r;
    tk_rng_seed(&r, 555);
    tk_sensor s;
    tk_sensor_mag(&r, 48.0, 2.0, &s);
    const size_t n = 400;
    trical_real *y = malloc(3 * n * sizeof *y), *work = malloc(6 * n * sizeof *work);
    const size_t wbytes = 6 * n * sizeof *work;
    raw_readings(&r, &s, TK_PI / 2, 0.01, n, y);
    TK_CHECK_INT(trical_workspace_size(n, TRICAL_METHOD_ML), wbytes);

    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_real gcost[128], mcost[128], mother[128];
    trical_trace gtr = {gcost, NULL, 128, 0}, mtr = {mcost, mother, 128, 0};
    trical_result gn, ml, ml2;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, &gtr, &gn), TRICAL_OK);
    st.method = TRICAL_METHOD_ML;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, wbytes, &mtr, &ml), TRICAL_OK);
    const int g = gn.report.iterations;
    printf("  report: gn %d iterations; ml %d in total (%d of its own), stop %s\n", g, ml.report.iterations,
           ml.report.iterations - g, trical_stop_reason_name(ml.report.stop_reason));
    TK_CHECK(ml.report.iterations > g);
    TK_CHECK(ml.report.converged);
    TK_CHECK_INT(mtr.length, ml.report.iterations + 1);
    for (int i = 0; i < g; i++) TK_CHECK_CLOSE(mcost[i], gcost[i], 0);
    for (size_t i = (size_t)g + 1; i < mtr.length; i++) TK_CHECK_LE(mcost[i], mcost[i - 1]);
    TK_CHECK_CLOSE(mcost[mtr.length - 1], ml.report.final_cost, 0);
    for (size_t i = 0; i < mtr.length; i++) TK_CHECK(isnan((double)mother[i]));

    /* Deterministic: the same call gives the same bits. */
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, wbytes, NULL, &ml2), TRICAL_OK);
    TK_CHECK(memcmp(&ml, &ml2, sizeof ml) == 0);

    /* The cap applies to the total: at g, ml takes no step of its own. */
    st.solver.max_iterations = g;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, wbytes, NULL, &ml2), TRICAL_OK);
    TK_CHECK_INT(ml2.report.iterations, g);
    TK_CHECK_INT(ml2.report.stop_reason, TRICAL_STOP_MAX_ITERATIONS);
    TK_CHECK(!ml2.report.converged);
    double gn_matrix[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) gn_matrix[i][j] = (double)gn.matrix[i][j];
    TK_CHECK_LE(tk_mat_rel_err(ml2.matrix, gn_matrix), 64 * (double)TRICAL_EPS); /* only T = H^-1 and back */
    st.solver.max_iterations = g + 1;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, wbytes, NULL, &ml2), TRICAL_OK);
    TK_CHECK_INT(ml2.report.iterations, g + 1);

    /* Workspace contract. */
    st.solver.max_iterations = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML).solver.max_iterations;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, work, wbytes - 1, NULL, &ml2), TRICAL_ERROR_WORKSPACE_TOO_SMALL);
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, NULL, &ml2), TRICAL_ERROR_NULL_ARGUMENT);
    trical_method m;
    TK_CHECK_STATUS(trical_method_from_name("ml", &m), TRICAL_OK);
    TK_CHECK_INT(m, TRICAL_METHOD_ML);
    free(y);
    free(work);
}

int main(void) {
    test_jacobian();
    test_one_step();
    test_noise_free();
    test_optimality();
    test_final_cost();
    test_cap90_better();
    test_gn_collapse();
    test_report();
    return tk_finish("test_ml");
}
