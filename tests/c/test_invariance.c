/**
 * @file test_invariance.c
 * @brief What the calibration must not depend on.
 *
 *  1. Units. The same readings in g, in counts of 16384 LSB/g, in counts of 1000 per field
 *     and multiplied by 1e4 give the same calibration up to the unit change c: M scales by
 *     1/c, b by c (noisy data, every method). For c a power of two every operation of the
 *     pipeline scales exactly (the scaling divides by a scale that is itself c times larger,
 *     sqrt of c^2 is exact), so the results must be bit-identical after the unit change:
 *     tolerance 0. For other c the scaled data z = (y - center) / scale differ by a few ulps
 *     (c y is rounded), and every solver maps that perturbation to its result with a gain
 *     of about cond(problem): tolerance UNIT_TOL below.
 *  2. The canonical form. Symmetric: M = M^T exactly (one triangle is computed and mirrored),
 *     and positive definite. Upper-triangular: exact zeros below the diagonal, positive
 *     diagonal, and M_upper^T M_upper = M_sym^T M_sym (the same calibration up to a rotation),
 *     to c eps kappa^2 |M|^2 (both factors are computed through a Gram matrix); on noise-free
 *     data M_upper recovers the upper factor of T^-1 to the recovery tolerance.
 *  3. The rotation the data cannot see. y = T R n + h for a random rotation R is the sensor
 *     T R, whose readings lie on the same ellipsoid as those of T: the returned M must be the
 *     same (noise-free data, to the recovery tolerance of test_recovery.c), although the
 *     estimate the descent reaches differs by a rotation (checked on the solver directly).
 *  4. Translation. Both sensors take their centre from the sphere fit, so calibrate(y + c) is
 *     calibrate(y) with the offset moved by c and the same matrix, for every sensor and every
 *     method (and the same model, verdict and reasons): an accelerometer in g moved by
 *     several g, a magnetometer in counts, and a raw-ADC accelerometer (integer counts, offset
 *     14 times the field) moved back to a small offset. TRANSLATION_TOL below.
 */
#include "testkit.h"
#include "config.h"
#include "problem.h"
#include "solver.h"
#include "descent.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N_SAMPLES 60
#define EPS ((double)TRICAL_EPS)

static trical_real base[3 * N_SAMPLES], scaled[3 * N_SAMPLES];
static trical_real workspace[4 * TRICAL_X_SIZE(N_SAMPLES)];

static const trical_method methods[4] = {TRICAL_METHOD_ELLIPSOID, TRICAL_METHOD_GN, TRICAL_METHOD_PAPER,
                                         TRICAL_METHOD_QUARTIC};
static const trical_method all_methods[TRICAL_METHOD_COUNT] = {TRICAL_METHOD_ELLIPSOID, TRICAL_METHOD_GN,
                                                               TRICAL_METHOD_ML, TRICAL_METHOD_PAPER,
                                                               TRICAL_METHOD_QUARTIC};
/* Enough for every method at N_SAMPLES (ml needs 6 N reals). */
static trical_real big_workspace[6 * N_SAMPLES + 4 * TRICAL_X_SIZE(N_SAMPLES)];

static trical_status calibrate(const trical_real *y, trical_sensor sensor, trical_method method,
                               trical_canonical canonical, trical_result *res) {
    trical_settings st = trical_settings_default(sensor, method);
    st.canonical = canonical;
    return trical_calibrate(y, N_SAMPLES, &st, workspace, sizeof workspace, NULL, res);
}

/* Largest |a - b| over the largest |b|. */
static double mat_diff(const double a[3][3], const double b[3][3]) {
    double d = 0, m = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            d = fabs(a[i][j] - b[i][j]) > d ? fabs(a[i][j] - b[i][j]) : d;
            m = fabs(b[i][j]) > m ? fabs(b[i][j]) : m;
        }
    return d / m;
}

/*
 * UNIT_TOL, for a unit change c that is not a power of two. The readings c y are rounded
 * (relative eps / 2), so the scaled problem is perturbed by ~eps.
 *  - ellipsoid: a linear least-squares solve, result perturbed by ~cond * eps with cond ~ 10
 *    here (measured ~12 eps in both builds): tolerance 256 eps.
 *  - gn, paper, quartic stop when the cost falls by less than 100 eps (relative) in one
 *    iteration. Near a minimum the cost is flat, J(x* + d) - J* = O(|d|^2) (relative to the
 *    solution's scale), so that rule resolves the stopping point only to ~sqrt(100 eps):
 *    two runs on data that differ by rounding may stop anywhere within it, and may take a
 *    few iterations more or less. Tolerance sqrt(100 eps) = 1.5e-7 (double), 3.4e-3 (float).
 *    (Measured at N = 60, double: gn <= 1e-10, paper/quartic <= 3e-9; float: ~1e-6 and <= 6e-5.)
 * The exact power-of-two case (tolerance 0) is the sharp test of the unit handling.
 */
