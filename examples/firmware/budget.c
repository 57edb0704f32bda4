/*
 * The measured budget of the on-device path: one magnetometer calibration (ellipsoid start,
 * then gn) through example_calibrate(), with its instructions counted and its peak stack
 * measured on a painted stack. run-qemu.sh builds it for 100, 300 and 1000 readings.
 */
#include "board.h"
#include "calibrate_readings.h"
#include "console.h"
#include "readings.h"
#include "trical.h"

/* The result is caller-owned memory like the readings' buffer (memory_bytes counts it): static, so
 * that the stack holds only what the call itself needs. */
static trical_result cal;

int main(void) {
    size_t memory_bytes = 0;
    uint32_t instructions = 0, stack_bytes = 0;
    board_probe probe;
    board_measure_begin(&probe, board_sp());
    const trical_status status = example_calibrate(TRICAL_SENSOR_MAG, example_mag, example_mag_count, &cal, &memory_bytes);
    const int measured = board_measure_end(&probe, &instructions, &stack_bytes);
    console_text("board", board_name);
    console_uint("budget.readings", (unsigned long)example_mag_count);
    console_uint("budget.status_code", (unsigned long)status);
    console_uint("budget.iterations", (unsigned long)cal.report.iterations);
    console_uint("budget.measured", measured == 0 ? 1ul : 0ul);
    console_uint("budget.instructions", (unsigned long)instructions);
    console_uint("budget.stack_bytes", (unsigned long)stack_bytes);
    console_uint("budget.memory_bytes", (unsigned long)memory_bytes);
    /* The batch path's calibration, for check.py compare against the host's: codes and bit sets as
     * numbers (the name functions would add their strings to the measured flash). */
    console_uint("mag.status_code", (unsigned long)status);
    if (status == TRICAL_OK || status == TRICAL_ERROR_REFUSED) {
        console_reals("mag.matrix", &cal.matrix[0][0], 9);
        console_reals("mag.offset", cal.offset, 3);
        console_uint("mag.iterations", (unsigned long)cal.report.iterations);
        console_uint("mag.verdict", (unsigned long)cal.verdict);
        console_uint("mag.model", (unsigned long)cal.model);
        console_uint("mag.reasons", (unsigned long)cal.reasons);
    }
    return status == TRICAL_OK ? 0 : 1;
}
