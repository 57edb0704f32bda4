/**
 * @file fuzz_calibrate.c
 * @brief libFuzzer harness over the C API: trical_calibrate() (every method, sensor, model,
 *        canonical form), trical_apply(), the stream calibrator and the static-pose detector
 *        on arbitrary bytes.
 *
 * Input layout: byte 0 method, 1 sensor, 2 model, 3 canonical, 4 lambda exponent, then
 * doubles (raw bits: NaN, Inf, denormals and 1e300 included) as readings. Iteration caps
 * (paper/quartic 200, gn/ml 20) keep it at thousands of executions per second; the workspace
 * is heap memory of exactly trical_workspace_size() bytes, so that ASan sees any write past it.
 *
 * Build (clang): cmake -DTRICAL_FUZZ=ON, or tests/fuzz/run.sh. Without libFuzzer,
 * fuzz_replay.c links this file and runs it on every file of tests/fuzz/corpus (ctest).
 */
#include "trical.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define FUZZ_MAX_READINGS 400

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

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
    s.lambda = (trical_real)(1 << (data[4] % 8)) / 16;
    s.max_iterations = (method == TRICAL_METHOD_PAPER || method == TRICAL_METHOD_QUARTIC) ? 200 : 20;
    const size_t bytes = trical_workspace_size(n, method);
    void *work = bytes ? malloc(bytes) : NULL;
    trical_result r;
    const trical_status st = trical_calibrate(y, n, &s, work, bytes, NULL, &r);
    if (st == TRICAL_OK && n > 0) {
        trical_real out[3];
        trical_apply(&r, 1, y, out);
    }
    free(work);

    /* The stream calibrator in a small fixed block. */
    static double memory_words[TRICAL_STREAM_BYTES(64) / sizeof(double) + 1];
    unsigned char *memory = (unsigned char *)memory_words; /* aligned for trical_real and size_t */
    trical_stream *stream = NULL;
    if (trical_stream_init(memory, TRICAL_STREAM_BYTES(64), &stream) == TRICAL_OK) {
        for (size_t k = 0; k < n; k++) (void)trical_stream_add(stream, y + 3 * k);
        trical_real fraction, gap, dir[3];
        trical_stream_coverage(stream, &fraction, &gap, dir);
    }
    /* The static-pose detector. */
    trical_static_settings ss = trical_static_settings_default(4 + data[4] % 16);
    trical_static_interval iv[8];
    trical_static_report report;
    (void)trical_static_detect(y, NULL, n, &ss, iv, 8, &report);
    free(y);
    return 0;
}
