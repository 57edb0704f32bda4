/**
 * @file test_verdict.c
 * @brief The verdict and its reasons (src/verdict.c; DESIGN.md "Judging a calibration"):
 *        each reason from a synthetic case built for it, and a near miss that must not
 *        trigger it.
 *
 *  - coverage / undetermined (refused): a blob, readings from a 10-degree cone; near miss: a
 *    120-degree cap (not refused).
 *  - planar (refused): a magnetometer turned about its z axis only (yaw), with 3 degrees of
 *    wobble; near miss: 45 degrees of wobble (no planar).
 *  - undetermined (refused): six static accelerometer poses (many noisy readings each) with
 *    the model forced to full, which six directions cannot determine; near miss: AUTO, which
 *    picks the diagonal model and is not refused.
 *  - refused: a blob of 3 degrees (a robot sliding on the floor) with a large hard-iron offset.
 *  - clipping: readings scaled so that a few % exceed the int16 rails, rounded and clipped;
 *    near miss: the same readings rounded, not clipped (none).
 *  - outliers: 2 % of the readings moved by half the field; near miss: the clean readings.
 *  - field_implausible: field_min / field_max around the fitted field; near miss: a range
 *    that holds it.
 *  - field_mismatch: field_expected 10 % away from the fitted field (tolerance 5 %, either side), and a
 *    readings' unit 100 times the declared one; near miss: within the tolerance; the dip only when
 *    measured (heading_dip_source), 6 degrees off against 5 (fires), 4 off (not).
 *  - not_converged: ml with max_iterations = 1, and paper stalled; near miss: the default cap.
 * Collapsed is triggered in test_failures.c (test_collapsed). And always: the verdict follows
 * from the bits (refused iff a refusing bit, good iff none), refusing is a subset of reasons,
 * and the status is TRICAL_ERROR_REFUSED exactly when the verdict is refused.
 */
#include "testkit.h"
#include "config.h"
#include "descent.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define N_MAX 2400

static trical_real y[3 * N_MAX], y2[3 * N_MAX];
static trical_real workspace[6 * N_MAX + 4 * TRICAL_X_SIZE(N_MAX)];

static const char *bits(unsigned b, char *buf, size_t size) {
    size_t len = 0;
    buf[0] = 0;
    for (int i = 0; i < TRICAL_REASON_COUNT; i++)
        if (b & (1u << i)) {
            int w = snprintf(buf + len, size - len, "%s%s", len ? "," : "", trical_reason_name((trical_reason)(1u << i)));
            if (w < 0 || (size_t)w >= size - len) break;
            len += (size_t)w;
        }
    return len ? buf : "-";
}

/* Calibrate and check what holds for every result: the verdict follows from the bits. */
static trical_status judge(const char *what, const trical_real *data, size_t n, const trical_settings *st,
                           trical_result *res) {
    trical_status s = trical_calibrate(data, n, st, workspace, sizeof workspace, NULL, res);
    char a[256], b[256];
    printf("  %-44s %-9s %-7s model %-8s reasons %s (refusing %s) gap %.0f deg, planar %.3g, reading_se %.3g, "
           "kurtosis %.3g, clipped %zu, field %.4g\n",
           what, trical_method_name(st->method), trical_verdict_name(res->verdict), trical_model_name(res->model),
           bits(res->reasons, a, sizeof a), bits(res->refusing, b, sizeof b), (double)res->coverage.gap_deg,
           (double)res->coverage.planar_ratio, (double)res->uncertainty.reading_se, (double)res->residuals.kurtosis, res->clipping.clipped,
           (double)res->field_magnitude);
    TK_CHECK_MSG(s == TRICAL_OK || s == TRICAL_ERROR_REFUSED, "%s: %s", what, trical_status_str(s));
    TK_CHECK((res->refusing & ~res->reasons) == 0);
    TK_CHECK(res->reasons < (1u << TRICAL_REASON_COUNT));
    TK_CHECK_INT(res->verdict, res->refusing ? TRICAL_VERDICT_REFUSED
                               : res->reasons ? TRICAL_VERDICT_USABLE : TRICAL_VERDICT_GOOD);
    TK_CHECK_INT(s == TRICAL_ERROR_REFUSED, res->verdict == TRICAL_VERDICT_REFUSED);
    TK_CHECK(res->model != TRICAL_MODEL_AUTO);
    /* Every reason that applies names the test that fired; none other names one. */
    for (int k = 0; k < TRICAL_REASON_COUNT; k++)
        TK_CHECK_MSG((res->cause[k] != TRICAL_CAUSE_NONE) == ((res->reasons >> k & 1u) != 0), "%s: reason %s, cause %s",
                     what, trical_reason_name((trical_reason)(1u << k)), trical_cause_name(res->cause[k]));
    return s;
}

