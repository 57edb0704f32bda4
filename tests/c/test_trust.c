/**
 * @file test_trust.c
 * @brief The whole-log judgment (issue 18): one calibration must explain every part of a log
 *        (reason inconsistent), the residuals' autocorrelation widens the standard errors, motion
 *        is measured on calibrated magnitudes, rails without a pile are seen, exact repeats count
 *        once, the fewest readings are the model's parameters, robust estimation comes when the
 *        evidence asks for it, and solvers that fail on clean data do not refuse it (strong
 *        soft iron, unequal accelerometer gains). Synthetic truth throughout; each bound says what
 *        the noise allows. bench/evidence_trust.py measures the same over seeded families.
 */
#include "testkit.h"
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { N = 2000 };
static trical_real y[3 * N], y2[3 * 4 * N];

static trical_status calibrate(const trical_real *readings, size_t n, const trical_settings *st, trical_result *r) {
    static trical_real work[6 * 4 * N + 64];
    return trical_calibrate(readings, n, st, work, sizeof work, NULL, r);
}

static const char *reasons(unsigned bits) {
    static char out[256];
    out[0] = 0;
    for (int i = 0; i < TRICAL_REASON_COUNT; i++)
        if (bits & (1u << i)) {
            if (out[0]) strcat(out, ",");
            strcat(out, trical_reason_name((trical_reason)(1u << i)));
        }
    return out[0] ? out : "-";
}

static void show(const char *what, const trical_result *r) {
    printf("  %-46s %-7s %-8s reasons %-28s consistency %.3g (part %d of %d) rho %.2f motion %.2f/%.3g clip %.3g\n",
           what, trical_verdict_name(r->verdict), trical_model_name(r->model), reasons(r->reasons),
           (double)r->consistency.misfit, r->consistency.part, r->consistency.parts, (double)r->uncertainty.autocorrelation,
           (double)r->motion.ratio, (double)r->motion.rms, (double)r->clipping.bias);
}

/* ------------------------------------------------------------ consistency */

/* A hard-iron step of 20 % of the field after 40 % of the readings (a motor switched on): the plain
 * fit sits between the two states, about 12 % from the first; the first parts want a calibration of
 * their own: inconsistent, refusing (above consistency_refuse, 5 %), and the part's own offset is the
 * step's share (0.6 x 20 % = 12 % of the field, within 30 % of that: the part mixes the fit's pull).
 * With the default (robust auto) the verdict is never good. */
static void test_hard_iron_step(void) {
    tk_rng r;
    tk_rng_seed(&r, 1801);
    tk_sensor s;
    tk_sensor_mag(&r, 50.0, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.005, N, NULL, y, NULL);
    double step[3];
    tk_unit(&r, step);
    for (size_t k = 2 * N / 5; k < N; k++)
        for (int i = 0; i < 3; i++) y[3 * k + i] += (trical_real)(0.2 * s.units * step[i]);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    st.robust.mode = TRICAL_ROBUST_OFF;
    trical_result res;
    TK_CHECK_STATUS(calibrate(y, N, &st, &res), TRICAL_ERROR_REFUSED);
    show("mag, hard-iron step 20 % at 40 %, plain", &res);
    TK_CHECK(res.refusing & TRICAL_REASON_INCONSISTENT);
    TK_CHECK_INT(res.consistency.parts, TRICAL_CONSISTENCY_MAX_PARTS);
    TK_CHECK_MSG(res.consistency.part < 3, "part %d: the step is after 40 %% of the log", res.consistency.part);
    const double moved = tk_norm3((double[3]){(double)res.consistency.offset[0], (double)res.consistency.offset[1],
                                              (double)res.consistency.offset[2]}) / (double)res.field_magnitude;
    TK_CHECK_MSG(moved > 0.7 * 0.12 && moved < 1.3 * 0.12, "the part's offset moved %.3g of the field", moved);
    st.robust.mode = TRICAL_ROBUST_AUTO;
    calibrate(y, N, &st, &res);
    show("mag, hard-iron step 20 % at 40 %, default", &res);
    TK_CHECK(res.verdict != TRICAL_VERDICT_GOOD);
}

