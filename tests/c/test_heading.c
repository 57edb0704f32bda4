/**
 * @file test_heading.c
 * @brief The expected heading error (heading.c) against hand cases, and as trical_calibrate()
 *        reports and judges it.
 *
 * Hand cases, on the unit sphere (H = I, v = 0, so the reading that calibrates to n is n), with
 * the normal equations diagonal (covariance diag(1 / a_k) per unit variance):
 * - a pure offset error, Cov(dv) = s^2 I: e = -dv at every attitude, so the heading error is
 *   s / cos(dip) radians at every attitude: rms = worst = s / cos(dip);
 * - one scale error, Var(dH11) = s^2: e = dH11 n_x x, u . e = dH11 n_x u_x; over a uniform orthonormal
 *   pair (n, u), E[n_x^2 u_x^2] = 1/15 (E[u_i u_k n_j n_l] = (2/15) d_ik d_jl - (1/30)(d_ij d_kl +
 *   d_il d_jk)), so rms = s / sqrt(15) / cos(dip); the largest n_x u_x is 1/2 (n and u at 45 degrees
 *   to x), so worst = s / 2 / cos(dip), which the grid of 106 directions approaches from below;
 * - the misfit alone: rms = worst = sigma / cos(dip).
 */
#include "testkit.h"
#include "config.h"
#include "judge.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define DEG 57.295779513082320876798

/* The diagonal normal equations diag(a) (packed 9 x 9) factored for the full model. */
static void diagonal_factor(const double a[TRICAL_NORMAL_P], trical_real A[TRICAL_NORMAL_TRI], trical_model_factor *f) {
    memset(A, 0, TRICAL_NORMAL_TRI * sizeof A[0]);
    for (int i = 0, t = 0; i < TRICAL_NORMAL_P; i++)
        for (int j = i; j < TRICAL_NORMAL_P; j++, t++)
            if (i == j) A[t] = (trical_real)a[i];
    TK_CHECK_STATUS(trical_model_factorize(TRICAL_MODEL_FULL, A, f), TRICAL_OK);
}

static void unit_sphere(trical_estimate *e) {
    memset(e, 0, sizeof *e);
    for (int i = 0; i < 3; i++) e->H[i][i] = 1;
}

static void test_hand_cases(void) {
    trical_real A[TRICAL_NORMAL_TRI];
    trical_model_factor f;
    trical_estimate e;
    trical_result_heading h;
    unit_sphere(&e);
    const double s = 0.01, big = 1 / (1e-4 * s * s), tol = 1e-4; /* big: a parameter known to 1 % of s (float: the
                                                                  factor's pivots within 1e4 of each other) */

    /* A pure offset error of 0.01 field on each axis: 0.01 / cos(60 deg) rad = 1.146 degrees. */
    const double offset_only[TRICAL_NORMAL_P] = {big, big, big, big, big, big, 1 / (s * s), 1 / (s * s), 1 / (s * s)};
    diagonal_factor(offset_only, A, &f);
    TK_CHECK_STATUS(trical_heading_measure(&f, TRICAL_MODEL_FULL, &e, 1, 0, 60, TRICAL_DIP_ASSUMED, &h), TRICAL_OK);
    TK_CHECK_CLOSE(h.rms_deg, s / 0.5 * DEG, tol * DEG);
    TK_CHECK_CLOSE(h.worst_deg, s / 0.5 * DEG, tol * DEG);
    TK_CHECK_CLOSE(h.calibration_deg, h.rms_deg, 1e-9);
    TK_CHECK(h.misfit_deg == 0);
    TK_CHECK(h.dip_deg == 60);
    TK_CHECK_INT(h.dip_source, TRICAL_DIP_ASSUMED);
    /* At the equator, the horizontal field is the whole field; the variance scales with calibration_variance. */
    TK_CHECK_STATUS(trical_heading_measure(&f, TRICAL_MODEL_FULL, &e, 4, 0, 0, TRICAL_DIP_MEASURED, &h), TRICAL_OK);
    TK_CHECK_CLOSE(h.rms_deg, 2 * s * DEG, tol * DEG);
    TK_CHECK_INT(h.dip_source, TRICAL_DIP_MEASURED);
    /* 80 degrees: cos = 0.17365. */
    TK_CHECK_STATUS(trical_heading_measure(&f, TRICAL_MODEL_FULL, &e, 1, 0, 80, TRICAL_DIP_ASSUMED, &h), TRICAL_OK);
    TK_CHECK_CLOSE(h.rms_deg, s / cos(80 / DEG) * DEG, tol * DEG);

    /* One scale error: the uniform mean 1/15 (the grid's midpoint rule within 1 %) and the worst 1/2. */
    const double scale_only[TRICAL_NORMAL_P] = {1 / (s * s), big, big, big, big, big, big, big, big};
    diagonal_factor(scale_only, A, &f);
    TK_CHECK_STATUS(trical_heading_measure(&f, TRICAL_MODEL_FULL, &e, 1, 0, 0, TRICAL_DIP_ASSUMED, &h), TRICAL_OK);
    const double rms = s / sqrt(15.0) * DEG, worst = s / 2 * DEG;
    TK_CHECK_MSG(fabs(h.rms_deg - rms) < 0.01 * rms, "scale error: rms %.5g degrees, want %.5g", (double)h.rms_deg, rms);
    TK_CHECK_MSG(h.worst_deg <= worst * (1 + 1e-3) && h.worst_deg > 0.95 * worst,
                 "scale error: worst %.5g degrees, want at most %.5g and near it", (double)h.worst_deg, worst);

    /* The misfit alone (the parameters exact): sigma / cos(dip) at every attitude. */
    const double exact[TRICAL_NORMAL_P] = {big, big, big, big, big, big, big, big, big};
    diagonal_factor(exact, A, &f);
    TK_CHECK_STATUS(trical_heading_measure(&f, TRICAL_MODEL_FULL, &e, 1, (trical_real)(s * s), 60, TRICAL_DIP_ASSUMED, &h), TRICAL_OK);
    TK_CHECK_CLOSE(h.rms_deg, 2 * s * DEG, tol * DEG);
    TK_CHECK_CLOSE(h.worst_deg, 2 * s * DEG, tol * DEG);
    TK_CHECK_CLOSE(h.misfit_deg, 2 * s * DEG, tol * DEG);
    TK_CHECK(h.calibration_deg < 0.05); /* the known parameters' 1 % */

    /* An offset on an ellipsoid: the reading that calibrates to n is H^-1 (n + v); an offset error is
     * still the same error at every attitude, whatever H and v. */
    trical_estimate g;
    memset(&g, 0, sizeof g);
    g.H[0][0] = 2, g.H[1][1] = 1, g.H[2][2] = (trical_real)0.5, g.H[0][1] = g.H[1][0] = (trical_real)0.2;
    g.v[0] = (trical_real)0.3, g.v[2] = (trical_real)-0.1;
    diagonal_factor(offset_only, A, &f);
    TK_CHECK_STATUS(trical_heading_measure(&f, TRICAL_MODEL_FULL, &g, 1, 0, 60, TRICAL_DIP_ASSUMED, &h), TRICAL_OK);
    TK_CHECK_CLOSE(h.rms_deg, s / 0.5 * DEG, tol * DEG);
}

