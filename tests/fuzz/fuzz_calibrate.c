/**
 * @file fuzz_calibrate.c
 * @brief libFuzzer harness over the C API: trical_calibrate() (every method, sensor, model,
 *        canonical form, robust mode), trical_apply(), the stream calibrator, the static-pose
 *        detector and the yaw model (trical_calibrate_yaw, the readings one on as the up directions)
 *        on arbitrary bytes, and the invariants each result must hold.
 *
 * Input layout: byte 0 method, 1 sensor, 2 model, 3 canonical, 4 lambda exponent (bits 0-2) and
 * robust mode (the rest, mod 3), then doubles (raw bits: NaN, Inf, denormals and 1e300 included)
 * as readings. Iteration caps (paper/quartic 200, gn/ml 20) keep it at thousands of executions
 * per second; the workspace is heap memory of exactly trical_workspace_size() bytes, so that ASan
 * sees any write past it.
 *
 * Invariants (a failure prints which and aborts, which libFuzzer reports as a crash):
 *  - status and verdict agree: TRICAL_OK is good (no reason) or usable (a reason, none refusing);
 *    TRICAL_ERROR_REFUSED is refused with a refusing reason among the reasons; any other status is
 *    refused with no reason;
 *  - counts within N: samples = N, clipped, rejected <= N, unique_samples <= N, cells hit <= 106;
 *  - finite outputs where a calibration was computed (OK or refused): M, b, the fitted field (a
 *    refused collapse's may be infinite), the errors before and after, coverage in [0, 1];
 *    standard errors not negative; trical_apply() finite on each reading;
 *  - the same bits on a rerun, with the workspace holding other bytes;
 *  - the stream: count = min(readings added, capacity), seen = readings added, its coverage in
 *    range, and its calibration the same invariants over its count;
 *  - the yaw model: the same invariants and bits on a rerun; its verdict never good, yaw_only among its
 *    reasons, its tilts and headings' gap in range;
 *  - the static detector: intervals in order, within the log, each at least min_samples long and
 *    whole blocks; finite means, non-negative spreads; as many as the report says; the same bits
 *    on a rerun.
 *
 * Build (clang): cmake -DTRICAL_FUZZ=ON, or tests/fuzz/run.sh (which instruments the library
 * too). Without libFuzzer, fuzz_replay.c links this file and runs it on every file of
 * tests/fuzz/corpus and tests/fuzz/crashes (ctest fuzz_corpus), the invariants included.
 */
#include "trical.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FUZZ_MAX_READINGS 400
#define FUZZ_STREAM_CAPACITY 64
#define FUZZ_INTERVALS 8

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The part being checked, for the message of a failed invariant. */
static const char *part = "";

