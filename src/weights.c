/**
 * @file weights.c
 * @brief Robust estimation (DESIGN.md: a weight per reading in every least-squares solver;
 *        README "Robustness"): a trimmed start, then iteratively reweighted least squares
 *        (IRLS) with Tukey's biweight on the magnitude residual, readings at the ADC rails
 *        excluded.
 *
 * No memory per reading. The weights are not stored: the problem carries a reference estimate
 * (H_ref, v_ref) and a cut c, and every pass that loads its readings through
 * trical_problem_block() computes reading k's weight from its residual
 * r_k = |H_ref z_k - v_ref| - 1 (trical_weights_reading(), problem.h) and puts its
 * root into the lane's `valid`, which every pass already multiplies into its residuals (gn's
 * |H z - v| - 1, ml's z - T n - h) and the ellipsoid fit into its moments (squared). A
 * weighted solve is therefore the unweighted solver, unchanged, on the problem with weights on.
 * The cost: a 3x3 product and a square root per reading and pass.
 *
 * Robust scale: sigma = 1.4826 median_k |r_k| (the MAD about 0, the residuals' centre at a
 * fit; 1.4826 makes it the standard deviation of normal residuals), the median found without
 * memory by two passes of histograms (median_abs_residual). Weight w(u) = (1 - u^2)^2 for
 * |u| < 1, 0 beyond, u = r / (robust.constant sigma): Tukey's biweight, redescending, so that a
 * gross outlier weighs exactly 0 (it is counted in `rejected`); 4.685 gives 95 % of least
 * squares' efficiency on normal residuals.
 *
 * Start. The algebraic ellipsoid fit breaks with a few percent of gross outliers (it refuses
 * "not an ellipsoid", or fits them). Concentration steps, as in least trimmed squares
 * (Rousseeuw & Van Driessen 2006): from the initial estimate, keep the three quarters of the
 * readings with the smallest |r| (WEIGHTS_START_KEEP; weight 1, the others 0), refit on them,
 * repeat WEIGHTS_START_STEPS times. Each step cannot increase the trimmed sum of squares of an
 * exact refit, and three quarters tolerate up to a quarter of the readings being outliers. Deterministic: no random subsets. The fit
 * is the model's ellipsoid fit for a magnetometer (whose initial estimate it is) and gn for an
 * accelerometer (whose static poses may not determine the algebraic fit), or gn where the fit on
 * the kept readings is not an ellipsoid; a step that fails or collapses (gn's H -> 0) ends the
 * steps. Two starts run, the one with the smaller median |r| is kept (trical_weights_start).
 *
 * IRLS. Each round computes sigma at the current estimate, sets the reference to it, and runs
 * the solver from it; it stops when the estimate moved by less than WEIGHTS_SETTLE of its
 * noise, sigma / sqrt(kept), in every entry of H and v (scaled units), or after
 * WEIGHTS_MAX_ROUNDS rounds, or when the iteration cap (summed over the rounds) is spent. The
 * robust scale is the MAD times sqrt(N / (N - p)) (a fit's residuals are shrunk by its p
 * parameters). With fewer than WEIGHTS_START_MIN readings a parameter (45 for the full model)
 * there is no robust scale to speak of (measured: 25 clean readings lost 0-6 to their own fit):
 * the solve is then plain least squares and nothing is rejected.
 */
#include "config.h"
#include "linalg.h"
#include "problem.h"
#include "model.h"
#include "solver.h"
#include "weights.h"

#include <string.h>

#define WEIGHTS_START_STEPS 5
/* The start keeps this many quarters of the readings: up to a quarter may be outliers. */
#define WEIGHTS_START_KEEP 3
#define WEIGHTS_START_MIN 5
/* Fewest readings a concentration step fits. */
#define WEIGHTS_CONCENTRATE_MIN 20
#define WEIGHTS_MAX_ROUNDS 20
#define WEIGHTS_SETTLE ((trical_real)0.01)
/* 1.4826 = 1 / Phi^-1(3/4): the MAD of normal residuals times it is their standard deviation. */
#define WEIGHTS_MAD_SCALE ((trical_real)1.482602218505602)

