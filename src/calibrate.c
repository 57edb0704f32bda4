/**
 * @file calibrate.c
 * @brief The calibration pipeline: validate, scale, initial estimate, solve,
 *        check for collapse, unscale, canonical form, metrics.
 */
#include "trical_internal.h"

#include <stdint.h>
#include <string.h>

trical_settings trical_settings_default(trical_sensor sensor, trical_method method) {
    trical_settings s;
    s.sensor = sensor;
    s.method = method;
    s.canonical = TRICAL_CANONICAL_SYMMETRIC;
    s.lambda = 1;
    s.initial_step = 1;
    s.armijo_alpha = (trical_real)0.3;
    s.backtrack_beta = (trical_real)0.5;
    /* Gradient descent needs ~N iterations (NOTES.md); the second-order solvers converge in
     * a handful, so many more means a valley the data do not determine. */
    s.max_iterations = (method == TRICAL_METHOD_PAPER || method == TRICAL_METHOD_QUARTIC) ? 100000 : 200;
    s.max_backtracks = 60;
    /* A decrease below ~100 ulps of J is rounding, not progress. */
    s.relative_tolerance = 100 * TRICAL_EPS;
    /* |grad| per sqrt(sample) at which the parameters are settled to ~1e-9 (double) / ~1e-4 (float). */
    s.gradient_tolerance = (trical_real)(TRICAL_EPS > (trical_real)1e-10 ? 1e-5 : 1e-10);
    /* A thousandth of a standard error: nothing the data can tell apart (1e-6 of the variance). */
    s.step_tolerance = (trical_real)1e-3;
    s.collapse_ratio = (trical_real)0.25;
    s.min_spread = (trical_real)0.05;
    return s;
}

size_t trical_workspace_size(size_t n, trical_method method) {
    const trical_solver *solver = trical_solver_find(method);
    if (!solver || n == 0) return 0;
    return solver->workspace_size(n);
}

static trical_status check_settings(const trical_settings *s) {
    int ok = (s->sensor == TRICAL_SENSOR_ACCEL || s->sensor == TRICAL_SENSOR_MAG) &&
             trical_solver_find(s->method) != NULL &&
             (s->canonical == TRICAL_CANONICAL_SYMMETRIC || s->canonical == TRICAL_CANONICAL_UPPER_TRIANGULAR) &&
             s->lambda > 0 && isfinite(s->lambda) && s->initial_step > 0 && isfinite(s->initial_step) &&
             s->armijo_alpha > 0 && s->armijo_alpha < (trical_real)0.5 && s->backtrack_beta > 0 &&
             s->backtrack_beta < 1 && s->max_iterations >= 1 && s->max_backtracks >= 1 &&
             s->relative_tolerance >= 0 && isfinite(s->relative_tolerance) && s->gradient_tolerance >= 0 &&
             isfinite(s->gradient_tolerance) && s->step_tolerance >= 0 && isfinite(s->step_tolerance) &&
             s->collapse_ratio >= 0 && s->collapse_ratio < 1 && s->min_spread >= 0 && s->min_spread < 1;
    return ok ? TRICAL_OK : TRICAL_ERROR_INVALID_SETTINGS;
}

/* The spread of the estimate e on the scaled problem. */
static trical_real estimate_spread(const trical_problem *p, const trical_estimate *e) {
    return trical_spread(p->samples, p->n, e->H, p->center, p->inv_scale, e->v, NULL);
}

static trical_real smallest_singular_value(const trical_real H[3][3]) {
    trical_real sv[3];
    trical_mat3_singular_values(H, sv);
    return sv[0];
}

/* n = H (y - c) / s - v = M (y - b) with M = H / s, b = c + s H^-1 v. */
static trical_status unscale(const trical_problem *p, const trical_estimate *e, trical_result *r) {
    trical_real Hinv[3][3], w[3];
    trical_status st = trical_mat3_inverse(e->H, Hinv);
    if (st != TRICAL_OK) return st;
    trical_mat3_vec(Hinv, e->v, w);
    for (int i = 0; i < 3; i++) {
        r->offset[i] = p->center[i] + p->scale * w[i];
        for (int j = 0; j < 3; j++) r->matrix[i][j] = e->H[i][j] * p->inv_scale;
    }
    return TRICAL_OK;
}

