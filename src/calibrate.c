/**
 * @file calibrate.c
 * @brief The calibration pipeline: validate, scale, and per model (AUTO: full, then
 *        smaller ones while the data do not determine it) initial estimate, solve,
 *        unscale to the canonical form, coverage, uncertainty, verdict.
 */
#include "config.h"
#include "linalg.h"
#include "problem.h"
#include "model.h"
#include "judge.h"
#include "settings.h"
#include "solver.h"
#include "weights.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

size_t trical_workspace_size(size_t n, trical_method method) {
    const trical_solver *solver = trical_solver_find(method);
    if (!solver || n == 0) return 0;
    if (n > TRICAL_WORKSPACE_MAX_READINGS) /* (48 + 12 n) reals would wrap around */
        return solver->workspace_size(TRICAL_MIN_SAMPLES) > 0 ? SIZE_MAX : 0;
    return solver->workspace_size(n);
}

/* One model's estimate: the initial estimate (paper sec. III) in the model's subspace (model.c),
 * then the solver (robust: weights.c, on p, whose weights it leaves at the solution). from_fit:
 * start from the algebraic ellipsoid fit whatever the sensor (an accelerometer starts from H = I).
 * Not inlined, like judge_model(): each has its own stack frame, live only while it runs. */
static TRICAL_NOINLINE trical_status solve_model(trical_problem *p, const trical_settings *s, int robust,
                                                 int from_fit, void *workspace, size_t workspace_bytes,
                                                 trical_trace *trace, trical_estimate *e, trical_estimate *start,
                                                 trical_real sv_start[3], trical_solver_report *report,
                                                 trical_result *r) {
    p->robust_cut = 0; /* weights off: a larger model tried before may have left its own */
    p->kept = p->n;
    robust = TRICAL_WITH_ROBUST && robust; /* a constant 0 without it: the weights are not linked */
    r->model = p->model;
    r->robust.used = robust;
    r->report.initial_estimate = TRICAL_INIT_IDENTITY;
    if (s->sensor == TRICAL_SENSOR_MAG || from_fit)
        r->report.initial_estimate = trical_ellipsoid_fit(p, p->model, e) == TRICAL_OK ? TRICAL_INIT_ELLIPSOID : TRICAL_INIT_SPHERE;
    if (r->report.initial_estimate != TRICAL_INIT_ELLIPSOID) trical_estimate_identity(e);
    trical_status st = trical_model_estimate(p->model, e);
    if (st != TRICAL_OK) return st;
    if (robust) trical_weights_start(p, s, e);
    trical_mat3_singular_values(e->H, sv_start);
    *start = *e;

    memset(report, 0, sizeof *report);
    report->stop_reason = TRICAL_STOP_CLOSED_FORM;
    const trical_solver *solver = trical_solver_find(s->method);
    if (robust)
        st = trical_weights_solve(p, s, solver, e, workspace, workspace_bytes, trace, report);
    else
        st = solver->solve(p, s, e, workspace, workspace_bytes, trace, report);
    r->robust.rejected = p->n - p->kept;
    r->robust.cut = robust ? p->robust_cut : 0;
    r->report.iterations = report->iterations;
    r->report.converged = report->converged;
    r->report.stop_reason = report->stop_reason;
    r->report.final_cost = report->final_cost;
    if (st != TRICAL_OK) return st;
    if (report->stop_reason == TRICAL_STOP_CANCELLED) return TRICAL_ERROR_CANCELLED;
    if (!trical_all_finite(&e->H[0][0], 9) || !trical_all_finite(e->v, 3)) return TRICAL_ERROR_NUMERICAL;
    if (trical_mat3_is_spd(e->H)) return TRICAL_OK; /* already the gauge the uncertainty is measured in */
    report->has_normal = 0;                       /* gn's J^T J was at another H */
    return trical_estimate_symmetrize(e);
}

trical_real trical_quantization_rms(const trical_problem *p, const trical_real M[3][3]) {
    trical_real sum = 0;
    for (int i = 0; i < 3; i++) {
        const trical_real widest = (p->hi[i] - p->lo[i]) * (trical_real)0.02, q = p->step[i] < widest ? p->step[i] : widest;
        /* q M[j][i] first: a step in the field's units (q^2 and M^2 overflow and underflow for
         * readings beyond 1e154 or below 1e-154 units). */
        for (int j = 0; j < 3; j++) sum += (q * M[j][i]) * (q * M[j][i]);
    }
    return TRICAL_SQRT(sum / 36);
}

