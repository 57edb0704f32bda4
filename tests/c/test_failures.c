/**
 * @file test_failures.c
 * @brief Every failure status of trical_calibrate(), each from the input that should
 *        cause it (and the near miss that should not), and the name/message functions.
 *
 *  NULL_ARGUMENT, TOO_FEW_SAMPLES, NONFINITE_INPUT (NaN, +Inf, -Inf anywhere),
 *  WORKSPACE_TOO_SMALL, WORKSPACE_MISALIGNED, INVALID_SETTINGS (every range of every
 *  setting, and the boundary values that are valid), DEGENERATE_INPUT (magnetometer
 *  readings in a plane; identical readings), REFUSED for an accelerometer that never left
 *  one pose (reason coverage: the pre-solve spread check is gone, the verdict judges the
 *  calibrated directions), NOT_ELLIPSOID (the ellipsoid method, model full, on readings
 *  from a hyperboloid), REFUSED with reason collapsed (paper and gn on readings from a
 *  narrow cap with noise, both natural, default settings but for the model: full).
 *  Then trical_status_str (never NULL), method, model, reason and verdict names (round
 *  trip where there is a parser), stop-reason names and the workspace size query.
 */
#include "testkit.h"
#include "linalg.h"
#include "descent.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define N_SAMPLES 60
#define PI 3.14159265358979323846

static trical_real good_accel[3 * N_SAMPLES], good_mag[3 * N_SAMPLES], bad[3 * 200];
/* Room for any method at 200 readings, plus one real to misalign into. */
static trical_real workspace[4 * TRICAL_X_SIZE(200) + 1];

static const trical_method issue_methods[4] = {TRICAL_METHOD_PAPER, TRICAL_METHOD_QUARTIC, TRICAL_METHOD_ELLIPSOID,
                                               TRICAL_METHOD_GN};

static trical_status cal(const trical_real *y, size_t n, const trical_settings *s, trical_result *res) {
    return trical_calibrate(y, n, s, workspace, sizeof workspace, NULL, res);
}

static int matrix_finite(const trical_result *r) {
    return trical_all_finite(&r->matrix[0][0], 9) && trical_all_finite(r->offset, 3);
}

static void test_null_and_sizes(void) {
    trical_result res;
    trical_settings s = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_PAPER);
    TK_CHECK_STATUS(cal(NULL, N_SAMPLES, &s, &res), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(cal(good_accel, N_SAMPLES, &s, NULL), TRICAL_ERROR_NULL_ARGUMENT);
    /* paper needs a workspace: NULL is refused, whatever size is claimed. */
    TK_CHECK_STATUS(trical_calibrate(good_accel, N_SAMPLES, &s, NULL, sizeof workspace, NULL, &res),
                    TRICAL_ERROR_NULL_ARGUMENT);
    /* Methods that need none accept NULL. */
    trical_settings e = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ELLIPSOID);
    TK_CHECK_INT(trical_workspace_size(N_SAMPLES, TRICAL_METHOD_ELLIPSOID), 0);
    TK_CHECK_STATUS(trical_calibrate(good_mag, N_SAMPLES, &e, NULL, 0, NULL, &res), TRICAL_OK);
    /* NULL settings: the documented default (magnetometer, ml). */
    size_t need_default = trical_workspace_size(N_SAMPLES, TRICAL_METHOD_ML);
    TK_CHECK_STATUS(trical_calibrate(good_mag, N_SAMPLES, NULL, need_default ? workspace : NULL, need_default, NULL, &res),
                    TRICAL_OK);
    TK_CHECK_INT(res.report.method, TRICAL_METHOD_ML);
    TK_CHECK_INT(res.report.initial_estimate, TRICAL_INIT_ELLIPSOID);

    /* Too few samples: 0 and TRICAL_MIN_SAMPLES - 1 fail, TRICAL_MIN_SAMPLES does not (with good data). */
    for (int m = 0; m < 4; m++) {
        trical_settings sm = trical_settings_default(TRICAL_SENSOR_ACCEL, issue_methods[m]);
        TK_CHECK_STATUS(cal(good_accel, 0, &sm, &res), TRICAL_ERROR_TOO_FEW_SAMPLES);
        TK_CHECK_STATUS(cal(good_accel, TRICAL_MIN_SAMPLES - 1, &sm, &res), TRICAL_ERROR_TOO_FEW_SAMPLES);
        TK_CHECK_INT(res.samples, TRICAL_MIN_SAMPLES - 1);
        trical_status st = cal(good_accel, TRICAL_MIN_SAMPLES, &sm, &res);
        TK_CHECK_MSG(st != TRICAL_ERROR_TOO_FEW_SAMPLES, "%s refused %d samples", trical_method_name(issue_methods[m]),
                     TRICAL_MIN_SAMPLES);
    }

    /* Workspace: one byte short, and misaligned (enough bytes, wrong address). */
    size_t need = trical_workspace_size(N_SAMPLES, TRICAL_METHOD_PAPER);
    TK_CHECK(need > 0 && need + sizeof(trical_real) <= sizeof workspace);
    TK_CHECK_STATUS(trical_calibrate(good_accel, N_SAMPLES, &s, workspace, need - 1, NULL, &res),
                    TRICAL_ERROR_WORKSPACE_TOO_SMALL);
    TK_CHECK_STATUS(trical_calibrate(good_accel, N_SAMPLES, &s, workspace, 0, NULL, &res),
                    TRICAL_ERROR_WORKSPACE_TOO_SMALL);
    TK_CHECK_STATUS(trical_calibrate(good_accel, N_SAMPLES, &s, workspace, need, NULL, &res), TRICAL_OK);
    unsigned char *base = (unsigned char *)workspace;
    for (size_t off = 1; off < sizeof(trical_real); off++)
        TK_CHECK_STATUS(trical_calibrate(good_accel, N_SAMPLES, &s, base + off, need, NULL, &res),
                        TRICAL_ERROR_WORKSPACE_MISALIGNED);
    TK_CHECK_STATUS(trical_calibrate(good_accel, N_SAMPLES, &s, base + sizeof(trical_real), need, NULL, &res),
                    TRICAL_OK);
}