/* The cause, value and limit the core recorded for one reason. */
static void check_cause(const trical_result *res, trical_reason reason, trical_cause cause, trical_real value,
                        trical_real limit) {
    int k = 0;
    while ((1u << k) != (unsigned)reason) k++;
    TK_CHECK_MSG(res->cause[k] == cause, "reason %s: cause %s, expected %s", trical_reason_name(reason),
                 trical_cause_name(res->cause[k]), trical_cause_name(cause));
    TK_CHECK_MSG(res->cause_value[k] == value && res->cause_limit[k] == limit, "reason %s: %g against %g, expected %g against %g",
                 trical_reason_name(reason), (double)res->cause_value[k], (double)res->cause_limit[k], (double)value,
                 (double)limit);
}

/* n readings units (T (n_k + sigma g) + h) with n_k uniform on the cap of half-angle deg about axis. */
static void cap_readings(tk_rng *r, const tk_sensor *s, const double axis[3], double deg, double sigma, size_t n,
                         trical_real *out) {
    tk_coverage cov = {deg * PI / 180, {axis[0], axis[1], axis[2]}};
    tk_readings(r, s, &cov, sigma, n, NULL, out, NULL);
}

/* ------------------------------------------------------------ coverage */

/* A blob: the device hardly turned. Uniform directions on a cap of half-angle a have a mean of
 * length (1 + cos a) / 2, so from a 10-degree cone direction_spread = (1 - cos a) / 2 = 0.008,
 * far below min_spread 0.05, if the calibration keeps them there; and what little the readings
 * span leaves the parameters undetermined: refused, for coverage or undetermined (which of
 * them depends on where the solver ends; measured: both), or where gn collapses for that alone
 * (its message names too few orientations; the start's directions about a sphere fitted to the
 * cone need not point one way). The near
 * miss, a 120-degree cap (three quarters of the sphere), determines the full model: not
 * refused, though the 60-degree hole it leaves may be reported (coverage_gap_deg 70 is the
 * threshold; measured gap 50 degrees, verdict good). */
static void test_blob(void) {
    static const trical_method methods[3] = {TRICAL_METHOD_GN, TRICAL_METHOD_ML, TRICAL_METHOD_ELLIPSOID};
    const double axis[3] = {0.2, -0.5, 0.84};
    for (int sensor = 0; sensor < 2; sensor++) {
        tk_rng r;
        tk_sensor s;
        tk_rng_seed(&r, 1010 + (uint64_t)sensor);
        if (sensor)
            tk_sensor_mag(&r, 48.0, 2.0, &s);
        else
            tk_sensor_accel(&r, 16384.0, &s);
        const trical_sensor which = sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL;
        for (int m = 0; m < 3; m++) {
            trical_settings st = trical_settings_default(which, methods[m]);
            trical_result res;
            cap_readings(&r, &s, axis, 10, 0.01, 600, y);
            TK_CHECK_STATUS(judge(sensor ? "mag, 10-degree cone" : "accel, 10-degree cone", y, 600, &st, &res),
                            TRICAL_ERROR_REFUSED);
            TK_CHECK(res.refusing & (TRICAL_REASON_COVERAGE | TRICAL_REASON_UNDETERMINED | TRICAL_REASON_COLLAPSED));
            cap_readings(&r, &s, axis, 120, 0.01, 600, y);
            judge(sensor ? "mag, 120-degree cap" : "accel, 120-degree cap", y, 600, &st, &res);
            TK_CHECK_MSG(res.refusing == 0, "120-degree cap refused (0x%x)", res.refusing);
            TK_CHECK_INT(res.model, TRICAL_MODEL_FULL);
        }
    }
}