static double unit_tol(trical_method m) {
    return m == TRICAL_METHOD_ELLIPSOID ? 256 * EPS : sqrt(100 * EPS);
}

static void test_units(void) {
    /* c: the unit change from the base readings (in field units: g, or fields for the magnetometer). */
    const double units[3] = {16384.0, 1000.0, 1e4};
    for (int sensor = 0; sensor < 2; sensor++) {
        const trical_sensor which = sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL;
        tk_rng r;
        tk_sensor s;
        tk_rng_seed(&r, 515 + (uint64_t)sensor);
        if (sensor)
            tk_sensor_mag(&r, 1.0, 3.0, &s);
        else
            tk_sensor_accel(&r, 1.0, &s);
        tk_readings(&r, &s, &tk_full_sphere, 0.01, N_SAMPLES, NULL, base, NULL);
        for (int m = 0; m < 4; m++) {
            trical_result ref, res;
            TK_CHECK_STATUS(calibrate(base, which, methods[m], TRICAL_CANONICAL_SYMMETRIC, &ref), TRICAL_OK);
            for (int u = 0; u < 3; u++) {
                const double c = units[u];
                for (size_t k = 0; k < 3 * N_SAMPLES; k++) scaled[k] = (trical_real)((double)base[k] * c);
                TK_CHECK_STATUS(calibrate(scaled, which, methods[m], TRICAL_CANONICAL_SYMMETRIC, &res), TRICAL_OK);
                /* Undo the unit change: c M and b / c must equal the reference. */
                double Mc[3][3], dm = 0, db = 0, bn = 0;
                for (int i = 0; i < 3; i++) {
                    for (int j = 0; j < 3; j++) Mc[i][j] = (double)res.matrix[i][j] * c;
                    db = fabs((double)res.offset[i] / c - (double)ref.offset[i]) > db
                             ? fabs((double)res.offset[i] / c - (double)ref.offset[i])
                             : db;
                    bn += (double)ref.offset[i] * (double)ref.offset[i];
                }
                double Mref[3][3];
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++) Mref[i][j] = (double)ref.matrix[i][j];
                dm = mat_diff(Mc, Mref);
                /* The offset relative to the field (1 in base units) or |b| when larger. */
                db /= sqrt(bn) > 1 ? sqrt(bn) : 1;
                const int exact = c == 16384.0;
                const double tol = exact ? 0 : unit_tol(methods[m]);
                printf("  %-13s %-9s x %-6g: max |c M - M_ref| / |M| = %.2e, |b/c - b_ref| = %.2e (tol %.0e), "
                       "iterations %d vs %d\n",
                       sensor ? "magnetometer" : "accelerometer", trical_method_name(methods[m]), c, dm, db, tol,
                       res.report.iterations, ref.report.iterations);
                TK_CHECK_LE(dm, tol);
                TK_CHECK_LE(db, tol);
                if (exact) {
                    TK_CHECK_INT(res.report.iterations, ref.report.iterations);
                    TK_CHECK(res.report.final_cost == ref.report.final_cost);
                }
                /* The dimensionless metrics do not depend on the units either. */
                TK_CHECK_CLOSE(res.residuals.magnitude_rms_after, ref.residuals.magnitude_rms_after,
                               exact ? 0 : 10 * tol + 16 * EPS);
                TK_CHECK_CLOSE(res.report.condition_number, ref.report.condition_number,
                               (exact ? 0 : 10 * tol + 16 * EPS) * (double)ref.report.condition_number);
            }
        }
    }
}

/* Positive definite by Cholesky in double (all leading minors > 0). */
static int positive_definite(const trical_real a[3][3]) {
    double L[3][3] = {{0}};
    for (int j = 0; j < 3; j++) {
        double d = (double)a[j][j];
        for (int k = 0; k < j; k++) d -= L[j][k] * L[j][k];
        if (!(d > 0)) return 0;
        L[j][j] = sqrt(d);
        for (int i = j + 1; i < 3; i++) {
            double s = (double)a[i][j];
            for (int k = 0; k < j; k++) s -= L[i][k] * L[j][k];
            L[i][j] = s / L[j][j];
        }
    }
    return 1;
}

