/**
 * @file test_stream.c
 * @brief The stream calibrator (src/stream.c): bounded memory laid out in the caller's block,
 *        readings refused whole, a block that can be copied as it is, the cells kept even,
 *        coverage that grows as the sensor turns, and a calibration close to that of every
 *        reading (synthetic truth: tk_fresh_rms against the noise floor).
 */
#include "testkit.h"

#include <math.h>
#include <string.h>

enum { N = 6000, CAPACITY = 256 };
static trical_real readings[3 * N];
static trical_real memory_a[TRICAL_STREAM_BYTES(CAPACITY) / sizeof(trical_real) + 1];
static trical_real memory_b[TRICAL_STREAM_BYTES(CAPACITY) / sizeof(trical_real) + 1];

static void test_layout_and_refusals(void) {
    trical_stream *s = NULL;
    TK_CHECK_INT((int)trical_stream_capacity(sizeof memory_a), CAPACITY);
    TK_CHECK(trical_stream_bytes(CAPACITY) == TRICAL_STREAM_BYTES(CAPACITY));
    TK_CHECK(trical_stream_bytes((size_t)-1) == 0); /* overflow */
    TK_CHECK_STATUS(trical_stream_init(NULL, sizeof memory_a, &s), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(trical_stream_init(memory_a, TRICAL_STREAM_BYTES(TRICAL_STREAM_MIN_CAPACITY - 1), &s),
                    TRICAL_ERROR_WORKSPACE_TOO_SMALL);
    TK_CHECK_STATUS(trical_stream_init((char *)memory_a + 1, sizeof memory_a - 1, &s),
                    TRICAL_ERROR_WORKSPACE_MISALIGNED);
    TK_CHECK_STATUS(trical_stream_init(memory_a, sizeof memory_a, &s), TRICAL_OK);
    TK_CHECK((void *)s == (void *)memory_a); /* everything lives in the caller's block */
    const trical_real bad[3] = {1, (trical_real)NAN, 0};
    TK_CHECK_STATUS(trical_stream_add(s, bad), TRICAL_ERROR_NONFINITE_INPUT);
    TK_CHECK_INT((int)trical_stream_seen(s), 0);
    trical_result r;
    TK_CHECK_STATUS(trical_stream_calibrate(s, NULL, NULL, 0, &r), TRICAL_ERROR_TOO_FEW_SAMPLES);
}

/* A full-sphere magnetometer, fed reading by reading: memory fixed, the cells even, the block
 * copyable, the calibration within 5 % of every reading's (both against the noise floor). */
static void test_full_sphere(void) {
    tk_rng rng;
    tk_rng_seed(&rng, 11);
    tk_sensor sensor;
    tk_sensor_mag(&rng, 300, 2, &sensor);
    const double sigma = 0.01;
    tk_readings(&rng, &sensor, &tk_full_sphere, sigma, N, NULL, readings, NULL);
    trical_stream *s;
    TK_CHECK_STATUS(trical_stream_init(memory_a, sizeof memory_a, &s), TRICAL_OK);
    trical_real previous = 0, fraction = 0, gap = 0, dir[3];
    for (size_t k = 0; k < N; k++) {
        TK_CHECK_STATUS(trical_stream_add(s, readings + 3 * k), TRICAL_OK);
        if (k == 999) {
            memcpy(memory_b, memory_a, sizeof memory_a); /* a copy goes on as the original does */
            trical_stream_coverage(s, &previous, NULL, NULL);
        }
    }
    TK_CHECK_INT((int)trical_stream_count(s), CAPACITY);
    TK_CHECK_INT((int)trical_stream_seen(s), N);
    trical_stream_coverage(s, &fraction, &gap, dir);
    TK_CHECK_MSG(fraction > (trical_real)0.9 && fraction >= previous, "coverage %g (at 1000: %g)", (double)fraction,
                 (double)previous);
    TK_CHECK_MSG(gap < 40, "gap %g degrees", (double)gap);

    trical_stream *copy = (trical_stream *)(void *)memory_b;
    for (size_t k = 1000; k < N; k++) trical_stream_add(copy, readings + 3 * k);
    TK_CHECK(memcmp(trical_stream_readings(copy), trical_stream_readings(s), 3 * CAPACITY * sizeof(trical_real)) == 0);

    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result stream, all;
    TK_CHECK_STATUS(trical_stream_calibrate(s, &st, NULL, 0, &stream), TRICAL_OK);
    TK_CHECK_STATUS(trical_calibrate(readings, N, &st, NULL, 0, NULL, &all), TRICAL_OK);
    TK_CHECK_INT(stream.verdict, TRICAL_VERDICT_GOOD);
    /* With 256 readings and 9 parameters the floor is reached to about sqrt(1 + 9/256) = 1.018;
     * 5 % leaves room for one sensor's chi-square scatter (bench/bench_stream.py: mean 1.016). */
    tk_rng fresh;
    tk_rng_seed(&fresh, 99);
    const double e_stream = tk_fresh_rms(&fresh, &stream, &sensor, sigma, 20000);
    tk_rng_seed(&fresh, 99);
    const double e_all = tk_fresh_rms(&fresh, &all, &sensor, sigma, 20000);
    TK_CHECK_MSG(e_stream <= 1.05 * e_all, "fresh RMS: stream %g, all %g", e_stream, e_all);
}

/* A user who dwelt: 5000 readings within a few degrees, then 1000 over the sphere. The
 * buffer keeps the sphere (cells even), where the first 256 readings are one blob. */
static void test_dwelling(void) {
    tk_rng rng;
    tk_rng_seed(&rng, 12);
    tk_sensor sensor;
    tk_sensor_mag(&rng, 300, 2, &sensor);
    const tk_coverage blob = {0.05, {0, 0, 1}};
    tk_readings(&rng, &sensor, &blob, 0.01, 5000, NULL, readings, NULL);
    tk_readings(&rng, &sensor, &tk_full_sphere, 0.01, 1000, NULL, readings + 3 * 5000, NULL);
    trical_stream *s;
    TK_CHECK_STATUS(trical_stream_init(memory_a, sizeof memory_a, &s), TRICAL_OK);
    for (size_t k = 0; k < N; k++) trical_stream_add(s, readings + 3 * k);
    trical_real fraction;
    trical_stream_coverage(s, &fraction, NULL, NULL);
    TK_CHECK_MSG(fraction > (trical_real)0.85, "coverage %g", (double)fraction);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result r;
    TK_CHECK_STATUS(trical_stream_calibrate(s, &st, NULL, 0, &r), TRICAL_OK);
    trical_result first;
    TK_CHECK_STATUS(trical_calibrate(readings, CAPACITY, &st, NULL, 0, NULL, &first), TRICAL_ERROR_REFUSED);
}

/* A long recording (60 000 readings, a sensor turned over the sphere again and again): the readings
 * held are spread over the whole of it in time, in the order they came (each cell a uniform sample
 * of its history: every tenth of the recording holds about a tenth of them, binomially about
 * 25.6 +- 4.8 of 256), not the latest ones. */
enum { LONG_N = 60000 };
static trical_real long_log[3 * LONG_N];

static void test_time_spread(void) {
    tk_rng rng;
    tk_rng_seed(&rng, 13);
    tk_sensor sensor;
    tk_sensor_mag(&rng, 300, 2, &sensor);
    tk_readings(&rng, &sensor, &tk_full_sphere, 0.01, LONG_N, NULL, long_log, NULL);
    trical_stream *s;
    TK_CHECK_STATUS(trical_stream_init(memory_a, sizeof memory_a, &s), TRICAL_OK);
    for (size_t k = 0; k < LONG_N; k++) trical_stream_add(s, long_log + 3 * k);
    const size_t held = trical_stream_count(s);
    TK_CHECK_INT((int)held, CAPACITY);
    const trical_real *y = trical_stream_readings(s);
    size_t tenth[10] = {0}, at = 0;
    int ordered = 1;
    for (size_t j = 0; j < held; j++) {
        size_t k = at;
        while (k < LONG_N && memcmp(long_log + 3 * k, y + 3 * j, 3 * sizeof *y) != 0) k++;
        ordered &= k < LONG_N; /* found after the one before: time order */
        if (k == LONG_N) break;
        tenth[k * 10 / LONG_N]++;
        at = k + 1;
    }
    TK_CHECK_MSG(ordered, "the readings held are not in the order they came");
    for (int t = 0; t < 10; t++)
        TK_CHECK_MSG(tenth[t] >= 10 && tenth[t] <= 45, "tenth %d of the recording holds %zu of %zu readings", t,
                     tenth[t], held);
}

/* trical_stream_settled: a calibration is settled against itself and against one within two of its
 * standard errors, not against one three away, nor when refused; NULL is never settled. */
static void test_settled(void) {
    tk_rng rng;
    tk_rng_seed(&rng, 14);
    tk_sensor sensor;
    tk_sensor_mag(&rng, 300, 2, &sensor);
    tk_readings(&rng, &sensor, &tk_full_sphere, 0.01, 2000, NULL, readings, NULL);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result a, b;
    TK_CHECK_STATUS(trical_calibrate(readings, 2000, &st, NULL, 0, NULL, &a), TRICAL_OK);
    b = a;
    TK_CHECK(trical_stream_settled(&a, &b, &st, 2));
    b.offset[1] += (trical_real)1.9 * b.uncertainty.offset[1];
    TK_CHECK(trical_stream_settled(&a, &b, &st, 2));
    b.offset[1] += (trical_real)1.2 * b.uncertainty.offset[1];
    TK_CHECK(!trical_stream_settled(&a, &b, &st, 2));
    b = a;
    b.matrix[0][2] -= 3 * b.uncertainty.matrix[0][2];
    TK_CHECK(!trical_stream_settled(&a, &b, &st, 2));
    b = a;
    b.verdict = TRICAL_VERDICT_REFUSED;
    TK_CHECK(!trical_stream_settled(&a, &b, &st, 2));
    b = a;
    b.coverage.gap_deg = st.judgment.coverage_gap_deg + 1;
    TK_CHECK(!trical_stream_settled(&a, &b, &st, 2));
    TK_CHECK(!trical_stream_settled(NULL, &b, &st, 2));
    trical_stream_coverage(NULL, NULL, NULL, NULL); /* NULL is no stream: nothing to read */
}

int main(void) {
    test_layout_and_refusals();
    test_full_sphere();
    test_dwelling();
    test_time_spread();
    test_settled();
    return tk_finish("test_stream");
}