/* A robot sliding on the floor: its magnetometer sees the field from within 3 degrees, with a
 * hard-iron offset of 5 fields. Nothing but the offset's direction can be told: refused. */
static void test_sliding_robot(void) {
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 1212);
    tk_sensor_mag(&r, 48.0, 5.0, &s);
    const double axis[3] = {0.5, 0.0, -0.866}; /* the field, inclined 60 degrees */
    cap_readings(&r, &s, axis, 3, 0.01, 1000, y);
    static const trical_method methods[3] = {TRICAL_METHOD_GN, TRICAL_METHOD_ML, TRICAL_METHOD_ELLIPSOID};
    for (int m = 0; m < 3; m++) {
        trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, methods[m]);
        trical_result res;
        TK_CHECK_STATUS(judge("mag, 3-degree blob, hard iron 5 fields", y, 1000, &st, &res), TRICAL_ERROR_REFUSED);
        TK_CHECK(res.refusing != 0);
    }
}

/* -------------------------------------------------------------- planar */

/* Rotation about the unit axis u by angle a (Rodrigues). */
static void axis_rotation(const double u[3], double a, double R[3][3]) {
    const double c = cos(a), s = sin(a), t = 1 - c;
    R[0][0] = t * u[0] * u[0] + c, R[0][1] = t * u[0] * u[1] - s * u[2], R[0][2] = t * u[0] * u[2] + s * u[1];
    R[1][0] = t * u[0] * u[1] + s * u[2], R[1][1] = t * u[1] * u[1] + c, R[1][2] = t * u[1] * u[2] - s * u[0];
    R[2][0] = t * u[0] * u[2] - s * u[1], R[2][1] = t * u[1] * u[2] + s * u[0], R[2][2] = t * u[2] * u[2] + c;
}

/* The field (inclination in degrees) seen by a device turned about its z axis (yaw uniform in
 * 360 degrees) and tilted by up to `wobble` degrees about a random horizontal axis:
 * f_sensor = (Rz(yaw) W)^T f. Without wobble the directions are a circle about z, at height
 * sin(inclination): a ring in a plane. */
static void yaw_readings(double inclination, tk_rng *r, const tk_sensor *s, double wobble, double sigma, size_t n, trical_real *out) {
    const double f[3] = {cos(inclination * PI / 180), 0.0, -sin(inclination * PI / 180)};
    for (size_t k = 0; k < n; k++) {
        const double yaw = 2 * PI * tk_uniform(r), tilt = wobble * PI / 180 * sqrt(tk_uniform(r));
        const double az = 2 * PI * tk_uniform(r), h[3] = {cos(az), sin(az), 0}, zaxis[3] = {0, 0, 1};
        double Z[3][3], W[3][3], R[3][3], Rt[3][3], d[3], yk[3];
        axis_rotation(zaxis, yaw, Z);
        axis_rotation(h, tilt, W);
        tk_mat_mul(Z, W, R);
        tk_mat_transpose(R, Rt);
        tk_mat_vec(Rt, f, d);
        for (int i = 0; i < 3; i++) d[i] += sigma * tk_gauss(r);
        tk_mat_vec(s->T, d, yk);
        for (int i = 0; i < 3; i++) out[3 * k + i] = (trical_real)(s->units * (yk[i] + s->h[i]));
    }
}

/* Planar, refusing: the directions' scatter has a smallest eigenvalue below planar_ratio 0.05
 * of the largest, and they form a ring (not a filled disc: a blob is coverage). With 3 degrees
 * of wobble the scatter across the plane is ~(3 deg)^2 / 2 against ~cos^2(inclination) / 2
 * within it: ratio ~1e-3. With 45 degrees of wobble, ~0.2 (measured 0.18): no planar.
 * Equator (inclination 0, a great circle): refused for planar in every model AUTO tries,
 * with every method. Inclination 60 (a small circle): the full model is refused for planar
 * (gn, ml; the full algebraic fit of a circle is no ellipsoid), and AUTO refuses. */