/* Histogram of |r|: WEIGHTS_OCTAVES octaves from 2^-WEIGHTS_LOW_EXP, WEIGHTS_SUB bins each, one
 * bin below and one above; the bin holding the median is then cut into WEIGHTS_FINE bins. The
 * median is the middle of its fine bin: within 1 / (2 WEIGHTS_SUB WEIGHTS_FINE) = 2.4e-4 of
 * itself (relative), far below the median's own sampling error. */
#define WEIGHTS_LOW_EXP 44
#define WEIGHTS_OCTAVES 48
#define WEIGHTS_SUB 8
#define WEIGHTS_COARSE (WEIGHTS_OCTAVES * WEIGHTS_SUB + 2)
#define WEIGHTS_FINE 256

/* |r| of reading k at e (scaled units), or -1 at a rail (never counted). */
static trical_real abs_residual(const trical_problem *p, const trical_estimate *e, size_t k) {
    const trical_real *y = p->samples + 3 * k;
    for (int i = 0; i < 3; i++)
        if ((p->rail[i][0] && y[i] == p->lo[i]) || (p->rail[i][1] && y[i] == p->hi[i])) return -1;
    trical_real z[3], w[3];
    trical_problem_scaled(p, k, z);
    trical_mat3_vec(e->H, z, w);
    for (int i = 0; i < 3; i++) w[i] -= e->v[i];
    return TRICAL_FABS(TRICAL_SQRT(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) - 1);
}

/* v 2^ex, exactly (products by powers of two; no libm beyond sqrt and fabs: ldexp is not used). */
static trical_real times_pow2(trical_real v, int ex) {
    for (; ex >= 8; ex -= 8) v *= 256;
    for (; ex <= -8; ex += 8) v /= 256;
    for (; ex > 0; ex--) v *= 2;
    for (; ex < 0; ex++) v /= 2;
    return v;
}

/* The coarse bin of a >= 0, and its edges. */
static int coarse_bin(trical_real a) {
    if (!(a >= times_pow2(1, -WEIGHTS_LOW_EXP))) return 0;
    if (!(a < times_pow2(1, WEIGHTS_OCTAVES - WEIGHTS_LOW_EXP))) return WEIGHTS_COARSE - 1;
    /* a = m 2^ex, m in [0.5, 1) (frexp's split, by exact products: a is within 2^-44 .. 2^4) */
    trical_real m = a;
    int ex = 0;
    for (; m < (trical_real)1 / 256; ex -= 8) m *= 256;
    for (; m < (trical_real)0.5; ex--) m *= 2;
    for (; m >= 1; ex++) m /= 2;
    int sub = (int)((m - (trical_real)0.5) * (2 * WEIGHTS_SUB));
    sub = sub < WEIGHTS_SUB ? sub : WEIGHTS_SUB - 1;
    return 1 + (ex - 1 + WEIGHTS_LOW_EXP) * WEIGHTS_SUB + sub;
}

static void coarse_edges(int bin, trical_real *lo, trical_real *hi) {
    const int ex = (bin - 1) / WEIGHTS_SUB + 1 - WEIGHTS_LOW_EXP, sub = (bin - 1) % WEIGHTS_SUB;
    *lo = times_pow2((trical_real)0.5 + (trical_real)sub / (2 * WEIGHTS_SUB), ex);
    *hi = times_pow2((trical_real)0.5 + (trical_real)(sub + 1) / (2 * WEIGHTS_SUB), ex);
}

/* The quantile (its rank: numerator / WEIGHTS_QUANTILE_DEN of them) of |r| at e over the readings
 * off the rails (two passes); *count gets their number. */
