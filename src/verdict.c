/**
 * @file verdict.c
 * @brief The verdict and its reasons (DESIGN.md, "Judging a calibration"), from what the
 *        pipeline measured on the final calibration. Every threshold is a setting; the
 *        README gives the evidence for each default.
 *
 * Refusing reasons (the data do not support the calibration): planar, undetermined (a
 * standard error above its limit, or a smaller model that misfits), worse_than_raw, collapsed,
 * coverage when the directions point one way (direction_spread < min_spread) or leave a gap
 * wider than coverage_refuse_deg, and inconsistent when a part of the log disagrees by more than
 * consistency_refuse. The others (coverage of part of the sphere, undetermined when there are
 * fewer than two readings per parameter, unchecked when there are no more readings than
 * parameters, not_converged, field_implausible, outliers, clipping, motion, inconsistent below
 * consistency_refuse, heading, field_mismatch) make it usable at best.
 * With the robust solver (weights.c) the measurements are those of the readings kept
 * (coverage_measure_kept): outliers then judges what the weights left, and the readings given
 * weight 0 are counted in `rejected` instead.
 */
#include "config.h"
#include "problem.h"
#include "judge.h"

#include <string.h>

/* Flat directions are a ring (a device turned about one axis), not a cap, when the
 * squared distances from their mean within the plane vary little: mean(rho^2)^2 /
 * mean(rho^4) is 1 on a circle, 3/4 on a uniformly filled disc (a cap, a blob). */
#define TRICAL_RING_RATIO ((trical_real)0.9)

/* worse_than_raw compares with the raw readings only where they resemble field vectors:
 * when the offset is many times the field (a raw ADC), |raw| hardly varies however the
 * sensor turns, and the "before" error says nothing about the raw directions. */
#define TRICAL_RAW_OFFSET_LIMIT 2

/* Magnitude errors (RMS of |M (y - b)| - 1) below this are rounding. */
#define TRICAL_ROUNDING_RMS (64 * TRICAL_EPS)

/* A parameter whose standard error times sqrt(N) exceeds 1 is determined by each reading no
 * better than pure noise would determine it (six static poses give 0.8-1.0, a 10-degree blob
 * 0.9-2): undetermined however the directions are spread. Clustered directions use the lower
 * max_reading_se. */
#define TRICAL_NOISE_ONLY_SE 1

void trical_verdict_add(trical_result *r, trical_reason reason, int refuses, trical_cause cause, trical_real value,
                trical_real limit) {
    int k = 0;
    while ((1u << k) != (unsigned)reason) k++;
    r->reasons |= (unsigned)reason;
    if (refuses) r->refusing |= (unsigned)reason;
    r->cause[k] = cause;
    r->cause_value[k] = value;
    r->cause_limit[k] = limit;
}

/* worse_than_raw allows a coarse sensor this many times the residual its quantisation alone gives
 * (result.quantization: a uniform error of a step on each axis). */
#define TRICAL_QUANTIZATION_ALLOWANCE 3

int trical_collapse_test(const trical_settings *s, trical_real singular_ratio, trical_real growth_ratio) {
    return !(singular_ratio >= s->judgment.collapse_ratio) || !(growth_ratio * s->judgment.collapse_ratio <= 1);
}

int trical_collapsed(const trical_settings *s, const trical_result *r) {
    return trical_collapse_test(s, r->report.singular_ratio, r->report.growth_ratio);
}

void trical_verdict_clear(trical_result *r) {
    r->reasons = r->refusing = 0;
    memset(r->cause, 0, sizeof r->cause);
    memset(r->cause_value, 0, sizeof r->cause_value);
    memset(r->cause_limit, 0, sizeof r->cause_limit);
}

