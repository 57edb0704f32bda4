/**
 * @file test_robust.c
 * @brief Robust estimation (src/weights.c, settings robust and robust_constant).
 *
 * Data: a magnetometer (soft iron, hard iron 3 fields, 1000 counts per field) and an
 * accelerometer (in g), N = 2000 readings over the full sphere, noise 1 % of the field.
 *  1. Clean data: the robust solver (ellipsoid, gn, ml) rejects at most 2 readings (the biweight's
 *     cut, 4.685 robust standard deviations, is passed by normal noise with probability 3e-6: 0.006
 *     readings expected) and stays within one standard error (the result's own) of the plain
 *     solver in every entry of M and b: at 95 % efficiency the two estimates differ by about
 *     sqrt(1 / 0.95 - 1) = 0.23 standard errors, so 1 is over 4 sigma of that difference.
 *  2. 5 % of the readings replaced by gross outliers (thirds: zero rows, the first axis at the
 *     ADC's rail 4 fields below the offset, the reading scaled by 2.5 about the offset): every
 *     entry of the robust M and b within 4 of its standard errors of the truth; rejected at
 *     least the outliers and at most 1 % more; the verdict not refused. The plain gn on the same
 *     data is not (it is refused, or some entry is more than 4 standard errors off): the test
 *     sees the difference.
 *  3. robust = 1 with paper or quartic, robust = 2 and robust_constant outside [2, 100] are
 *     invalid settings; two robust runs give the same bits.
 */
#include "testkit.h"
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N 2000
#define SIGMA 0.01

static trical_real clean[3 * N], dirty[3 * N];
static trical_real workspace[6 * N];
static size_t outliers;

static trical_status run(const trical_real *y, trical_sensor sensor, trical_method method, int robust,
                         trical_result *res) {
    trical_settings st = trical_settings_default(sensor, method);
    st.robust.mode = robust;
    TK_CHECK_LE(trical_workspace_size(N, method), sizeof workspace);
    return trical_calibrate(y, N, &st, workspace, sizeof workspace, NULL, res);
}

/* The largest |a - b| of M and b entries in units of the standard errors se (of a). */
static double worst_se(const trical_result *r, const double M[3][3], const double b[3]) {
    double worst = 0;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            const double d = fabs((double)r->matrix[i][j] - M[i][j]) / (double)r->uncertainty.matrix[i][j];
            worst = d > worst ? d : worst;
        }
        const double d = fabs((double)r->offset[i] - b[i]) / (double)r->uncertainty.offset[i];
        worst = d > worst ? d : worst;
    }
    return worst;
}

static void contaminate(const tk_sensor *s, tk_rng *r) {
    memcpy(dirty, clean, sizeof clean);
    outliers = 0;
    for (size_t k = 0; k < N; k++) {
        if (tk_uniform(r) >= 0.05) continue;
        trical_real *y = dirty + 3 * k;
        const int kind = (int)(outliers++ % 3);
        if (kind == 0) {
            y[0] = y[1] = y[2] = 0;
        } else if (kind == 1) {
            y[0] = (trical_real)(s->units * (s->h[0] - 4));
        } else {
            for (int i = 0; i < 3; i++) y[i] = (trical_real)(s->units * s->h[i] + 2.5 * (y[i] - s->units * s->h[i]));
        }
    }
}

