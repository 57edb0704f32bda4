/**
 * @file test_gn.c
 * @brief Method `gn`: its residual's Jacobian against central finite differences,
 *        noise-free recovery (accelerometer, and magnetometer with strong soft and
 *        hard iron), and on noisy data: the gradient of F vanishes at the solution,
 *        the trace is non-increasing and ends at final_cost.
 *
 * Jacobian error budget. r(q) = |w(q)| - 1 with w = H z - v affine in q, so along
 * one coordinate w(t) = w + t c with c = dw/dq_a (|c| <= |z| sqrt 2 for the
 * off-diagonal entries of H, 1 for v). The third derivative of |w + t c| is bounded
 * by 3 |c|^3 / |w|^2, so the central difference D has truncation error
 * <= h^2 |c|^3 / (2 |w|^2). Evaluating r costs ~10 operations on O(|z| + 1)
 * quantities, so each evaluation is off by <= 10 eps (|w| + 1) and D by that over h.
 * The tolerance is 4 times the sum, with h = cbrt(eps) (6e-6 double, 5e-3 float):
 * about 1e-9 (double) and 2e-3 (float) on O(1) derivatives. A dropped term of the
 * symmetric off-diagonal derivative (u_i z_j + u_j z_i) or a wrong sign is O(0.1..1)
 * off; that the check sees it is checked too.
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

static double norm3r(const trical_real x[3]) {
    return sqrt((double)x[0] * x[0] + (double)x[1] * x[1] + (double)x[2] * x[2]);
}

/* A random symmetric H near a strong calibration, v, and a reading z near its ellipsoid. */
static void random_point(tk_rng *r, trical_real q[9], trical_real z[3]) {
    double D[3] = {1 / 0.7, 1.0, 1 / 1.4}, R[3][3], H[3][3];
    tk_rotation(r, R);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            H[i][j] = 0;
            for (int k = 0; k < 3; k++) H[i][j] += R[i][k] * D[k] * R[j][k];
        }
    double v[3], n[3], w[3], Hi[3][3];
    for (int i = 0; i < 3; i++) v[i] = 0.5 * tk_gauss(r);
    const double qd[9] = {H[0][0], H[1][1], H[2][2], H[0][1], H[0][2], H[1][2], v[0], v[1], v[2]};
    for (int a = 0; a < 9; a++) q[a] = (trical_real)qd[a];
    /* z = H^-1 (n (1 + 0.1 g) + v): off the ellipsoid by ~10 %, so that r != 0. */
    tk_unit(r, n);
    double len = 1 + 0.1 * tk_gauss(r);
    for (int i = 0; i < 3; i++) w[i] = n[i] * len + v[i];
    tk_mat_inverse(H, Hi);
    tk_mat_vec(Hi, w, n);
    for (int i = 0; i < 3; i++) z[i] = (trical_real)n[i];
}

static void test_jacobian(void) {
    const double eps = (double)TRICAL_EPS, h = cbrt(eps);
    tk_rng r;
    tk_rng_seed(&r, 4242);
    double worst = 0, worst_wrong = 1e300;
    for (int c = 0; c < 50; c++) {
        trical_real q[9], z[3], d[9];
        random_point(&r, q, z);
        trical_real r0 = trical_gn_residual(q, z, d);
        TK_CHECK(isfinite((double)r0));
        for (int a = 0; a < 9; a++) {
            trical_real qa = q[a], qp = (trical_real)(qa + h), qm = (trical_real)(qa - h);
            double step = (double)qp - (double)qm;
            q[a] = qp;
            double fp = (double)trical_gn_residual(q, z, NULL);
            q[a] = qm;
            double fm = (double)trical_gn_residual(q, z, NULL);
            q[a] = qa;
            double fd = (fp - fm) / step, hh = step / 2;
            /* |c| and |w| of the header comment: |w| = r + 1. */
            double cz = a < 3 ? fabs((double)z[a]) : a < 6 ? sqrt(2) * norm3r(z) : 1;
            double wn = (double)r0 + 1;
            double tol = 4 * (hh * hh * cz * cz * cz / (2 * wn * wn) + 10 * eps * (wn + 1) / hh);
            double err = fabs(fd - (double)d[a]);
            if (err / tol > worst) worst = err / tol;
            TK_CHECK_MSG(err <= tol, "gn dr/dq[%d]: analytic %.12g, central %.12g, |diff| %.3g > tol %.3g", a,
                         (double)d[a], fd, err, tol);
            /* A dropped half of the symmetric off-diagonal derivative must fail the same check. */
            if (a >= 3 && a < 6) {
                double wrong = (double)d[a] / 2;
                double e = fabs(fd - wrong) / tol;
                if (e < worst_wrong && fabs(fd) > 0.05) worst_wrong = e;
            }
        }
    }
    printf("  gn Jacobian: worst |analytic - central| / tolerance = %.3g; a halved off-diagonal term: %.3g\n", worst,
           worst_wrong);
    TK_CHECK(worst_wrong > 1);
    /* At H z - v = 0 the derivative is reported as 0, the residual as -1. */
    trical_real q0[9] = {1, 1, 1, 0, 0, 0, 0.5, 0, 0}, z0[3] = {0.5, 0, 0}, d0[9];
    TK_CHECK_CLOSE(trical_gn_residual(q0, z0, d0), -1, 0);
    for (int a = 0; a < 9; a++) TK_CHECK_CLOSE(d0[a], 0, 0);
}