static void test_planar(void) {
    static const trical_method methods[3] = {TRICAL_METHOD_GN, TRICAL_METHOD_ML, TRICAL_METHOD_ELLIPSOID};
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 1313);
    tk_sensor_mag(&r, 48.0, 1.0, &s);
    for (int m = 0; m < 3; m++) {
        trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, methods[m]);
        trical_result res;
        yaw_readings(0, &r, &s, 3, 0.005, 800, y);
        TK_CHECK_STATUS(judge("mag, yaw, equator, 3-degree wobble", y, 800, &st, &res), TRICAL_ERROR_REFUSED);
        TK_CHECK(res.refusing & TRICAL_REASON_PLANAR);
        TK_CHECK_LE(res.coverage.planar_ratio, st.judgment.planar_ratio);
        check_cause(&res, TRICAL_REASON_PLANAR, TRICAL_CAUSE_RING, res.coverage.planar_ratio, st.judgment.planar_ratio);
        yaw_readings(0, &r, &s, 45, 0.005, 800, y);
        judge("mag, yaw, equator, 45-degree wobble", y, 800, &st, &res);
        TK_CHECK_MSG(!(res.reasons & TRICAL_REASON_PLANAR), "45-degree wobble called planar (ratio %.3g)",
                     (double)res.coverage.planar_ratio);
        TK_CHECK(res.coverage.planar_ratio > st.judgment.planar_ratio);

        yaw_readings(60, &r, &s, 3, 0.005, 800, y);
        TK_CHECK_STATUS(judge("mag, yaw, inclined 60, 3-degree wobble", y, 800, &st, &res), TRICAL_ERROR_REFUSED);
        st.model = TRICAL_MODEL_FULL;
        if (methods[m] == TRICAL_METHOD_ELLIPSOID) {
            TK_CHECK_STATUS(trical_calibrate(y, 800, &st, workspace, sizeof workspace, NULL, &res),
                            TRICAL_ERROR_NOT_ELLIPSOID);
        } else {
            TK_CHECK_STATUS(judge("mag, yaw, inclined 60, wobble 3, full", y, 800, &st, &res), TRICAL_ERROR_REFUSED);
            TK_CHECK(res.refusing & TRICAL_REASON_PLANAR);
        }
        st.model = TRICAL_MODEL_AUTO;
        yaw_readings(60, &r, &s, 45, 0.005, 800, y);
        judge("mag, yaw, inclined 60, 45-degree wobble", y, 800, &st, &res);
        TK_CHECK(!(res.reasons & TRICAL_REASON_PLANAR));
    }
}

/* ---------------------------------------------------------- undetermined */

/* Six static poses (+-x, +-y, +-z up to 3 degrees of placement error), 100 readings each with
 * 1 % noise: six directions determine six parameters (diagonal M and b), not nine. */
static void test_six_poses(void) {
    static const trical_method methods[3] = {TRICAL_METHOD_GN, TRICAL_METHOD_ML, TRICAL_METHOD_ELLIPSOID};
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 1414);
    tk_sensor_accel(&r, 16384.0, &s);
    const size_t per = 100, n = 6 * per;
    for (int p = 0; p < 6; p++) {
        double axis[3] = {0, 0, 0};
        axis[p / 2] = p % 2 ? -1 : 1;
        tk_coverage pose = {0.0, {axis[0], axis[1], axis[2]}};
        double d[3];
        tk_unit_cap(&r, axis, 3 * PI / 180, d); /* where the pose really is */
        for (int i = 0; i < 3; i++) pose.axis[i] = d[i];
        tk_readings(&r, &s, &pose, 0.01, per, NULL, y + 3 * per * (size_t)p, NULL);
    }
    for (int m = 0; m < 3; m++) {
        trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, methods[m]);
        trical_result res;
        st.model = TRICAL_MODEL_FULL;
        TK_CHECK_STATUS(judge("accel, six poses, model full", y, n, &st, &res), TRICAL_ERROR_REFUSED);
        TK_CHECK(res.refusing & TRICAL_REASON_UNDETERMINED);
        check_cause(&res, TRICAL_REASON_UNDETERMINED, TRICAL_CAUSE_POSES, 6, 9); /* one constraint a pose */
        st.model = TRICAL_MODEL_AUTO;
        TK_CHECK_STATUS(judge("accel, six poses, model auto", y, n, &st, &res), TRICAL_OK);
        TK_CHECK_INT(res.model, TRICAL_MODEL_DIAGONAL);
        TK_CHECK(!(res.reasons & TRICAL_REASON_UNDETERMINED));
        TK_CHECK(res.verdict != TRICAL_VERDICT_REFUSED);
    }
}