static void test_nonfinite(void) {
    const trical_real values[3] = {(trical_real)NAN, (trical_real)INFINITY, -(trical_real)INFINITY};
    const size_t where[4] = {0, 3 * (N_SAMPLES / 2) + 1, 3 * N_SAMPLES - 1, 3 * N_SAMPLES - 3};
    trical_result res;
    for (int m = 0; m < 4; m++) {
        trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, issue_methods[m]);
        for (int v = 0; v < 3; v++)
            for (int w = 0; w < 4; w++) {
                memcpy(bad, good_mag, sizeof good_mag);
                bad[where[w]] = values[v];
                TK_CHECK_STATUS(cal(bad, N_SAMPLES, &s, &res), TRICAL_ERROR_NONFINITE_INPUT);
            }
    }
    /* A huge but finite reading is not refused as non-finite. */
    memcpy(bad, good_mag, sizeof good_mag);
    bad[5] = (trical_real)1e30;
    trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    TK_CHECK(cal(bad, N_SAMPLES, &s, &res) != TRICAL_ERROR_NONFINITE_INPUT);
}

static void test_settings(void) {
    trical_result res;
    const trical_real nan = (trical_real)NAN, inf = (trical_real)INFINITY;
    for (int m = 0; m < 4; m++) {
        const trical_settings d = trical_settings_default(TRICAL_SENSOR_ACCEL, issue_methods[m]);
        trical_settings s;
#define BAD(field, value)                                                                                     \
    do {                                                                                                      \
        s = d;                                                                                                \
        s.field = value;                                                                                      \
        TK_CHECK_MSG(cal(good_accel, N_SAMPLES, &s, &res) == TRICAL_ERROR_INVALID_SETTINGS,                   \
                     "%s: %s = %s accepted", trical_method_name(issue_methods[m]), #field, #value);           \
    } while (0)
#define GOOD(field, value)                                                                                    \
    do {                                                                                                      \
        s = d;                                                                                                \
        s.field = value;                                                                                      \
        TK_CHECK_MSG(cal(good_accel, N_SAMPLES, &s, &res) != TRICAL_ERROR_INVALID_SETTINGS,                   \
                     "%s: valid %s = %s refused", trical_method_name(issue_methods[m]), #field, #value);      \
    } while (0)
        BAD(sensor, (trical_sensor)2);
        BAD(sensor, (trical_sensor)-1);
        BAD(method, (trical_method)TRICAL_METHOD_COUNT);
        BAD(method, (trical_method)-1);
        BAD(canonical, (trical_canonical)2);
        BAD(canonical, (trical_canonical)-1);
        BAD(solver.lambda, 0);
        BAD(solver.lambda, -1);
        BAD(solver.lambda, nan);
        BAD(solver.lambda, inf);
        BAD(solver.initial_step, 0);
        BAD(solver.initial_step, -1);
        BAD(solver.initial_step, nan);
        BAD(solver.initial_step, inf);
        BAD(solver.armijo_alpha, 0);
        BAD(solver.armijo_alpha, (trical_real)0.5);
        BAD(solver.armijo_alpha, nan);
        BAD(solver.backtrack_beta, 0);
        BAD(solver.backtrack_beta, 1);
        BAD(solver.backtrack_beta, nan);
        BAD(solver.max_iterations, 0);
        BAD(solver.max_iterations, -5);
        BAD(solver.max_backtracks, 0);
        BAD(solver.relative_tolerance, -1);
        BAD(solver.relative_tolerance, nan);
        BAD(solver.relative_tolerance, inf);
        BAD(solver.gradient_tolerance, -1);
        BAD(solver.gradient_tolerance, nan);
        BAD(solver.gradient_tolerance, inf);
        BAD(solver.step_tolerance, -1);
        BAD(solver.step_tolerance, nan);
        BAD(solver.step_tolerance, inf);
        BAD(judgment.collapse_ratio, -(trical_real)0.1);
        BAD(judgment.collapse_ratio, 1);
        BAD(judgment.collapse_ratio, nan);
        BAD(judgment.min_spread, -(trical_real)0.1);
        BAD(judgment.min_spread, 1);
        BAD(judgment.min_spread, nan);
        BAD(model, (trical_model)TRICAL_MODEL_COUNT);
        BAD(model, (trical_model)-1);
        /* The tolerances' upper bounds: a stop rule that loose would call any point converged. */
        BAD(solver.relative_tolerance, (trical_real)2e-2);
        BAD(solver.gradient_tolerance, (trical_real)2e-2);
        BAD(solver.step_tolerance, (trical_real)1.5);
        /* The judgment's thresholds. */
        BAD(judgment.coverage_gap_deg, 0);
        BAD(judgment.coverage_gap_deg, -1);
        BAD(judgment.coverage_gap_deg, (trical_real)180.5);
        BAD(judgment.coverage_gap_deg, nan);
        BAD(judgment.planar_ratio, -(trical_real)0.1);
        BAD(judgment.planar_ratio, 1);
        BAD(judgment.planar_ratio, nan);
        BAD(judgment.max_relative_se, 0);
        BAD(judgment.max_relative_se, -1);
        BAD(judgment.max_relative_se, nan);
        BAD(judgment.max_relative_se, inf);
        BAD(judgment.max_reading_se, 0);
        BAD(judgment.max_reading_se, nan);
        BAD(judgment.max_reading_se, inf);
        BAD(judgment.outlier_kurtosis, 3);
        BAD(judgment.outlier_kurtosis, nan);
        BAD(judgment.outlier_kurtosis, inf);
        BAD(judgment.field_min, -1);
        BAD(judgment.field_min, nan);
        BAD(judgment.field_min, inf);
        BAD(judgment.field_max, -1);
        BAD(judgment.field_max, nan);
        BAD(judgment.field_max, inf);
        s = d; /* an empty range: field_max below field_min */
        s.judgment.field_min = 2;
        s.judgment.field_max = 1;
        TK_CHECK_STATUS(cal(good_accel, N_SAMPLES, &s, &res), TRICAL_ERROR_INVALID_SETTINGS);
        /* The documented boundaries that are inside the ranges (short runs: max_iterations 50). */
        s = d;
        s.solver.max_iterations = 50;
        TK_CHECK(cal(good_accel, N_SAMPLES, &s, &res) == TRICAL_OK);
        TK_CHECK_INT(res.report.converged, issue_methods[m] == TRICAL_METHOD_ELLIPSOID || res.report.iterations < 50);
        const trical_settings d50 = s;
#undef BAD
#undef GOOD
#define GOOD50(field, value)                                                                                  \
    do {                                                                                                      \
        s = d50;                                                                                              \
        s.field = value;                                                                                      \
        TK_CHECK_MSG(cal(good_accel, N_SAMPLES, &s, &res) != TRICAL_ERROR_INVALID_SETTINGS,                   \
                     "%s: valid %s = %s refused", trical_method_name(issue_methods[m]), #field, #value);      \
    } while (0)
        GOOD50(solver.relative_tolerance, 0);
        GOOD50(solver.gradient_tolerance, 0);
        GOOD50(solver.step_tolerance, 0);
        GOOD50(judgment.collapse_ratio, 0);
        GOOD50(judgment.min_spread, 0);
        GOOD50(solver.max_iterations, 1);
        GOOD50(solver.max_backtracks, 1);
        GOOD50(solver.armijo_alpha, (trical_real)0.49);
        GOOD50(solver.backtrack_beta, (trical_real)0.99);
        GOOD50(canonical, TRICAL_CANONICAL_UPPER_TRIANGULAR);
        GOOD50(solver.relative_tolerance, (trical_real)1e-2);
        GOOD50(solver.gradient_tolerance, (trical_real)1e-2);
        GOOD50(solver.step_tolerance, 1);
        GOOD50(model, TRICAL_MODEL_FULL);
        GOOD50(model, TRICAL_MODEL_DIAGONAL);
        GOOD50(model, TRICAL_MODEL_OFFSET);
        GOOD50(judgment.coverage_gap_deg, 180);
        GOOD50(judgment.coverage_gap_deg, (trical_real)0.5);
        GOOD50(judgment.planar_ratio, 0);
        GOOD50(judgment.planar_ratio, (trical_real)0.99);
        GOOD50(judgment.outlier_kurtosis, (trical_real)3.5);
        GOOD50(judgment.field_min, 1);
        GOOD50(judgment.field_max, 1);
        s = d50; /* a range of one value is not empty */
        s.judgment.field_min = s.judgment.field_max = 1;
        TK_CHECK(cal(good_accel, N_SAMPLES, &s, &res) != TRICAL_ERROR_INVALID_SETTINGS);
#undef GOOD50
    }
}

static void test_degenerate(void) {
    trical_result res;
    tk_rng r;
    tk_sensor s;
    /* An accelerometer that never left one pose: 100 readings of one direction with 1 % noise.
     * The noise spreads them in 3-D (not planar), so a calibration is computed, and refused.
     * How depends on where the solver ends (under AUTO, in the offset model, the last tried):
     * either M shrinks until every calibrated direction is the pose's (reason collapsed; paper,
     * gn, quartic), or a sphere is fitted to the noise ball itself (field_magnitude ~0.02 g,
     * calibrated directions everywhere: spread ~0.5; ellipsoid), which only its standard errors
     * refuse (reading_se 0.80 > 0.7: undetermined). */
    tk_rng_seed(&r, 9191);
    tk_sensor_accel(&r, 1.0, &s);
    const double up[3] = {0.3, -0.2, 0.93};
    tk_coverage one_pose = {0.0, {up[0], up[1], up[2]}};
    tk_readings(&r, &s, &one_pose, 0.01, 100, NULL, bad, NULL);
    for (int m = 0; m < 4; m++) {
        trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, issue_methods[m]);
        TK_CHECK_STATUS(cal(bad, 100, &st, &res), TRICAL_ERROR_REFUSED);
        printf("  one pose, %-9s: refused (0x%03x), model %s, direction_spread %.3g, reading_se %.3g, field %.3g g\n",
               trical_method_name(issue_methods[m]), res.refusing, trical_model_name(res.model),
               (double)res.coverage.direction_spread, (double)res.uncertainty.reading_se, (double)res.field_magnitude);
        TK_CHECK_INT(res.verdict, TRICAL_VERDICT_REFUSED);
        TK_CHECK(res.refusing != 0 && (res.refusing & ~res.reasons) == 0);
        TK_CHECK(matrix_finite(&res)); /* the result is filled in */
        TK_CHECK(res.refusing & (TRICAL_REASON_COVERAGE | TRICAL_REASON_UNDETERMINED | TRICAL_REASON_COLLAPSED));
        /* Directions that point one way are refused for coverage, whatever else applies. */
        if (res.coverage.direction_spread < st.judgment.min_spread) TK_CHECK(res.refusing & TRICAL_REASON_COVERAGE);
        /* A collapse says only that, and what the readings show with the initial estimate (their
         * coverage and flatness, which for a ball of noise about the sphere fit's centre point
         * everywhere): the collapse's own directions are not facts about the readings. */
        if (res.refusing & TRICAL_REASON_COLLAPSED)
            TK_CHECK(!(res.reasons & (TRICAL_REASON_UNDETERMINED | TRICAL_REASON_WORSE_THAN_RAW |
                                      TRICAL_REASON_OUTLIERS | TRICAL_REASON_INCONSISTENT)));
    }
    /* The same readings tilted within 60 degrees of that pose are accepted (the near miss). */
    tk_coverage tilted = {60.0 * PI / 180, {up[0], up[1], up[2]}};
    tk_readings(&r, &s, &tilted, 0.001, 100, NULL, bad, NULL);
    {
        trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_ELLIPSOID);
        TK_CHECK_STATUS(cal(bad, 100, &st, &res), TRICAL_OK);
        TK_CHECK(!(res.refusing & TRICAL_REASON_COVERAGE));
    }

    /* A magnetometer turned about one axis only: directions on a circle, readings in a plane
     * (a great circle and a small circle; noise-free, and with noise 1e-4 of the field). */
    tk_sensor_mag(&r, 1000.0, 2.0, &s);
    const double heights[2] = {0.0, 0.6};
    for (int hgt = 0; hgt < 2; hgt++)
        for (int noisy = 0; noisy < 2; noisy++) {
            for (size_t k = 0; k < 100; k++) {
                double phi = 2 * PI * (double)k / 100, rho = sqrt(1 - heights[hgt] * heights[hgt]);
                double n[3] = {rho * cos(phi), rho * sin(phi), heights[hgt]}, y[3];
                if (noisy)
                    for (int i = 0; i < 3; i++) n[i] += 1e-4 * tk_gauss(&r);
                tk_mat_vec(s.T, n, y);
                for (int i = 0; i < 3; i++) bad[3 * k + i] = (trical_real)(s.units * (y[i] + s.h[i]));
            }
            for (int m = 0; m < 4; m++) {
                trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, issue_methods[m]);
                TK_CHECK_STATUS(cal(bad, 100, &st, &res), TRICAL_ERROR_DEGENERATE_INPUT);
            }
        }
    /* A full sphere of 300 counts with one reading of 1e6 on an axis (a spike), or 1e300 (a
     * corrupted line): the rest look like a point beside it, and the cause is that reading, not the
     * directions: FAR_READINGS; the same sphere without it calibrates. With a tenth of the readings
     * that far it is a degenerate log again (they are the data). */
    {
        static trical_real sphere[3 * 500];
        for (size_t k = 0; k < 500; k++) {
            double n[3], y[3];
            tk_unit(&r, n);
            tk_mat_vec(s.T, n, y);
            for (int i = 0; i < 3; i++) sphere[3 * k + i] = (trical_real)(300 * (y[i] + s.h[i]) + tk_gauss(&r));
        }
        trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
        TK_CHECK_STATUS(cal(sphere, 500, &st, &res), TRICAL_OK);
        const double spikes[2] = {1e6, TRICAL_EPS < 1e-10 ? 1e300 : 1e30};
        for (int j = 0; j < 2; j++) {
            const trical_real keep = sphere[300];
            sphere[300] = (trical_real)spikes[j];
            TK_CHECK_STATUS(cal(sphere, 500, &st, &res), TRICAL_ERROR_FAR_READINGS);
            sphere[300] = keep;
        }
        for (size_t k = 0; k < 500; k += 10) sphere[3 * k] = (trical_real)1e6;
        const trical_status many = cal(sphere, 500, &st, &res);
        TK_CHECK_MSG(many != TRICAL_ERROR_FAR_READINGS, "50 of 500 readings far away are the data: status %d", (int)many);
    }
    /* Identical readings (zero spread), for both sensors. */
    for (size_t k = 0; k < 100; k++) {
        bad[3 * k] = 100;
        bad[3 * k + 1] = -200;
        bad[3 * k + 2] = 900;
    }
    for (int m = 0; m < 4; m++)
        for (int sensor = 0; sensor < 2; sensor++) {
            trical_settings st = trical_settings_default(sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL, issue_methods[m]);
            TK_CHECK_STATUS(cal(bad, 100, &st, &res), TRICAL_ERROR_DEGENERATE_INPUT);
        }
}