/* Noise-free readings: gn recovers the calibration to working precision. */
static void test_noise_free(void) {
    const double tol = TK_DOUBLE_BUILD ? 1e-9 : 1e-4;
    for (int sensor = 0; sensor < 2; sensor++)
        for (int cover = 0; cover < 2; cover++) {
            tk_rng r;
            tk_rng_seed(&r, (uint64_t)(100 + 10 * sensor + cover));
            tk_sensor s;
            if (sensor == 0)
                tk_sensor_accel(&r, 16384.0, &s);
            else
                tk_sensor_mag(&r, 48.0, 3.0, &s);
            const tk_coverage cap = {TK_PI / 2, {0.3, -0.2, 1}};
            const size_t n = 300;
            trical_real y[3 * 300];
            tk_readings(&r, &s, cover ? &cap : &tk_full_sphere, 0, n, NULL, y, NULL);
            trical_settings st =
                trical_settings_default(sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
            trical_result res;
            TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, NULL, &res), TRICAL_OK);
            double M[3][3], b[3];
            tk_sensor_truth(&s, TRICAL_CANONICAL_SYMMETRIC, M, b);
            double em = tk_mat_rel_err(res.matrix, M), d[3];
            for (int i = 0; i < 3; i++) d[i] = ((double)res.offset[i] - b[i]) / s.units; /* per field */
            double eb = tk_norm3(d);
            printf("  gn noise-free %s, %s: |M - M_true| / |M_true| = %.3g, |b - b_true| / field = %.3g, "
                   "%d iterations (%s)\n",
                   sensor ? "mag (axis ratio 2, hard iron 3)" : "accel", cover ? "90-degree cap" : "full sphere", em,
                   eb, res.report.iterations, trical_stop_reason_name(res.report.stop_reason));
            TK_CHECK_LE(em, tol);
            TK_CHECK_LE(eb, tol);
            TK_CHECK(res.report.converged);
            TK_CHECK_INT(res.model, TRICAL_MODEL_FULL); /* exact data determine all 9 parameters */
        }
}

/* Noisy data: the gradient of F vanishes at the solution (relative to its per-sample
 * terms), and the trace is non-increasing and ends at final_cost. */