/* ------------------------------------------------------------ clipping */

/* An int16 accelerometer whose range a few % of the readings exceed: 16384 counts per g would
 * leave 2 g of headroom, so the scale here is 34500 counts per g (the rails at 0.95 g: a
 * uniform direction's axis component exceeds 0.95 with probability 2.5 %, per rail).
 * Rounded and clipped to [-32768, 32767]: readings pile up at the rails, reason clipping
 * (usable at best), clipped = the readings at a piled-up rail (here none is at two). The same
 * readings rounded but not clipped: none (a rounded continuous distribution has one or two
 * readings at its extreme, not a pile). */
static void test_clipping(void) {
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 1515);
    tk_sensor_accel(&r, 34500.0, &s);
    const size_t n = 2000;
    tk_readings(&r, &s, &tk_full_sphere, 0.005, n, NULL, y, NULL);
    size_t rail[3][2] = {{0}}, beyond = 0;
    for (size_t k = 0; k < 3 * n; k++) {
        const double v = floor((double)y[k] + 0.5);
        y2[k] = (trical_real)v; /* rounded, not clipped */
        beyond += v > 32767 || v < -32768;
        y[k] = (trical_real)(v > 32767 ? 32767 : v < -32768 ? -32768 : v);
        rail[k % 3][0] += y[k] == -32768;
        rail[k % 3][1] += y[k] == 32767;
    }
    /* clipped counts the readings at each rail that holds a pile: at least 3 of them (fewer at
     * an extreme are what a continuous distribution has, clipping.c), and more than the
     * readings within 1 % of the range next to it (here: none of those; checked below). */
    size_t at_rail = 0;
    for (int i = 0; i < 3; i++)
        for (int e = 0; e < 2; e++) {
            size_t next = 0;
            for (size_t k = 0; k < n; k++) {
                const double v = (double)y[3 * k + i], edge = e ? 32767 : -32768;
                next += v != edge && fabs(v - edge) <= 65535 / 100.0;
            }
            if (rail[i][e] >= 3 && rail[i][e] > next) at_rail += rail[i][e];
            printf("  int16: axis %d, %s rail: %zu readings at it, %zu within 1 %% of the range\n", i,
                   e ? "upper" : "lower", rail[i][e], next);
        }
    TK_CHECK(at_rail > 0);
    printf("  int16: %zu of %zu axis readings (%.1f %%) beyond the rails\n", beyond, 3 * n,
           100.0 * (double)beyond / (double)(3 * n));
    TK_CHECK(beyond > 0.01 * 3 * (double)n && beyond < 0.1 * 3 * (double)n); /* a few % */
    static const trical_method methods[3] = {TRICAL_METHOD_GN, TRICAL_METHOD_ML, TRICAL_METHOD_ELLIPSOID};
    for (int m = 0; m < 3; m++) {
        trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, methods[m]);
        trical_result res;
        judge("accel int16, clipped at the rails", y, n, &st, &res);
        TK_CHECK(res.reasons & TRICAL_REASON_CLIPPING);
        TK_CHECK(!(res.refusing & TRICAL_REASON_CLIPPING)); /* reported, not refusing */
        TK_CHECK(res.verdict != TRICAL_VERDICT_GOOD);
        TK_CHECK_INT(res.clipping.clipped, at_rail);
        judge("accel int16, rounded, not clipped", y2, n, &st, &res);
        TK_CHECK(!(res.reasons & TRICAL_REASON_CLIPPING));
        TK_CHECK_INT(res.clipping.clipped, 0);
    }
}

/* ------------------------------------------------------------ outliers */

