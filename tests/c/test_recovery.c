/**
 * @file test_recovery.c
 * @brief Noise-free synthetic data with a known sensor: every method recovers the true
 *        calibration M = canonical(T^-1), b = h.
 *
 * Data: N = 300 readings from the full sphere (fixed seed), no noise, so that the true
 * calibration is an exact minimum of every method's cost (J = J0 = 0 there, and the
 * algebraic fit is exact). The only errors left are rounding and where each iterative
 * solver stops.
 *   - accelerometer: T = I + scale-factor and cross-coupling errors of a few %, h ~ 3 % of 1 g,
 *     readings in g;
 *   - magnetometer: soft iron with axis ratio 2 (T = R1 diag(0.7, 1, 1.4) R2), hard iron 3
 *     times the field, readings in counts (1000 per field).
 * Tolerances (issue 2): double build, `ellipsoid` 1e-9 (a closed-form least-squares solve
 * on exact data: ~cond * eps), `paper`, `quartic`, `gn` 1e-6 (the iterative solvers stop at
 * |grad| <= 1e-10 sqrt(N) in double, which leaves parameter errors ~1e-10); float build,
 * all 1e-4 (float stops at |grad| <= 1e-5 sqrt(N), ~1e-5 in the parameters; float readings
 * carry 6e-8 rounding).
 * Errors are relative: |M - M_true|_F / |M_true|_F, and for the offset |b - b_true| over
 * max(|b_true|, field), the field being the field magnitude in input units. The offset of
 * an accelerometer is small against 1 g (3 % here), and an offset error dB moves a
 * calibrated reading by |M dB| ~ dB / field, so the field is its natural scale; for the
 * magnetometer |b_true| = 3 fields and the test is relative to |b_true|.
 */
#include "testkit.h"
#include "linalg.h"
#include "descent.h"

#include <math.h>
#include <stdio.h>

#define N_SAMPLES 300

static trical_real samples[3 * N_SAMPLES];
/* paper and quartic need 4 x-vectors (the iterate, the gradient, the trial point and its gradient). */
static trical_real workspace[4 * TRICAL_X_SIZE(N_SAMPLES)];

static void recover(const char *what, trical_sensor sensor, const tk_sensor *s, trical_method method) {
    trical_settings st = trical_settings_default(sensor, method);
    size_t need = trical_workspace_size(N_SAMPLES, method);
    TK_CHECK_LE(need, sizeof workspace);
    trical_result res;
    trical_status rc = trical_calibrate(samples, N_SAMPLES, &st, workspace, sizeof workspace, NULL, &res);
    TK_CHECK_STATUS(rc, TRICAL_OK);

    double M[3][3], b[3];
    tk_sensor_truth(s, TRICAL_CANONICAL_SYMMETRIC, M, b);
    double db[3] = {(double)res.offset[0] - b[0], (double)res.offset[1] - b[1], (double)res.offset[2] - b[2]};
    double bscale = tk_norm3(b) > s->units ? tk_norm3(b) : s->units;
    double em = tk_mat_rel_err(res.matrix, M), eb = tk_norm3(db) / bscale;
    double tol = tk_recovery_tolerance(method);
    printf("  %-13s %-9s %s: |dM|/|M| = %.2e, |db|/max(|b|, field) = %.2e (tol %.0e), %d iterations, stop %s\n", what,
           trical_method_name(method), trical_status_str(rc), em, eb, tol, res.report.iterations,
           trical_stop_reason_name(res.report.stop_reason));
    TK_CHECK_MSG(em <= tol, "%s %s: matrix error %.3g > %.3g", what, trical_method_name(method), em, tol);
    TK_CHECK_MSG(eb <= tol, "%s %s: offset error %.3g > %.3g", what, trical_method_name(method), eb, tol);

    /* What the result says about itself. */
    TK_CHECK_INT(res.report.method, method);
    TK_CHECK_INT(res.report.canonical, TRICAL_CANONICAL_SYMMETRIC);
    TK_CHECK_INT(res.samples, N_SAMPLES);
    TK_CHECK_INT(res.report.converged, 1);
    /* A full 9-parameter truth on a full sphere: AUTO keeps the full model, and nothing is wrong. */
    TK_CHECK_INT(res.model, TRICAL_MODEL_FULL);
    TK_CHECK_MSG(res.refusing == 0, "%s %s: refused (0x%x)", what, trical_method_name(method), res.refusing);
    TK_CHECK_MSG(res.reasons == 0, "%s %s: reasons 0x%x", what, trical_method_name(method), res.reasons);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    TK_CHECK_INT(res.report.initial_estimate, sensor == TRICAL_SENSOR_MAG ? TRICAL_INIT_ELLIPSOID : TRICAL_INIT_IDENTITY);
    if (method == TRICAL_METHOD_ELLIPSOID) {
        TK_CHECK_INT(res.report.stop_reason, TRICAL_STOP_CLOSED_FORM);
        TK_CHECK_INT(res.report.iterations, 0);
    } else {
        TK_CHECK(res.report.stop_reason == TRICAL_STOP_GRADIENT || res.report.stop_reason == TRICAL_STOP_RELATIVE_DECREASE);
        TK_CHECK(res.report.iterations <= st.solver.max_iterations);
    }
    /* On exact data the calibrated magnitudes are 1 to the tolerance, the raw ones are not. */
    TK_CHECK_LE(res.residuals.magnitude_rms_after, tol);
    TK_CHECK(res.residuals.magnitude_rms_before > 100 * tol);
    /* cond(M_true): the singular values of T^-1 are 1 / those of T. */
    double sv_ratio;
    {
        trical_real Mr[3][3], sv[3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) Mr[i][j] = (trical_real)M[i][j];
        trical_mat3_singular_values(Mr, sv);
        sv_ratio = (double)sv[2] / (double)sv[0];
    }
    TK_CHECK_CLOSE(res.report.condition_number, sv_ratio, 10 * tol * sv_ratio);
    TK_CHECK(res.report.final_cost >= 0 && res.report.final_cost <= 1e3 * tol * tol * N_SAMPLES);
    TK_CHECK(res.coverage.direction_spread > 0.9); /* full sphere: the mean unit direction is ~0 */
}

int main(void) {
    const trical_method methods[4] = {TRICAL_METHOD_ELLIPSOID, TRICAL_METHOD_GN, TRICAL_METHOD_PAPER,
                                      TRICAL_METHOD_QUARTIC};
    tk_rng r;
    tk_sensor s;

    tk_rng_seed(&r, 20190101);
    tk_sensor_accel(&r, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0, N_SAMPLES, NULL, samples, NULL);
    for (int m = 0; m < 4; m++) recover("accelerometer", TRICAL_SENSOR_ACCEL, &s, methods[m]);

    tk_rng_seed(&r, 20190202);
    tk_sensor_mag(&r, 1000.0, 3.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0, N_SAMPLES, NULL, samples, NULL);
    for (int m = 0; m < 4; m++) recover("magnetometer", TRICAL_SENSOR_MAG, &s, methods[m]);

    return tk_finish("test_recovery");
}