trical_status trical_calibrate(const trical_real *samples, size_t n, const trical_settings *settings,
                               void *workspace, size_t workspace_bytes, trical_trace *trace,
                               trical_result *result) {
    if (!result || !samples) return TRICAL_ERROR_NULL_ARGUMENT;
    memset(result, 0, sizeof *result);
    if (trace) trace->length = 0;
    trical_settings s = settings ? *settings : trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_ML);
    trical_status st = check_settings(&s);
    if (st != TRICAL_OK) return st;
    const trical_solver *solver = trical_solver_find(s.method);
    result->method = s.method;
    result->canonical = s.canonical;
    result->samples = n;
    if (n < TRICAL_MIN_SAMPLES) return TRICAL_ERROR_TOO_FEW_SAMPLES;
    size_t need = solver->workspace_size(n);
    if (need > 0) {
        if (!workspace) return TRICAL_ERROR_NULL_ARGUMENT;
        if (workspace_bytes < need) return TRICAL_ERROR_WORKSPACE_TOO_SMALL;
        if ((uintptr_t)workspace % sizeof(trical_real) != 0) return TRICAL_ERROR_WORKSPACE_MISALIGNED;
    }
    trical_problem p;
    st = trical_problem_init(&p, samples, n, s.sensor);
    if (st != TRICAL_OK) return st;
    result->magnitude_rms_before = p.raw_magnitude_rms;
    result->scale = p.scale;
    memcpy(result->center, p.center, sizeof p.center);

    /* Initial estimate (paper sec. III). */
    trical_estimate e;
    trical_estimate_identity(&e);
    result->initial_estimate = TRICAL_INIT_IDENTITY;
    if (s.sensor == TRICAL_SENSOR_MAG) {
        trical_estimate fit;
        if (trical_ellipsoid_fit(&p, &fit) == TRICAL_OK) {
            e = fit;
            result->initial_estimate = TRICAL_INIT_ELLIPSOID;
        } else {
            result->initial_estimate = TRICAL_INIT_SPHERE;
        }
    }
    /* Coverage: readings from (nearly) one direction determine no calibration. For H = I and
     * c = 0 (the accelerometer's start) the first pass over the readings has the spread already. */
    const trical_real spread =
        result->initial_estimate == TRICAL_INIT_IDENTITY ? p.raw_direction_spread : estimate_spread(&p, &e);
    if (spread < s.min_spread) return TRICAL_ERROR_DEGENERATE_INPUT;
    const trical_real sigma_start = smallest_singular_value(e.H);

    trical_solver_report report = {0, 0, TRICAL_STOP_CLOSED_FORM, 0};
    st = solver->solve(&p, &s, &e, workspace, workspace_bytes, trace, &report);
    result->iterations = report.iterations;
    result->converged = report.converged;
    result->stop_reason = report.stop_reason;
    result->final_cost = report.final_cost;
    if (st != TRICAL_OK) return st;
    if (!trical_all_finite(&e.H[0][0], 9) || !trical_all_finite(e.v, 3)) return TRICAL_ERROR_NUMERICAL;

    /* The degenerate minimum H = 0 (NOTES.md): the matrix shrinks while J falls. */
    trical_real sv[3];
    trical_mat3_singular_values(e.H, sv); /* M = R H / s has the same condition number */
    result->singular_ratio = sv[0] / sigma_start;
    result->condition_number = sv[2] / sv[0];
    if (s.method != TRICAL_METHOD_ELLIPSOID && !(result->singular_ratio >= s.collapse_ratio))
        return TRICAL_ERROR_COLLAPSED;

    st = unscale(&p, &e, result);
    if (st != TRICAL_OK) return st;
    /* Canonical form: the data cannot see a rotation R M (NOTES.md). */
    if (s.canonical == TRICAL_CANONICAL_SYMMETRIC)
        trical_mat3_polar(result->matrix, result->matrix);
    else
        trical_mat3_upper(result->matrix, result->matrix);

    /* calibrated = M (y - b): the final spread and the "after" metric in one pass. */
    static const trical_real no_shift[3] = {0, 0, 0};
    trical_real sq;
    result->direction_spread = trical_spread(samples, n, result->matrix, result->offset, 1, no_shift, &sq);
    result->magnitude_rms_after = TRICAL_SQRT(sq / (trical_real)n);
    return TRICAL_OK;
}

void trical_apply(const trical_result *c, trical_real field, const trical_real raw[3], trical_real out[3]) {
    trical_real d[3] = {raw[0] - c->offset[0], raw[1] - c->offset[1], raw[2] - c->offset[2]};
    trical_mat3_vec(c->matrix, d, out);
    out[0] *= field;
    out[1] *= field;
    out[2] *= field;
}