/* An offset drifting by 6 % of the field over the log (temperature): flagged (the end parts are
 * 3 % from the middle), not good; the same log without the drift is good and consistent. */
static void test_drift(void) {
    tk_rng r;
    tk_rng_seed(&r, 1802);
    tk_sensor s;
    tk_sensor_accel(&r, 16384.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.003, N, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    trical_result res;
    TK_CHECK_STATUS(calibrate(y, N, &st, &res), TRICAL_OK);
    show("accel, clean", &res);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    TK_CHECK(res.consistency.misfit == 0);
    TK_CHECK_INT(res.consistency.parts, TRICAL_CONSISTENCY_MAX_PARTS);
    for (size_t k = 0; k < N; k++) y[3 * k + 1] += (trical_real)(0.06 * s.units * ((double)k / N - 0.5));
    calibrate(y, N, &st, &res);
    show("accel, offset drifting 6 %", &res);
    TK_CHECK(res.reasons & TRICAL_REASON_INCONSISTENT);
    TK_CHECK(res.verdict != TRICAL_VERDICT_GOOD);
    TK_CHECK_MSG(res.consistency.part == 0 || res.consistency.part == TRICAL_CONSISTENCY_MAX_PARTS - 1,
                 "part %d: a drift disagrees most at its ends", res.consistency.part);
}

/* Readings with no time order (pose means), consistency_parts 0: not checked; fewer than
 * 2 parts of TRICAL_CONSISTENCY_PER_PART readings a parameter (120 for the full model's six
 * gains and offsets): not checked either. A solver stopped short of its minimum (paper, 7
 * iterations) does not make the parts disagree: they are judged against the log's own best fit. */
static void test_not_checked(void) {
    tk_rng r;
    tk_rng_seed(&r, 1803);
    tk_sensor s;
    tk_sensor_mag(&r, 50.0, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.005, 400, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result res;
    st.judgment.consistency_parts = 0;
    TK_CHECK_STATUS(calibrate(y, 400, &st, &res), TRICAL_OK);
    TK_CHECK_INT(res.consistency.parts, 0);
    st.judgment.consistency_parts = TRICAL_CONSISTENCY_MAX_PARTS;
    TK_CHECK_STATUS(calibrate(y, 119, &st, &res), TRICAL_OK);
    TK_CHECK_INT(res.consistency.parts, 0);
    TK_CHECK_STATUS(calibrate(y, 400, &st, &res), TRICAL_OK);
    TK_CHECK_INT(res.consistency.parts, 400 / 60);
    st.judgment.consistency_parts = 1;
    TK_CHECK_STATUS(calibrate(y, 400, &st, &res), TRICAL_ERROR_INVALID_SETTINGS);
    st.judgment.consistency_parts = TRICAL_CONSISTENCY_MAX_PARTS + 1;
    TK_CHECK_STATUS(calibrate(y, 400, &st, &res), TRICAL_ERROR_INVALID_SETTINGS);
    st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_PAPER);
    st.solver.max_iterations = 7;
    static trical_real work[12 * 400 + 64];
    trical_calibrate(y, 400, &st, work, sizeof work, NULL, &res);
    show("mag, paper stopped after 7 iterations", &res);
    TK_CHECK(!(res.reasons & TRICAL_REASON_INCONSISTENT));
    TK_CHECK(res.reasons & TRICAL_REASON_NOT_CONVERGED);
}

/* ------------------------------------------------------------ autocorrelation */

/* A path over the sphere as a hand turns a board: each direction a few degrees from the one before
 * (a random walk of steps of about 3 degrees), noise-free readings of it. */
static void path_readings(tk_rng *r, const tk_sensor *s, size_t n, trical_real *out) {
    double d[3];
    tk_unit(r, d);
    for (size_t k = 0; k < n; k++) {
        double f[3];
        for (int i = 0; i < 3; i++) d[i] += 0.05 * tk_gauss(r);
        const double norm = tk_norm3(d);
        for (int i = 0; i < 3; i++) d[i] /= norm;
        tk_mat_vec(s->T, d, f);
        for (int i = 0; i < 3; i++) out[3 * k + i] = (trical_real)(s->units * (f[i] + s->h[i]));
    }
}

/* AR(1) noise of lag-1 correlation 0.6 on the field (a filtered sensor) along a path (the
 * directions change slowly, so that the noise of consecutive readings is seen through about the
 * same direction): the autocorrelation is measured (0.6 to its sampling error, 1 / sqrt(N) = 0.02,
 * and what the path's turning takes of it: within 0.1), and the standard errors are about
 * sqrt((1 + 0.6) / (1 - 0.6)) = 2 times those of the same noise white (within 25 %: both are
 * estimates); white noise measures 0 (below its gate, 2 / sqrt(N)). The Monte Carlo check that the
 * widened errors are the true spread is tests/python/test_trust.py's. */
static void test_autocorrelation(void) {
    tk_rng r;
    tk_rng_seed(&r, 1804);
    tk_sensor s;
    tk_sensor_mag(&r, 50.0, 1.0, &s);
    path_readings(&r, &s, N, y);
    memcpy(y2, y, sizeof y);
    double e[3] = {0, 0, 0};
    const double rho = 0.6, sigma = 0.005;
    for (size_t k = 0; k < N; k++) {
        double w[3], f[3];
        for (int i = 0; i < 3; i++) {
            e[i] = rho * e[i] + sqrt(1 - rho * rho) * sigma * tk_gauss(&r);
            w[i] = sigma * tk_gauss(&r);
        }
        tk_mat_vec(s.T, e, f);
        for (int i = 0; i < 3; i++) y[3 * k + i] += (trical_real)(s.units * f[i]);
        tk_mat_vec(s.T, w, f);
        for (int i = 0; i < 3; i++) y2[3 * k + i] += (trical_real)(s.units * f[i]);
    }
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result ar, white;
    TK_CHECK_STATUS(calibrate(y, N, &st, &ar), TRICAL_OK);
    TK_CHECK_STATUS(calibrate(y2, N, &st, &white), TRICAL_OK);
    show("mag, AR(1) noise 0.6", &ar);
    show("mag, white noise", &white);
    TK_CHECK_CLOSE(ar.uncertainty.autocorrelation, rho, 0.1);
    TK_CHECK(white.uncertainty.autocorrelation == 0);
    TK_CHECK_INT(ar.verdict, TRICAL_VERDICT_GOOD);
    for (int i = 0; i < 3; i++) {
        const double ratio = (double)ar.uncertainty.offset[i] / (double)white.uncertainty.offset[i];
        TK_CHECK_MSG(ratio > 2 * 0.75 && ratio < 2 * 1.25, "offset %d: standard error %.3g times white noise's", i, ratio);
    }
}

/* ------------------------------------------------------------ repeats */

/* A logger three times faster than its sensor repeats each reading exactly: the same calibration,
 * the same standard errors (to rounding) and the same verdict as the readings once; counted once. */
static void test_repeats(void) {
    tk_rng r;
    tk_rng_seed(&r, 1805);
    tk_sensor s;
    tk_sensor_mag(&r, 50.0, 1.0, &s);
    const size_t n = 500;
    tk_readings(&r, &s, &tk_full_sphere, 0.005, n, NULL, y, NULL);
    for (size_t k = 0; k < 3 * n; k++) memcpy(y2 + 3 * k, y + 3 * (k / 3), 3 * sizeof *y);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result once, thrice;
    TK_CHECK_STATUS(calibrate(y, n, &st, &once), TRICAL_OK);
    TK_CHECK_STATUS(calibrate(y2, 3 * n, &st, &thrice), TRICAL_OK);
    TK_CHECK_INT(thrice.uncertainty.unique_samples, n);
    TK_CHECK_INT(thrice.verdict, once.verdict);
    TK_CHECK_INT(thrice.reasons, once.reasons);
    TK_CHECK(thrice.clipping.clipped == once.clipping.clipped);
    const double rounding = TK_DOUBLE_BUILD ? 1e-9 : 1e-4; /* the same minimum, summed in another order */
    for (int i = 0; i < 3; i++) {
        TK_CHECK_CLOSE(thrice.offset[i], once.offset[i], rounding * s.units);
        TK_CHECK_CLOSE(thrice.uncertainty.offset[i], once.uncertainty.offset[i],
                       1e3 * rounding * (double)once.uncertainty.offset[i]);
    }
    TK_CHECK_CLOSE(thrice.uncertainty.reading_se, once.uncertainty.reading_se, 1e3 * rounding * (double)once.uncertainty.reading_se);
}

/* ------------------------------------------------------------ few readings */

/* The classic six-position calibration: six pose means of a sensor with a scale per axis and an
 * offset (no cross-coupling: the diagonal model is its truth) give that model exactly (to rounding),
 * verdict usable with reason unchecked: nothing redundant checks it. Four readings suffice for the
 * offset model; three are refused outright; five under AUTO give the offset model. */
static void test_few_readings(void) {
    const double g[3] = {1.03, 0.97, 1.01}, h[3] = {0.02, -0.04, 0.03}, units = 16384.0;
    trical_real poses[18];
    for (int p = 0; p < 6; p++)
        for (int i = 0; i < 3; i++)
            poses[3 * p + i] = (trical_real)(units * ((i == p / 2 ? (p % 2 ? -1.0 : 1.0) : 0.0) * g[i] + h[i]));
    trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    st.model = TRICAL_MODEL_DIAGONAL;
    trical_result res;
    TK_CHECK_STATUS(calibrate(poses, 6, &st, &res), TRICAL_OK);
    show("accel, six pose means, diagonal", &res);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_USABLE);
    TK_CHECK_INT(res.reasons, TRICAL_REASON_UNCHECKED);
    const double exact = TK_DOUBLE_BUILD ? 1e-9 : 1e-5; /* to rounding */
    for (int i = 0; i < 3; i++) {
        TK_CHECK_CLOSE(res.matrix[i][i], 1 / (units * g[i]), exact / units);
        TK_CHECK_CLOSE(res.offset[i], units * h[i], 1e3 * exact * units);
    }
    st.model = TRICAL_MODEL_AUTO;
    TK_CHECK_STATUS(calibrate(poses, 6, &st, &res), TRICAL_OK);
    TK_CHECK_INT(res.model, TRICAL_MODEL_DIAGONAL);
    st.model = TRICAL_MODEL_FULL;
    TK_CHECK_STATUS(calibrate(poses, 6, &st, &res), TRICAL_ERROR_TOO_FEW_SAMPLES);
    st.model = TRICAL_MODEL_AUTO;
    calibrate(poses, 5, &st, &res);
    show("accel, five pose means, auto", &res);
    TK_CHECK_INT(res.model, TRICAL_MODEL_OFFSET);
    TK_CHECK_STATUS(calibrate(poses, 3, &st, &res), TRICAL_ERROR_TOO_FEW_SAMPLES);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_REFUSED);
}