/* 2 % of the readings moved by half the field in a random direction: their residuals are
 * ~0.3-0.5 against a noise of 0.01, so the plain fit's residuals have a kurtosis of ~1 / 0.02 = 50,
 * far above outlier_kurtosis 10; clean Gaussian residuals have 3 (measured 2.9-3.2). By default
 * (robust auto) that evidence brings the robust fit, which gives the moved readings weight 0:
 * reason outliers for the readings it rejected, the kept ones' kurtosis normal. */
static void test_outliers(void) {
    static const trical_method methods[3] = {TRICAL_METHOD_GN, TRICAL_METHOD_ML, TRICAL_METHOD_ELLIPSOID};
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 1616);
    tk_sensor_mag(&r, 48.0, 2.0, &s);
    const size_t n = 1000;
    tk_readings(&r, &s, &tk_full_sphere, 0.01, n, NULL, y, NULL);
    memcpy(y2, y, 3 * n * sizeof *y);
    for (size_t k = 0; k < n; k += 50) { /* every 50th: 2 % */
        double d[3];
        tk_unit(&r, d);
        for (int i = 0; i < 3; i++) y2[3 * k + i] = (trical_real)((double)y2[3 * k + i] + 0.5 * s.units * d[i]);
    }
    for (int m = 0; m < 3; m++) {
        trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, methods[m]);
        trical_result res;
        judge("mag, 2 % of readings moved by half the field", y2, n, &st, &res);
        TK_CHECK(res.reasons & TRICAL_REASON_OUTLIERS);
        TK_CHECK(!(res.refusing & TRICAL_REASON_OUTLIERS));
        TK_CHECK_INT(res.verdict, TRICAL_VERDICT_USABLE);
#if TRICAL_WITH_ROBUST
        TK_CHECK(res.robust.used);
        TK_CHECK_MSG(res.robust.rejected >= n / 50 - 2 && res.robust.rejected <= n / 50 + 5, "rejected %zu of the %zu moved",
                     res.robust.rejected, n / 50);
        TK_CHECK_LE(res.residuals.kurtosis, 4);
#endif
        st.robust.mode = TRICAL_ROBUST_OFF;
        judge("mag, 2 % of readings moved, --no-robust", y2, n, &st, &res);
        TK_CHECK(res.reasons & TRICAL_REASON_OUTLIERS);
        TK_CHECK(!res.robust.used && res.robust.rejected == 0);
        TK_CHECK(res.residuals.kurtosis > st.judgment.outlier_kurtosis);
        st.robust.mode = TRICAL_ROBUST_AUTO;
        TK_CHECK_STATUS(judge("mag, clean", y, n, &st, &res), TRICAL_OK);
        TK_CHECK(!(res.reasons & TRICAL_REASON_OUTLIERS));
        TK_CHECK_CLOSE(res.residuals.kurtosis, 3, 0.5); /* normal, to its sampling error (sd ~ sqrt(24 / N) = 0.15) */
        TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    }
}

/* ------------------------------------------------------- field_mismatch */

/* The field expected at the place (the Earth's field model): the fitted field (48 x 1.0333 input
 * units, its se ~5e-4 of it) against field_expected +- field_tolerance, either side; readings 100
 * times the declared unit (gauss declared as uT) fire it too, and a measured dip further than
 * dip_tolerance_deg from dip_expected_deg (signed: the other sign is an inverted axis) does. An
 * assumed or model dip is never compared (it is
 * no measurement). Usable at best, never refusing (verdict.c). The readings are test_field's (in y). */