static void check_sensor(const char *what, trical_sensor sensor, const tk_sensor *s, tk_rng *r) {
    double M[3][3], b[3];
    tk_sensor_truth(s, TRICAL_CANONICAL_SYMMETRIC, M, b);
    const trical_method methods[3] = {TRICAL_METHOD_ELLIPSOID, TRICAL_METHOD_GN, TRICAL_METHOD_ML};
    contaminate(s, r);
    for (int m = 0; m < 3; m++) {
        trical_result plain, robust;
        TK_CHECK_STATUS(run(clean, sensor, methods[m], 0, &plain), TRICAL_OK);
        TK_CHECK_STATUS(run(clean, sensor, methods[m], 1, &robust), TRICAL_OK);
        double Mp[3][3], bp[3];
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) Mp[i][j] = (double)plain.matrix[i][j];
            bp[i] = (double)plain.offset[i];
        }
        const double clean_gap = worst_se(&robust, Mp, bp);
        printf("  %s %-9s clean: rejected %zu, robust - plain <= %.2f se\n", what, trical_method_name(methods[m]),
               robust.robust.rejected, clean_gap);
        TK_CHECK_LE(robust.robust.rejected, 2);
        TK_CHECK_LE(clean_gap, 1.0);

        const trical_status st = run(dirty, sensor, methods[m], 1, &robust);
        TK_CHECK_STATUS(st, TRICAL_OK);
        const double err = worst_se(&robust, M, b);
        printf("  %s %-9s 5 %% outliers (%zu): rejected %zu, %s, truth within %.2f se\n", what,
               trical_method_name(methods[m]), outliers, robust.robust.rejected, trical_verdict_name(robust.verdict), err);
        TK_CHECK_LE(err, 4.0);
        TK_CHECK_LE(outliers, robust.robust.rejected);
        TK_CHECK_LE(robust.robust.rejected, outliers + N / 100);
        TK_CHECK(robust.verdict != TRICAL_VERDICT_REFUSED);
    }
    trical_result plain;
    const trical_status st = run(dirty, sensor, TRICAL_METHOD_GN, 0, &plain);
    const double err = st == TRICAL_OK ? worst_se(&plain, M, b) : INFINITY;
    printf("  %s gn plain with outliers: %s, truth within %.3g se\n", what, trical_status_str(st), err);
    TK_CHECK(st != TRICAL_OK || err > 4.0);
}

int main(void) {
#if !TRICAL_WITH_ROBUST
    /* Built without robust estimation (CMake TRICAL_WITH_ROBUST=OFF): robust = 1 is refused as
     * invalid, plain least squares still runs. */
    trical_result a;
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    st.robust.mode = 1;
    TK_CHECK_STATUS(trical_calibrate(clean, N, &st, workspace, sizeof workspace, NULL, &a),
                    TRICAL_ERROR_INVALID_SETTINGS);
    (void)run;
    (void)check_sensor;
    (void)outliers;
    printf("test_robust: built without robust estimation (TRICAL_WITH_ROBUST=0): only its refusal checked\n");
    return tk_finish("test_robust");
#else
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 20261216);
    tk_sensor_mag(&r, 1000.0, 3.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, SIGMA, N, NULL, clean, NULL);
    check_sensor("magnetometer ", TRICAL_SENSOR_MAG, &s, &r);

    tk_sensor_accel(&r, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, SIGMA, N, NULL, clean, NULL);
    check_sensor("accelerometer", TRICAL_SENSOR_ACCEL, &s, &r);

    /* Settings. */
    trical_result a, b;
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_PAPER);
    st.robust.mode = 1;
    TK_CHECK_STATUS(trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a),
                    TRICAL_ERROR_INVALID_SETTINGS);
    st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_QUARTIC);
    st.robust.mode = 1;
    TK_CHECK_STATUS(trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a),
                    TRICAL_ERROR_INVALID_SETTINGS);
    st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_PAPER);
    st.robust.mode = TRICAL_ROBUST_AUTO; /* the descent methods take auto as off */
    TK_CHECK(trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a) != TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK(!a.robust.used && a.robust.rejected == 0);
    st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    st.robust.mode = 3;
    TK_CHECK_STATUS(trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a),
                    TRICAL_ERROR_INVALID_SETTINGS);
    st.robust.mode = -1;
    TK_CHECK_STATUS(trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a),
                    TRICAL_ERROR_INVALID_SETTINGS);
    st.robust.mode = 1;
    st.robust.constant = (trical_real)1.5;
    TK_CHECK_STATUS(trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a),
                    TRICAL_ERROR_INVALID_SETTINGS);
    st.robust.constant = 101;
    TK_CHECK_STATUS(trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a),
                    TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_INT(trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN).robust.mode,
                 TRICAL_WITH_ROBUST ? TRICAL_ROBUST_AUTO : TRICAL_ROBUST_OFF);

    /* The same bits twice. */
    st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_ML);
    st.robust.mode = 1;
    trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &a);
    trical_calibrate(dirty, N, &st, workspace, sizeof workspace, NULL, &b);
    TK_CHECK(memcmp(&a, &b, sizeof a) == 0);
    return tk_finish("test_robust");
#endif
}