/* ------------------------------------------------------------ motion, rails */

/* An accelerometer moved by a hand (a slowly varying acceleration of 0.1 g RMS, correlated over
 * 2 s at 50 readings a second) while it turns: motion (its calibrated magnitude varies among
 * readings of one direction by several percent against a noise of 0.3 %). The same sensor only
 * turned: no motion, good. */
static void test_motion(void) {
    tk_rng r;
    tk_rng_seed(&r, 1806);
    tk_sensor s;
    tk_sensor_accel(&r, 16384.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.003, N, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    st.judgment.motion_window = 25;
    trical_result res;
    TK_CHECK_STATUS(calibrate(y, N, &st, &res), TRICAL_OK);
    show("accel, turned only", &res);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    TK_CHECK_LE(res.motion.ratio, st.judgment.motion_threshold);
    double a[3] = {0, 0, 0};
    const double c = exp(-1.0 / 100);
    for (size_t k = 0; k < N; k++) {
        double f[3];
        for (int i = 0; i < 3; i++) a[i] = c * a[i] + sqrt(1 - c * c) * 0.1 / sqrt(3.0) * tk_gauss(&r);
        tk_mat_vec(s.T, a, f);
        for (int i = 0; i < 3; i++) y[3 * k + i] += (trical_real)(s.units * f[i]);
    }
    calibrate(y, N, &st, &res);
    show("accel, moved by a hand (0.1 g)", &res);
    TK_CHECK(res.verdict != TRICAL_VERDICT_GOOD);
#if TRICAL_WITH_MOTION
    TK_CHECK(res.reasons & TRICAL_REASON_MOTION);
    TK_CHECK(res.motion.rms > st.judgment.motion_min);
#else
    TK_CHECK(res.motion.ratio == 0 && !(res.reasons & TRICAL_REASON_MOTION)); /* not measured */
#endif
}

/* An analog stage at its rail on +x at 85 % of the extent, the ADC's noise after it (no two readings
 * alike at the rail: no pile): reason clipping from the readings near +x inside the ellipsoid. */
static void test_rail_without_pile(void) {
    tk_rng r;
    tk_rng_seed(&r, 1807);
    tk_sensor s;
    tk_sensor_accel(&r, 16384.0, &s);
    s.T[0][1] = s.T[0][2] = s.T[1][0] = s.T[2][0] = 0; /* +x of the readings is the sensor's */
    tk_readings(&r, &s, &tk_full_sphere, 0.0, N, NULL, y, NULL);
    const double rail = s.units * (s.h[0] + 0.85 * s.T[0][0]);
    for (size_t k = 0; k < N; k++) {
        if ((double)y[3 * k] > rail) y[3 * k] = (trical_real)rail;
        for (int i = 0; i < 3; i++) y[3 * k + i] += (trical_real)(0.003 * s.units * tk_gauss(&r));
    }
    trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    st.robust.mode = TRICAL_ROBUST_OFF;
    trical_result res;
    calibrate(y, N, &st, &res);
    show("accel, analog rail at 85 % of +x", &res);
    TK_CHECK(res.reasons & TRICAL_REASON_CLIPPING);
    TK_CHECK(res.clipping.clipped == 0);
    TK_CHECK_INT(res.clipping.axis, 0);
    TK_CHECK(res.clipping.bias > st.judgment.clipping_bias);
}

/* ------------------------------------------------------------ solvers that failed */

/* Soft iron of condition number 12 on a full sphere: the sphere fit's centre can lie outside so
 * elongated an ellipsoid, and the quadric about it came out indefinite; about the readings' mean it
 * is an ellipsoid. Calibrated to the noise floor (matrix and offset within 1 %), good. */
static void test_strong_soft_iron(void) {
    tk_rng r;
    tk_rng_seed(&r, 1808);
    tk_sensor s = {{{3.2, 0.4, 0.1}, {0.4, 0.3, 0.05}, {0.1, 0.05, 1.0}}, {0.5, -0.2, 0.3}, 50.0};
    tk_readings(&r, &s, &tk_full_sphere, 0.003, N, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_result res;
    TK_CHECK_STATUS(calibrate(y, N, &st, &res), TRICAL_OK);
    show("mag, soft iron condition 12", &res);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    TK_CHECK_INT(res.model, TRICAL_MODEL_FULL);
    double M[3][3], b[3];
    tk_sensor_truth(&s, TRICAL_CANONICAL_SYMMETRIC, M, b);
    TK_CHECK_LE(tk_mat_rel_err(res.matrix, M), 0.01);
    TK_CHECK_LE(tk_vec_rel_err(res.offset, b), 0.01);
}

/* An accelerometer whose axes' gains are 6 times apart (one axis on another range): gn from H = I
 * fell into the degenerate minimum; from the algebraic fit it calibrates, good. */
static void test_unequal_gains(void) {
    tk_rng r;
    tk_rng_seed(&r, 1809);
    tk_sensor s = {{{1.0, 0.01, 0.0}, {0.0, 6.0, 0.02}, {0.0, 0.0, 2.5}}, {0.02, -0.1, 0.05}, 4096.0};
    tk_readings(&r, &s, &tk_full_sphere, 0.003, N, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    trical_result res;
    TK_CHECK_STATUS(calibrate(y, N, &st, &res), TRICAL_OK);
    show("accel, gains 6x apart", &res);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    double M[3][3], b[3];
    tk_sensor_truth(&s, TRICAL_CANONICAL_SYMMETRIC, M, b);
    TK_CHECK_LE(tk_mat_rel_err(res.matrix, M), 0.01);
}

/* ------------------------------------------------------------ robust by default */

/* 2 % spikes of half the field on a full sphere: the default (robust auto) sees the plain fit's
 * heavy tails and refits robustly: usable (outliers, the spikes given weight 0), at the clean fit's
 * accuracy; clean readings keep the plain fit (result.robust 0), good. */
static void test_robust_auto(void) {
    tk_rng r;
    tk_rng_seed(&r, 1810);
    tk_sensor s;
    tk_sensor_mag(&r, 50.0, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.005, N, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_result clean, spiked;
    TK_CHECK_STATUS(calibrate(y, N, &st, &clean), TRICAL_OK);
    TK_CHECK(!clean.robust.used && clean.robust.rejected == 0);
    TK_CHECK_INT(clean.verdict, TRICAL_VERDICT_GOOD);
    for (size_t k = 0; k < N; k += 50) {
        double d[3];
        tk_unit(&r, d);
        for (int i = 0; i < 3; i++) y[3 * k + i] += (trical_real)(0.5 * s.units * d[i]);
    }
#if !TRICAL_WITH_ROBUST
    calibrate(y, N, &st, &spiked); /* auto without robust estimation: the plain fit */
    TK_CHECK(!spiked.robust.used && spiked.verdict != TRICAL_VERDICT_GOOD);
    return;
#endif
    TK_CHECK_STATUS(calibrate(y, N, &st, &spiked), TRICAL_OK);
    show("mag, 2 % spikes, default", &spiked);
    TK_CHECK(spiked.robust.used);
    TK_CHECK_INT(spiked.verdict, TRICAL_VERDICT_USABLE);
    TK_CHECK_INT(spiked.reasons, TRICAL_REASON_OUTLIERS);
    TK_CHECK_INT(spiked.model, TRICAL_MODEL_FULL);
    double M[3][3], b[3];
    tk_sensor_truth(&s, TRICAL_CANONICAL_SYMMETRIC, M, b);
    TK_CHECK_LE(tk_mat_rel_err(spiked.matrix, M), 3 * tk_mat_rel_err(clean.matrix, M) + 1e-3);
}

/* ------------------------------------------------------------ failures */

/* A calibration that fails says so whatever its result held before (a reused result): NULL
 * readings, and too few readings, leave verdict refused and no reasons. */
static void test_failed_result(void) {
    tk_rng r;
    tk_rng_seed(&r, 1811);
    tk_sensor s;
    tk_sensor_mag(&r, 50.0, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.005, 400, NULL, y, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result res;
    TK_CHECK_STATUS(calibrate(y, 400, &st, &res), TRICAL_OK);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_GOOD);
    TK_CHECK_STATUS(trical_calibrate(NULL, 400, &st, NULL, 0, NULL, &res), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_INT(res.verdict, TRICAL_VERDICT_REFUSED);
    TK_CHECK(res.reasons == 0 && res.refusing == 0);
}

int main(void) {
    test_hard_iron_step();
    test_drift();
    test_not_checked();
    test_autocorrelation();
    test_repeats();
    test_few_readings();
    test_motion();
    test_rail_without_pile();
    test_strong_soft_iron();
    test_unequal_gains();
    test_robust_auto();
    test_failed_result();
    return tk_finish("test_trust");
}
