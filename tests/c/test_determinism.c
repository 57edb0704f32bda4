/**
 * @file test_determinism.c
 * @brief Two runs on the same input produce identical bytes: the trical_result and
 *        the cost trace, for every method and both sensors.
 *
 * The runs differ in everything that must not matter: the result structs and the trace
 * arrays are pre-filled with different garbage (trical_calibrate zeroes the result first:
 * without that a padding byte or field it forgets to write would differ), so is the
 * workspace (a read of workspace memory before it is written shows up), and so is the stack
 * below the caller's frame (a read of an uninitialised local shows up: trical_calibrate's
 * zeroing cannot hide that). The comparison is shown to see a change of one reading by a few ulps.
 * No tolerance: the library has no global state and is built without FMA contraction, so
 * the same binary on the same input must give the same bits.
 */
#include "testkit.h"
#include "solver.h"
#include "descent.h"

#include <stdio.h>
#include <string.h>

#define N_SAMPLES 80
#define TRACE_CAP 100001

static trical_real samples[3 * N_SAMPLES];
static trical_real workspace[2][4 * TRICAL_X_SIZE(N_SAMPLES)];
static trical_real cost[2][TRACE_CAP], other[2][TRACE_CAP];

/* Fills the stack below this frame with byte: the next call's locals start as that garbage. */
static void paint_stack(unsigned char byte) {
    volatile unsigned char area[64 * 1024];
    for (size_t i = 0; i < sizeof area; i++) area[i] = byte;
}

static void run_twice(const char *what, trical_sensor sensor, trical_method method, trical_canonical canonical) {
    trical_result res[2];
    trical_trace tr[2];
    trical_status st[2];
    trical_settings s = trical_settings_default(sensor, method);
    s.canonical = canonical;
    const unsigned char fill[2] = {0x00, 0xA5};
    for (int run = 0; run < 2; run++) {
        memset(&res[run], fill[run], sizeof res[run]);
        memset(workspace[run], fill[run] ^ 0x5A, sizeof workspace[run]);
        memset(cost[run], fill[run], sizeof cost[run]);
        memset(other[run], fill[run] ^ 0xFF, sizeof other[run]);
        tr[run].cost = cost[run];
        tr[run].cost_other = other[run];
        tr[run].capacity = TRACE_CAP;
        tr[run].length = (size_t)run * 12345; /* the library sets it */
        paint_stack(fill[run] ^ 0x3C);
        st[run] = trical_calibrate(samples, N_SAMPLES, &s, workspace[run], sizeof workspace[run], &tr[run], &res[run]);
    }
    TK_CHECK_MSG(st[0] == st[1], "%s %s: statuses differ (%d, %d)", what, trical_method_name(method), st[0], st[1]);
    TK_CHECK_MSG(memcmp(&res[0], &res[1], sizeof res[0]) == 0, "%s %s: the two trical_result differ", what,
                 trical_method_name(method));
    TK_CHECK_MSG(tr[0].length == tr[1].length, "%s %s: trace lengths differ (%zu, %zu)", what,
                 trical_method_name(method), tr[0].length, tr[1].length);
    size_t len = tr[0].length < tr[1].length ? tr[0].length : tr[1].length;
    TK_CHECK(memcmp(cost[0], cost[1], len * sizeof cost[0][0]) == 0);
    TK_CHECK(memcmp(other[0], other[1], len * sizeof other[0][0]) == 0);
    /* Not vacuous: the solvers ran and (iterative ones) recorded something. */
    if (st[0] == TRICAL_OK && method != TRICAL_METHOD_ELLIPSOID) {
        TK_CHECK(res[0].report.iterations > 0 || sensor == TRICAL_SENSOR_MAG);
        TK_CHECK(tr[0].length >= 1);
    }
    printf("  %-13s %-9s %-5s status %d, %d iterations, trace %zu entries: %s\n", what, trical_method_name(method),
           canonical == TRICAL_CANONICAL_SYMMETRIC ? "sym" : "upper", st[0], res[0].report.iterations, tr[0].length,
           memcmp(&res[0], &res[1], sizeof res[0]) == 0 ? "identical" : "DIFFERENT");
}

/* The comparison can fail: one reading a few ulps away changes the result's bytes. */
static void test_sensitive(trical_method method) {
    trical_result res[2];
    const trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, method);
    for (int run = 0; run < 2; run++) {
        if (run) samples[0] += samples[0] * 4 * TRICAL_EPS + TRICAL_EPS; /* a few ulps */
        memset(&res[run], 0, sizeof res[run]);
        trical_calibrate(samples, N_SAMPLES, &s, workspace[run], sizeof workspace[run], NULL, &res[run]);
    }
    TK_CHECK_MSG(memcmp(&res[0], &res[1], sizeof res[0]) != 0, "%s: a changed reading left the result's bytes alike",
                 trical_method_name(method));
}

int main(void) {
    for (int sensor = 0; sensor < 2; sensor++) {
        tk_rng r;
        tk_sensor s;
        tk_rng_seed(&r, 4040 + (uint64_t)sensor);
        if (sensor)
            tk_sensor_mag(&r, 1000.0, 3.0, &s);
        else
            tk_sensor_accel(&r, 16384.0, &s);
        tk_readings(&r, &s, &tk_full_sphere, 0.01, N_SAMPLES, NULL, samples, NULL);
        for (int m = 0; m < TRICAL_METHOD_COUNT; m++) {
            if (!trical_solver_find((trical_method)m)) continue; /* a method not built in (yet) */
            run_twice(sensor ? "magnetometer" : "accelerometer", sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL,
                      (trical_method)m, m == TRICAL_METHOD_PAPER ? TRICAL_CANONICAL_UPPER_TRIANGULAR
                                                                 : TRICAL_CANONICAL_SYMMETRIC);
        }
        run_twice(sensor ? "magnetometer" : "accelerometer", sensor ? TRICAL_SENSOR_MAG : TRICAL_SENSOR_ACCEL,
                  TRICAL_METHOD_PAPER, TRICAL_CANONICAL_SYMMETRIC);
    }
    for (int m = 0; m < TRICAL_METHOD_COUNT; m++)
        if (trical_solver_find((trical_method)m)) test_sensitive((trical_method)m);
    return tk_finish("test_determinism");
}