static void test_not_ellipsoid(void) {
    /* Readings on the one-sheet hyperboloid x^2 + y^2 - z^2 / 4 = 1 (|z| <= 2), in counts,
     * offset and rotated: the algebraic fit is exact there and its quadric is indefinite. */
    tk_rng r;
    tk_rng_seed(&r, 31337);
    double R[3][3];
    tk_rotation(&r, R);
    for (size_t k = 0; k < 200; k++) {
        double z = 4 * tk_uniform(&r) - 2, phi = 2 * PI * tk_uniform(&r), rho = sqrt(1 + z * z / 4);
        double p[3] = {rho * cos(phi), rho * sin(phi), z}, q[3];
        tk_mat_vec(R, p, q);
        for (int i = 0; i < 3; i++) bad[3 * k + i] = (trical_real)(500.0 * q[i] + 300.0 * (i + 1));
    }
    trical_result res;
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ELLIPSOID);
    st.model = TRICAL_MODEL_FULL;
    memset(&res, 0x7F, sizeof res);
    TK_CHECK_STATUS(cal(bad, 200, &st, &res), TRICAL_ERROR_NOT_ELLIPSOID);
    TK_CHECK(matrix_finite(&res)); /* never a NaN matrix */
    /* AUTO does not stop there: a full fit that is no ellipsoid makes it try the smaller models
     * (an axis-aligned quadric, a sphere), whose fits are ellipsoids. */
    st.model = TRICAL_MODEL_AUTO;
    trical_status sauto = cal(bad, 200, &st, &res);
    TK_CHECK(sauto != TRICAL_ERROR_NOT_ELLIPSOID);
    TK_CHECK(res.model != TRICAL_MODEL_FULL);
    TK_CHECK(matrix_finite(&res));
    /* The iterative methods do not stop there: they start from the sphere fit instead. */
    st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    st.model = TRICAL_MODEL_FULL;
    trical_status sgn = cal(bad, 200, &st, &res);
    TK_CHECK(sgn != TRICAL_ERROR_NOT_ELLIPSOID);
    TK_CHECK_INT(res.report.initial_estimate, TRICAL_INIT_SPHERE);
    TK_CHECK(matrix_finite(&res));

    /* The near miss: the ellipsoid x^2 + y^2 + z^2 / 4 = 1 sampled the same way is accepted. */
    for (size_t k = 0; k < 200; k++) {
        double z = 4 * tk_uniform(&r) - 2, phi = 2 * PI * tk_uniform(&r), rho = sqrt(1 - z * z / 4);
        double p[3] = {rho * cos(phi), rho * sin(phi), z}, q[3];
        tk_mat_vec(R, p, q);
        for (int i = 0; i < 3; i++) bad[3 * k + i] = (trical_real)(500.0 * q[i] + 300.0 * (i + 1));
    }
    st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ELLIPSOID);
    TK_CHECK_STATUS(cal(bad, 200, &st, &res), TRICAL_OK);
}