static void test_canonical(void) {
    for (int sensor = 0; sensor < 2; sensor++) {
        const trical_sensor which = sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL;
        for (int noisy = 0; noisy < 2; noisy++) {
            tk_rng r;
            tk_sensor s;
            tk_rng_seed(&r, 616 + 2 * (uint64_t)sensor + (uint64_t)noisy);
            if (sensor)
                tk_sensor_mag(&r, 1000.0, 3.0, &s);
            else
                tk_sensor_accel(&r, 16384.0, &s);
            tk_readings(&r, &s, &tk_full_sphere, noisy ? 0.01 : 0, N_SAMPLES, NULL, base, NULL);
            double Mu_true[3][3], b_true[3];
            tk_sensor_truth(&s, TRICAL_CANONICAL_UPPER_TRIANGULAR, Mu_true, b_true);
            for (int m = 0; m < 4; m++) {
                trical_result sym, up;
                TK_CHECK_STATUS(calibrate(base, which, methods[m], TRICAL_CANONICAL_SYMMETRIC, &sym), TRICAL_OK);
                TK_CHECK_STATUS(calibrate(base, which, methods[m], TRICAL_CANONICAL_UPPER_TRIANGULAR, &up), TRICAL_OK);
                TK_CHECK_INT(sym.report.canonical, TRICAL_CANONICAL_SYMMETRIC);
                TK_CHECK_INT(up.report.canonical, TRICAL_CANONICAL_UPPER_TRIANGULAR);
                double mmax = 0;
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++)
                        mmax = fabs((double)sym.matrix[i][j]) > mmax ? fabs((double)sym.matrix[i][j]) : mmax;
                /* Symmetric positive definite. */
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < i; j++) TK_CHECK(sym.matrix[i][j] == sym.matrix[j][i]);
                TK_CHECK(positive_definite(sym.matrix));
                /* Upper triangular, positive diagonal. */
                for (int i = 0; i < 3; i++) {
                    TK_CHECK_MSG(up.matrix[i][i] > 0, "%s: upper M[%d][%d] = %g is not positive", trical_method_name(methods[m]),
                                 i, i, (double)up.matrix[i][i]);
                    for (int j = 0; j < i; j++) TK_CHECK(up.matrix[i][j] == 0);
                }
                /* The same offset, and the same calibration up to a rotation: Mu^T Mu = Ms^T Ms. */
                for (int i = 0; i < 3; i++) TK_CHECK(up.offset[i] == sym.offset[i]);
                const double kappa = (double)sym.report.condition_number;
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++) {
                        double gu = 0, gs = 0;
                        for (int k = 0; k < 3; k++) {
                            gu += (double)up.matrix[k][i] * (double)up.matrix[k][j];
                            gs += (double)sym.matrix[k][i] * (double)sym.matrix[k][j];
                        }
                        TK_CHECK_CLOSE(gu, gs, 64 * EPS * kappa * kappa * mmax * mmax);
                    }
                /* Noise-free: the upper factor of the truth. */
                if (!noisy) {
                    double e = tk_mat_rel_err(up.matrix, Mu_true);
                    TK_CHECK_MSG(e <= tk_recovery_tolerance(methods[m]), "%s %s upper: |M - M_true| / |M_true| = %.3g > %.0e",
                                 sensor ? "magnetometer" : "accelerometer", trical_method_name(methods[m]), e,
                                 tk_recovery_tolerance(methods[m]));
                }
            }
        }
    }
}

