/**
 * @file test_hostile.c
 * @brief Regression tests for hostile input to the C API (issue 10, part B).
 *
 *  - trical_workspace_size() for n so large that (48 + 12 n) reals wrap around size_t:
 *    SIZE_MAX (no buffer is that large), and trical_calibrate() refuses such an n with
 *    TRICAL_ERROR_WORKSPACE_TOO_SMALL before it reads a reading (defect 1).
 *  - max_iterations = INT_MAX is refused (the loops `it <= max_iterations` would overflow).
 *  - The progress callback: called once per iteration, 1, 2, 3, ... with the cap; non-zero
 *    cancels every iterative solver with TRICAL_ERROR_CANCELLED and stop reason cancelled; a
 *    callback that returns 0 changes no bit of the result.
 *  - Readings scaled by 1e150 (double; 1e30 in float) calibrate as the unscaled ones do
 *    (defect 6: the central sums overflowed and the readings were called planar).
 *  - Float summation at large N: offset 20000 counts, field 300 counts, N = 4e6 readings in the
 *    float build (2e5 in double): the offset within 1 count (plain float sums were 116 counts off,
 *    and ellipsoid / gn failed at 4e6).
 *  - clipped counts readings, not (reading, axis) pairs: an int16 accelerometer clipped at 0.66 g
 *    on every axis, where many clipped readings sit at two rails or three (issue 25, defect 3:
 *    clipped exceeded N).
 *  - Readings beyond 2^TRICAL_RANGE_EXP or below 2^-TRICAL_RANGE_EXP units (denormals): their
 *    calibration is not representable, TRICAL_ERROR_OUT_OF_RANGE (issue 25, defect 9: 1e-310 was
 *    called planar).
 */
#include "testkit.h"
#include "solver.h"
#include "descent.h"

#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N_SMALL 300

static trical_real small[3 * N_SMALL];
static trical_real work[4 * TRICAL_X_SIZE(N_SMALL)];
static tk_sensor small_sensor;

static void make_small(void) {
    tk_rng r;
    tk_rng_seed(&r, 10);
    tk_sensor_mag(&r, 1000, 0.3, &small_sensor);
    tk_readings(&r, &small_sensor, &tk_full_sphere, 0.01, N_SMALL, NULL, small, NULL);
}

static void test_workspace_overflow(void) {
    const trical_method methods[3] = {TRICAL_METHOD_PAPER, TRICAL_METHOD_QUARTIC, TRICAL_METHOD_ML};
    const size_t limit = TRICAL_WORKSPACE_MAX_READINGS;
    for (int i = 0; i < 3; i++) {
        /* At the limit the size is exact (no wrap: more bytes than 6 reals a reading). */
        const size_t at = trical_workspace_size(limit, methods[i]);
        TK_CHECK_MSG(at != SIZE_MAX && at / sizeof(trical_real) >= 6 * limit, "%s at the limit: %zu",
                     trical_method_name(methods[i]), at);
        TK_CHECK(trical_workspace_size(limit + 1, methods[i]) == SIZE_MAX);
        TK_CHECK(trical_workspace_size(SIZE_MAX / 12 + 1, methods[i]) == SIZE_MAX); /* wrapped to ~0 before */
        TK_CHECK(trical_workspace_size(SIZE_MAX, methods[i]) == SIZE_MAX);
        /* calibrate refuses before reading a sample (small holds 300 readings, n claims more). */
        trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, methods[i]);
        trical_result res;
        TK_CHECK_STATUS(trical_calibrate(small, limit + 1, &s, work, sizeof work, NULL, &res),
                        TRICAL_ERROR_WORKSPACE_TOO_SMALL);
        TK_CHECK_STATUS(trical_calibrate(small, limit + 1, &s, work, SIZE_MAX, NULL, &res),
                        TRICAL_ERROR_WORKSPACE_TOO_SMALL);
    }
    TK_CHECK_INT(trical_workspace_size(SIZE_MAX, TRICAL_METHOD_GN), 0); /* gn needs none */
}

static void test_iteration_cap(void) {
    trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result res;
    s.solver.max_iterations = INT_MAX;
    TK_CHECK_STATUS(trical_calibrate(small, N_SMALL, &s, work, sizeof work, NULL, &res),
                    TRICAL_ERROR_INVALID_SETTINGS);
    s.solver.max_iterations = INT_MAX - 1; /* the largest cap: gn converges long before it */
    TK_CHECK_STATUS(trical_calibrate(small, N_SMALL, &s, work, sizeof work, NULL, &res), TRICAL_OK);
}

typedef struct {
    int calls, last, cap, cancel_at, in_order;
} counter;

static int count_progress(void *context, int iteration, int max_iterations) {
    counter *c = context;
    c->calls++;
    if (iteration < c->last || iteration > c->last + 1) c->in_order = 0; /* ml repeats gn's last */
    c->last = iteration;
    c->cap = max_iterations;
    return c->cancel_at > 0 && iteration >= c->cancel_at;
}

