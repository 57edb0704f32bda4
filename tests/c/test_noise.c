/**
 * @file test_noise.c
 * @brief Noisy synthetic data: the calibration fitted on N = 300 readings, judged on
 *        FRESH readings of the same sensor, reaches the floor of NOTES.md.
 *
 * Noise: sigma = 1 % of the field per axis, added to the field (y = T (n + sigma g) + h, the
 * paper's eq. 9: the error of H y adds directly to the specific force), so that a perfect
 * calibration leaves isotropic noise sigma on the calibrated reading whatever T is.
 * Floor (NOTES.md): RMS of |calibrated| - 1 on fresh data ~ sigma sqrt(1 + 9/N), 9 being the
 * number of parameters the data determine (6 of a symmetric M, 3 of b); 1.0149 sigma at
 * N = 300. The shrink bias of NOTES.md (~2 sigma^2 = 2e-4 in magnitude) adds (2e-4)^2 to a
 * mean square of 1e-4: negligible.
 * Tolerance (issue 2): within 10 % of the floor for `paper`, `quartic` and `gn`, within 25 % for
 * the algebraic `ellipsoid` fit on the magnetometer (not a maximum-likelihood estimate).
 * Why these numbers test the fit and not the sampling: the RMS over N_FRESH = 20000 fresh
 * readings has a relative standard error of about 1 / sqrt(2 N_FRESH) = 0.5 %; the fit's own
 * excess, sigma^2 chi^2_9 / N in mean square, varies between data sets by sqrt(18) / N = 1.4 %
 * of sigma^2, i.e. 0.7 % in RMS. Together ~0.9 %: the 10 % band is more than 10 standard
 * errors wide, so a seed cannot fail by bad luck, and a calibration whose own error adds
 * ~0.46 sigma (RMS) to the noise fails. So one seed per sensor decides, and paper and
 * quartic (thousands of iterations each, the bulk of the suite's time under the sanitizers)
 * run on one; gn and ellipsoid, cheap, on three, which also shows the spread between data
 * sets (under 1 %). That the band rejects a calibration off by sigma (the fitted M scaled by
 * 1 + sigma), and the raw data, is checked too.
 */
#include "testkit.h"
#include "config.h"
#include "descent.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N_SAMPLES 300
#define N_FRESH 20000
#define SIGMA 0.01
#define N_SEEDS 3         /* gn and ellipsoid: cheap */
#define N_DESCENT_SEEDS 1 /* paper and quartic: thousands of iterations each, see below */

static trical_real samples[3 * N_SAMPLES];
static trical_real workspace[4 * TRICAL_X_SIZE(N_SAMPLES)];

static double floor_rms(void) { return SIGMA * sqrt(1.0 + 9.0 / N_SAMPLES); }

/* Fits, then measures on fresh readings (the same fresh readings for every method: fresh_seed). */
static double fresh_ratio(const char *what, trical_sensor sensor, const tk_sensor *s, trical_method method,
                          uint64_t fresh_seed, double band, trical_result *out) {
    trical_settings st = trical_settings_default(sensor, method);
    trical_result res;
    TK_CHECK_STATUS(trical_calibrate(samples, N_SAMPLES, &st, workspace, sizeof workspace, NULL, &res), TRICAL_OK);
    /* The floor counts 9 parameters: AUTO must keep the full model on these data, and judge them good. */
    TK_CHECK_INT(res.model, TRICAL_MODEL_FULL);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    tk_rng fr;
    tk_rng_seed(&fr, fresh_seed);
    double rms = tk_fresh_rms(&fr, &res, s, SIGMA, N_FRESH);
    double ratio = rms / floor_rms();
    printf("  %-13s %-9s fresh RMS %.5f = %.4f x sigma sqrt(1 + 9/N)   (fit RMS %.5f, %d iterations, %s)\n", what,
           trical_method_name(method), rms, ratio, (double)res.residuals.magnitude_rms_after, res.report.iterations,
           trical_stop_reason_name(res.report.stop_reason));
    TK_CHECK_MSG(fabs(ratio - 1) <= band, "%s %s: fresh RMS %.5f is %.1f %% off sigma sqrt(1 + 9/N) = %.5f (band %.0f %%)",
                 what, trical_method_name(method), rms, 100 * (ratio - 1), floor_rms(), 100 * band);
    if (out) *out = res;
    return ratio;
}

