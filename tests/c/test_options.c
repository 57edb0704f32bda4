/*
 * The compile-time options (src/config.h, docs/c-and-firmware.md "Compile-time options"): what a
 * build with a part left out accepts, refuses and reports, and that it keeps the verdict where the
 * part plays no role. Every build runs it: the full builds check that each part is there, the
 * "judged" build of tests/run.sh (every such part left out) checks its documented contract.
 */
#include "config.h"
#include "testkit.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N 300

static trical_real readings[3 * N];

/* A magnetometer on a full sphere, 300 readings, noise 0.5 % of the field: good with every part. */
static void sphere(uint64_t seed) {
    tk_rng rng;
    tk_rng_seed(&rng, seed);
    tk_sensor s;
    tk_sensor_mag(&rng, 1000, 0.3, &s);
    tk_readings(&rng, &s, &tk_full_sphere, 0.005, N, NULL, readings, NULL);
}

static trical_status calibrate_with(trical_settings s, trical_trace *trace, trical_result *r) {
    return trical_calibrate(readings, N, &s, NULL, 0, trace, r);
}

int main(void) {
    const trical_settings gn = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    trical_result r;
    sphere(7);

    /* The part every build holds: a good calibration of a clean sphere, the full model, no reason. */
    TK_CHECK_INT(calibrate_with(gn, NULL, &r), TRICAL_OK);
    TK_CHECK_INT(r.verdict, TRICAL_VERDICT_GOOD);
    TK_CHECK_INT(r.model, TRICAL_MODEL_FULL);
    TK_CHECK_INT(r.reasons, 0);

    /* The heading: estimated with the option (the dip assumed), not without it. */
    TK_CHECK_INT(r.heading.dip_source, TRICAL_WITH_HEADING ? TRICAL_DIP_ASSUMED : TRICAL_DIP_NONE);
    TK_CHECK(TRICAL_WITH_HEADING ? r.heading.rms_deg > 0 : r.heading.rms_deg == 0);

    /* The upper-triangular form: accepted with the option, an invalid setting without it. */
    trical_settings s = gn;
    s.canonical = TRICAL_CANONICAL_UPPER_TRIANGULAR;
    const trical_status upper = calibrate_with(s, NULL, &r);
    TK_CHECK_INT(upper, TRICAL_WITH_UPPER_TRIANGULAR ? TRICAL_OK : TRICAL_ERROR_INVALID_SETTINGS);
    if (TRICAL_WITH_UPPER_TRIANGULAR) TK_CHECK(r.matrix[1][0] == 0 && r.matrix[2][0] == 0 && r.matrix[2][1] == 0);

    /* The small models: asked for, accepted or invalid; auto is the full model either way here. */
    /* (this sensor has soft iron: the smaller models are refused for what they lack, or usable) */
    for (int model = TRICAL_MODEL_DIAGONAL; model <= TRICAL_MODEL_OFFSET; model++) {
        s = gn;
        s.model = (trical_model)model;
        const trical_status st = calibrate_with(s, NULL, &r);
        if (TRICAL_WITH_SMALL_MODELS) {
            TK_CHECK(st == TRICAL_OK || st == TRICAL_ERROR_REFUSED);
            TK_CHECK_INT(r.model, model);
        } else {
            TK_CHECK_INT(st, TRICAL_ERROR_INVALID_SETTINGS);
        }
    }
    s.model = TRICAL_MODEL_AUTO;
    TK_CHECK_INT(calibrate_with(s, NULL, &r), TRICAL_OK);
    TK_CHECK_INT(r.model, TRICAL_MODEL_FULL);

    /* The settings' ranges: a negative tolerance is invalid with the check; without it only what
     * memory safety needs is refused (a method not held, an enumeration out of range, the parts). */
    s = gn;
    s.solver.relative_tolerance = -1;
    TK_CHECK_INT(calibrate_with(s, NULL, &r), TRICAL_WITH_SETTINGS_CHECK ? TRICAL_ERROR_INVALID_SETTINGS : TRICAL_OK);
    s = gn;
    s.method = TRICAL_METHOD_COUNT;
    TK_CHECK_INT(calibrate_with(s, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    s = gn;
    s.judgment.consistency_parts = TRICAL_CONSISTENCY_MAX_PARTS + 1;
    TK_CHECK_INT(calibrate_with(s, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    s = gn;
    s.judgment.consistency_parts = 1;
    TK_CHECK_INT(calibrate_with(s, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    s = gn;
    s.model = (trical_model)TRICAL_MODEL_COUNT;
    TK_CHECK_INT(calibrate_with(s, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);
    s = gn;
    s.canonical = (trical_canonical)2;
    TK_CHECK_INT(calibrate_with(s, NULL, &r), TRICAL_ERROR_INVALID_SETTINGS);

    /* The trace: filled with the option, empty without it. */
    trical_real cost[64];
    trical_trace trace = {cost, NULL, 64, 0};
    TK_CHECK_INT(calibrate_with(gn, &trace, &r), TRICAL_OK);
    TK_CHECK(TRICAL_WITH_TRACE ? trace.length > 0 : trace.length == 0);

    /* Clipping: the sphere with its +x readings cut at a rail reads usable for clipping with the
     * part; without it nothing is measured, and the verdict is what the other reasons give. */
    trical_real rail = -INFINITY;
    for (size_t k = 0; k < N; k++) rail = readings[3 * k] > rail ? readings[3 * k] : rail;
    trical_real lowest = INFINITY;
    for (size_t k = 0; k < N; k++) lowest = readings[3 * k] < lowest ? readings[3 * k] : lowest;
    rail = lowest + (rail - lowest) * (trical_real)0.85;
    for (size_t k = 0; k < N; k++) readings[3 * k] = readings[3 * k] > rail ? rail : readings[3 * k];
    const trical_status clipped = calibrate_with(gn, NULL, &r);
    TK_CHECK(clipped == TRICAL_OK || clipped == TRICAL_ERROR_REFUSED);
    if (TRICAL_WITH_CLIPPING) {
        TK_CHECK_MSG(r.reasons & TRICAL_REASON_CLIPPING, "a clipped sphere without the reason clipping (reasons %#x)", r.reasons);
        TK_CHECK(r.clipping.clipped > 0);
    } else {
        TK_CHECK(!(r.reasons & TRICAL_REASON_CLIPPING));
        TK_CHECK(r.clipping.clipped == 0 && r.clipping.bias == 0);
    }
    printf("test_options: upper_triangular %d, small_models %d, clipping %d, settings_check %d, trace %d, heading %d\n",
           TRICAL_WITH_UPPER_TRIANGULAR, TRICAL_WITH_SMALL_MODELS, TRICAL_WITH_CLIPPING, TRICAL_WITH_SETTINGS_CHECK,
           TRICAL_WITH_TRACE, TRICAL_WITH_HEADING);
    return tk_finish("test_options");
}
