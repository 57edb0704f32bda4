/**
 * @file clipping.c
 * @brief Readings stuck at an ADC's rails (DESIGN.md, reason `clipping`).
 *
 * A saturated axis reports its extreme value for every reading beyond it, so readings
 * pile up at exactly that value. Per axis and per extreme (its minimum and its maximum
 * over the readings): when at least TRICAL_CLIP_MIN readings equal the extreme exactly
 * and they outnumber the readings in the band next to it, they are counted as clipped.
 * The band is 1 % of the axis' range wide, or TRICAL_CLIP_STEPS quantisation steps if
 * wider (up to 5 %: step()): a sensor with fewer than a hundred steps across its range (a
 * 10-bit accelerometer, a 14-bit magnetometer: tens of counts per unit field) has about
 * one step's worth of readings at its extreme, the band two steps' worth; a rail holds
 * every reading beyond it. A continuous distribution has few readings at exactly its
 * extreme. One pass over the readings (the ranges and the steps come from problem.c's
 * first pass), and one more to count the readings where more than one rail holds a pile (a reading
 * at two rails, an axis' and another's, is one clipped reading).
 *
 * Where the step is as large as the readings' noise, a pile is not yet a rail: a few
 * readings gather at an extreme by chance, and a static pose along an axis piles its
 * readings there, both at the fitted ellipsoid's extent. After the fit,
 * trical_clipping_confirmed() keeps such a pile only where the ellipsoid reaches beyond it
 * (a rail cut off the readings there) or it lies beyond the ellipsoid (an overflow marker,
 * a value no field gives), by more than a reading's standard deviation and a step. Finer
 * readings pile up only at a rail or a marker.
 *
 * An analog stage at its rail leaves no pile: the ADC's noise after it spreads the readings that
 * stop at the rail over a few counts. A compressing amplifier has no rail at all. Both leave the
 * readings near the axis' extreme inside the fitted ellipsoid, and (the fit spreading the deficit)
 * the others a little outside: trical_clipping_inward() takes, for each axis' extreme (+x, -x, ...),
 * the mean residual |M (y - b)| - 1 (after each part's own correction: consistency.c) of the
 * readings whose calibrated direction lies within 25 degrees of it, against the mean of all the
 * others. Their difference, where it is beyond TRICAL_CLIP_Z of its standard error, is the inward
 * bias, and verdict.c gives the reason when it is above settings clipping_bias. The standard error
 * is white noise's: along a path the residuals' autocorrelation comes mostly from the very misfit
 * measured here (a rail's deficit follows the direction), and widening by it would hide the rail;
 * the size limit keeps noise out.
 *
 * Readings that repeat the reading before exactly count once (a logger faster than its sensor
 * would otherwise make a pile of any value).
 *
 * A yaw log (yaw.c) gets both tests in its own geometry (trical_clipping_yaw): its "ellipsoid" is what
 * the calibration makes of each reading's field put on the model, and its sides are headings.
 */
#include <string.h>

#include "config.h"
#include "linalg.h"
#include "problem.h"
#include "judge.h"

#define TRICAL_CLIP_MIN 3
/* The band spans two steps of a quantised sensor (the values extreme + 1 and + 2 steps). */
#define TRICAL_CLIP_STEPS ((trical_real)2.5)

/* Axis i's quantisation step (problem.c), up to 2 % of its range (the band then 5 %): readings in
 * a shuffled order change by more than a step from one to the next. 0 for a constant axis. */
static trical_real step(const trical_problem *p, int i) {
    const trical_real widest = (p->hi[i] - p->lo[i]) * (trical_real)0.02;
    return p->step[i] < widest ? p->step[i] : widest;
}

/* The readings (exact repeats counted once) with a value at a rail marked in on[axis][0: lowest,
 * 1: highest]: each once, whatever the number of its axes at a rail. With a single rail marked that
 * is the rail's count (rail); with more, one pass. */
