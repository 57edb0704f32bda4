/*
 * The yaw model (src/yaw.c, trical_yaw.h): a vehicle's log of turns about the vertical with a little
 * roll and pitch. Noise-free, the calibration of a sensor the model holds (M symmetric: its block in any
 * frame of the vertical is) comes back to rounding; a level log its horizontal terms; AUTO picks the yaw
 * model for a yaw-only log and the sphere's models for a tumbled one; the refusals and the failures;
 * the same bits twice.
 */
#include "config.h"
#include "testkit.h"

#include <math.h>
#include <string.h>

#define N 600
#define PI 3.14159265358979323846

/* The rotation of angle t (radians) about the unit axis a (Rodrigues). */
static void rotation(const double a[3], double t, double R[3][3]) {
    const double c = cos(t), s = sin(t), v = 1 - c, x = a[0], y = a[1], z = a[2];
    const double Q[3][3] = {{c + x * x * v, x * y * v - z * s, x * z * v + y * s},
                            {y * x * v + z * s, c + y * y * v, y * z * v - x * s},
                            {z * x * v - y * s, z * y * v + x * s, c + z * z * v}};
    memcpy(R, Q, sizeof Q);
}

/* A vehicle's log: `turns` turns about the world's vertical, rolling and pitching by up to tilt_deg;
 * readings y = T f_board + h (+ noise sigma on the field), up = the world's up in the board (+ noise). */
static void vehicle(const double T[3][3], const double h[3], double tilt_deg, double turns, double dip_deg,
                    double sigma, tk_rng *rng, trical_real *y, trical_real *up) {
    const double dip = dip_deg * PI / 180, tilt = tilt_deg * PI / 180;
    const double x[3] = {1, 0, 0}, yy[3] = {0, 1, 0}, z[3] = {0, 0, 1};
    for (int k = 0; k < N; k++) {
        double Rz[3][3], Rx[3][3], Ry[3][3], t[3][3], W[3][3], Wt[3][3];
        rotation(z, 2 * PI * turns * k / N, Rz);
        rotation(x, tilt * sin(2 * PI * 2.3 * k / N), Rx);
        rotation(yy, tilt * sin(2 * PI * 3.1 * k / N + 1), Ry);
        tk_mat_mul(Rz, Rx, t);
        tk_mat_mul(t, Ry, W); /* board -> world */
        tk_mat_transpose(W, Wt);
        const double f_w[3] = {cos(dip), 0, -sin(dip)};
        double f[3], u[3], m[3];
        tk_mat_vec(Wt, f_w, f);
        tk_mat_vec(Wt, z, u);
        for (int i = 0; i < 3; i++) f[i] += sigma * tk_gauss(rng);
        tk_mat_vec(T, f, m);
        for (int i = 0; i < 3; i++) {
            y[3 * k + i] = (trical_real)(m[i] + h[i]);
            up[3 * k + i] = (trical_real)(9.81 * (u[i] + sigma * tk_gauss(rng)));
        }
    }
}

/* A symmetric soft iron (eigenvalues 0.75 .. 1.3 in a random frame) and a hard iron of 2 fields. */
static void sensor(tk_rng *rng, double T[3][3], double h[3]) {
    double R[3][3], Rt[3][3], D[3][3] = {{0.75, 0, 0}, {0, 1.0, 0}, {0, 0, 1.3}}, t[3][3];
    tk_rotation(rng, R);
    tk_mat_transpose(R, Rt);
    tk_mat_mul(R, D, t);
    tk_mat_mul(t, Rt, T);
    tk_unit(rng, h);
    for (int i = 0; i < 3; i++) h[i] *= 2;
}