#define WEIGHTS_QUANTILE_DEN 4
static trical_real quantile_abs_residual(const trical_problem *p, const trical_estimate *e, int numerator,
                                         size_t *count) {
    size_t coarse[WEIGHTS_COARSE] = {0}, fine[WEIGHTS_FINE] = {0}, total = 0;
    for (size_t k = 0; k < p->n; k++) {
        const trical_real a = abs_residual(p, e, k);
        if (a < 0) continue;
        coarse[coarse_bin(a)]++;
        total++;
    }
    *count = total;
    if (total == 0) return 0;
    /* ceil(total numerator / DEN), 1-based, without overflow: the lower median for 2 / 4. */
    const size_t rank = (total / WEIGHTS_QUANTILE_DEN) * (size_t)numerator +
                        (total % WEIGHTS_QUANTILE_DEN * (size_t)numerator + WEIGHTS_QUANTILE_DEN - 1) /
                            WEIGHTS_QUANTILE_DEN;
    size_t below = 0;
    int bin = 0;
    while (below + coarse[bin] < rank) below += coarse[bin++];
    if (bin == 0) return 0;                                                  /* below 2^-44: a perfect fit */
    if (bin == WEIGHTS_COARSE - 1) return times_pow2(1, WEIGHTS_OCTAVES - WEIGHTS_LOW_EXP); /* no fit */
    trical_real lo, hi;
    coarse_edges(bin, &lo, &hi);
    const trical_real width = (hi - lo) / WEIGHTS_FINE;
    for (size_t k = 0; k < p->n; k++) {
        const trical_real a = abs_residual(p, e, k);
        if (a < 0 || coarse_bin(a) != bin) continue;
        int j = (int)((a - lo) / width);
        fine[j < 0 ? 0 : j < WEIGHTS_FINE ? j : WEIGHTS_FINE - 1]++;
    }
    int j = 0;
    while (j < WEIGHTS_FINE - 1 && below + fine[j] < rank) below += fine[j++];
    return lo + ((trical_real)j + (trical_real)0.5) * width;
}

static void set_reference(trical_problem *p, const trical_estimate *e, trical_real cut, int trim) {
    memcpy(p->robust_H, e->H, sizeof p->robust_H);
    memcpy(p->robust_v, e->v, sizeof p->robust_v);
    p->robust_cut = cut;
    p->robust_trim = trim;
}

/* The lower median of |r|. */
static trical_real median_abs_residual(const trical_problem *p, const trical_estimate *e, size_t *count) {
    return quantile_abs_residual(p, e, 2, count);
}

/* Readings of nonzero weight. */
static size_t count_kept(const trical_problem *p) {
    size_t kept = 0;
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3];
        trical_problem_scaled(p, k, z);
        kept += trical_weights_reading(p, p->samples + 3 * k, z) > 0;
    }
    return kept;
}

/* WEIGHTS_START_STEPS concentration steps in p's model; returns when a step fails or collapses. */
static void concentrate(trical_problem *p, const trical_settings *s, trical_estimate *e) {
    for (int step = 0; step < WEIGHTS_START_STEPS; step++) {
        size_t count;
        const trical_real cut = quantile_abs_residual(p, e, WEIGHTS_START_KEEP, &count);
        if (!(cut > 0) || count < WEIGHTS_CONCENTRATE_MIN) break; /* a perfect fit, or too few readings */
        set_reference(p, e, cut, 1);
        trical_estimate next = *e;
        trical_status st = TRICAL_ERROR_NOT_ELLIPSOID;
        if (s->sensor == TRICAL_SENSOR_MAG || p->model == TRICAL_MODEL_OFFSET) /* a sphere fit: linear */
            st = trical_ellipsoid_fit(p, p->model, &next);
        const int by_gn = st != TRICAL_OK;
        if (by_gn) { /* an accelerometer, or kept readings that are not an ellipsoid */
            next = *e;
            trical_settings gs = *s;
            gs.solver.max_iterations = 20; /* a start, not the solution */
            trical_solver_report report;
            memset(&report, 0, sizeof report);
            st = trical_solver_gn.solve(p, &gs, &next, NULL, 0, NULL, &report);
        }
        if (st == TRICAL_OK) st = trical_model_estimate(p->model, &next);
        if (st != TRICAL_OK || !trical_all_finite(&next.H[0][0], 9) || !trical_all_finite(next.v, 3)) break;
        /* gn's degenerate minimum H -> 0 (NOTES.md) fits any subset: not a start. (The algebraic
         * fit has none; its first step may rightly scale H by far more: a start whose radius
         * outliers inflated.) */
        trical_real sv0[3], sv1[3];
        trical_mat3_singular_values(e->H, sv0);
        trical_mat3_singular_values(next.H, sv1);
        if (by_gn && !(sv1[0] >= s->judgment.collapse_ratio * sv0[0])) break;
        *e = next;
    }
}