#define REQUIRE(cond)                                                                                              \
    do {                                                                                                           \
        if (!(cond)) fail(#cond, __LINE__);                                                                        \
    } while (0)

static void fail(const char *what, int line) {
    fprintf(stderr, "fuzz_calibrate.c:%d: %s: invariant failed: %s\n", line, part, what);
    abort();
}

static int finite(const trical_real *x, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

static int not_negative(const trical_real *x, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (x[i] < 0) return 0;
    return 1;
}

/* The invariants of a trical_calibrate() result r of n readings y with status st. */
static void check_result(trical_status st, const trical_result *r, const trical_real *y, size_t n) {
    const unsigned all = (1u << TRICAL_REASON_COUNT) - 1;
    REQUIRE((r->reasons & ~all) == 0 && (r->refusing & ~r->reasons) == 0);
    if (st == TRICAL_OK) {
        REQUIRE(r->refusing == 0);
        REQUIRE(r->verdict == (r->reasons ? TRICAL_VERDICT_USABLE : TRICAL_VERDICT_GOOD));
    } else if (st == TRICAL_ERROR_REFUSED) {
        REQUIRE(r->verdict == TRICAL_VERDICT_REFUSED && r->refusing != 0);
    } else {
        REQUIRE(r->verdict == TRICAL_VERDICT_REFUSED && r->reasons == 0 && r->refusing == 0);
    }
    for (int k = 0; k < TRICAL_REASON_COUNT; k++) /* a reason names its test; no other does */
        REQUIRE((r->cause[k] != TRICAL_CAUSE_NONE) == ((r->reasons >> k & 1u) != 0) &&
                (unsigned)r->cause[k] < (unsigned)TRICAL_CAUSE_COUNT);
    if (st == TRICAL_ERROR_INVALID_SETTINGS) return;
    REQUIRE(r->samples == n);
    REQUIRE(r->clipping.clipped <= n && r->robust.rejected <= n && r->uncertainty.unique_samples <= n);
    REQUIRE(r->coverage.cells_hit >= 0 && r->coverage.cells_hit <= TRICAL_COVERAGE_CELLS);
    REQUIRE(r->report.iterations >= 0);
    if (st != TRICAL_OK && st != TRICAL_ERROR_REFUSED) return;
    REQUIRE(finite(&r->matrix[0][0], 9) && finite(r->offset, 3));
    /* A collapse (refused) may leave an axis of the ellipsoid infinite. */
    REQUIRE(r->field_magnitude > 0 && (st == TRICAL_ERROR_REFUSED || isfinite(r->field_magnitude)));
    REQUIRE(isfinite(r->residuals.magnitude_rms_before) && r->residuals.magnitude_rms_before >= 0);
    REQUIRE(isfinite(r->residuals.magnitude_rms_after) && r->residuals.magnitude_rms_after >= 0);
    REQUIRE(r->coverage.fraction >= 0 && r->coverage.fraction <= 1);
    REQUIRE(not_negative(&r->uncertainty.matrix[0][0], 9) && not_negative(r->uncertainty.offset, 3));
    for (size_t k = 0; k < n; k++) {
        trical_real out[3];
        trical_apply(r, 1, y + 3 * k, out);
        REQUIRE(finite(out, 3));
    }
}

/* trical_calibrate() twice, the second time with a workspace full of other bytes: the same bits. */
static void calibrate_twice(const trical_real *y, size_t n, const trical_settings *s) {
    const size_t bytes = trical_workspace_size(n, s->method);
    void *work = bytes ? malloc(bytes) : NULL;
    if (bytes && !work) return;
    trical_result a, b;
    part = "trical_calibrate";
    const trical_status st = trical_calibrate(y, n, s, work, bytes, NULL, &a);
    check_result(st, &a, y, n);
    if (work) memset(work, 0xA5, bytes);
    REQUIRE(trical_calibrate(y, n, s, work, bytes, NULL, &b) == st);
    REQUIRE(memcmp(&a, &b, sizeof a) == 0);
    free(work);
}

static void fuzz_stream(const trical_real *y, size_t n, const trical_settings *s) {
    static double memory_words[TRICAL_STREAM_BYTES(FUZZ_STREAM_CAPACITY) / sizeof(double) + 1];
    unsigned char *memory = (unsigned char *)memory_words; /* aligned for trical_real and size_t */
    trical_stream *stream = NULL;
    part = "the stream";
    REQUIRE(trical_stream_init(memory, TRICAL_STREAM_BYTES(FUZZ_STREAM_CAPACITY), &stream) == TRICAL_OK);
    const size_t capacity = trical_stream_capacity(TRICAL_STREAM_BYTES(FUZZ_STREAM_CAPACITY));
    size_t added = 0;
    for (size_t k = 0; k < n; k++) {
        const trical_status st = trical_stream_add(stream, y + 3 * k);
        REQUIRE(st == (finite(y + 3 * k, 3) ? TRICAL_OK : TRICAL_ERROR_NONFINITE_INPUT));
        added += st == TRICAL_OK;
    }
    const size_t count = trical_stream_count(stream);
    REQUIRE(trical_stream_seen(stream) == added && count == (added < capacity ? added : capacity));
    trical_real fraction, gap, dir[3];
    trical_stream_coverage(stream, &fraction, &gap, dir);
    REQUIRE(fraction >= 0 && fraction <= 1 && gap >= 0 && gap <= 180);
    const size_t bytes = trical_workspace_size(count, s->method);
    void *work = bytes ? malloc(bytes) : NULL;
    if (bytes && !work) return;
    trical_result r;
    const trical_status st = trical_stream_calibrate(stream, s, work, bytes, &r);
    check_result(st, &r, trical_stream_readings(stream), count);
    free(work);
}

/* The yaw model (trical_calibrate_yaw): readings y, the up directions the readings one on, a dip from the
 * input (some beyond the range), the yaw model or auto; twice, the same bits; its own measures in range. */
static void fuzz_yaw(const trical_real *y, const trical_real *up, size_t n, const trical_settings *base,
                     uint8_t byte) {
    trical_settings s = *base;
    s.sensor = TRICAL_SENSOR_MAG;
    s.model = byte & 1 ? TRICAL_MODEL_YAW : TRICAL_MODEL_AUTO;
    const trical_real dip = (trical_real)((int)(byte >> 1) * 3 - 190) / 2; /* -95 .. 95.5 degrees */
    const size_t bytes = trical_workspace_size(n, s.method);
    void *work = bytes ? malloc(bytes) : NULL;
    if (bytes && !work) return;
    trical_result a, b;
    part = "trical_calibrate_yaw";
    const trical_status st = trical_calibrate_yaw(y, up, n, dip, &s, work, bytes, NULL, &a);
    check_result(st, &a, y, n);
    if ((st == TRICAL_OK || st == TRICAL_ERROR_REFUSED) && a.model == TRICAL_MODEL_YAW) {
        REQUIRE(a.verdict != TRICAL_VERDICT_GOOD && (a.reasons & TRICAL_REASON_YAW_ONLY));
        REQUIRE(a.yaw.tilt_deg >= 0 && a.yaw.tilt_deg <= 180 && a.yaw.tilt_rms_deg >= 0 && a.yaw.tilt_rms_deg <= 180);
        REQUIRE(a.yaw.arc_gap_deg >= 0 && a.yaw.arc_gap_deg <= 360 && finite(a.yaw.up, 3));
    }
    if (work) memset(work, 0xA5, bytes);
    REQUIRE(trical_calibrate_yaw(y, up, n, dip, &s, work, bytes, NULL, &b) == st);
    REQUIRE(memcmp(&a, &b, sizeof a) == 0);
    free(work);
}

static void fuzz_static(const trical_real *y, const trical_real *gyro, size_t n, size_t window) {
    trical_static_settings ss = trical_static_settings_default(window);
    trical_static_interval iv[FUZZ_INTERVALS], again[FUZZ_INTERVALS];
    trical_static_report report, report_again;
    part = gyro ? "the static detector, with gyro" : "the static detector";
    memset(iv, 0, sizeof iv); /* and the padding bytes memcmp compares */
    memset(again, 0, sizeof again);
    memset(&report, 0, sizeof report);
    memset(&report_again, 0, sizeof report_again);
    REQUIRE(trical_static_detect(y, gyro, n, &ss, iv, FUZZ_INTERVALS, &report) == TRICAL_OK);
    REQUIRE(report.still_samples <= n && report.intervals <= report.blocks && report.blocks <= n / window);
    REQUIRE(isfinite(report.motion) && report.motion >= 0);
    size_t end = 0, still = 0;
    for (size_t k = 0; k < report.intervals && k < FUZZ_INTERVALS; k++) {
        REQUIRE(iv[k].start >= end && iv[k].count >= ss.min_samples && iv[k].count % window == 0);
        end = iv[k].start + iv[k].count;
        REQUIRE(end <= n);
        REQUIRE(finite(iv[k].mean, 3) && finite(iv[k].spread, 3) && not_negative(iv[k].spread, 3));
        still += iv[k].count;
    }
    if (report.intervals <= FUZZ_INTERVALS) REQUIRE(still == report.still_samples);
    REQUIRE(trical_static_detect(y, gyro, n, &ss, again, FUZZ_INTERVALS, &report_again) == TRICAL_OK);
    REQUIRE(memcmp(iv, again, sizeof iv) == 0 && memcmp(&report, &report_again, sizeof report) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 5) return 0;
    const size_t n = (size - 5) / (3 * sizeof(double)) < FUZZ_MAX_READINGS ? (size - 5) / (3 * sizeof(double))
                                                                          : FUZZ_MAX_READINGS;
    trical_real *y = malloc((3 * n + 3) * sizeof *y);
    if (!y) return 0;
    for (size_t i = 0; i < 3 * n; i++) {
        double d;
        memcpy(&d, data + 5 + i * sizeof d, sizeof d);
        y[i] = (trical_real)d;
    }
    const trical_method method = (trical_method)(data[0] % (TRICAL_METHOD_COUNT + 1)); /* one invalid */
    trical_settings s = trical_settings_default((trical_sensor)(data[1] % 2), method);
    s.model = (trical_model)(data[2] % TRICAL_MODEL_COUNT);
    s.canonical = (trical_canonical)(data[3] % 2);
    s.solver.lambda = (trical_real)(1 << (data[4] % 8)) / 16;
    s.robust.mode = (data[4] >> 3) % 3; /* off, on, auto */
    s.solver.max_iterations = (method == TRICAL_METHOD_PAPER || method == TRICAL_METHOD_QUARTIC) ? 200 : 20;
    calibrate_twice(y, n, &s);
    fuzz_stream(y, n, &s);
    /* The static detector: alone, and with the readings one reading on as the gyro. */
    const size_t window = 4 + data[4] % 16;
    fuzz_static(y, NULL, n, window);
    if (n > 1) fuzz_static(y, y + 3, n - 1, window);
    if (n > 1) fuzz_yaw(y, y + 3, n - 1, &s, data[3]);
    free(y);
    return 0;
}