static size_t readings_at(const trical_problem *p, const size_t rail[3][2], const int on[3][2]) {
    size_t marked = 0, single = 0;
    for (int i = 0; i < 3; i++)
        for (int s = 0; s < 2; s++)
            if (on[i][s]) {
                marked++;
                single = rail[i][s];
            }
    if (marked <= 1) return single;
    size_t count = 0;
    for (size_t k = 0; k < p->n; k++) {
        if (trical_problem_repeat(p, k)) continue;
        const trical_real *y = p->samples + 3 * k;
        int at = 0;
        for (int i = 0; i < 3; i++) at |= (on[i][0] && y[i] == p->lo[i]) || (on[i][1] && y[i] == p->hi[i]);
        count += (size_t)at;
    }
    return count;
}

size_t trical_clipping_rails(const trical_problem *p, size_t rail[3][2]) {
    const trical_real *lo = p->lo, *hi = p->hi;
    size_t at[3][2] = {{0}}, near[3][2] = {{0}};
    trical_real band[3], lo_band[3], hi_band[3];
    for (int i = 0; i < 3; i++) {
        band[i] = (hi[i] - lo[i]) / 100;
        const trical_real steps = TRICAL_CLIP_STEPS * step(p, i), width = steps > band[i] ? steps : band[i];
        lo_band[i] = lo[i] + width;
        hi_band[i] = hi[i] - width;
    }
    /* Most readings are inside both bands: two comparisons an axis. */
    for (size_t k = 0; k < p->n; k++) {
        if (trical_problem_repeat(p, k)) continue;
        for (int i = 0; i < 3; i++) {
            const trical_real y = p->samples[3 * k + i];
            if (y <= lo_band[i]) {
                if (y == lo[i])
                    at[i][0]++;
                else
                    near[i][0]++;
            }
            if (y >= hi_band[i]) {
                if (y == hi[i])
                    at[i][1]++;
                else
                    near[i][1]++;
            }
        }
    }
    int on[3][2];
    for (int i = 0; i < 3; i++)
        for (int s = 0; s < 2; s++) {
            rail[i][s] = band[i] > 0 && at[i][s] >= TRICAL_CLIP_MIN && at[i][s] > near[i][s] ? at[i][s] : 0;
            on[i][s] = rail[i][s] > 0;
        }
    return readings_at(p, rail, on);
}

/* A coarse axis' rail must lie inside the fitted ellipsoid's extent (a marker beyond it) by more
 * than a standard deviation of a reading along the axis and a step: a chance pile sits at the
 * extent, the readings nearest the axis' pole reaching it to their noise. Coarse: a step of at
 * least TRICAL_CLIP_COARSE standard deviations. Measured on quantised spheres and static poses
 * (README, "Clipping"); an allowance for the gap between directions at the pole (2 / N of the
 * extent) cost more rails at N = 50 than the chance piles it kept out. */
#define TRICAL_CLIP_COARSE ((trical_real)0.25)

/* (scale M)^-1, of which M^-1 = scale (scale M)^-1: scale M has entries near 1, whatever the input units
 * (M's own determinant underflows for readings of 1e110 units). */
static trical_status scaled_inverse(const trical_real M[3][3], trical_real scale, trical_real Cinv[3][3]) {
    trical_real C[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) C[i][j] = M[i][j] * scale;
    return trical_mat3_inverse(C, Cinv);
}

size_t trical_clipping_confirmed(const trical_problem *p, const trical_result *r) {
    trical_real Cinv[3][3];
    if (scaled_inverse(r->matrix, p->scale, Cinv) != TRICAL_OK) return 0;
    int on[3][2];
    for (int i = 0; i < 3; i++) {
        /* The ellipsoid |M (y - b)| = 1 spans b_i -+ |row i of M^-1| along axis i. */
        const trical_real extent = p->scale * trical_vec3_norm(Cinv[i]);
        const trical_real sigma = r->residuals.rms * extent, q = step(p, i);
        const trical_real margin = sigma + q;
        const trical_real lo_inside = p->lo[i] - (r->offset[i] - extent); /* < 0: beyond the ellipsoid */
        const trical_real hi_inside = (r->offset[i] + extent) - p->hi[i];
        const int fine = q < TRICAL_CLIP_COARSE * sigma; /* a pile is a rail or a marker */
        on[i][0] = p->rail[i][0] > 0 && (fine || TRICAL_FABS(lo_inside) > margin);
        on[i][1] = p->rail[i][1] > 0 && (fine || TRICAL_FABS(hi_inside) > margin);
    }
    return readings_at(p, p->rail, on);
}

