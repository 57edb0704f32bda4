/*
 * Where the instructions of the on-device path go, stage by stage, on the magnetometer
 * readings: the two scaling passes (trical_problem_init), the ellipsoid fit's pass, one
 * spread pass (the coverage check and the final metrics are one each), one pass of gn
 * (gn's solve stopped before its first step), all of gn's solve, and trical_calibrate().
 * It calls the library's internal functions (src/trical_internal.h), so it follows their
 * signatures: built only on demand (run-qemu.sh --profile), not part of the budget.
 */
#include "board.h"
#include "console.h"
#include "readings.h"
#include "trical_internal.h"

#ifndef EXAMPLE_CAPACITY
#define EXAMPLE_CAPACITY 300
#endif

static trical_real buffer[3 * EXAMPLE_CAPACITY];
static board_probe probe;

static void begin(void) { board_measure_begin(&probe, board_sp()); }

static void end(const char *key) {
    uint32_t instructions = 0, stack_bytes = 0;
    if (board_measure_end(&probe, &instructions, &stack_bytes) != 0) instructions = 0;
    console_uint(key, (unsigned long)instructions);
}

int main(void) {
    const size_t n = example_mag_count;
    for (size_t k = 0; k < n; k++)
        for (size_t i = 0; i < 3; i++) buffer[3 * k + i] = (trical_real)example_mag[k][i];
    console_text("board", board_name);
    console_uint("profile.readings", (unsigned long)n);
    trical_settings s = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    s.gradient_tolerance = 0; /* as calibrate_readings.c */
    trical_problem p;
    trical_estimate e, start;
    trical_solver_report report;

    begin();
    trical_status st = trical_problem_init(&p, buffer, n, TRICAL_SENSOR_MAG);
    end("profile.problem_init");
    begin();
    st |= trical_ellipsoid_fit(&p, &start);
    end("profile.ellipsoid_fit");
    begin();
    (void)trical_spread(p.samples, p.n, start.H, p.center, p.inv_scale, start.v, NULL);
    end("profile.spread_pass");

    trical_settings one = s;
    one.max_iterations = 0; /* the pass at the start point, no step */
    e = start;
    begin();
    st |= trical_solver_gn.solve(&p, &one, &e, NULL, 0, NULL, &report);
    end("profile.gn_one_pass");
    e = start;
    begin();
    st |= trical_solver_gn.solve(&p, &s, &e, NULL, 0, NULL, &report);
    end("profile.gn_solve");
    console_uint("profile.gn_iterations", (unsigned long)report.iterations);

    trical_result result;
    begin();
    st |= trical_calibrate(buffer, n, &s, NULL, 0, NULL, &result);
    end("profile.calibrate");
    console_uint("profile.status_code", (unsigned long)st);
    return st == TRICAL_OK ? 0 : 1;
}
