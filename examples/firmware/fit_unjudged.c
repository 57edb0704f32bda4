/*
 * The "fit only" image: trical_fit_unjudged() (trical_fit.h) on the magnetometer's readings, with
 * its instructions and peak stack measured like the budget programs'. It links none of the
 * judgment, and nothing in it says whether the readings support the fit: run-qemu.sh prints its
 * flash on a line of its own so that nobody takes it for the judged calibration's.
 */
#include "board.h"
#include "console.h"
#include "readings.h"
#include "trical.h"

static trical_real buffer[3 * 300];

int main(void) {
    trical_real matrix[3][3], offset[3];
    uint32_t instructions = 0, stack_bytes = 0;
    const size_t n = example_mag_count < 300 ? example_mag_count : 300;
    for (size_t k = 0; k < n; k++)
        for (size_t i = 0; i < 3; i++) buffer[3 * k + i] = (trical_real)example_mag[k][i];
    board_probe probe;
    board_measure_begin(&probe, board_sp());
    const trical_status status = trical_fit_unjudged(buffer, n, matrix, offset);
    const int measured = board_measure_end(&probe, &instructions, &stack_bytes);
    console_text("board", board_name);
    console_uint("fit.readings", (unsigned long)n);
    console_uint("fit.status_code", (unsigned long)status);
    console_uint("fit.measured", measured == 0 ? 1ul : 0ul);
    console_uint("fit.instructions", (unsigned long)instructions);
    console_uint("fit.stack_bytes", (unsigned long)stack_bytes);
    console_reals("fit.matrix", &matrix[0][0], 9);
    console_reals("fit.offset", offset, 3);
    return status == TRICAL_OK ? 0 : 1;
}
