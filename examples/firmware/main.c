/*
 * The firmware example: calibrate a magnetometer and an accelerometer on the device and
 * print what a developer checks, as "key = value" lines over semihosting.
 *
 *   examples/firmware/run-qemu.sh      builds it for QEMU's Cortex-M4F and Cortex-M0 boards
 *                                      and a host reference, runs them, compares
 *
 * The readings stand in for a sensor driver: an excerpt of a real QMC5883L recording
 * (raw counts) and the static-pose means of an MPU-6050 (m/s^2), from examples/data/.
 */
#include "board.h"
#include "calibrate_readings.h"
#include "console.h"
#include "readings.h"
#include "trical.h"

/* "prefix.name" into out. */
static char *key_of(char *out, const char *prefix, const char *name) {
    char *o = out;
    while (*prefix) *o++ = *prefix++;
    *o++ = '.';
    while (*name) *o++ = *name++;
    *o = 0;
    return out;
}

static void report(const char *sensor_name, trical_sensor sensor, const float (*readings)[3], size_t n) {
    char key[48];
#define KEY(name) (key_of(key, sensor_name, name))
    trical_result cal;
    size_t memory_bytes = 0;
    board_probe probe;
    uint32_t instructions = 0, stack_bytes = 0;
    board_measure_begin(&probe, board_sp());
    trical_real coverage = 0;
    const trical_status status = example_stream_calibrate(sensor, readings, n, &cal, &memory_bytes, &coverage);
    const int measured = board_measure_end(&probe, &instructions, &stack_bytes);
    console_uint(KEY("readings"), (unsigned long)n);
    /* The host measures nothing; on the device a stack overflow (the painted stack used up) has
     * overwritten memory and nothing after it can be trusted. */
    if (board_measures && measured != 0) {
        console_text(KEY("error"), "stack overflow or counter wrap: the measurement failed");
        board_exit(1);
    }
    console_uint(KEY("stack_bytes"), (unsigned long)stack_bytes);
    console_uint(KEY("status_code"), (unsigned long)status);
    console_text(KEY("status"), trical_status_str(status));
    if (status != TRICAL_OK && status != TRICAL_ERROR_REFUSED) return;
    console_reals(KEY("matrix"), &cal.matrix[0][0], 9);
    console_reals(KEY("offset"), cal.offset, 3);
    console_uint(KEY("iterations"), (unsigned long)cal.report.iterations);
    console_text(KEY("stop"), trical_stop_reason_name(cal.report.stop_reason));
    console_uint(KEY("converged"), (unsigned long)cal.report.converged);
    /* The verdict the device reached, and each reason that applies. */
    console_text(KEY("verdict"), trical_verdict_name(cal.verdict));
    console_text(KEY("model"), trical_model_name(cal.model));
    char reasons[160]; /* every name with commas: 114 characters */
    size_t len = 0;
    for (int i = 0; i < TRICAL_REASON_COUNT; i++) {
        if (!(cal.reasons >> i & 1u)) continue;
        if (len > 0) reasons[len++] = ',';
        for (const char *c = trical_reason_name((trical_reason)(1u << i)); *c; c++) reasons[len++] = *c;
    }
    reasons[len] = 0;
    console_text(KEY("reasons"), reasons[0] ? reasons : "none");
    console_reals(KEY("coverage_fraction"), &coverage, 1);
    console_reals(KEY("field_magnitude"), &cal.field_magnitude, 1);
    console_reals(KEY("magnitude_rms_before"), &cal.residuals.magnitude_rms_before, 1);
    console_reals(KEY("magnitude_rms_after"), &cal.residuals.magnitude_rms_after, 1);
    console_uint(KEY("memory_bytes"), (unsigned long)memory_bytes);
#undef KEY
}

int main(void) {
    console_text("board", board_name);
    console_uint("real_bytes", (unsigned long)sizeof(trical_real));
    console_uint("lanes", (unsigned long)TRICAL_LANES);
    report("mag", TRICAL_SENSOR_MAG, example_mag, example_mag_count);
    report("accel", TRICAL_SENSOR_ACCEL, example_accel, example_accel_count);
    return 0;
}