/* Readings within 25 degrees of an axis' extreme (cos 25 degrees), at least this many, an inward
 * bias of at least this many standard errors. */
#define TRICAL_CLIP_CAP_COS ((trical_real)0.9063078)
#define TRICAL_CLIP_CAP_MIN 20
#define TRICAL_CLIP_Z ((trical_real)4)

/* The inward bias: the largest of the six sides' (+x 0, -x 1, ...: the readings near each, against all the
 * others) beyond TRICAL_CLIP_Z standard errors, into r->clipping.bias and .axis; sums of the residuals and
 * of their squares, per side and over all readings. */
typedef struct {
    trical_real sum[6], sq[6], all_sum, all_sq;
    size_t count[6], all;
} inward_sums;

static void inward_reading(inward_sums *w, trical_real res) {
    w->all_sum += res;
    w->all_sq += res * res;
    w->all++;
}

static void inward_add(inward_sums *w, int side, trical_real res) {
    w->sum[side] += res;
    w->sq[side] += res * res;
    w->count[side]++;
}

static void inward_bias(const inward_sums *w, trical_result *r) {
    r->clipping.bias = 0;
    r->clipping.axis = 0;
    for (int side = 0; side < 6; side++) {
        const size_t rest = w->all - w->count[side];
        if (w->count[side] < TRICAL_CLIP_CAP_MIN || rest < TRICAL_CLIP_CAP_MIN) continue;
        const trical_real n = (trical_real)w->count[side], nr = (trical_real)rest;
        const trical_real mean = w->sum[side] / n, mean_rest = (w->all_sum - w->sum[side]) / nr;
        const trical_real var = (w->sq[side] - w->sum[side] * mean) / (n - 1);
        const trical_real var_rest = ((w->all_sq - w->sq[side]) - (w->all_sum - w->sum[side]) * mean_rest) / (nr - 1);
        const trical_real floor = TRICAL_EPS; /* residuals below sqrt(eps) are rounding */
        const trical_real se = TRICAL_SQRT((var > floor ? var : floor) / n + (var_rest > floor ? var_rest : floor) / nr);
        const trical_real bias = mean_rest - mean;
        if (bias > TRICAL_CLIP_Z * se && bias > r->clipping.bias) {
            r->clipping.bias = bias;
            r->clipping.axis = side;
        }
    }
}

void trical_clipping_inward(const trical_problem *p, const trical_estimate *e, const trical_parts *parts,
                            trical_result *r) {
    inward_sums w = {{0}, {0}, 0, 0, {0}, 0};
    trical_parts_cursor at = {0, 0};
    for (size_t k = 0; k < p->n; k++) {
        trical_real res, u[3];
        if (!(trical_parts_residual(p, e, parts, k, &at, &res, u) > 0)) continue;
        inward_reading(&w, res);
        for (int i = 0; i < 3; i++)
            if (TRICAL_FABS(u[i]) > TRICAL_CLIP_CAP_COS) inward_add(&w, 2 * i + (u[i] < 0), res);
    }
    inward_bias(&w, r);
}

/* A yaw log's pile beyond the noise-free readings by more than this many standard deviations (and a step)
 * is a marker: each axis' readings of a level vehicle gather about one value (the vertical axis' all the
 * time), whose noise reaches past the noise-free readings by a few standard deviations (a sphere's pole
 * holds few readings). */
#define TRICAL_CLIP_YAW_BEYOND TRICAL_CLIP_Z
/* An axis whose reading's largest change lies at least this much across the mean up direction: its
 * extremes are headings, the inward test's sides (a vertical axis' are tilts). */
#define TRICAL_CLIP_YAW_ACROSS ((trical_real)0.25)