static void test_field_mismatch(size_t n) {
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_result res;
    TK_CHECK_STATUS(judge("mag, nothing expected", y, n, &st, &res), TRICAL_OK);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    const trical_real F = res.field_magnitude;
    const double expected[5] = {1.1, 0.9, 1.04, 0.96, 1.0}; /* x F: beyond the 5 % tolerance, then within */
    for (int k = 0; k < 5; k++) {
        st.judgment.field_expected = (trical_real)expected[k] * F;
        st.judgment.field_tolerance = (trical_real)0.05 * F;
        char what[64];
        snprintf(what, sizeof what, "mag, field expected %.2f x fitted", expected[k]);
        TK_CHECK_STATUS(judge(what, y, n, &st, &res), TRICAL_OK);
        TK_CHECK_INT(!!(res.reasons & TRICAL_REASON_FIELD_MISMATCH), k < 2);
        TK_CHECK(!(res.refusing & TRICAL_REASON_FIELD_MISMATCH));
        TK_CHECK_INT(res.verdict, k < 2 ? TRICAL_VERDICT_USABLE : TRICAL_VERDICT_GOOD);
        if (k < 2)
            check_cause(&res, TRICAL_REASON_FIELD_MISMATCH, TRICAL_CAUSE_FIELD_STRENGTH, F - st.judgment.field_expected,
                        st.judgment.field_tolerance);
    }
    /* The wrong unit: the same readings in a unit 100 times larger than the declared one. */
    for (size_t i = 0; i < 3 * n; i++) y2[i] = y[i] / 100;
    st.judgment.field_expected = F;
    st.judgment.field_tolerance = (trical_real)0.3 * F;
    TK_CHECK_STATUS(judge("mag, readings in a unit 100x the declared", y2, n, &st, &res), TRICAL_OK);
    TK_CHECK(res.reasons & TRICAL_REASON_FIELD_MISMATCH);
    TK_CHECK_STATUS(judge("mag, readings in the declared unit", y, n, &st, &res), TRICAL_OK);
    TK_CHECK(!(res.reasons & TRICAL_REASON_FIELD_MISMATCH));
    /* Invalid: an expected field without a tolerance. */
    st.judgment.field_tolerance = 0;
    TK_CHECK_STATUS(trical_calibrate(y, n, &st, workspace, sizeof workspace, NULL, &res), TRICAL_ERROR_INVALID_SETTINGS);
    st.judgment.field_expected = 0;
    /* The dip: compared only when measured. */
    const trical_dip_source sources[3] = {TRICAL_DIP_MEASURED, TRICAL_DIP_ASSUMED, TRICAL_DIP_MODEL};
    const double dips[2] = {6, 4}; /* degrees from the expected 64, against a tolerance of 5 */
    for (int k = 0; k < 3; k++)
        for (int d = 0; d < 2; d++) {
            st.judgment.heading_dip_source = sources[k];
            st.judgment.heading_dip_deg = (trical_real)(64 + dips[d]);
            st.judgment.dip_measured_deg = (trical_real)-(64 + dips[d]); /* the southern hemisphere: signed */
            st.judgment.dip_expected_deg = -64;
            st.judgment.dip_tolerance_deg = 5;
            char what[64];
            snprintf(what, sizeof what, "mag, dip source %d, %.0f degrees off", (int)sources[k], dips[d]);
            TK_CHECK_STATUS(judge(what, y, n, &st, &res), TRICAL_OK);
            const int fires = k == 0 && d == 0;
            TK_CHECK_INT(!!(res.reasons & TRICAL_REASON_FIELD_MISMATCH), fires);
            TK_CHECK_INT(res.heading.dip_source, sources[k]);
            if (fires) check_cause(&res, TRICAL_REASON_FIELD_MISMATCH, TRICAL_CAUSE_DIP, (trical_real)-dips[d], 5);
        }
    /* A measured dip of the other sign (an inverted axis) disagrees by twice the dip. */
    st.judgment.heading_dip_source = TRICAL_DIP_MEASURED;
    st.judgment.heading_dip_deg = 64;
    st.judgment.dip_measured_deg = 64;
    st.judgment.dip_expected_deg = -64;
    TK_CHECK_STATUS(judge("mag, dip of the other sign", y, n, &st, &res), TRICAL_OK);
    check_cause(&res, TRICAL_REASON_FIELD_MISMATCH, TRICAL_CAUSE_DIP, 128, 5);
}

/* ---------------------------------------------------- field_implausible */

/* The fitted field of a full-sphere magnetometer (48 per field) is 48 to the noise (~1e-3).
 * Ranges that miss it by 2 % trigger field_implausible (usable, not refused); ranges that hold
 * it by 2 %, or one-sided limits that it passes, do not. */
