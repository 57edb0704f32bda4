/*
 * trical_fit_unjudged (trical_fit.h): the same M and b as trical_calibrate() with the method
 * "ellipsoid", the full model and the symmetric form, on the same readings (it takes the same
 * steps: the scaled problem, the algebraic fit, the unscaling); its errors for what no ellipsoid
 * fits; and, against the sensor's truth, the accuracy the closed form has on a full sphere.
 */
#include "testkit.h"

#include <math.h>
#include <string.h>

#define N 400
static trical_real y[3 * N];

int main(void) {
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 4242);
    tk_sensor_mag(&r, 48.0, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.002, N, NULL, y, NULL);

    trical_real M[3][3], b[3];
    TK_CHECK_STATUS(trical_fit_unjudged(y, N, M, b), TRICAL_OK);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ELLIPSOID);
    st.model = TRICAL_MODEL_FULL;
    trical_result res;
    TK_CHECK_STATUS(trical_calibrate(y, N, &st, NULL, 0, NULL, &res), TRICAL_OK);
    /* The same arithmetic: the same bits. */
    TK_CHECK_MSG(memcmp(M, res.matrix, sizeof M) == 0 && memcmp(b, res.offset, sizeof b) == 0,
                 "trical_fit_unjudged differs from trical_calibrate(ellipsoid, full): M00 %.17g vs %.17g",
                 (double)M[0][0], (double)res.matrix[0][0]);
    /* Against the truth: 400 readings at 0.2 % noise give the closed form's M and b within 0.5 % of
     * the field (its bias on a full sphere is far below that; the test's own noise floor is ~0.02 %). */
    trical_result cal = res;
    memcpy(cal.matrix, M, sizeof M);
    memcpy(cal.offset, b, sizeof b);
    TK_CHECK_LE(tk_fresh_rms(&r, &cal, &s, 0.0, 2000), 0.005);

    /* What no ellipsoid fits, and misuse. */
    TK_CHECK_STATUS(trical_fit_unjudged(NULL, N, M, b), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(trical_fit_unjudged(y, N, NULL, b), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(trical_fit_unjudged(y, 3, M, b), TRICAL_ERROR_TOO_FEW_SAMPLES);
    TK_CHECK_STATUS(trical_fit_unjudged(y, 8, M, b), TRICAL_ERROR_TOO_FEW_SAMPLES);
    static trical_real flat[3 * N];
    for (size_t k = 0; k < N; k++) { /* a circle in the z = 0 plane */
        const double a = 2 * 3.141592653589793 * (double)k / N;
        flat[3 * k] = (trical_real)(40 * cos(a));
        flat[3 * k + 1] = (trical_real)(40 * sin(a));
        flat[3 * k + 2] = 0;
    }
    const trical_status planar = trical_fit_unjudged(flat, N, M, b);
    TK_CHECK_MSG(planar == TRICAL_ERROR_DEGENERATE_INPUT || planar == TRICAL_ERROR_NOT_ELLIPSOID,
                 "a circle: %s", trical_status_str(planar));
    y[5] = (trical_real)NAN;
    TK_CHECK_STATUS(trical_fit_unjudged(y, N, M, b), TRICAL_ERROR_NONFINITE_INPUT);
    return tk_finish("test_fit_unjudged");
}