int main(void) {
    double sum[2][4] = {{0}};
    int count[2][4] = {{0}};
    for (int sensor = 0; sensor < 2; sensor++) {
        const char *what = sensor ? "magnetometer" : "accelerometer";
        const trical_sensor which = sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL;
        for (uint64_t seed = 1; seed <= N_SEEDS; seed++) {
            tk_rng r;
            tk_sensor s;
            tk_rng_seed(&r, 3000 + 100 * (uint64_t)sensor + seed);
            if (sensor)
                tk_sensor_mag(&r, 1000.0, 3.0, &s);
            else
                tk_sensor_accel(&r, 1.0, &s);
            tk_readings(&r, &s, &tk_full_sphere, SIGMA, N_SAMPLES, NULL, samples, NULL);
            const uint64_t fresh_seed = 9000 + seed;
            trical_result gn;
            sum[sensor][0] += fresh_ratio(what, which, &s, TRICAL_METHOD_GN, fresh_seed, 0.10, &gn);
            count[sensor][0]++;
            if (sensor) {
                sum[sensor][3] += fresh_ratio(what, which, &s, TRICAL_METHOD_ELLIPSOID, fresh_seed, 0.25, NULL);
                count[sensor][3]++;
            }
            /* paper and quartic (thousands of iterations each) on the first N_DESCENT_SEEDS. */
            for (int m = 1; m <= 2 && seed <= N_DESCENT_SEEDS; m++) {
                const trical_method method = m == 1 ? TRICAL_METHOD_PAPER : TRICAL_METHOD_QUARTIC;
                trical_result a, b;
                sum[sensor][m] += fresh_ratio(what, which, &s, method, fresh_seed, 0.10, &a);
                count[sensor][m]++;
                /* The default stop rules leave the descent converged: running on until the cost
                 * does not decrease at all (relative_tolerance 0, no gradient rule) moves M by
                 * less than the resolution of the relative-decrease rule, sqrt(100 eps)
                 * (test_invariance.c explains the bound): 1.5e-7 double, 3.4e-3 float, against
                 * a statistical error of M of ~sigma sqrt(9/N) = 1.7e-3. Measured: ~2e-8
                 * (double), ~6e-4 (float: there the minimum itself is resolved only to about
                 * that). */
                trical_settings st = trical_settings_default(which, method);
                st.solver.relative_tolerance = 0;
                st.solver.gradient_tolerance = 0;
                TK_CHECK_STATUS(trical_calibrate(samples, N_SAMPLES, &st, workspace, sizeof workspace, NULL, &b), TRICAL_OK);
                double Mb[3][3];
                for (int i = 0; i < 3; i++)
                    for (int j = 0; j < 3; j++) Mb[i][j] = (double)b.matrix[i][j];
                double d = tk_mat_rel_err(a.matrix, Mb), tol = sqrt(100 * (double)TRICAL_EPS);
                printf("  %-13s %-9s default stop after %d iterations vs run on to %d: |dM|/|M| = %.2e (tol %.1e)\n",
                       what, trical_method_name(method), a.report.iterations, b.report.iterations, d, tol);
                TK_CHECK_LE(d, tol);
                TK_CHECK(b.report.iterations >= a.report.iterations);
            }

            /* The band discriminates: M off by a factor 1 + sigma gives RMS ~ sqrt(2) sigma. */
            trical_result off = gn;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) off.matrix[i][j] = (trical_real)((double)off.matrix[i][j] * (1 + SIGMA));
            tk_rng fr;
            tk_rng_seed(&fr, fresh_seed);
            double bad = tk_fresh_rms(&fr, &off, &s, SIGMA, N_FRESH) / floor_rms();
            TK_CHECK_MSG(fabs(bad - 1) > 0.25, "%s: a calibration off by 1 %% passed the band (ratio %.3f)", what, bad);
            /* And so are the raw data (their magnitude spread, scaled by the mean magnitude). */
            double raw = (double)gn.residuals.magnitude_rms_before / floor_rms();
            printf("  %-13s raw data: %.4f x sigma sqrt(1 + 9/N); calibration off by 1 %%: %.4f\n", what, raw, bad);
            TK_CHECK_MSG(fabs(raw - 1) > 0.25, "%s: the raw data passed the band (ratio %.3f)", what, raw);
        }
    }
    for (int sensor = 0; sensor < 2; sensor++)
        printf("  mean, %s: gn %.4f (%d seeds), paper %.4f, quartic %.4f (%d)%s", sensor ? "magnetometer" : "accelerometer",
               sum[sensor][0] / count[sensor][0], count[sensor][0], sum[sensor][1] / count[sensor][1],
               sum[sensor][2] / count[sensor][2], count[sensor][1], sensor ? "" : "\n");
    printf(", ellipsoid %.4f (%d) (x sigma sqrt(1 + 9/N))\n", sum[1][3] / count[1][3], count[1][3]);
    return tk_finish("test_noise");
}