static void test_rotation(void) {
    static double dirs[3 * N_SAMPLES];
    for (int sensor = 0; sensor < 2; sensor++) {
        const trical_sensor which = sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL;
        tk_rng r, r2;
        tk_sensor s;
        double R[3][3];
        tk_rng_seed(&r, 717 + (uint64_t)sensor);
        if (sensor)
            tk_sensor_mag(&r, 1000.0, 3.0, &s);
        else
            tk_sensor_accel(&r, 1.0, &s);
        tk_rotation(&r, R);
        r2 = r; /* the same directions (and noise draws) for both sets */
        tk_readings(&r, &s, &tk_full_sphere, 0, N_SAMPLES, NULL, base, dirs);
        tk_readings(&r2, &s, &tk_full_sphere, 0, N_SAMPLES, (const double(*)[3])R, scaled, NULL);
        double Mt[3][3], bt[3];
        tk_sensor_truth(&s, TRICAL_CANONICAL_SYMMETRIC, Mt, bt);
        for (int m = 0; m < 4; m++) {
            trical_result a, b;
            TK_CHECK_STATUS(calibrate(base, which, methods[m], TRICAL_CANONICAL_SYMMETRIC, &a), TRICAL_OK);
            TK_CHECK_STATUS(calibrate(scaled, which, methods[m], TRICAL_CANONICAL_SYMMETRIC, &b), TRICAL_OK);
            double Ma[3][3];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) Ma[i][j] = (double)a.matrix[i][j];
            double d = tk_mat_rel_err(b.matrix, Ma), tol = tk_recovery_tolerance(methods[m]);
            printf("  %-13s %-9s M(T R) vs M(T): %.2e (tol %.0e)\n", sensor ? "magnetometer" : "accelerometer",
                   trical_method_name(methods[m]), d, 2 * tol);
            TK_CHECK_LE(d, 2 * tol);
            TK_CHECK_LE(tk_mat_rel_err(b.matrix, Mt), tol);
        }
        /* Without the canonical form the two would differ: the descent's own estimate
         * (H / scale, before trical_calibrate takes its polar factor) depends on the data's
         * orientation, and differs between the two sets by far more than the tolerance. */
        {
            trical_settings st = trical_settings_default(which, TRICAL_METHOD_PAPER);
            trical_problem pa, pb;
            trical_estimate ea, eb;
            trical_solver_report rep;
            TK_CHECK_STATUS(trical_problem_init(&pa, base, N_SAMPLES), TRICAL_OK);
            TK_CHECK_STATUS(trical_problem_init(&pb, scaled, N_SAMPLES), TRICAL_OK);
            if (sensor) {
                TK_CHECK_STATUS(trical_ellipsoid_fit(&pa, TRICAL_MODEL_FULL, &ea), TRICAL_OK);
                TK_CHECK_STATUS(trical_ellipsoid_fit(&pb, TRICAL_MODEL_FULL, &eb), TRICAL_OK);
            } else {
                trical_estimate_identity(&ea);
                trical_estimate_identity(&eb);
            }
            TK_CHECK_STATUS(trical_solver_paper.solve(&pa, &st, &ea, workspace, sizeof workspace, NULL, &rep), TRICAL_OK);
            TK_CHECK_STATUS(trical_solver_paper.solve(&pb, &st, &eb, workspace, sizeof workspace, NULL, &rep), TRICAL_OK);
            trical_real Ha[3][3];
            double Hb[3][3];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    Ha[i][j] = (trical_real)((double)ea.H[i][j] / (double)pa.scale);
                    Hb[i][j] = (double)eb.H[i][j] / (double)pb.scale;
                }
            double raw = tk_mat_rel_err(Ha, Hb);
            printf("  %-13s paper, before the canonical form: |H_a - H_b| / |H_b| = %.2e\n",
                   sensor ? "magnetometer" : "accelerometer", raw);
            TK_CHECK_MSG(raw > 10 * 2 * tk_recovery_tolerance(TRICAL_METHOD_PAPER), /* ten times the tolerance above */
                         "the rotation test is vacuous: the raw estimates agree to %.3g", raw);
        }
    }
}

/*
 * TRANSLATION_TOL. y + c is rounded only where it is not exact (the raw-ADC readings and their
 * c are integers: exact); the sums of the sphere fit and the centring y - center round
 * differently on the two sets, so the scaled data z differ by ~eps times the largest |y| over
 * the field (mag_ratio below, 17 for the raw ADC). Then, as for UNIT_TOL: the ellipsoid fit
 * maps that to its result with a gain ~cond ~ 10, tolerance 256 eps mag_ratio; the
 * iterative solvers stop where the cost falls by less than 100 eps, which resolves the
 * stopping point only to sqrt(100 eps) (1.5e-7 double, 3.4e-3 float), whatever the
 * perturbation below it. Measured (double): ellipsoid <= ~1e-14, iterative <= ~1e-9.
 */