/*
 * Reason collapsed, from natural data with default settings (for gn also with the model
 * forced to full, where it collapses). An accelerometer tilted only within a cone
 * about one axis leaves most of the calibration undetermined, and with noise the penalty
 * J of eq. 11 is lower toward the degenerate minimum H = 0 (NOTES.md): the descent drifts
 * there (sigma_min(H) falls steadily, 0.8 -> 0.6 -> 0.3 -> 0.1 of its start after 1e3, 3e3,
 * 1e4, 3e4 iterations at N = 24, 35 degrees, 3 % noise) until the collapse check refuses it.
 * gn's cost sum (|H z - v| - 1)^2 has the same degenerate minimum (H = 0, |v| = 1) and
 * Levenberg-Marquardt reaches it within ~100 iterations on a 60-degree cap with 1 % noise.
 * Disabling the check (collapse_ratio = 0) removes the reason collapsed from the same run,
 * which leaves a matrix shrunk by orders of magnitude (still refused: its standard errors
 * are infinite, reason undetermined): the reason comes from the check. AUTO, on the same
 * gn data, gives up the full and diagonal models (both collapse) and calibrates the offset
 * model (4 parameters, which a 60-degree cap determines): no collapse, only the coverage
 * gap reported (the cap leaves a 120-degree hole), usable. (The gn case pins gn's present
 * behaviour on such data: should gn gain a safeguard that keeps it off the degenerate
 * minimum, that part of the test will say so and needs a new case.)
 */