static void test_progress(void) {
    const trical_method methods[4] = {TRICAL_METHOD_PAPER, TRICAL_METHOD_QUARTIC, TRICAL_METHOD_GN, TRICAL_METHOD_ML};
    for (int i = 0; i < 4; i++) {
        const char *name = trical_method_name(methods[i]);
        trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, methods[i]);
        s.model = TRICAL_MODEL_FULL;
        trical_result plain, watched, cancelled;
        const trical_status st = trical_calibrate(small, N_SMALL, &s, work, sizeof work, NULL, &plain);
        TK_CHECK_MSG(st == TRICAL_OK, "%s: %s", name, trical_status_str(st));
        TK_CHECK(s.progress == NULL && s.progress_context == NULL); /* the default: none */

        counter c = {0, 0, 0, 0, 1};
        s.progress = count_progress;
        s.progress_context = &c;
        TK_CHECK_STATUS(trical_calibrate(small, N_SMALL, &s, work, sizeof work, NULL, &watched), st);
        TK_CHECK_MSG(memcmp(plain.matrix, watched.matrix, sizeof plain.matrix) == 0 &&
                         memcmp(plain.offset, watched.offset, sizeof plain.offset) == 0 &&
                         plain.report.iterations == watched.report.iterations,
                     "%s: a callback that returns 0 changed the result", name);
        /* Called before each iteration: the last call is the iteration that stopped (gradient or
         * relative decrease break inside it) or, for ml, one past it. */
        TK_CHECK_MSG(c.in_order && c.calls >= 1 && c.last >= plain.report.iterations && c.last <= plain.report.iterations + 1,
                     "%s: %d calls, last %d, %d iterations", name, c.calls, c.last, plain.report.iterations);
        TK_CHECK_INT(c.cap, s.solver.max_iterations);

        if (plain.report.iterations < 3) continue;
        counter k = {0, 0, 0, 3, 1};
        s.progress_context = &k;
        TK_CHECK_STATUS(trical_calibrate(small, N_SMALL, &s, work, sizeof work, NULL, &cancelled),
                        TRICAL_ERROR_CANCELLED);
        TK_CHECK_INT(cancelled.report.stop_reason, TRICAL_STOP_CANCELLED);
        TK_CHECK_INT(cancelled.report.iterations, 2);
        TK_CHECK_INT(cancelled.report.converged, 0);
        TK_CHECK_INT(k.last, 3); /* stopped there: no further model tried (AUTO would) */
    }
    TK_CHECK(strcmp(trical_stop_reason_name(TRICAL_STOP_CANCELLED), "cancelled") == 0);
    TK_CHECK(strstr(trical_status_str(TRICAL_ERROR_CANCELLED), "cancel") != NULL);
}

static void test_huge_scale(void) {
    /* 1e150 in double: squares 1e300, cubes of the central sums overflow without the scaling.
     * float: 1e30 (squares overflow float at 1.8e19). */
    const double factor = sizeof(trical_real) == sizeof(double) ? 1e150 : 1e30;
    static trical_real big[3 * N_SMALL];
    for (size_t i = 0; i < 3 * N_SMALL; i++) big[i] = (trical_real)(small[i] * factor);
    const trical_method methods[3] = {TRICAL_METHOD_ELLIPSOID, TRICAL_METHOD_GN, TRICAL_METHOD_ML};
    for (int i = 0; i < 3; i++) {
        trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, methods[i]);
        trical_result a, b;
        TK_CHECK_STATUS(trical_calibrate(small, N_SMALL, &s, work, sizeof work, NULL, &a), TRICAL_OK);
        const trical_status st = trical_calibrate(big, N_SMALL, &s, work, sizeof work, NULL, &b);
        TK_CHECK_MSG(st == TRICAL_OK, "%s x %g: %s (reasons %x, rms %g, se %g)", trical_method_name(methods[i]), factor,
                     trical_status_str(st), b.refusing, (double)b.residuals.rms, (double)b.uncertainty.relative_se);
        /* Same calibration up to the factor: rounding of the scaled problem, a few ulps of the
         * solver's tolerance (1e-6 relative is 1000x the double noise of the fit, and 10x float's). */
        double tol = sizeof(trical_real) == sizeof(double) ? 1e-6 : 1e-3;
        for (int r = 0; r < 3; r++) {
            TK_CHECK_MSG(fabs((double)b.offset[r] / factor - (double)a.offset[r]) <= tol * 1000,
                         "%s: offset %d %g vs %g", trical_method_name(methods[i]), r, (double)b.offset[r] / factor,
                         (double)a.offset[r]);
            for (int c = 0; c < 3; c++)
                TK_CHECK(fabs((double)b.matrix[r][c] * factor - (double)a.matrix[r][c]) <= tol / 1000 * 2);
        }
    }
}