static void test_translation(void) {
    static trical_real y[3 * N_SAMPLES], moved[3 * N_SAMPLES];
    for (int which = 0; which < 3; which++) {
        const char *what = which == 0 ? "accelerometer (g)" : which == 1 ? "magnetometer" : "raw-ADC accel";
        const trical_sensor sensor = which == 1 ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL;
        tk_rng r;
        tk_sensor s;
        tk_rng_seed(&r, 818 + (uint64_t)which);
        double c[3];
        if (which == 0) {
            tk_sensor_accel(&r, 1.0, &s);
            c[0] = 3, c[1] = -2, c[2] = 5; /* g */
        } else if (which == 1) {
            tk_sensor_mag(&r, 1000.0, 3.0, &s);
            c[0] = -2500, c[1] = 4000, c[2] = 1250; /* counts, 1000 per field */
        } else {
            /* 16384 counts per g and an offset of 14 g (a raw ADC reading around mid-scale). */
            tk_sensor_accel(&r, 16384.0, &s);
            const double dir[3] = {0.48, -0.6, 0.64}; /* unit */
            for (int i = 0; i < 3; i++) s.h[i] = 14 * dir[i];
        }
        tk_readings(&r, &s, &tk_full_sphere, 0.01, N_SAMPLES, NULL, y, NULL);
        if (which == 2) {
            /* Integer counts, moved back to an offset of about 0.01 g: every sum exact to the count. */
            for (size_t k = 0; k < 3 * N_SAMPLES; k++) y[k] = (trical_real)floor((double)y[k] + 0.5);
            for (int i = 0; i < 3; i++) c[i] = -floor(s.units * s.h[i] + 0.5) + 100 * (i - 1);
        }
        double ymax = 0;
        for (size_t k = 0; k < N_SAMPLES; k++) {
            double a = 0, b = 0;
            for (int i = 0; i < 3; i++) {
                moved[3 * k + i] = (trical_real)((double)y[3 * k + i] + c[i]);
                a += (double)y[3 * k + i] * (double)y[3 * k + i];
                b += (double)moved[3 * k + i] * (double)moved[3 * k + i];
            }
            ymax = fmax(ymax, fmax(sqrt(a), sqrt(b)));
        }
        const double mag_ratio = fmax(1, ymax / s.units);
        for (int m = 0; m < TRICAL_METHOD_COUNT; m++) {
            const trical_method method = all_methods[m];
            trical_settings st = trical_settings_default(sensor, method);
            trical_result a, b;
            TK_CHECK_STATUS(trical_calibrate(y, N_SAMPLES, &st, big_workspace, sizeof big_workspace, NULL, &a),
                            TRICAL_OK);
            TK_CHECK_STATUS(trical_calibrate(moved, N_SAMPLES, &st, big_workspace, sizeof big_workspace, NULL, &b),
                            TRICAL_OK);
            double Ma[3][3], db[3];
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) Ma[i][j] = (double)a.matrix[i][j];
                db[i] = ((double)b.offset[i] - ((double)a.offset[i] + c[i])) / s.units; /* per field */
            }
            const double dm = tk_mat_rel_err(b.matrix, Ma), dbn = tk_norm3(db);
            const double tol = method == TRICAL_METHOD_ELLIPSOID ? 256 * EPS * mag_ratio : sqrt(100 * EPS);
            printf("  %-17s %-9s y + c: |dM|/|M| = %.2e, |b(y + c) - b(y) - c| / field = %.2e (tol %.1e), "
                   "model %s, %d vs %d iterations\n",
                   what, trical_method_name(method), dm, dbn, tol, trical_model_name(b.model), b.report.iterations,
                   a.report.iterations);
            TK_CHECK_LE(dm, tol);
            TK_CHECK_LE(dbn, tol);
            /* Full-sphere data with cross-coupling: AUTO keeps the full model, in both frames. */
            TK_CHECK_INT(a.model, TRICAL_MODEL_FULL);
            TK_CHECK_INT(b.model, TRICAL_MODEL_FULL);
            TK_CHECK_INT(b.verdict, a.verdict);
            TK_CHECK_INT(b.reasons, a.reasons);
            /* The dimensionless judgment does not move either (coverage is a count of cells:
             * equal unless a direction sits within ~tol of a cell edge). */
            TK_CHECK_CLOSE(b.residuals.magnitude_rms_after, a.residuals.magnitude_rms_after, 10 * tol + 16 * EPS);
            TK_CHECK_CLOSE(b.field_magnitude, a.field_magnitude, 10 * tol * (double)a.field_magnitude);
            TK_CHECK_INT(b.coverage.cells_hit, a.coverage.cells_hit);
        }
    }
}

int main(void) {
    test_units();
    test_canonical();
    test_rotation();
    test_translation();
    return tk_finish("test_invariance");
}