static void test_collapsed(void) {
    trical_result res;
    tk_rng r;
    tk_sensor s;
    for (uint64_t seed = 1; seed <= 2; seed++) {
        tk_rng_seed(&r, seed);
        tk_sensor_accel(&r, 1.0, &s);
        tk_coverage cone = {35.0 * PI / 180, {0, 0, 1}};
        tk_readings(&r, &s, &cone, 0.03, 24, NULL, bad, NULL);
        {
            /* Default settings: AUTO tries full, diagonal and offset, and every one collapses
             * (full alone: the same, measured sigma_min ratio 0.015-0.019 after the 1e5 cap). */
            trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_PAPER);
            TK_CHECK_STATUS(cal(bad, 24, &st, &res), TRICAL_ERROR_REFUSED);
            TK_CHECK(res.refusing & TRICAL_REASON_COLLAPSED);
            TK_CHECK_INT(res.verdict, TRICAL_VERDICT_REFUSED);
            TK_CHECK_LE(res.report.singular_ratio, st.judgment.collapse_ratio);
            TK_CHECK(res.report.iterations > 0);
            TK_CHECK(matrix_finite(&res));
            printf("  paper, 24 readings in a 35-degree cone, 3 %% noise (seed %d, model auto -> %s): refused (0x%03x) "
                   "after %d iterations, sigma_min(H) ratio %.3g\n",
                   (int)seed, trical_model_name(res.model), res.refusing, res.report.iterations, (double)res.report.singular_ratio);
        }
    }
    for (uint64_t seed = 1; seed <= 3; seed++) {
        tk_rng_seed(&r, seed);
        tk_sensor_accel(&r, 1.0, &s);
        tk_coverage cone = {60.0 * PI / 180, {0, 0, 1}};
        tk_readings(&r, &s, &cone, 0.01, 100, NULL, bad, NULL);
        trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
        st.model = TRICAL_MODEL_FULL;
        TK_CHECK_STATUS(cal(bad, 100, &st, &res), TRICAL_ERROR_REFUSED);
        TK_CHECK(res.refusing & TRICAL_REASON_COLLAPSED);
        TK_CHECK_LE(res.report.singular_ratio, st.judgment.collapse_ratio);
        printf("  gn, 100 readings in a 60-degree cone, 1 %% noise (seed %d): refused (0x%03x) after %d iterations, "
               "sigma_min(H) ratio %.2e\n",
               (int)seed, res.refusing, res.report.iterations, (double)res.report.singular_ratio);
        st.judgment.collapse_ratio = 0;
        TK_CHECK_STATUS(cal(bad, 100, &st, &res), TRICAL_ERROR_REFUSED);
        TK_CHECK(!(res.reasons & TRICAL_REASON_COLLAPSED));
        TK_CHECK(res.refusing & TRICAL_REASON_UNDETERMINED);
        /* What the check protects from: a near-zero matrix (|M| ~ |H| / scale, scale ~ 1 g). */
        double mnorm = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) mnorm += (double)res.matrix[i][j] * (double)res.matrix[i][j];
        TK_CHECK_LE(sqrt(mnorm), 0.25);
        /* AUTO: the offset model, not collapsed (sigma_min ratio measured 0.99), usable. */
        st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
        TK_CHECK_STATUS(cal(bad, 100, &st, &res), TRICAL_OK);
        TK_CHECK_INT(res.model, TRICAL_MODEL_OFFSET);
        TK_CHECK_INT(res.verdict, TRICAL_VERDICT_USABLE);
        TK_CHECK_INT(res.reasons, TRICAL_REASON_COVERAGE);
        TK_CHECK(res.report.singular_ratio >= st.judgment.collapse_ratio);
    }
}