int main(void) {
    static trical_real y[3 * N], up[3 * N];
    static unsigned char workspace[1 << 16] __attribute__((aligned(16)));
    trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    s.model = TRICAL_MODEL_YAW;
    trical_result r, again;
    tk_rng rng;
    double T[3][3], Tinv[3][3], h[3];
    tk_rng_seed(&rng, 7);
    sensor(&rng, T, h);
    tk_mat_inverse(T, Tinv);

    /* Noise-free, tilted (the vertical axis' terms calibrated): M = T^-1 and b = h to rounding. */
    vehicle(T, h, 8, 2, 64, 0, &rng, y, up);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &r), TRICAL_OK);
    TK_CHECK_INT(r.model, TRICAL_MODEL_YAW);
    TK_CHECK(r.yaw.vertical_calibrated && r.yaw.tilt_rms_deg > 4 && r.yaw.tilt_deg < 12);
    TK_CHECK_MSG(tk_mat_rel_err(r.matrix, Tinv) < 1e5 * TRICAL_EPS, "noise-free M off by %.3g", tk_mat_rel_err(r.matrix, Tinv));
    TK_CHECK_MSG(tk_vec_rel_err(r.offset, h) < 1e5 * TRICAL_EPS, "noise-free b off by %.3g", tk_vec_rel_err(r.offset, h));
    TK_CHECK(r.reasons & TRICAL_REASON_YAW_ONLY);
    TK_CHECK(r.cause[14] == TRICAL_CAUSE_YAW_TILT);

    /* Level (no tilt): what a level log determines, the field at level headings (|horizontal| = cos(dip),
     * vertical = -sin(dip) for new readings at every heading) to rounding, the vertical gain taken from the
     * horizontal block (vertical_calibrated 0). */
    vehicle(T, h, 0, 2, 64, 0, &rng, y, up);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &r), TRICAL_OK);
    TK_CHECK(!r.yaw.vertical_calibrated && r.yaw.tilt_deg < 1e-3);
    vehicle(T, h, 0, 1.37, 64, 0, &rng, y, up); /* other headings */
    double worst = 0;
    for (int k = 0; k < N; k++) {
        trical_real m[3];
        trical_apply(&r, 1, y + 3 * k, m);
        const double hor = sqrt((double)m[0] * m[0] + (double)m[1] * m[1]);
        const double e = fmax(fabs(hor - cos(64 * PI / 180)), fabs((double)m[2] + sin(64 * PI / 180)));
        worst = e > worst ? e : worst;
    }
    TK_CHECK_MSG(worst < 1e5 * TRICAL_EPS, "level: a level reading calibrates %.3g off the level field", worst);

    /* Noisy, with a consistency step: the second half's hard iron moved by 5 % of the field. */
    vehicle(T, h, 6, 4, 64, 0.003, &rng, y, up);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &r), TRICAL_OK);
    TK_CHECK_INT(r.verdict, TRICAL_VERDICT_USABLE);
    TK_CHECK_INT(r.reasons, TRICAL_REASON_YAW_ONLY);
    TK_CHECK(r.heading.rms_deg > 0 && r.heading.rms_deg < 1 && r.uncertainty.offset[0] > 0);
    for (int k = N / 2; k < N; k++) y[3 * k] += (trical_real)0.05;
    trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &r);
    TK_CHECK_MSG(r.reasons & TRICAL_REASON_INCONSISTENT, "a hard-iron step passes: reasons %#x, misfit %.3g", r.reasons,
                 (double)r.consistency.misfit);

    /* The same bits twice. */
    trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &again);
    TK_CHECK(memcmp(&r, &again, sizeof r) == 0);

    /* Half a turn: refused for the headings it lacks. */
    vehicle(T, h, 5, 0.45, 64, 0.003, &rng, y, up);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &r), TRICAL_ERROR_REFUSED);
    TK_CHECK((r.refusing & TRICAL_REASON_COVERAGE) && r.cause[0] == TRICAL_CAUSE_YAW_ARC && r.yaw.arc_gap_deg > 150);

    /* AUTO: the yaw model for the vehicle; the sphere's models for a tumbled sensor (its up anywhere). */
    vehicle(T, h, 6, 3, 64, 0.003, &rng, y, up);
    s.model = TRICAL_MODEL_AUTO;
    trical_calibrate_yaw(y, up, N, 64, &s, workspace, sizeof workspace, NULL, &r);
    TK_CHECK_INT(r.model, TRICAL_MODEL_YAW);
    for (int k = 0; k < N; k++) {
        double n[3], m[3];
        tk_unit(&rng, n);
        tk_mat_vec(T, n, m);
        for (int i = 0; i < 3; i++) y[3 * k + i] = (trical_real)(m[i] + h[i]);
        tk_unit(&rng, n);
        for (int i = 0; i < 3; i++) up[3 * k + i] = (trical_real)n[i];
    }
    TK_CHECK(trical_workspace_size(N, s.method) <= sizeof workspace);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &s, workspace, sizeof workspace, NULL, &r), TRICAL_OK);
    TK_CHECK_INT(r.model, TRICAL_MODEL_FULL);

    /* Failures: NULL, a dip beyond TRICAL_YAW_MAX_DIP_DEG, an accelerometer, a zero up, too few readings,
     * and trical_calibrate() with the yaw model (it has no up directions). */
    s.model = TRICAL_MODEL_YAW;
    TK_CHECK_STATUS(trical_calibrate_yaw(y, NULL, N, 64, &s, NULL, 0, NULL, &r), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 81, &s, NULL, 0, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, (trical_real)NAN, &s, NULL, 0, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, TRICAL_YAW_PARAMETERS, 64, &s, NULL, 0, NULL, &r), TRICAL_ERROR_TOO_FEW_SAMPLES);
    vehicle(T, h, 6, 2, 64, 0.003, &rng, y, up);
    up[3 * 10] = up[3 * 10 + 1] = up[3 * 10 + 2] = 0;
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &r), TRICAL_ERROR_DEGENERATE_INPUT);
    TK_CHECK_INT(r.verdict, TRICAL_VERDICT_REFUSED);
    up[3 * 10 + 2] = 1;
    y[3 * 20] = (trical_real)INFINITY;
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &s, NULL, 0, NULL, &r), TRICAL_ERROR_NONFINITE_INPUT);
    trical_settings accel = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    accel.model = TRICAL_MODEL_YAW;
    TK_CHECK_STATUS(trical_calibrate_yaw(y, up, N, 64, &accel, NULL, 0, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_STATUS(trical_calibrate(y, N, &s, workspace, sizeof workspace, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_INT(trical_model_parameters(TRICAL_MODEL_YAW), 11);
    return tk_finish("test_yaw");
}