/* Collapsed (verdict.c): r's calibrated directions describe the collapse, not the readings; the
 * directions the initial estimate gives them (the start, which has no such minimum) say whether they
 * cover the sphere, or lie in a plane. 1 when those are judged: the start's calibration in M, b. */
static int start_directions(const trical_problem *p, const trical_settings *s, const trical_estimate *start,
                            const trical_result *r, trical_real M[3][3], trical_real b[3]) {
    return trical_collapsed(s, r) && trical_problem_unscale(p, start, TRICAL_CANONICAL_SYMMETRIC, M, b) == TRICAL_OK;
}

/* The coverage of the calibration r (from the coverage sums of its readings, or NULL: a pass of its
 * own; the start's directions when collapsed) and its residuals' figures. Out of line: its figures
 * are on the stack only while it runs. */
static TRICAL_NOINLINE void judge_coverage(const trical_problem *p, const trical_settings *s,
                                           const trical_estimate *start, const trical_coverage_sums *sums,
                                           trical_real full_rms, trical_result *r) {
    trical_coverage c;
    if (sums)
        trical_coverage_finish(sums, p->samples, p->n, NULL, &c);
    else
        trical_coverage_measure_kept(p, r->matrix, r->offset, &c); /* every reading when not robust */
    r->residuals.misfit_ratio = full_rms > 0 ? c.residual_rms / full_rms : 1;
    r->residuals.magnitude_rms_after = r->residuals.rms = c.residual_rms;
    r->residuals.kurtosis = c.residual_kurtosis;
    trical_real start_M[3][3], start_b[3];
    if (start_directions(p, s, start, r, start_M, start_b)) trical_coverage_measure_kept(p, start_M, start_b, &c);
    trical_coverage_result(&c, &r->coverage);
}

/* The verdict on r, with the calibrated directions judge_coverage() took (the start's when collapsed).
 * Out of line, like judge_coverage(). */
static TRICAL_NOINLINE void judge_verdict(const trical_problem *p, const trical_settings *s,
                                          const trical_estimate *start, trical_result *r) {
    trical_real start_M[3][3], start_b[3];
    if (start_directions(p, s, start, r, start_M, start_b))
        trical_verdict_judge(s, p, (const trical_real(*)[3])start_M, start_b, r);
    else
        trical_verdict_judge(s, p, r->matrix, r->offset, r);
}

/* One model's judgment: unscale to the canonical form, coverage, uncertainty, verdict.
 * full_rms: the full model's residual RMS when AUTO tried it first (0: none).
 * TRICAL_ERROR_REFUSED when a refusing reason applies. */
static TRICAL_NOINLINE trical_status judge_model(const trical_problem *p, const trical_settings *s,
                                                 const trical_estimate *e, const trical_estimate *start,
                                                 const trical_real sv_start[3], trical_solver_report *report,
                                                 trical_real full_rms, trical_result *r) {
    /* The degenerate minima (NOTES.md): H shrinks toward 0 (J, F), or grows (ml). */
    trical_real sv[3];
    trical_mat3_singular_values(e->H, sv); /* M = R H / s has the same condition number */
    r->report.singular_ratio = sv[0] / sv_start[0];
    r->report.growth_ratio = sv[2] / sv_start[2];
    r->report.condition_number = sv[2] / sv[0];
    r->field_magnitude = p->scale * (1 / sv[0] + 1 / sv[1] + 1 / sv[2]) / 3;

    trical_status st = trical_problem_unscale(p, e, s->canonical, r->matrix, r->offset);
    if (st != TRICAL_OK) return st;
    /* The coverage's sums made in the consistency test's pass, where its parts' directions are the
     * calibration's: the symmetric form (M = H / s: H z - v = M (y - b)), every reading weighing 1,
     * not collapsed (the start's directions are then judged). The same sums, bit for bit, as the
     * coverage's own pass. */
    const int upper = TRICAL_WITH_UPPER_TRIANGULAR && s->canonical == TRICAL_CANONICAL_UPPER_TRIANGULAR;
    const int shared = !upper && !TRICAL_WEIGHTED(p) && !trical_collapsed(s, r);
    trical_coverage_sums sums;
    trical_coverage_begin(&sums, r->matrix, r->offset);
    if (!shared) judge_coverage(p, s, start, NULL, full_rms, r);
    trical_parts parts;
    const int at_minimum = s->method == TRICAL_METHOD_GN && r->report.converged && !TRICAL_WEIGHTED(p);
    /* also the autocorrelation and the readings that count */
    const int summed = trical_consistency_measure(p, e, s, at_minimum, r, &parts, shared ? &sums : NULL);
    if (shared) judge_coverage(p, s, start, summed ? &sums : NULL, full_rms, r);

    r->residuals.quantization = trical_quantization_rms(p, r->matrix);
    r->clipping.clipped = TRICAL_WITH_CLIPPING ? trical_clipping_confirmed(p, r) : 0;
    if (!report->has_normal) report->normal_cost = trical_gn_normal(p, e, report->normal); /* not from gn */
    trical_uncertainty(p, e, s, report->normal, report->normal_cost, r); /* and relative_se, reading_se */
    if (TRICAL_WITH_CLIPPING) trical_clipping_inward(p, e, &parts, r);
    if (TRICAL_WITH_MOTION && s->sensor == TRICAL_SENSOR_ACCEL) trical_motion_measure(p, e, &parts, s->judgment.motion_window, r);
    judge_verdict(p, s, start, r);
    return r->verdict == TRICAL_VERDICT_REFUSED ? TRICAL_ERROR_REFUSED : TRICAL_OK;
}