static void test_large_n_summation(void) {
    const int is_float = sizeof(trical_real) == sizeof(float);
    const size_t n = is_float ? 4000000 : 200000;
    trical_real *y = malloc(3 * n * sizeof *y);
    TK_CHECK(y != NULL);
    if (!y) return;
    tk_rng r;
    tk_rng_seed(&r, 20000);
    tk_sensor sensor;
    tk_sensor_mag(&r, 300, 20000.0 / 300.0, &sensor); /* |b| = 20000 counts, field 300 counts */
    tk_readings(&r, &sensor, &tk_full_sphere, 0.01, n, NULL, y, NULL);
    double M[3][3], b[3];
    tk_sensor_truth(&sensor, TRICAL_CANONICAL_SYMMETRIC, M, b);
    const trical_method methods[2] = {TRICAL_METHOD_ELLIPSOID, TRICAL_METHOD_GN};
    for (int i = 0; i < 2; i++) {
        trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, methods[i]);
        trical_result res;
        const trical_status st = trical_calibrate(y, n, &s, NULL, 0, NULL, &res);
        TK_CHECK_MSG(st == TRICAL_OK, "%s, N = %zu: %s", trical_method_name(methods[i]), n, trical_status_str(st));
        /* The offset's noise is ~3 counts / sqrt(N) and float rounding of 20000 counts ~0.002
         * counts: 1 count is far above both and far below the 116 counts of plain sums. */
        double err = 0;
        for (int k = 0; k < 3; k++) err = fmax(err, fabs((double)res.offset[k] - b[k]));
        TK_CHECK_MSG(err <= 1.0, "%s, N = %zu: offset %g counts off", trical_method_name(methods[i]), n, err);
    }
    free(y);
}

static void test_clipped_counts_readings(void) {
    enum { N = 2000 };
    static trical_real y[3 * N];
    tk_rng r;
    tk_sensor sensor;
    tk_rng_seed(&r, 25);
    tk_sensor_accel(&r, 16384.0, &sensor);
    tk_readings(&r, &sensor, &tk_full_sphere, 0.002, N, NULL, y, NULL);
    const double rail = 0.66 * 16384;
    size_t readings = 0, pairs = 0;
    for (size_t k = 0; k < N; k++) {
        int at = 0;
        for (int i = 0; i < 3; i++) {
            double v = floor((double)y[3 * k + i] + 0.5);
            v = v > rail ? rail : v < -rail ? -rail : v;
            y[3 * k + i] = (trical_real)v;
            at += fabs(v) == rail;
        }
        readings += at > 0;
        pairs += (size_t)at;
    }
    TK_CHECK(pairs > readings + N / 20); /* many clipped readings at more than one rail */
    const trical_method methods[2] = {TRICAL_METHOD_GN, TRICAL_METHOD_ELLIPSOID}; /* no workspace */
    for (int m = 0; m < 2; m++) {
        trical_settings s = trical_settings_default(TRICAL_SENSOR_ACCEL, methods[m]);
        trical_result res;
        const trical_status st = trical_calibrate(y, N, &s, NULL, 0, NULL, &res);
        TK_CHECK_MSG(st == TRICAL_OK || st == TRICAL_ERROR_REFUSED, "%s: %s", trical_method_name(methods[m]), trical_status_str(st));
        TK_CHECK(res.reasons & TRICAL_REASON_CLIPPING);
        TK_CHECK_MSG(res.clipping.clipped == readings, "%s: clipped %zu, %zu readings at a rail (%zu pairs) of %d",
                     trical_method_name(methods[m]), res.clipping.clipped, readings, pairs, N);
    }
}

static void test_out_of_range(void) {
    trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result res;
    static trical_real y[3 * N_SMALL];
    /* 2^RANGE_EXP, and 2^-RANGE_EXP: the edges calibrate; beyond them, the status says why. */
    trical_real edge = 1;
    for (int k = 0; k < TRICAL_RANGE_EXP; k++) edge *= 2;
    double peak = 0;
    for (size_t i = 0; i < 3 * N_SMALL; i++) peak = fmax(peak, fabs((double)small[i]));
    const trical_real factors[4] = {edge / (trical_real)(2 * peak), 1 / edge / (trical_real)(peak / 2),
                                    2 * edge / (trical_real)peak, 1 / edge / (trical_real)(4 * peak)};
    for (int f = 0; f < 4; f++) {
        for (size_t i = 0; i < 3 * N_SMALL; i++) y[i] = small[i] * factors[f];
        const trical_status st = trical_calibrate(y, N_SMALL, &s, work, sizeof work, NULL, &res);
        if (f < 2)
            TK_CHECK_MSG(st == TRICAL_OK, "x %g: %s", (double)factors[f], trical_status_str(st));
        else
            TK_CHECK_STATUS(st, TRICAL_ERROR_OUT_OF_RANGE);
        TK_CHECK(f < 2 ? res.verdict == TRICAL_VERDICT_GOOD : res.verdict == TRICAL_VERDICT_REFUSED);
    }
}

int main(void) {
    make_small();
    test_workspace_overflow();
    test_iteration_cap();
    test_progress();
    test_huge_scale();
    test_large_n_summation();
    test_clipped_counts_readings();
    test_out_of_range();
    return tk_finish("test_hostile");
}