/* trical_calibrate() fills result.heading for a magnetometer, not for an accelerometer; its dip is the
 * setting's; a limit below the estimate gives the reason heading (usable, not refused). */
static void test_calibrate(void) {
    static trical_real y[3 * 400];
    static double workspace[48 + 12 * 400]; /* trical_workspace_size(400, any method), checked below */
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 2323);
    tk_sensor_mag(&r, 48.0, 1.0, &s);
    const size_t n = 400;
    const double sigma = 0.01;
    tk_readings(&r, &s, &tk_full_sphere, sigma, n, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_result res;
    TK_CHECK(trical_workspace_size(n, TRICAL_METHOD_ML) <= sizeof workspace);
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, workspace, sizeof workspace, NULL, &res), TRICAL_OK);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
#if !TRICAL_WITH_HEADING
    /* Compiled out: no estimate, and no reason however low the limit. */
    TK_CHECK_INT(res.heading.dip_source, TRICAL_DIP_NONE);
    st.judgment.max_heading_error_deg = (trical_real)1e-6;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, workspace, sizeof workspace, NULL, &res), TRICAL_OK);
    TK_CHECK(!(res.reasons & TRICAL_REASON_HEADING));
    TK_CHECK(res.heading.rms_deg == 0);
#else
    TK_CHECK_INT(res.heading.dip_source, TRICAL_DIP_ASSUMED);
    TK_CHECK(res.heading.dip_deg == 60);
    /* The misfit's share: the per-reading noise, 0.01 / cos(60 deg) = 1.15 degrees, to the residual's spread. */
    TK_CHECK_CLOSE(res.heading.misfit_deg, sigma / 0.5 * DEG, 0.1 * sigma / 0.5 * DEG);
    /* The calibration's share, of 400 readings over the sphere: several times smaller. */
    TK_CHECK(res.heading.calibration_deg > 0 && res.heading.calibration_deg < 0.5 * res.heading.misfit_deg);
    TK_CHECK(res.heading.worst_deg >= res.heading.rms_deg);
    TK_CHECK(!(res.reasons & TRICAL_REASON_HEADING));
    const double rms60 = (double)res.heading.rms_deg;

    st.judgment.heading_dip_deg = 0;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, workspace, sizeof workspace, NULL, &res), TRICAL_OK);
    TK_CHECK_CLOSE(res.heading.rms_deg, rms60 / 2, 100 * TRICAL_EPS * rms60);

    st.judgment.heading_dip_deg = 60;
    st.judgment.max_heading_error_deg = (trical_real)(0.5 * rms60);
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, workspace, sizeof workspace, NULL, &res), TRICAL_OK);
    TK_CHECK(res.reasons & TRICAL_REASON_HEADING);
    TK_CHECK(!(res.refusing & TRICAL_REASON_HEADING));
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_USABLE);
    TK_CHECK_INT(res.cause[12], TRICAL_CAUSE_HEADING_MISFIT);
    TK_CHECK_CLOSE(res.cause_value[12], rms60, 100 * TRICAL_EPS * rms60);
    TK_CHECK_CLOSE(res.cause_limit[12], 0.5 * rms60, 100 * TRICAL_EPS * rms60);

    /* Out of range: a dip of 90 degrees has no horizontal field. */
    st.judgment.heading_dip_deg = 90;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, workspace, sizeof workspace, NULL, &res), TRICAL_ERROR_INVALID_SETTINGS);
#endif

    /* An accelerometer has no heading. */
    tk_sensor a;
    tk_sensor_accel(&r, 1.0, &a);
    tk_readings(&r, &a, &tk_full_sphere, 0.005, n, NULL, y, NULL);
    trical_settings sa = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    TK_CHECK_STATUS(trical_calibrate(y, n, &sa, workspace, sizeof workspace, NULL, &res), TRICAL_OK);
    TK_CHECK_INT(res.heading.dip_source, TRICAL_DIP_NONE);
    TK_CHECK(res.heading.rms_deg == 0 && res.heading.worst_deg == 0);
}

int main(void) {
    test_hand_cases();
    test_calibrate();
    return tk_finish("test_heading");
}