/* One fit of p->model: estimate, then judgment. */
static trical_status fit_model(trical_problem *p, const trical_settings *s, int robust, int from_fit,
                               trical_real full_rms, void *workspace, size_t workspace_bytes, trical_trace *trace,
                               trical_result *r) {
    trical_estimate e, start;
    trical_real sv_start[3];
    trical_solver_report report;
    const trical_status st =
        solve_model(p, s, robust, from_fit, workspace, workspace_bytes, trace, &e, &start, sv_start, &report, r);
    if (st != TRICAL_OK) return st;
    return judge_model(p, s, &e, &start, sv_start, &report, full_rms, r);
}

/* How bad a fit's outcome is: a solver's failure 3, refused 2, usable 1, good 0. */
static int outcome(trical_status st, const trical_result *r) {
    if (st != TRICAL_OK && st != TRICAL_ERROR_REFUSED) return 3;
    return r->verdict == TRICAL_VERDICT_GOOD ? 0 : r->verdict == TRICAL_VERDICT_USABLE ? 1 : 2;
}

/* Reasons that readings the robust fit leaves out can cause: heavy tails, a collapse, rails. */
#define ROBUST_EVIDENCE (TRICAL_REASON_OUTLIERS | TRICAL_REASON_COLLAPSED | TRICAL_REASON_CLIPPING)

/* One model (p->model): the plain fit (or the robust one, settings robust.mode on); then, for an
 * accelerometer whose fit from H = I failed or collapsed (axes' gains several times apart put the
 * identity far from the solution), the same from the algebraic fit; then, robust auto, the robust
 * fit where the evidence asks for it. A second fit is kept only where its outcome is no worse;
 * otherwise the first is fitted again (the same bits: nothing of it needs to be kept meanwhile). */
static trical_status calibrate_model(trical_problem *p, const trical_settings *s, trical_real full_rms,
                                     void *workspace, size_t workspace_bytes, trical_trace *trace,
                                     trical_result *r) {
    int robust = s->robust.mode == TRICAL_ROBUST_ON, from_fit = 0;
    trical_status st = fit_model(p, s, robust, from_fit, full_rms, workspace, workspace_bytes, trace, r);
    if (st == TRICAL_ERROR_CANCELLED) return st;
    if (s->sensor == TRICAL_SENSOR_ACCEL &&
        (outcome(st, r) == 3 || (r->refusing & TRICAL_REASON_COLLAPSED))) {
        const int before = outcome(st, r);
        st = fit_model(p, s, robust, 1, full_rms, workspace, workspace_bytes, trace, r);
        if (st == TRICAL_ERROR_CANCELLED) return st;
        if (r->report.initial_estimate == TRICAL_INIT_ELLIPSOID && outcome(st, r) < before)
            from_fit = 1;
        else
            st = fit_model(p, s, robust, 0, full_rms, workspace, workspace_bytes, trace, r);
    }
    /* Robust auto: where the plain fit shows outliers, a collapse or rails, or was refused or failed.
     * The robust fit is kept where its outcome is better, or as good where the plain fit showed what
     * the readings it leaves out cause and it changed that: it left some out, or it did not collapse
     * where the plain fit did (its trimmed start avoided the degenerate minimum). A refusal both share
     * is otherwise the plain fit's (its reasons are about every reading), and a robust fit that
     * rejected nothing is the plain one, its rounds spent. */
    const int evidence = (r->reasons & ROBUST_EVIDENCE) != 0, collapsed = (r->reasons & TRICAL_REASON_COLLAPSED) != 0;
    const int capable = TRICAL_WITH_ROBUST && trical_method_robust(s->method); /* a constant 0 without it */
    if (s->robust.mode == TRICAL_ROBUST_AUTO && capable && (evidence || outcome(st, r) >= 2)) {
        const int before = outcome(st, r);
        st = fit_model(p, s, 1, from_fit, full_rms, workspace, workspace_bytes, trace, r);
        if (st == TRICAL_ERROR_CANCELLED) return st;
        const int after = outcome(st, r);
        const int changed = r->robust.rejected > 0 || (collapsed && !(r->reasons & TRICAL_REASON_COLLAPSED));
        if (after > before || (after == before && !(evidence && changed)))
            st = fit_model(p, s, 0, from_fit, full_rms, workspace, workspace_bytes, trace, r);
    }
    return st;
}