void trical_clipping_yaw(trical_problem *p, const trical_real *up, const trical_real u0[3], trical_real sin_dip,
                         trical_real cos_dip, trical_result *r) {
    r->clipping.bias = 0;
    r->clipping.axis = 0;
    r->clipping.clipped = 0;
    trical_clipping_rails(p, p->rail);
    trical_clipping_rail_values(p, r);
    /* M^-1, with the yaw model's scale (a ring of readings leaves p's unset): row i maps a field direction
     * to axis i's reading. */
    const trical_real scale = r->report.scale;
    trical_real M[3][3], Minv[3][3];
    memcpy(M, r->matrix, sizeof M);
    if (scaled_inverse(M, scale, Minv) != TRICAL_OK) return;
    for (int i = 0; i < 9; i++) Minv[i / 3][i % 3] *= scale;
    /* The sides: row i of M^-1 across u0, where an axis' reading is largest (its opposite: smallest). */
    trical_real g[3][3];
    int across[3];
    for (int i = 0; i < 3; i++) {
        const trical_real along = trical_vec3_dot(Minv[i], u0), whole = trical_vec3_norm(Minv[i]);
        for (int j = 0; j < 3; j++) g[i][j] = Minv[i][j] - along * u0[j];
        const trical_real h = trical_vec3_norm(g[i]);
        across[i] = h > TRICAL_CLIP_YAW_ACROSS * whole;
        for (int j = 0; j < 3 && across[i]; j++) g[i][j] /= h;
    }
    trical_real reach_lo[3] = {INFINITY, INFINITY, INFINITY}, reach_hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    inward_sums w = {{0}, {0}, 0, 0, {0}, 0};
    for (size_t k = 0; k < p->n; k++) {
        if (trical_problem_repeat(p, k)) continue;
        const trical_real *y = p->samples + 3 * k, *a = up + 3 * k;
        const trical_real d[3] = {y[0] - r->offset[0], y[1] - r->offset[1], y[2] - r->offset[2]};
        trical_real m[3], u[3], h[3], h0[3];
        trical_mat3_vec(M, d, m);
        const trical_real un = trical_vec3_norm(a), mn = trical_vec3_norm(m);
        if (!(un > 0) || !(mn > 0)) continue;
        for (int j = 0; j < 3; j++) u[j] = a[j] / un;
        /* The noise-free reading: the field direction put on the model (vertical part -sin dip along the
         * reading's up, horizontal part cos dip long), mapped back. */
        const trical_real mv = trical_vec3_dot(m, u), m0 = trical_vec3_dot(m, u0);
        for (int j = 0; j < 3; j++) {
            h[j] = m[j] - mv * u[j];
            h0[j] = m[j] - m0 * u0[j];
        }
        const trical_real hn = trical_vec3_norm(h), h0n = trical_vec3_norm(h0);
        if (!(hn > 0) || !(h0n > 0)) continue;
        trical_real ideal[3];
        for (int j = 0; j < 3; j++) ideal[j] = -sin_dip * u[j] + cos_dip * h[j] / hn;
        for (int i = 0; i < 3; i++) {
            const trical_real x = r->offset[i] + trical_vec3_dot(Minv[i], ideal);
            reach_lo[i] = x < reach_lo[i] ? x : reach_lo[i];
            reach_hi[i] = x > reach_hi[i] ? x : reach_hi[i];
        }
        /* |M (y - b)| - 1, by the heading's side */
        const trical_real res = mn - 1;
        inward_reading(&w, res);
        for (int i = 0; i < 3; i++) {
            if (!across[i]) continue;
            const trical_real c = trical_vec3_dot(h0, g[i]) / h0n;
            if (TRICAL_FABS(c) > TRICAL_CLIP_CAP_COS) inward_add(&w, 2 * i + (c < 0), res);
        }
    }
    int on[3][2];
    for (int i = 0; i < 3; i++) {
        /* The step as measured, not capped at 2 % of the range (step()): a yaw log's vertical axis spans a few
         * steps of a coarse sensor, whose piles the cap would take for a fine sensor's rails. */
        const trical_real sigma = r->residuals.rms * trical_vec3_norm(Minv[i]), q = p->step[i];
        const int fine = q < TRICAL_CLIP_COARSE * sigma; /* a pile is a rail or a marker */
        /* > 0: the noise-free readings reach beyond the pile (a rail cut them off); < 0: it lies beyond them */
        const trical_real inside[2] = {p->lo[i] - reach_lo[i], reach_hi[i] - p->hi[i]};
        for (int s = 0; s < 2; s++)
            on[i][s] = p->rail[i][s] > 0 &&
                       (fine || inside[s] > sigma + q || -inside[s] > TRICAL_CLIP_YAW_BEYOND * sigma + q);
    }
    r->clipping.clipped = readings_at(p, p->rail, on);
    inward_bias(&w, r);
}