static void test_noisy(void) {
    tk_rng r;
    tk_rng_seed(&r, 77);
    tk_sensor s;
    tk_sensor_mag(&r, 48.0, 2.0, &s);
    const size_t n = 1000;
    trical_real *y = malloc(3 * n * sizeof *y);
    tk_readings(&r, &s, &tk_full_sphere, 0.01, n, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_real cost[64];
    trical_trace tr = {cost, NULL, 64, 0};
    trical_result res;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, NULL, 0, &tr, &res), TRICAL_OK);
    TK_CHECK(res.report.converged);
    TK_CHECK_INT(tr.length, res.report.iterations + 1);
    for (size_t i = 1; i < tr.length; i++) TK_CHECK_LE(cost[i], cost[i - 1]);
    TK_CHECK_CLOSE(cost[tr.length - 1], res.report.final_cost, 0);
    /* F in raw units: n = M (y - b) = M y - v with v = M b; same F as on the scaled data. */
    trical_real q[9] = {res.matrix[0][0], res.matrix[1][1], res.matrix[2][2], res.matrix[0][1],
                        res.matrix[0][2], res.matrix[1][2], 0, 0, 0};
    trical_mat3_vec(res.matrix, res.offset, q + 6);
    double g[9] = {0}, A[9] = {0}, F = 0;
    for (size_t k = 0; k < n; k++) {
        trical_real d[9], rk = trical_gn_residual(q, y + 3 * k, d);
        F += (double)rk * rk;
        for (int a = 0; a < 9; a++) {
            g[a] += (double)d[a] * rk;
            A[a] += (double)d[a] * d[a];
        }
    }
    /* Each gradient component in units of its statistical scale: |g_a| <= sqrt(A_aa) |delta|_A
     * (Cauchy-Schwarz), and gn stops once |delta|_A is below 1e-3 standard errors
     * (sigma = sqrt(F / (N - 9))) or once the model gains less than relative_tolerance F, i.e.
     * |delta|_A / sigma below sqrt(relative_tolerance (N - 9)): the looser of the two in float. */
    const double sigma = sqrt(F / (double)(n - 9));
    double worst = 0;
    for (int a = 0; a < 9; a++) worst = fmax(worst, fabs(g[a]) / (sqrt(A[a]) * sigma));
    const double bound = 1.1 * fmax(1e-3, sqrt((double)st.solver.relative_tolerance * (double)(n - 9)));
    printf("  gn noisy mag (N %zu, 1%%): F %.6g (final_cost %.6g), %d iterations, stop %s, gradient <= %.3g of its "
           "scale (bound %.3g)\n",
           n, F, (double)res.report.final_cost, res.report.iterations, trical_stop_reason_name(res.report.stop_reason), worst, bound);
    TK_CHECK_LE(worst, bound);
    TK_CHECK_CLOSE(F, res.report.final_cost, (TK_DOUBLE_BUILD ? 1e-9 : 1e-3) * F);
    free(y);
}

/* The default stops end where iterating to the end ends (relative_tolerance =
 * gradient_tolerance = 0 runs until no step lowers F at all). They stop when the last step,
 * or the model for the next, gains at most relative_tolerance F, or when the next step is
 * below 1e-3 standard errors, i.e. gains at most 1e-6 F / (N - 9). What is left is then at
 * most that times 1 / (1 - rho) for a convergence rate rho far below 1/2: bound twice the
 * larger. Both sensors, N from a few blocks to many. */
static void test_settled_stop_is_not_early(void) {
    static const size_t sizes[3] = {37, 1000, 20000};
    tk_rng r;
    tk_rng_seed(&r, 91);
    trical_real *y = malloc(3 * sizes[2] * sizeof *y);
    double worst = 0;
    int settled = 0;
    for (int which = 0; which < 2; which++)
        for (int i = 0; i < 3; i++) {
            tk_sensor s;
            const trical_sensor sensor = which ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL;
            if (which)
                tk_sensor_mag(&r, 48.0, 2.0, &s);
            else
                tk_sensor_accel(&r, 16384.0, &s);
            tk_readings(&r, &s, &tk_full_sphere, 0.01, sizes[i], NULL, y, NULL);
            trical_settings st = trical_settings_default(sensor, TRICAL_METHOD_GN);
            const double bound = 2 * fmax((double)st.solver.relative_tolerance, 1e-6 / (double)(sizes[i] - 9));
            trical_result def, full;
            TK_CHECK_STATUS(trical_calibrate(y, sizes[i], &st, NULL, 0, NULL, &def), TRICAL_OK);
            st.solver.relative_tolerance = 0;
            st.solver.gradient_tolerance = 0;
            st.solver.step_tolerance = 0;
            TK_CHECK_STATUS(trical_calibrate(y, sizes[i], &st, NULL, 0, NULL, &full), TRICAL_OK);
            const double excess = ((double)def.report.final_cost - (double)full.report.final_cost) / (double)full.report.final_cost;
            settled += def.report.stop_reason == TRICAL_STOP_SETTLED;
            worst = fmax(worst, excess);
            TK_CHECK_MSG(excess <= bound, "%s N %zu: default stop at F %.17g, iterating on reaches %.17g",
                         which ? "mag" : "accel", sizes[i], (double)def.report.final_cost, (double)full.report.final_cost);
        }
    printf("  gn default stop vs iterating to the end: F higher by at most %.3g relative (%d settled)\n", worst,
           settled);
    free(y);
}

int main(void) {
    test_jacobian();
    test_noise_free();
    test_noisy();
    test_settled_stop_is_not_early();
    return tk_finish("test_gn");
}