static void test_field(void) {
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 1717);
    tk_sensor_mag(&r, 48.0, 2.0, &s);
    const size_t n = 500;
    tk_readings(&r, &s, &tk_full_sphere, 0.01, n, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_result res;
    TK_CHECK_STATUS(judge("mag, no field range", y, n, &st, &res), TRICAL_OK);
    const double F = (double)res.field_magnitude;
    /* field_magnitude is the mean semi-axis of the fitted ellipsoid: the mean singular value of
     * T (0.7, 1, 1.4: 1.0333) times 48, to the noise (se ~ 1 % / sqrt(500) = 5e-4: 0.5 % is 10 se). */
    TK_CHECK_CLOSE(F, 48 * (0.7 + 1 + 1.4) / 3, 48 * 0.005);
    TK_CHECK(!(res.reasons & TRICAL_REASON_FIELD_IMPLAUSIBLE));
    const double ranges[6][2] = {
        {1.02 * F, 0},        /* above field_min only: too weak */
        {0, 0.98 * F},        /* field_max only: too strong */
        {1.02 * F, 2 * F},    /* a range above it */
        {0.98 * F, 1.02 * F}, /* near misses: holding it */
        {0.98 * F, 0},
        {0, 1.02 * F}};
    for (int k = 0; k < 6; k++) {
        st.judgment.field_min = (trical_real)ranges[k][0];
        st.judgment.field_max = (trical_real)ranges[k][1];
        char what[64];
        snprintf(what, sizeof what, "mag, field range [%.2f, %.2f]", ranges[k][0], ranges[k][1]);
        const trical_status rc = judge(what, y, n, &st, &res);
        TK_CHECK_INT(!!(res.reasons & TRICAL_REASON_FIELD_IMPLAUSIBLE), k < 3);
        TK_CHECK(!(res.refusing & TRICAL_REASON_FIELD_IMPLAUSIBLE));
        TK_CHECK_STATUS(rc, TRICAL_OK);
        TK_CHECK_INT(res.verdict, k < 3 ? TRICAL_VERDICT_USABLE : TRICAL_VERDICT_GOOD);
    }
    test_field_mismatch(n);
}

/* -------------------------------------------------------- not_converged */

/* ml with max_iterations = 1: one step of gn, then the cap: not converged, usable (the
 * calibration is the one step's). The default cap converges: no reason. */
static void test_not_converged(void) {
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 1818);
    tk_sensor_mag(&r, 48.0, 2.0, &s);
    const size_t n = 500;
    tk_readings(&r, &s, &tk_full_sphere, 0.01, n, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_result res;
    st.solver.max_iterations = 1;
    judge("mag, ml, max_iterations 1", y, n, &st, &res);
    TK_CHECK(!res.report.converged);
    TK_CHECK_INT(res.report.stop_reason, TRICAL_STOP_MAX_ITERATIONS);
    TK_CHECK(res.reasons & TRICAL_REASON_NOT_CONVERGED);
    TK_CHECK(!(res.refusing & TRICAL_REASON_NOT_CONVERGED));
    st.solver.max_iterations = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML).solver.max_iterations;
    TK_CHECK_STATUS(judge("mag, ml, default cap", y, n, &st, &res), TRICAL_OK);
    TK_CHECK(res.report.converged);
    TK_CHECK(!(res.reasons & TRICAL_REASON_NOT_CONVERGED));
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    /* A stall is not convergence either: paper with a first step of 1e6 and one halving finds
     * no decrease at the start (the ellipsoid fit, already close), stops STALLED after 0
     * iterations: not converged, reason not_converged, though the calibration is good. */
    st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_PAPER);
    st.solver.initial_step = (trical_real)1e6;
    st.solver.max_backtracks = 1;
    TK_CHECK_STATUS(judge("mag, paper, stalled", y, n, &st, &res), TRICAL_OK);
    TK_CHECK_INT(res.report.stop_reason, TRICAL_STOP_STALLED);
    TK_CHECK(!res.report.converged);
    TK_CHECK_INT(res.reasons, TRICAL_REASON_NOT_CONVERGED);
}

int main(void) {
    test_blob();
    test_sliding_robot();
    test_planar();
    test_six_poses();
    test_clipping();
    test_outliers();
    test_field();
    test_not_converged();
    return tk_finish("test_verdict");
}
