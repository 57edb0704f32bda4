#include "calibrate_readings.h"

#ifndef EXAMPLE_CAPACITY
#define EXAMPLE_CAPACITY 300
#endif

/* The method (CMake: EXAMPLE_METHOD): gn, the on-device path, unless measuring another. */
#ifndef EXAMPLE_METHOD
#define EXAMPLE_METHOD TRICAL_METHOD_GN
#endif
/* Workspace of that method for EXAMPLE_CAPACITY readings (gn needs none; C has no empty arrays). */
#ifndef EXAMPLE_WORKSPACE_REALS
#define EXAMPLE_WORKSPACE_REALS 1
#endif

const size_t example_capacity = EXAMPLE_CAPACITY;

/* The stream calibrator's memory: a fixed block, whatever the number of readings that pass. */
#ifndef EXAMPLE_STREAM_CAPACITY
#define EXAMPLE_STREAM_CAPACITY 256
#endif
static trical_real stream_memory[TRICAL_STREAM_BYTES(EXAMPLE_STREAM_CAPACITY) / sizeof(trical_real) + 1];

trical_status example_stream_calibrate(trical_sensor sensor, const float (*readings)[3], size_t n,
                                       trical_result *result, size_t *memory_bytes, trical_real *coverage) {
    trical_stream *stream;
    trical_status st = trical_stream_init(stream_memory, sizeof stream_memory, &stream);
    *memory_bytes = sizeof stream_memory;
    if (st != TRICAL_OK) return st;
    for (size_t k = 0; k < n; k++) { /* one reading at a time, as a sensor driver delivers them */
        const trical_real y[3] = {(trical_real)readings[k][0], (trical_real)readings[k][1], (trical_real)readings[k][2]};
        st = trical_stream_add(stream, y);
        if (st != TRICAL_OK) return st;
    }
    trical_stream_coverage(stream, coverage, NULL, NULL); /* known at every step; reported at the end */
    trical_settings settings = trical_settings_default(sensor, TRICAL_METHOD_GN);
    settings.solver.gradient_tolerance = 0; /* as example_calibrate(), below */
    return trical_stream_calibrate(stream, &settings, NULL, 0, result);
}

/* Every reading, row-major: what a batch calibration needs in RAM while the device turns. */
static trical_real buffer[3 * EXAMPLE_CAPACITY];
static trical_real workspace[EXAMPLE_WORKSPACE_REALS];

/* The batch calibration's settings: caller-owned memory like the readings' buffer and the result
 * (memory_bytes counts them), static, and made in a frame of their own (trical_settings_default returns
 * them by value), so that the stack budget.c measures holds only what trical_calibrate needs. */
static __attribute__((noinline)) const trical_settings *batch_settings(trical_sensor sensor, trical_method method) {
    static trical_settings settings;
    settings = trical_settings_default(sensor, method);
    /* Stop on the cost's relative decrease or a settled step only: the float default gradient
     * tolerance (1e-5 sqrt(N), an absolute one) stops gn early on low-noise data. On the
     * accelerometer's static means it stopped 1.4 standard errors short of the optimum, which
     * run-qemu.sh's comparison with the host caught; with it off the two agree to 0.02 of a
     * tenth of a standard error. */
    settings.solver.gradient_tolerance = 0;
    return &settings;
}

trical_status example_calibrate(trical_sensor sensor, const float (*readings)[3], size_t n, trical_result *result,
                                size_t *memory_bytes) {
    const trical_method method = EXAMPLE_METHOD;
    const size_t need = trical_workspace_size(n, method);
    *memory_bytes = 0;
    if (n > EXAMPLE_CAPACITY || need > sizeof workspace) return TRICAL_ERROR_WORKSPACE_TOO_SMALL;
    for (size_t k = 0; k < n; k++) /* one reading at a time, as they arrive */
        for (size_t i = 0; i < 3; i++) buffer[3 * k + i] = (trical_real)readings[k][i];
    const trical_settings *settings = batch_settings(sensor, method);
    *memory_bytes = 3 * n * sizeof(trical_real) + need + sizeof *settings + sizeof *result;
    return trical_calibrate(buffer, n, settings, workspace, sizeof workspace, NULL, result);
}
