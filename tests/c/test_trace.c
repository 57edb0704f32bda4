/**
 * @file test_trace.c
 * @brief The optional per-iteration cost trace (paper Figs. 1-3).
 *
 *  - entry 0 is the initial point, entry k the point after iteration k: length is
 *    iterations + 1, entry 0 equals the cost function evaluated at the documented initial
 *    point (bit for bit: the same function on the same inputs), the last entry is the final
 *    cost, and with the Armijo rule every accepted step strictly decreases the cost;
 *  - cost_other holds the other penalty at the same iterate (J0 for paper, J for quartic);
 *  - a capacity smaller than the iterations: no write past it, length == capacity, and
 *    the entries written are the first entries of the full trace; capacity 0 writes
 *    nothing; either array may be NULL; the caller's length is reset;
 *  - a trace does not change the result.
 */
#include "testkit.h"
#include "problem.h"
#include "descent.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N_SAMPLES 50
#define CAP 20000
#define GUARD ((trical_real)-12345.0)

static trical_real samples[3 * N_SAMPLES];
static trical_real workspace[4 * TRICAL_X_SIZE(N_SAMPLES)];
static trical_real cost[CAP + 8], other[CAP + 8], cost2[CAP + 8], other2[CAP + 8];

static void fill(trical_real *a, size_t n) {
    for (size_t i = 0; i < n; i++) a[i] = GUARD;
}

static trical_status run(trical_method method, trical_real *c, trical_real *o, size_t capacity, trical_trace *tr,
                         trical_result *res) {
    trical_settings s = trical_settings_default(TRICAL_SENSOR_ACCEL, method);
    tr->cost = c;
    tr->cost_other = o;
    tr->capacity = capacity;
    tr->length = 777; /* garbage: the library resets it */
    return trical_calibrate(samples, N_SAMPLES, &s, workspace, sizeof workspace, tr, res);
}

static void test_full(trical_method method) {
    trical_trace tr;
    trical_result res, plain;
    fill(cost, CAP + 8);
    fill(other, CAP + 8);
    TK_CHECK_STATUS(run(method, cost, other, CAP, &tr, &res), TRICAL_OK);
    const char *name = trical_method_name(method);
    printf("  %-9s %d iterations, trace length %zu, cost %.6g -> %.6g\n", name, res.report.iterations, tr.length,
           (double)cost[0], tr.length ? (double)cost[tr.length - 1] : 0.0);
    if (method == TRICAL_METHOD_ELLIPSOID) {
        TK_CHECK_INT(tr.length, 0);
        TK_CHECK(cost[0] == GUARD && other[0] == GUARD);
        return;
    }
    TK_CHECK(res.report.iterations > 1);
    TK_CHECK_INT(tr.length, res.report.iterations + 1);
    TK_CHECK(tr.length >= 1 && cost[tr.length - 1] == res.report.final_cost);
    TK_CHECK(cost[tr.length] == GUARD && other[tr.length] == GUARD);
    int decreasing = 1;
    for (size_t i = 1; i < tr.length; i++)
        if (!(cost[i] < cost[i - 1])) decreasing = 0;
    TK_CHECK_MSG(decreasing, "%s: the cost trace is not strictly decreasing", name);

    /* Entry 0 at the documented initial point of the accelerometer: H = I, v = 0 (so T = I,
     * h = 0 for quartic), n_k = z_k. */
    trical_problem p;
    TK_CHECK_STATUS(trical_problem_init(&p, samples, N_SAMPLES), TRICAL_OK);
    static trical_real n0[3 * N_SAMPLES];
    for (size_t k = 0; k < N_SAMPLES; k++) trical_problem_scaled(&p, k, n0 + 3 * k);
    const trical_real id[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    trical_settings s = trical_settings_default(TRICAL_SENSOR_ACCEL, method);
    trical_real j = trical_cost_j(&p, s.solver.lambda, id, n0, NULL), j0 = trical_cost_j0(&p, s.solver.lambda, id, n0, NULL);
    if (method == TRICAL_METHOD_PAPER) {
        TK_CHECK(cost[0] == j);
        TK_CHECK(other[0] == j0);
    } else if (method == TRICAL_METHOD_QUARTIC) {
        TK_CHECK(cost[0] == j0);
        TK_CHECK(other[0] == j);
    } else {
        /* gn (and ml) record their own cost; no second penalty (NaN). */
        TK_CHECK(isnan((double)other[0]));
    }
    /* The other penalty along the paper/quartic descent: finite, and it ends small as well. */
    if (method == TRICAL_METHOD_PAPER || method == TRICAL_METHOD_QUARTIC) {
        int finite = 1;
        for (size_t i = 0; i < tr.length; i++)
            if (!isfinite((double)other[i])) finite = 0;
        TK_CHECK(finite);
        TK_CHECK(other[tr.length - 1] < other[0]);
    }
    /* The trace does not change the result. */
    TK_CHECK_STATUS(run(method, NULL, NULL, 0, &tr, &plain), TRICAL_OK);
    TK_CHECK(memcmp(&plain, &res, sizeof res) == 0);

    /* A capacity smaller than the iterations: the first entries, nothing past them. */
    const size_t full = res.report.iterations + 1, small = full > 5 ? 5 : full - 1;
    TK_CHECK(small >= 1 && small < full);
    fill(cost2, CAP + 8);
    fill(other2, CAP + 8);
    TK_CHECK_STATUS(run(method, cost2, other2, small, &tr, &plain), TRICAL_OK);
    TK_CHECK_INT(tr.length, small);
    TK_CHECK(memcmp(cost2, cost, small * sizeof cost[0]) == 0);
    TK_CHECK(memcmp(other2, other, small * sizeof other[0]) == 0);
    TK_CHECK(cost2[small] == GUARD && other2[small] == GUARD);
    TK_CHECK(memcmp(&plain, &res, sizeof res) == 0);

    /* Capacity 0 with arrays: nothing written. Only one of the arrays: the other stays NULL. */
    fill(cost2, 4);
    TK_CHECK_STATUS(run(method, cost2, other2, 0, &tr, &plain), TRICAL_OK);
    TK_CHECK_INT(tr.length, 0);
    TK_CHECK(cost2[0] == GUARD);
    fill(other2, CAP + 8);
    TK_CHECK_STATUS(run(method, NULL, other2, CAP, &tr, &plain), TRICAL_OK);
    TK_CHECK_INT(tr.length, res.report.iterations + 1);
    TK_CHECK(memcmp(other2, other, tr.length * sizeof other[0]) == 0);
    fill(cost2, CAP + 8);
    TK_CHECK_STATUS(run(method, cost2, NULL, 1, &tr, &plain), TRICAL_OK);
    TK_CHECK_INT(tr.length, 1);
    TK_CHECK(cost2[0] == cost[0] && cost2[1] == GUARD);
}

int main(void) {
    tk_rng r;
    tk_sensor s;
    tk_rng_seed(&r, 808);
    tk_sensor_accel(&r, 1.0, &s);
    tk_readings(&r, &s, &tk_full_sphere, 0.01, N_SAMPLES, NULL, samples, NULL);
    const trical_method methods[4] = {TRICAL_METHOD_PAPER, TRICAL_METHOD_QUARTIC, TRICAL_METHOD_GN,
                                      TRICAL_METHOD_ELLIPSOID};
    for (int m = 0; m < 4; m++) test_full(methods[m]);
    return tk_finish("test_trace");
}