/* The median of axis i's readings off the rails: two passes of WEIGHTS_FINE bins over [lo, hi]. */
static trical_real axis_median(const trical_problem *p, int i) {
    size_t bins[WEIGHTS_FINE], total = 0, below = 0;
    trical_real lo = p->lo[i], width = (p->hi[i] - p->lo[i]) / WEIGHTS_FINE;
    int bin = 0;
    for (int level = 0; level < 2 && width > 0; level++) {
        memset(bins, 0, sizeof bins);
        size_t inside = 0;
        for (size_t k = 0; k < p->n; k++) {
            const trical_real *y = p->samples + 3 * k;
            int rail = 0;
            for (int a = 0; a < 3; a++) rail |= (p->rail[a][0] && y[a] == p->lo[a]) || (p->rail[a][1] && y[a] == p->hi[a]);
            if (rail) continue;
            if (level == 0) total++;
            const trical_real t = (y[i] - lo) / width;
            if (level == 1 && !(t >= 0 && t < WEIGHTS_FINE)) continue; /* another coarse bin */
            int j = (int)t;
            bins[j < 0 ? 0 : j < WEIGHTS_FINE ? j : WEIGHTS_FINE - 1]++;
            inside++;
        }
        (void)inside;
        if (total == 0) return (p->lo[i] + p->hi[i]) / 2;
        const size_t rank = (total + 1) / 2;
        bin = 0;
        while (bin < WEIGHTS_FINE - 1 && below + bins[bin] < rank) below += bins[bin++];
        if (level == 0) {
            lo += (trical_real)bin * width;
            width /= WEIGHTS_FINE;
        }
    }
    return lo + ((trical_real)bin + (trical_real)0.5) * width;
}

void trical_weights_start(trical_problem *p, const trical_settings *s, trical_estimate *e) {
    /* Below WEIGHTS_START_MIN readings a parameter, a 3/4 subset is fitted nearly exactly by
     * every model and concentration steps chase noise; trical_weights_solve then solves plainly. */
    if (p->n < (size_t)(WEIGHTS_START_MIN * trical_model_parameters(p->model))) return;
    /* Two starts, the better kept (the smaller median |residual|, the criterion of least median
     * and least trimmed squares): the initial estimate, concentrated in the model; and a sphere
     * about the readings' coordinate-wise median (the algebraic fit needs the origin inside the
     * readings' surface, which outliers can move the problem's centre out of: problem.c's sphere
     * fit is least squares), concentrated (the offset model: 4 parameters, determined by most of
     * a sphere's readings even with a cap left out), then in the model. */
    trical_estimate direct = *e;
    concentrate(p, s, &direct);
    trical_problem local = *p;
    for (int i = 0; i < 3; i++) local.center[i] = axis_median(p, i);
    trical_estimate sphere;
    trical_estimate_identity(&sphere);
    local.model = TRICAL_MODEL_OFFSET;
    concentrate(&local, s, &sphere);
    /* In p's scaling: z_local = z + (c - c_local) / s, so v <- v - H (c - c_local) / s. */
    trical_real d[3], Hd[3];
    for (int i = 0; i < 3; i++) d[i] = (p->center[i] - local.center[i]) * p->inv_scale;
    trical_mat3_vec(sphere.H, d, Hd);
    for (int i = 0; i < 3; i++) sphere.v[i] -= Hd[i];
    if (trical_model_estimate(p->model, &sphere) == TRICAL_OK) {
        concentrate(p, s, &sphere);
        size_t count;
        if (median_abs_residual(p, &sphere, &count) < median_abs_residual(p, &direct, &count)) direct = sphere;
    }
    *e = direct;
    p->robust_cut = 0;
    p->robust_trim = 0;
}

