/*
 * Calibrate readings from standard input with the trical C library, the way
 * firmware would: no heap (a static buffer for the readings and one for the
 * workspace), the size query, then one call.
 *
 *   cc -std=c99 -Iinclude examples/c/calibrate_stdin.c build/libtrical.a -lm -o calibrate_stdin
 *   ./calibrate_stdin mag < readings.txt      (three numbers per line; other lines are skipped)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "trical.h"

#define MAX_READINGS 50000

static trical_real readings[3 * MAX_READINGS];
/* Enough for every method but paper/quartic (gn needs none, ml 6 reals a reading). */
static trical_real workspace[6 * MAX_READINGS];

int main(int argc, char **argv) {
    trical_sensor sensor = (argc > 1 && strcmp(argv[1], "accel") == 0) ? TRICAL_SENSOR_ACCEL : TRICAL_SENSOR_MAG;
    trical_method method = TRICAL_METHOD_GN;
    if (argc > 2 && trical_method_from_name(argv[2], &method) != TRICAL_OK) {
        fprintf(stderr, "unknown method '%s'\n", argv[2]);
        return 2;
    }
    size_t n = 0;
    char line[512];
    while (n < MAX_READINGS && fgets(line, sizeof line, stdin)) {
        double x, y, z;
        if (sscanf(line, "%lf%*[ ,;\t]%lf%*[ ,;\t]%lf", &x, &y, &z) == 3) {
            readings[3 * n] = (trical_real)x;
            readings[3 * n + 1] = (trical_real)y;
            readings[3 * n + 2] = (trical_real)z;
            n++;
        }
    }
    /* The size-query contract: ask, then pass a buffer at least that big. */
    size_t need = trical_workspace_size(n, method);
    if (need > sizeof workspace) {
        fprintf(stderr, "method %s needs %zu bytes of workspace for %zu readings; this example has %zu\n",
                trical_method_name(method), need, n, sizeof workspace);
        return 2;
    }
    trical_settings settings = trical_settings_default(sensor, method);
    trical_result cal;
    trical_status status = trical_calibrate(readings, n, &settings, workspace, sizeof workspace, NULL, &cal);
    if (status != TRICAL_OK) {
        fprintf(stderr, "calibration failed: %s\n", trical_status_str(status));
        return 3;
    }
    printf("method %s, %zu readings, %d iterations, %s (%s)\n", trical_method_name(method), n, cal.report.iterations,
           cal.report.converged ? "converged" : "NOT converged", trical_stop_reason_name(cal.report.stop_reason));
    printf("matrix M (unit field per input unit):\n");
    for (int i = 0; i < 3; i++)
        printf("  %14.8g %14.8g %14.8g\n", (double)cal.matrix[i][0], (double)cal.matrix[i][1],
               (double)cal.matrix[i][2]);
    printf("offset b (input units): %.8g %.8g %.8g\n", (double)cal.offset[0], (double)cal.offset[1],
           (double)cal.offset[2]);
    printf("magnitude error (RMS of |M (y - b)| - 1): before %.3f %%, after %.3f %%\n",
           100 * (double)cal.residuals.magnitude_rms_before, 100 * (double)cal.residuals.magnitude_rms_after);
    trical_real out[3];
    trical_apply(&cal, 1, readings, out);
    printf("first reading calibrated: %.6f %.6f %.6f\n", (double)out[0], (double)out[1], (double)out[2]);
    return 0;
}