static void test_names(void) {
    const char *msgs[TRICAL_ERROR_REFUSED + 1];
    for (int st = TRICAL_OK; st <= TRICAL_ERROR_REFUSED; st++) {
        msgs[st] = trical_status_str((trical_status)st);
        TK_CHECK(msgs[st] != NULL && msgs[st][0] != 0);
        TK_CHECK_MSG(msgs[st] && strcmp(msgs[st], trical_status_str((trical_status)1000)) != 0,
                     "status %d has the out-of-range message", st);
        for (int o = 0; o < st; o++) TK_CHECK_MSG(msgs[o] && msgs[st] && strcmp(msgs[o], msgs[st]) != 0,
                                                  "statuses %d and %d share a message", o, st);
    }
    const int out_of_range[3] = {-1, TRICAL_ERROR_REFUSED + 1, 1000};
    for (int i = 0; i < 3; i++) {
        const char *m = trical_status_str((trical_status)out_of_range[i]);
        TK_CHECK(m != NULL && m[0] != 0);
    }

    for (int m = 0; m < TRICAL_METHOD_COUNT; m++) {
        const char *name = trical_method_name((trical_method)m);
        TK_CHECK(name != NULL);
        if (!name) continue;
        trical_method back = (trical_method)-1;
        TK_CHECK_STATUS(trical_method_from_name(name, &back), TRICAL_OK);
        TK_CHECK_INT(back, m);
    }
    TK_CHECK(strcmp(trical_method_name(TRICAL_METHOD_PAPER), "paper") == 0);
    TK_CHECK(strcmp(trical_method_name(TRICAL_METHOD_QUARTIC), "quartic") == 0);
    TK_CHECK(strcmp(trical_method_name(TRICAL_METHOD_ELLIPSOID), "ellipsoid") == 0);
    TK_CHECK(strcmp(trical_method_name(TRICAL_METHOD_GN), "gn") == 0);
    TK_CHECK(trical_method_name((trical_method)-1) == NULL);
    TK_CHECK(trical_method_name((trical_method)TRICAL_METHOD_COUNT) == NULL);
    trical_method mm = TRICAL_METHOD_GN;
    TK_CHECK_STATUS(trical_method_from_name("bogus", &mm), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_STATUS(trical_method_from_name("", &mm), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_STATUS(trical_method_from_name("Paper", &mm), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_STATUS(trical_method_from_name("paper ", &mm), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_INT(mm, TRICAL_METHOD_GN); /* untouched on failure */
    TK_CHECK_STATUS(trical_method_from_name(NULL, &mm), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(trical_method_from_name("paper", NULL), TRICAL_ERROR_NULL_ARGUMENT);

    /* Models: the contract names, a round trip, and the parser's refusals. */
    static const char *const model_names[TRICAL_MODEL_COUNT] = {"full", "diagonal", "offset", "auto", "yaw"};
    for (int m = 0; m < TRICAL_MODEL_COUNT; m++) {
        const char *name = trical_model_name((trical_model)m);
        TK_CHECK(name != NULL && strcmp(name, model_names[m]) == 0);
        trical_model back = (trical_model)-1;
        TK_CHECK_STATUS(trical_model_from_name(model_names[m], &back), TRICAL_OK);
        TK_CHECK_INT(back, m);
    }
    TK_CHECK(trical_model_name((trical_model)-1) == NULL);
    TK_CHECK(trical_model_name((trical_model)TRICAL_MODEL_COUNT) == NULL);
    trical_model mo = TRICAL_MODEL_DIAGONAL;
    TK_CHECK_STATUS(trical_model_from_name("Full", &mo), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_STATUS(trical_model_from_name("", &mo), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_INT(mo, TRICAL_MODEL_DIAGONAL); /* untouched on failure */
    TK_CHECK_STATUS(trical_model_from_name(NULL, &mo), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(trical_model_from_name("full", NULL), TRICAL_ERROR_NULL_ARGUMENT);

    /* Reasons: the stable codes of DESIGN.md, one per bit; NULL for no bit, two bits, or beyond. */
    static const char *const reason_codes[TRICAL_REASON_COUNT] = {
        "coverage", "planar", "undetermined", "worse_than_raw", "not_converged",
        "collapsed", "field_implausible", "outliers", "clipping", "motion", "inconsistent", "unchecked",
        "heading", "field_mismatch", "yaw_only"};
    const trical_reason reason_bits[TRICAL_REASON_COUNT] = {
        TRICAL_REASON_COVERAGE,      TRICAL_REASON_PLANAR,          TRICAL_REASON_UNDETERMINED,
        TRICAL_REASON_WORSE_THAN_RAW, TRICAL_REASON_NOT_CONVERGED,  TRICAL_REASON_COLLAPSED,
        TRICAL_REASON_FIELD_IMPLAUSIBLE, TRICAL_REASON_OUTLIERS,    TRICAL_REASON_CLIPPING,
        TRICAL_REASON_MOTION,        TRICAL_REASON_INCONSISTENT,    TRICAL_REASON_UNCHECKED,
        TRICAL_REASON_HEADING,       TRICAL_REASON_FIELD_MISMATCH,  TRICAL_REASON_YAW_ONLY};
    for (int i = 0; i < TRICAL_REASON_COUNT; i++) {
        TK_CHECK_INT(reason_bits[i], 1 << i);
        const char *code = trical_reason_name(reason_bits[i]);
        TK_CHECK_MSG(code != NULL && strcmp(code, reason_codes[i]) == 0, "reason bit %d: code %s, want %s", i,
                     code ? code : "(null)", reason_codes[i]);
    }
    TK_CHECK(trical_reason_name((trical_reason)0) == NULL);
    TK_CHECK(trical_reason_name((trical_reason)(TRICAL_REASON_COVERAGE | TRICAL_REASON_PLANAR)) == NULL);
    TK_CHECK(trical_reason_name((trical_reason)(1 << TRICAL_REASON_COUNT)) == NULL);

    /* Verdicts. */
    TK_CHECK(strcmp(trical_verdict_name(TRICAL_VERDICT_GOOD), "good") == 0);
    TK_CHECK(strcmp(trical_verdict_name(TRICAL_VERDICT_USABLE), "usable") == 0);
    TK_CHECK(strcmp(trical_verdict_name(TRICAL_VERDICT_REFUSED), "refused") == 0);
    TK_CHECK(trical_verdict_name((trical_verdict)3) == NULL);
    TK_CHECK(trical_verdict_name((trical_verdict)-1) == NULL);

    const char *stops[6];
    for (int s = TRICAL_STOP_CLOSED_FORM; s <= TRICAL_STOP_SETTLED; s++) {
        stops[s] = trical_stop_reason_name((trical_stop_reason)s);
        TK_CHECK(stops[s] != NULL && stops[s][0] != 0);
        for (int o = 0; o < s; o++) TK_CHECK(stops[o] && stops[s] && strcmp(stops[o], stops[s]) != 0);
    }
    TK_CHECK(trical_stop_reason_name((trical_stop_reason)99) != NULL);

    /* The size query. */
    TK_CHECK_INT(trical_workspace_size(0, TRICAL_METHOD_PAPER), 0);
    TK_CHECK_INT(trical_workspace_size(100, (trical_method)-1), 0);
    TK_CHECK_INT(trical_workspace_size(100, (trical_method)TRICAL_METHOD_COUNT), 0);
    TK_CHECK(trical_workspace_size(200, TRICAL_METHOD_PAPER) > trical_workspace_size(100, TRICAL_METHOD_PAPER));
    TK_CHECK(trical_workspace_size(100, TRICAL_METHOD_PAPER) >= (size_t)TRICAL_X_SIZE(100) * sizeof(trical_real));
}

int main(void) {
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 2222);
    tk_sensor_accel(&r, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.01, N_SAMPLES, NULL, good_accel, NULL);
    tk_sensor_mag(&r, 1000.0, 3.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.01, N_SAMPLES, NULL, good_mag, NULL);

    test_null_and_sizes();
    test_nonfinite();
    test_settings();
    test_degenerate();
    test_not_ellipsoid();
    test_collapsed();
    test_names();
    return tk_finish("test_failures");
}