/* A calibration that failed (not refused: no calibration at all) says so in its result whatever a
 * model judged before it: verdict refused, no reasons. */
static trical_status finished(trical_status st, trical_result *r) {
    if (st != TRICAL_OK && st != TRICAL_ERROR_REFUSED) {
        r->verdict = TRICAL_VERDICT_REFUSED;
        trical_verdict_clear(r);
    }
    return st;
}

/* settings NULL: the defaults, in a frame of their own (the settings are not copied otherwise; a
 * firmware short of stack passes its own). */
static TRICAL_NOINLINE trical_status calibrate_defaults(const trical_real *samples, size_t n, void *workspace,
                                                        size_t workspace_bytes, trical_trace *trace,
                                                        trical_result *result) {
    const trical_settings defaults = trical_settings_default(TRICAL_SENSOR_MAG, trical_default_method(TRICAL_SENSOR_MAG));
    return trical_calibrate(samples, n, &defaults, workspace, workspace_bytes, trace, result);
}

trical_status trical_calibrate(const trical_real *samples, size_t n, const trical_settings *settings,
                               void *workspace, size_t workspace_bytes, trical_trace *trace,
                               trical_result *result) {
    if (!result) return TRICAL_ERROR_NULL_ARGUMENT;
    memset(result, 0, sizeof *result);
    result->verdict = TRICAL_VERDICT_REFUSED; /* a result that failed never reads good */
    if (trace) trace->length = 0;
    if (!samples) return TRICAL_ERROR_NULL_ARGUMENT;
    if (!settings) return calibrate_defaults(samples, n, workspace, workspace_bytes, trace, result);
    const trical_settings *s = settings; /* not copied: the stack of a microcontroller is small */
    trical_status st = trical_settings_check(s);
    if (st != TRICAL_OK) return st;
    if (s->model == TRICAL_MODEL_YAW) return TRICAL_ERROR_INVALID_SETTINGS; /* it needs the up directions: trical_calibrate_yaw() */
    result->report.method = s->method;
    result->report.canonical = s->canonical;
    result->samples = n;
    if (n < TRICAL_MIN_SAMPLES) return TRICAL_ERROR_TOO_FEW_SAMPLES;
    size_t need = trical_workspace_size(n, s->method);
    if (need == SIZE_MAX) return TRICAL_ERROR_WORKSPACE_TOO_SMALL; /* no buffer holds SIZE_MAX bytes */
    if (need > 0) {
        if (!workspace) return TRICAL_ERROR_NULL_ARGUMENT;
        if (workspace_bytes < need) return TRICAL_ERROR_WORKSPACE_TOO_SMALL;
        if ((uintptr_t)workspace % sizeof(trical_real) != 0) return TRICAL_ERROR_WORKSPACE_MISALIGNED;
    }
    trical_problem p;
    st = trical_problem_init(&p, samples, n);
    if (st != TRICAL_OK) return st;
    result->residuals.magnitude_rms_before = p.raw_magnitude_rms;
    result->report.scale = p.scale;
    memcpy(result->report.center, p.center, sizeof p.center);
    /* The piles robust weights exclude; judged after the fit. */
    result->clipping.clipped = TRICAL_WITH_CLIPPING ? trical_clipping_rails(&p, p.rail) : 0;
    trical_clipping_rail_values(&p, result);
    /* The models tried, in order: models_tried[s->model], up to TRICAL_MODEL_AUTO. AUTO: the largest
     * model the data determine, full -> diagonal -> offset; the next is tried when a model is
     * undetermined, planar or collapsed, or its solver failed. A smaller model asked for: the full
     * model first, for its residual only, then that model. The first ones are skipped while the
     * readings are fewer than their parameters (exact repeats counted once); the last left needs them. */
    static const unsigned char models_tried[TRICAL_MODEL_COUNT][4] = {
        [TRICAL_MODEL_FULL] = {TRICAL_MODEL_FULL, TRICAL_MODEL_AUTO},
        [TRICAL_MODEL_DIAGONAL] = {TRICAL_MODEL_FULL, TRICAL_MODEL_DIAGONAL, TRICAL_MODEL_AUTO},
        [TRICAL_MODEL_OFFSET] = {TRICAL_MODEL_FULL, TRICAL_MODEL_OFFSET, TRICAL_MODEL_AUTO},
        [TRICAL_MODEL_AUTO] = {TRICAL_MODEL_FULL, TRICAL_MODEL_DIAGONAL, TRICAL_MODEL_OFFSET, TRICAL_MODEL_AUTO},
    };
    const unsigned char *model = models_tried[TRICAL_MODEL_HELD(s->model)]; /* auto is full without the small models */
    while (model[1] != TRICAL_MODEL_AUTO && p.unique < (size_t)trical_model_parameters((trical_model)*model)) model++;
    if (p.unique < (size_t)trical_model_parameters((trical_model)*model)) return TRICAL_ERROR_TOO_FEW_SAMPLES;

    /* A smaller model is taken only when it fits about as well as the full one (max_misfit_ratio):
     * otherwise the data need the parameters it lacks. A refusal also keeps `planar` from a
     * larger model tried (its advice, tilt the device, is then the useful one). */
    const unsigned undetermined = TRICAL_REASON_UNDETERMINED | TRICAL_REASON_COLLAPSED | TRICAL_REASON_PLANAR;
    trical_real full_rms = 0;
    trical_real planar_before = -1; /* >= 0: a larger model was refused as planar, with this planar_ratio */
    for (; *model != TRICAL_MODEL_AUTO; model++) {
        const int last = model[1] == TRICAL_MODEL_AUTO;
        p.model = (trical_model)*model;
        st = calibrate_model(&p, s, full_rms, workspace, workspace_bytes, trace, result);
        if (p.model == TRICAL_MODEL_FULL && (st == TRICAL_OK || st == TRICAL_ERROR_REFUSED) &&
            !(result->refusing & TRICAL_REASON_COLLAPSED) && !result->robust.used)
            full_rms = result->residuals.rms; /* the smaller models' reference: every reading's (not a robust fit's few) */
        if (s->model != TRICAL_MODEL_AUTO && !last) { /* the full model, for the smaller one asked for */
            if (st == TRICAL_ERROR_CANCELLED) return finished(st, result);
            continue;
        }
        const int failed = st == TRICAL_ERROR_SINGULAR || st == TRICAL_ERROR_NUMERICAL ||
                           st == TRICAL_ERROR_NOT_ELLIPSOID ||
                           (st == TRICAL_ERROR_REFUSED && (result->refusing & undetermined));
        if (st == TRICAL_ERROR_REFUSED && planar_before >= 0 && !(result->reasons & TRICAL_REASON_PLANAR))
            trical_verdict_add(result, TRICAL_REASON_PLANAR, 1, TRICAL_CAUSE_RING, planar_before, s->judgment.planar_ratio);
        if (last || !failed) return finished(st, result);
        if (st == TRICAL_ERROR_REFUSED && (result->refusing & TRICAL_REASON_PLANAR))
            planar_before = result->coverage.planar_ratio; /* its advice (tilt) is then the useful one */
    }
    return finished(st, result); /* not reached: the last model returns */
}

void trical_apply(const trical_result *c, trical_real field, const trical_real raw[3], trical_real out[3]) {
    trical_real d[3] = {raw[0] - c->offset[0], raw[1] - c->offset[1], raw[2] - c->offset[2]};
    trical_mat3_vec(c->matrix, d, out);
    out[0] *= field;
    out[1] *= field;
    out[2] *= field;
}