trical_status trical_weights_solve(trical_problem *p, const trical_settings *s, const trical_solver *solver,
                                   trical_estimate *e, void *work, size_t work_bytes, trical_trace *trace,
                                   trical_solver_report *report) {
    /* Too few readings a parameter for a robust scale (the median of a few dozen residuals of a
     * fit that nearly interpolates them): plain least squares, every reading kept. */
    if (p->n < (size_t)(WEIGHTS_START_MIN * trical_model_parameters(p->model))) {
        p->robust_cut = 0;
        p->kept = p->n;
        return solver->solve(p, s, e, work, work_bytes, trace, report);
    }
    /* Residuals below this are rounding (scaled units): noise-free data keep every reading. */
    const trical_real sigma_floor = TRICAL_SQRT(TRICAL_EPS);
    trical_settings rs = *s;
    int iterations = 0;
    trical_status st = TRICAL_OK;
    for (int round = 0; round < WEIGHTS_MAX_ROUNDS && iterations < s->solver.max_iterations; round++) {
        size_t count;
        trical_real sigma = WEIGHTS_MAD_SCALE * median_abs_residual(p, e, &count);
        /* A fit of p parameters shrinks its N residuals by about sqrt((N - p) / N): undone, so that
         * a few dozen readings do not look like outliers to their own fit. */
        const size_t params = (size_t)trical_model_parameters(p->model);
        if (count > 2 * params) sigma *= TRICAL_SQRT((trical_real)count / (trical_real)(count - params));
        sigma = sigma > sigma_floor ? sigma : sigma_floor;
        const trical_estimate before = *e;
        /* The round runs about the estimate's centre c + s H^-1 v (v = 0 there): the ellipsoid
         * fit needs the origin inside the readings, which outliers can move problem.c's centre
         * out of. Back in p's scaling, v = v_local - H (c - c_local) / s. */
        trical_problem local = *p;
        trical_real Hi[3][3], centre[3];
        if (trical_mat3_inverse(e->H, Hi) == TRICAL_OK) {
            trical_mat3_vec(Hi, e->v, centre);
            for (int i = 0; i < 3; i++) local.center[i] = p->center[i] + p->scale * centre[i];
            e->v[0] = e->v[1] = e->v[2] = 0;
        }
        set_reference(&local, e, s->robust.constant * sigma, 0);
        trical_solver_report rr;
        memset(&rr, 0, sizeof rr);
        rr.stop_reason = TRICAL_STOP_CLOSED_FORM;
        rs.solver.max_iterations = s->solver.max_iterations - iterations; /* the cap holds for the rounds together */
        st = solver->solve(&local, &rs, e, work, work_bytes, trace, &rr);
        trical_real d[3], Hd[3];
        for (int i = 0; i < 3; i++) d[i] = (p->center[i] - local.center[i]) * p->inv_scale;
        trical_mat3_vec(e->H, d, Hd);
        for (int i = 0; i < 3; i++) e->v[i] -= Hd[i];
        p->robust_cut = local.robust_cut;
        iterations += rr.iterations;
        *report = rr;
        report->iterations = iterations;
        if (st != TRICAL_OK) break;
        trical_real moved = 0;
        for (int i = 0; i < 3; i++) {
            const trical_real dv = TRICAL_FABS(e->v[i] - before.v[i]);
            moved = dv > moved ? dv : moved;
            for (int j = 0; j < 3; j++) {
                const trical_real dh = TRICAL_FABS(e->H[i][j] - before.H[i][j]);
                moved = dh > moved ? dh : moved;
            }
        }
        if (!(moved > WEIGHTS_SETTLE * sigma / TRICAL_SQRT((trical_real)(count > 0 ? count : 1)))) break;
    }
    /* The weights at the solution: what `rejected`, the coverage, the uncertainty and the verdict
     * see. The solver's normal equations (gn) were those of the last round's weights and of its
     * own centre (local): calibrate.c computes them anew at the solution. */
    set_reference(p, e, p->robust_cut, 0);
    p->kept = count_kept(p);
    report->has_normal = 0;
    return st;
}

void trical_rejected(const trical_result *r, const trical_real *samples, size_t n, unsigned char *rejected) {
    for (size_t k = 0; k < n; k++) {
        const trical_real *y = samples + 3 * k;
        int out = 0;
        if (r->robust.cut > 0) { /* the solution's weights (set_reference): 0 at a rail or beyond the cut */
            for (int i = 0; i < 3; i++) out |= y[i] == r->clipping.rail_value[i][0] || y[i] == r->clipping.rail_value[i][1];
            const trical_real d[3] = {y[0] - r->offset[0], y[1] - r->offset[1], y[2] - r->offset[2]};
            trical_real m[3];
            trical_mat3_vec(r->matrix, d, m);
            out |= !(TRICAL_FABS(TRICAL_SQRT(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) - 1) < r->robust.cut);
        }
        rejected[k] = (unsigned char)out;
    }
}