void trical_verdict_judge(const trical_settings *s, const trical_problem *p, const trical_real M[3][3],
                          const trical_real b[3], trical_result *r) {
    trical_verdict_clear(r);
    trical_real offset2 = 0; /* |b| / field_magnitude, squared: of order one whatever the units */
    for (int i = 0; i < 3; i++) offset2 += (r->offset[i] / r->field_magnitude) * (r->offset[i] / r->field_magnitude);
    r->residuals.before_comparable = offset2 <= TRICAL_RAW_OFFSET_LIMIT * TRICAL_RAW_OFFSET_LIMIT;
    const int yaw = r->model == TRICAL_MODEL_YAW;
    if (yaw) {
        /* The yaw model (yaw.c): judged by the headings its log turned through, not by the sphere's
         * directions, which a yaw-only log leaves as a ring; what it leaves uncalibrated is said. */
        if (r->yaw.arc_gap_deg > s->judgment.coverage_refuse_deg)
            trical_verdict_add(r, TRICAL_REASON_COVERAGE, 1, TRICAL_CAUSE_YAW_ARC, r->yaw.arc_gap_deg, s->judgment.coverage_refuse_deg);
        else if (r->yaw.arc_gap_deg > s->judgment.coverage_gap_deg)
            trical_verdict_add(r, TRICAL_REASON_COVERAGE, 0, TRICAL_CAUSE_YAW_ARC, r->yaw.arc_gap_deg, s->judgment.coverage_gap_deg);
        trical_verdict_add(r, TRICAL_REASON_YAW_ONLY, 0, TRICAL_CAUSE_YAW_TILT, r->yaw.tilt_deg, TRICAL_YAW_MAX_TILT_DEG);
    } else if (r->coverage.direction_spread < s->judgment.min_spread)
        trical_verdict_add(r, TRICAL_REASON_COVERAGE, 1, TRICAL_CAUSE_SPREAD, r->coverage.direction_spread, s->judgment.min_spread);
    else if (r->coverage.gap_deg > s->judgment.coverage_refuse_deg)
        trical_verdict_add(r, TRICAL_REASON_COVERAGE, 1, TRICAL_CAUSE_GAP_REFUSE, r->coverage.gap_deg, s->judgment.coverage_refuse_deg);
    else if (r->coverage.gap_deg > s->judgment.coverage_gap_deg)
        trical_verdict_add(r, TRICAL_REASON_COVERAGE, 0, TRICAL_CAUSE_GAP, r->coverage.gap_deg, s->judgment.coverage_gap_deg);
    if (!yaw && r->coverage.planar_ratio < s->judgment.planar_ratio &&
        trical_coverage_ring(p->samples, p->n, M, b, r->coverage.planar_normal) > TRICAL_RING_RATIO)
        trical_verdict_add(r, TRICAL_REASON_PLANAR, 1, TRICAL_CAUSE_RING, r->coverage.planar_ratio, s->judgment.planar_ratio);
    /* The degenerate minimum (NOTES.md): the residuals and standard errors of a collapsed fit describe
     * the collapse, not the readings (a full sphere with a few spikes collapses as a cap does), so
     * only the collapse is said, with what the readings show of themselves: their coverage and
     * flatness, measured with the initial estimate (calibrate.c), and the rails' piles. */
    if (trical_collapsed(s, r)) {
        if (!(r->report.singular_ratio >= s->judgment.collapse_ratio))
            trical_verdict_add(r, TRICAL_REASON_COLLAPSED, 1, TRICAL_CAUSE_SHRANK, r->report.singular_ratio, s->judgment.collapse_ratio);
        else
            trical_verdict_add(r, TRICAL_REASON_COLLAPSED, 1, TRICAL_CAUSE_GREW, r->report.growth_ratio, 1 / s->judgment.collapse_ratio);
        if (r->clipping.clipped > 0) trical_verdict_add(r, TRICAL_REASON_CLIPPING, 0, TRICAL_CAUSE_PILE, (trical_real)r->clipping.clipped, 0);
        r->verdict = TRICAL_VERDICT_REFUSED;
        return;
    }
    /* reading_se tells noise-only information (static poses: few distinct directions, each
     * parameter seen through the readings' jitter) from a continuous log's, whose reading_se
     * grows with the noise: it applies where the directions fill fewer than two cells a
     * parameter. */
    const int params = trical_model_parameters(r->model);
    const size_t n = r->uncertainty.unique_samples;
    const int clustered = !yaw && r->coverage.cells_hit < 2 * params; /* a yaw log's ring is no cluster of poses */
    const trical_real reading_limit = clustered ? s->judgment.max_reading_se : TRICAL_NOISE_ONLY_SE;
    if (n <= (size_t)params) {
        /* As many readings as parameters (six pose means for the diagonal model): the fit is exact,
         * and nothing redundant can check it (its standard errors rest on no residual). */
        trical_verdict_add(r, TRICAL_REASON_UNCHECKED, 0, TRICAL_CAUSE_EXACT, (trical_real)n, (trical_real)params);
    } else if (clustered && r->coverage.poses < params) {
        /* Static poses give one constraint each (|M (y - b)| = 1 at the pose): fewer poses than
         * parameters leave the model undetermined, whatever their noise says. */
        trical_verdict_add(r, TRICAL_REASON_UNDETERMINED, 1, TRICAL_CAUSE_POSES, (trical_real)r->coverage.poses, (trical_real)params);
    } else if (!(r->uncertainty.relative_se <= s->judgment.max_relative_se)) {
        trical_verdict_add(r, TRICAL_REASON_UNDETERMINED, 1, TRICAL_CAUSE_RELATIVE_SE, r->uncertainty.relative_se, s->judgment.max_relative_se);
    } else if (!(r->uncertainty.reading_se <= reading_limit)) {
        trical_verdict_add(r, TRICAL_REASON_UNDETERMINED, 1, TRICAL_CAUSE_READING_SE, r->uncertainty.reading_se, reading_limit);
    } else if (r->residuals.misfit_ratio > s->judgment.max_misfit_ratio) {
        /* Under AUTO the full model was undetermined and this one lacks parameters the data need:
         * refused; a smaller model asked for: the data show what it lacks. */
        trical_verdict_add(r, TRICAL_REASON_UNDETERMINED, s->model == TRICAL_MODEL_AUTO, TRICAL_CAUSE_MISFIT, r->residuals.misfit_ratio,
            s->judgment.max_misfit_ratio);
    } else if (n < 2 * (size_t)params) {
        /* Fewer than 2 readings a parameter: the fit cannot be checked against the noise (residual
         * variance from < p degrees of freedom). */
        trical_verdict_add(r, TRICAL_REASON_UNDETERMINED, 0, TRICAL_CAUSE_FEW_READINGS, (trical_real)n, (trical_real)(2 * params));
    }
    const trical_real coarse = TRICAL_QUANTIZATION_ALLOWANCE * r->residuals.quantization;
    const trical_real residual_limit = s->judgment.max_residual > coarse ? s->judgment.max_residual : coarse;
    /* Worse than raw by more than rounding: a noise-free sphere's errors, before and after, are a
     * few ulps each, in either order. */
    if (!(r->residuals.magnitude_rms_after <= residual_limit))
        trical_verdict_add(r, TRICAL_REASON_WORSE_THAN_RAW, 1, TRICAL_CAUSE_RESIDUAL_LIMIT, r->residuals.magnitude_rms_after, residual_limit);
    else if (r->residuals.magnitude_rms_after > r->residuals.magnitude_rms_before + TRICAL_ROUNDING_RMS && r->residuals.before_comparable)
        trical_verdict_add(r, TRICAL_REASON_WORSE_THAN_RAW, 1, TRICAL_CAUSE_WORSE_THAN_BEFORE, r->residuals.magnitude_rms_after,
            r->residuals.magnitude_rms_before);
    if (!r->report.converged)
        trical_verdict_add(r, TRICAL_REASON_NOT_CONVERGED, 0, TRICAL_CAUSE_STOPPED, (trical_real)r->report.iterations,
            (trical_real)s->solver.max_iterations);
    if (s->judgment.field_min > 0 && r->field_magnitude < s->judgment.field_min)
        trical_verdict_add(r, TRICAL_REASON_FIELD_IMPLAUSIBLE, 0, TRICAL_CAUSE_FIELD_LOW, r->field_magnitude, s->judgment.field_min);
    else if (s->judgment.field_max > 0 && r->field_magnitude > s->judgment.field_max)
        trical_verdict_add(r, TRICAL_REASON_FIELD_IMPLAUSIBLE, 0, TRICAL_CAUSE_FIELD_HIGH, r->field_magnitude, s->judgment.field_max);
    /* Heavy tails among the readings judged, or readings the robust fit gave weight 0. */
    if (r->residuals.kurtosis > s->judgment.outlier_kurtosis)
        trical_verdict_add(r, TRICAL_REASON_OUTLIERS, 0, TRICAL_CAUSE_KURTOSIS, r->residuals.kurtosis, s->judgment.outlier_kurtosis);
    else if (r->robust.rejected > 0)
        trical_verdict_add(r, TRICAL_REASON_OUTLIERS, 0, TRICAL_CAUSE_REJECTED, (trical_real)r->robust.rejected, 0);
    /* A yaw log whose parts disagree beyond the refusal's limit (below) is not one sensor state, and a
     * disturbance over a few readings (a passing car, a current for a while) lowers the residuals at the
     * headings it happened at, as a rail lowers them at its axis': the inward bias is then no rail's
     * evidence. bench/evidence_yaw_trust.py, 50 sets: disturbances read as rails beside `inconsistent` 13
     * times without this, 8 with; a rail itself makes the parts disagree less (with the flag's limit
     * instead, 13 analog rails more were named `inconsistent` alone). A step or a drift, whose biases the
     * whole log's fit spreads over every heading, is not read as a rail either way. Said or not (a log
     * refused as undetermined leaves `inconsistent` unsaid), the parts' disagreement decides. */
    const int changed = yaw && r->consistency.misfit > s->judgment.consistency_refuse;
    if (r->clipping.clipped > 0)
        trical_verdict_add(r, TRICAL_REASON_CLIPPING, 0, TRICAL_CAUSE_PILE, (trical_real)r->clipping.clipped, 0);
    else if (r->clipping.bias > s->judgment.clipping_bias && !changed)
        trical_verdict_add(r, TRICAL_REASON_CLIPPING, 0, TRICAL_CAUSE_INWARD, r->clipping.bias, s->judgment.clipping_bias);
    /* An accelerometer that moved reads differently at one direction from one moment to the next, and
     * so from one part of the log to another: motion is then the cause, and inconsistent is not said.
     * Nor where the readings do not determine the calibration (refused for coverage, planar or
     * undetermined): its parts then differ by the freedom the readings leave it. */
    unsigned undetermined = TRICAL_REASON_COVERAGE | TRICAL_REASON_PLANAR | TRICAL_REASON_UNDETERMINED;
    /* The yaw model's standard errors are widened by its residual misfit, which two sensor states in one
     * log inflate until it reads as undetermined: where its parts disagree beyond the refusal's limit over
     * a whole turn (coverage not refusing), that is said too (bench/evidence_yaw_trust.py: 12 of 50 steps
     * and 12 of 50 two-state logs were refused as undetermined alone). */
    if (changed) undetermined &= ~(unsigned)TRICAL_REASON_UNDETERMINED;
    if (r->motion.ratio > s->judgment.motion_threshold && r->motion.rms > s->judgment.motion_min)
        trical_verdict_add(r, TRICAL_REASON_MOTION, 0, TRICAL_CAUSE_MOTION, r->motion.ratio, s->judgment.motion_threshold);
    else if (r->consistency.misfit > s->judgment.consistency_flag && !(r->refusing & undetermined)) {
        const int refuses = r->consistency.misfit > s->judgment.consistency_refuse;
        trical_verdict_add(r, TRICAL_REASON_INCONSISTENT, refuses, TRICAL_CAUSE_PARTS, r->consistency.misfit,
            refuses ? s->judgment.consistency_refuse : s->judgment.consistency_flag);
    }
    /* The expected heading error (heading.c) beyond what a compass wants: usable at best (the data
     * support the calibration; the compass it makes is poor). Its cause names the larger share: the
     * calibration's standard errors (more readings, more directions help) or the residual misfit (a
     * reading's noise, or distortion the model lacks: filtering, or moving away from iron, helps). */
    if (TRICAL_WITH_HEADING && r->heading.dip_source != TRICAL_DIP_NONE && r->heading.rms_deg > s->judgment.max_heading_error_deg)
        trical_verdict_add(r, TRICAL_REASON_HEADING, 0,
            r->heading.calibration_deg >= r->heading.misfit_deg ? TRICAL_CAUSE_HEADING_CALIBRATION : TRICAL_CAUSE_HEADING_MISFIT,
            r->heading.rms_deg, s->judgment.max_heading_error_deg);
    else if (TRICAL_WITH_HEADING && r->heading.unbounded) /* no estimate (uncertainty.c): the smaller model's soft iron */
        trical_verdict_add(r, TRICAL_REASON_HEADING, 0, TRICAL_CAUSE_HEADING_UNBOUNDED, 0, 0);
    /* The field expected at the place (settings field_expected, dip_expected_deg: the Earth's field
     * model, e.g. the WMM, set by the caller from a location and date). The fitted field
     * (field_magnitude, the ellipsoid's mean semi-axis, input units) is the local field's strength as
     * the sensor's gain reads it; a measured dip (trical_align's, passed as heading_dip_deg with
     * heading_dip_source measured; signed, dip_measured_deg) is the angle of the field below the horizontal.
     * Either further from the expectation than its tolerance (physical units: input units, degrees):
     *
     *     |field_magnitude - field_expected| > field_tolerance,   |dip_measured - dip_expected| > dip_tolerance
     *
     * (a dip of the other sign: a magnetometer axis inverted, or an accelerometer reading -1 g up)
     *
     * says a disturbed place (iron, steel in a building, a vehicle's field that does not turn with the
     * sensor), a wrong unit (readings in gauss declared as uT: a factor 100), a sensor gain far from its
     * datasheet, or (the dip) a calibration of either sensor that is off. Usable at best, not refusing:
     * the readings still support the calibration of the sensor's own errors (they fit the ellipsoid,
     * which the other reasons judge), but not as good: what it calibrates to is not the place's field,
     * and a compass there points by a field that is not the Earth's. Only the strength is compared when
     * no dip was measured (a magnetometer alone). */
    if (s->judgment.field_expected > 0) {
        const trical_real off = r->field_magnitude - s->judgment.field_expected;
        if (!(TRICAL_FABS(off) <= s->judgment.field_tolerance))
            trical_verdict_add(r, TRICAL_REASON_FIELD_MISMATCH, 0, TRICAL_CAUSE_FIELD_STRENGTH, off, s->judgment.field_tolerance);
    }
    if (!(r->reasons & TRICAL_REASON_FIELD_MISMATCH) && s->judgment.dip_tolerance_deg > 0 &&
        s->judgment.heading_dip_source == TRICAL_DIP_MEASURED) {
        const trical_real off = s->judgment.dip_measured_deg - s->judgment.dip_expected_deg;
        if (TRICAL_FABS(off) > s->judgment.dip_tolerance_deg)
            trical_verdict_add(r, TRICAL_REASON_FIELD_MISMATCH, 0, TRICAL_CAUSE_DIP, off, s->judgment.dip_tolerance_deg);
    }
    r->verdict = r->refusing ? TRICAL_VERDICT_REFUSED : r->reasons ? TRICAL_VERDICT_USABLE : TRICAL_VERDICT_GOOD;
}
