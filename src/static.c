/**
 * @file static.c
 * @brief Static-pose detection: the still intervals of a continuous log, each averaged into
 *        one reading (include/trical.h, section "static-pose detection").
 *
 * Not in the paper: the paper calibrates from readings in many orientations, and for an
 * accelerometer every reading taken while the sensor moves carries the motion's specific
 * force on top of gravity (|a| != 1 g), which no calibration removes. Averaging the still
 * intervals keeps the orientations and drops the motion (the multi-position scheme of
 * Tedaldi, Pretto & Menegatti 2014, who judge stillness by the variance of the readings).
 *
 * Streaming: readings are summed into blocks of `window` readings, relative to the block's
 * first reading (so that float sums of counts keep their precision); each full block is
 * judged still or moving once, and still blocks are merged into the run in progress with
 * the shifted-sum update (sums about one point moved to another):
 *     S1' = S1 + n d,   S2' = S2 + 2 d S1 + n d^2,   d = shift_block - shift_run.
 * Variances are sample variances (n - 1), per axis, summed over the three axes:
 * (input units)^2.
 *
 * Every sum is of readings divided by a power of 2 (the gyro's by its own): the same bits as the
 * readings' own sums, and no square overflows or underflows for readings of 1e200 or 1e-200 units.
 * The batch form takes the power at or below the log's largest |value|; trical_static_push alone
 * the one of the first nonzero reading, and a reading it scales beyond the real type's range is
 * taken for non-finite. Floors, means and spreads are scaled back where they leave the detector.
 */
#include "config.h"

#include <string.h>

trical_static_settings trical_static_settings_default(size_t window) {
    trical_static_settings s;
    s.window = window;
    s.min_samples = 2 * window;
    s.edge_blocks = 0;
    s.accel_factor = (trical_real)4;
    s.gyro_factor = (trical_real)1000;
    s.accel_floor = 0;
    s.gyro_floor = 0;
    /* Still-pose logs give 1.3-1.9, a slow continuous tumbling 3.9 (its calibration is good:
     * 0.4 %), a handheld log 4.6 and logs with handling between poses 14-15 (their calibration
     * from every row leaves 3.3-4.4 %). */
    s.motion_threshold = (trical_real)4.5;
    s.max_noise = (trical_real)0.1;
    return s;
}

static int finite_positive(trical_real x) { return isfinite(x) && x > 0; }

/* The power of 2 at or below the largest finite |value| m of v[0 .. n - 1] (m / s in [1, 2): none
 * above the largest real is a power of 2), 0 when there is none but 0. */
static trical_real power_of_2(const trical_real *v, size_t n) {
    trical_real m = 0;
    for (size_t i = 0; i < n; i++) m = isfinite(v[i]) && TRICAL_FABS(v[i]) > m ? TRICAL_FABS(v[i]) : m;
    if (m == 0) return 0;
    trical_real s = 1;
    while (s <= m / 2) s *= 2;
    while (s > m) s /= 2;
    return s;
}

static int settings_valid(const trical_static_settings *s) {
    return s->window >= 2 && s->min_samples >= 1 && s->edge_blocks <= TRICAL_STATIC_MAX_EDGE &&
           finite_positive(s->accel_factor) && s->accel_factor > 1 && finite_positive(s->gyro_factor) &&
           s->gyro_factor > 1 && isfinite(s->accel_floor) && s->accel_floor >= 0 && isfinite(s->gyro_floor) &&
           s->gyro_floor >= 0 && finite_positive(s->motion_threshold) && s->motion_threshold > 1 &&
           finite_positive(s->max_noise) && s->max_noise <= 1;
}

static void run_reset(trical_static_state *st) {
    st->pending_count = 0;
    st->run_blocks = 0;
    st->run_start = 0;
    st->run_count = 0;
    for (int i = 0; i < 3; i++) st->run_shift[i] = st->run_sum[i] = st->run_sq[i] = 0;
    st->run_max = st->run_gmax = 0;
}

trical_status trical_static_init(trical_static_state *state, const trical_static_settings *settings, int has_gyro) {
    if (!state || !settings) return TRICAL_ERROR_NULL_ARGUMENT;
    if (!settings_valid(settings)) return TRICAL_ERROR_INVALID_SETTINGS;
    memset(state, 0, sizeof *state);
    state->settings = *settings;
    state->has_gyro = has_gyro ? 1 : 0;
    state->floor = settings->accel_floor; /* (input units)^2 until the scale is known (push) */
    state->gfloor = settings->gyro_floor;
    state->learn = settings->accel_floor == 0;
    state->glearn = settings->gyro_floor == 0;
    state->scale = state->gscale = 1;
    state->scaled = 0;
    run_reset(state);
    return TRICAL_OK;
}

/* Summed per-axis sample variance from sums about a shift (n >= 2). */
static trical_real variance3(const trical_real sum[3], const trical_real sq[3], size_t n) {
    const trical_real rn = (trical_real)n;
    trical_real v = 0;
    for (int i = 0; i < 3; i++) {
        trical_real vi = (sq[i] - sum[i] * sum[i] / rn) / (rn - 1);
        v += vi > 0 ? vi : 0;
    }
    return v;
}

static trical_real variance1(trical_real sum, trical_real sq, size_t n) {
    const trical_real rn = (trical_real)n;
    trical_real v = (sq - sum * sum / rn) / (rn - 1);
    return v > 0 ? v : 0;
}

/* Merge a still block's sums into the run (the shifted-sum update of the file comment). */
static void run_merge(trical_static_state *st, const trical_static_block *b) {
    const trical_real rn = (trical_real)b->count;
    if (st->run_count == 0) {
        st->run_start = b->start;
        for (int i = 0; i < 3; i++) st->run_shift[i] = b->shift[i];
    }
    for (int i = 0; i < 3; i++) {
        const trical_real d = b->shift[i] / st->scale - st->run_shift[i] / st->scale;
        st->run_sq[i] += b->sq[i] + 2 * d * b->sum[i] + rn * d * d;
        st->run_sum[i] += b->sum[i] + rn * d;
    }
    st->run_count += b->count;
}

/* The run ends: write it when it is long enough; start a new one. */
static int run_close(trical_static_state *st, trical_static_interval *out) {
    int emitted = 0;
    const size_t n = st->run_count;
    if (n > 0 && n >= st->settings.min_samples) {
        const trical_real rn = (trical_real)n;
        if (out) {
            out->start = st->run_start;
            out->count = n;
            for (int i = 0; i < 3; i++) {
                out->mean[i] = st->run_shift[i] + st->scale * (st->run_sum[i] / rn);
                trical_real v = n > 1 ? (st->run_sq[i] - st->run_sum[i] * st->run_sum[i] / rn) / (rn - 1) : 0;
                out->spread[i] = v > 0 ? st->scale * TRICAL_SQRT(v) : 0;
            }
        }
        emitted = 1;
    }
    run_reset(st);
    return emitted;
}

/* A full block: judge it, extend or end the run. Returns 1 when a run ended and was written. */
static int block_judge(trical_static_state *st, trical_static_interval *out) {
    const trical_static_block *b = &st->block;
    const trical_static_settings *s = &st->settings;
    const trical_real va = variance3(b->sum, b->sq, b->count);
    const trical_real vg = st->has_gyro ? variance3(b->gsum, b->gsq, b->count) : 0;
    const trical_real vm = variance1(b->msum, b->msq, b->count);
    /* A sum beyond the real type's range (readings far beyond the scale) is a non-finite block. */
    if (b->nonfinite || !isfinite(va) || !isfinite(vg) || !isfinite(vm)) return run_close(st, out);
    st->blocks++;
    st->mvar_sum += vm;
    if (vm > 0 && (st->mfloor == 0 || vm < st->mfloor)) st->mfloor = vm;
    /* Noisier than max_noise of its own magnitude: never still, never the floor. */
    trical_real mean[3], m2 = 0;
    for (int i = 0; i < 3; i++) {
        mean[i] = b->shift[i] / st->scale + b->sum[i] / (trical_real)b->count;
        m2 += mean[i] * mean[i];
    }
    if (va > 3 * s->max_noise * s->max_noise * m2) return run_close(st, out);
    /* A lower floor (a quieter block than any before): the run in progress may not be
     * still by it. Zero-variance blocks (a stuck or clipped sensor) never set the floor. */
    int lowered = 0;
    if (st->learn && va > 0 && (st->floor == 0 || va < st->floor)) {
        st->floor = va;
        lowered = 1;
    }
    if (st->has_gyro && st->glearn && vg > 0 && (st->gfloor == 0 || vg < st->gfloor)) {
        st->gfloor = vg;
        lowered = 1;
    }
    int emitted = 0;
    if (lowered && (st->run_max > s->accel_factor * st->floor || st->run_gmax > s->gyro_factor * st->gfloor))
        run_reset(st); /* judged still against a floor the log has since shown to be too high */
    const int still = va <= s->accel_factor * st->floor && (!st->has_gyro || vg <= s->gyro_factor * st->gfloor);
    if (!still) return run_close(st, out);
    /* A still block whose mean moved from the last still block's by more than a still block's
     * spread may lie in another pose (a jump between blocks, or a log joined from pieces):
     * the run ends and a new one starts here. */
    trical_real jump = 0;
    for (int i = 0; i < 3; i++) jump += (mean[i] - st->last_mean[i]) * (mean[i] - st->last_mean[i]);
    for (int i = 0; i < 3; i++) st->last_mean[i] = mean[i];
    if (st->run_blocks > 0 && jump > s->accel_factor * st->floor) emitted = run_close(st, out);
    if (va > st->run_max) st->run_max = va;
    if (vg > st->run_gmax) st->run_gmax = vg;
    st->run_blocks++;
    if (st->run_blocks <= s->edge_blocks) return emitted; /* the run's first blocks are dropped */
    st->pending[st->pending_count++] = *b;
    if (st->pending_count > s->edge_blocks) { /* the oldest held-back block is not an end block */
        run_merge(st, &st->pending[0]);
        for (size_t i = 1; i < st->pending_count; i++) st->pending[i - 1] = st->pending[i];
        st->pending_count--;
    }
    return emitted;
}

/* Sets the readings' scale (gyro 0) or the gyro's (gyro 1) to the power of 2 s, and a floor given
 * in the settings to its scaled value. */
static void set_scale(trical_static_state *st, int gyro, trical_real s) {
    if (gyro) {
        st->gscale = s;
        if (!st->glearn) st->gfloor = st->gfloor / s / s;
    } else {
        st->scale = s;
        if (!st->learn) st->floor = st->floor / s / s;
    }
    st->scaled |= 1 << gyro;
}

/* The scales, from the first nonzero finite reading (and gyro reading), where none was set: until
 * then every value pushed is 0, and so is every sum, in any scale. */
static void learn_scales(trical_static_state *st, const trical_real reading[3], const trical_real *gyro) {
    trical_real s;
    if (!(st->scaled & 1) && (s = power_of_2(reading, 3)) > 0) set_scale(st, 0, s);
    if (gyro && !(st->scaled & 2) && (s = power_of_2(gyro, 3)) > 0) set_scale(st, 1, s);
}

int trical_static_push(trical_static_state *state, const trical_real reading[3], const trical_real *gyro,
                       trical_static_interval *out) {
    if (!state || !reading) return 0;
    trical_static_block *b = &state->block;
    const int use_gyro = state->has_gyro && gyro;
    int finite = isfinite(reading[0]) && isfinite(reading[1]) && isfinite(reading[2]);
    if (state->has_gyro) finite = finite && use_gyro && isfinite(gyro[0]) && isfinite(gyro[1]) && isfinite(gyro[2]);
    if (finite) learn_scales(state, reading, use_gyro ? gyro : NULL);
    const trical_real s = state->scale, gs = state->gscale;
    trical_real y[3] = {0, 0, 0}, g[3] = {0, 0, 0}; /* scaled */
    if (finite)
        for (int i = 0; i < 3; i++) {
            y[i] = reading[i] / s;
            g[i] = use_gyro ? gyro[i] / gs : 0;
            finite = finite && isfinite(y[i]) && isfinite(g[i]);
        }
    const trical_real mag = TRICAL_SQRT(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
    if (b->count == 0) {
        memset(b, 0, sizeof *b);
        b->start = state->index;
        if (finite) {
            for (int i = 0; i < 3; i++) {
                b->shift[i] = reading[i];
                b->gshift[i] = use_gyro ? gyro[i] : 0;
            }
            b->mshift = mag;
        } else {
            b->nonfinite = 1;
        }
    }
    if (!finite) {
        b->nonfinite = 1;
    } else if (!b->nonfinite) {
        for (int i = 0; i < 3; i++) {
            const trical_real d = y[i] - b->shift[i] / s;
            b->sum[i] += d;
            b->sq[i] += d * d;
            if (use_gyro) {
                const trical_real e = g[i] - b->gshift[i] / gs;
                b->gsum[i] += e;
                b->gsq[i] += e * e;
            }
        }
        const trical_real dm = mag - b->mshift;
        b->msum += dm;
        b->msq += dm * dm;
    }
    b->count++;
    state->index++;
    if (b->count < state->settings.window) return 0;
    const int emitted = block_judge(state, out);
    b->count = 0;
    return emitted;
}

int trical_static_finish(trical_static_state *state, trical_static_interval *out) {
    if (!state) return 0;
    state->block.count = 0; /* a last, partial block is not judged */
    return run_close(state, out);
}

trical_real trical_static_motion(const trical_static_state *state) {
    if (!state || state->blocks == 0) return 0;
    if (state->mfloor == 0) return 1; /* every block's magnitude constant: nothing moved */
    /* Two roots: the quotient overflows for a denormal floor. */
    return TRICAL_SQRT(state->mvar_sum / (trical_real)state->blocks) / TRICAL_SQRT(state->mfloor);
}

trical_status trical_static_detect(const trical_real *readings, const trical_real *gyro, size_t n,
                                   const trical_static_settings *settings, trical_static_interval *intervals,
                                   size_t capacity, trical_static_report *report) {
    if (!settings || (n > 0 && !readings) || (capacity > 0 && !intervals)) return TRICAL_ERROR_NULL_ARGUMENT;
    if (!settings_valid(settings)) return TRICAL_ERROR_INVALID_SETTINGS;
    const int has_gyro = gyro != NULL;
    trical_static_state st;
    /* Pass 1: the floors (the quietest block of the whole log) and the motion measure, the sums in
     * units of the log's largest values (none overflows). */
    trical_status status = trical_static_init(&st, settings, has_gyro);
    if (status != TRICAL_OK) return status;
    const trical_real scale = power_of_2(readings, 3 * n), gscale = has_gyro ? power_of_2(gyro, 3 * n) : 0;
    if (scale > 0) set_scale(&st, 0, scale);
    if (gscale > 0) set_scale(&st, 1, gscale);
    for (size_t k = 0; k < n; k++) trical_static_push(&st, readings + 3 * k, has_gyro ? gyro + 3 * k : NULL, NULL);
    const trical_real motion = trical_static_motion(&st), floor = st.floor, gfloor = st.gfloor;
    const int scaled = st.scaled;
    /* Pass 2: every block judged against those floors (scaled: in pass 1's scales). */
    status = trical_static_init(&st, settings, has_gyro);
    if (status != TRICAL_OK) return status;
    st.scale = scale > 0 ? scale : 1;
    st.gscale = gscale > 0 ? gscale : 1;
    st.scaled = scaled;
    st.floor = floor;
    st.gfloor = gfloor;
    st.learn = floor == 0;
    st.glearn = gfloor == 0;
    size_t found = 0, still = 0;
    trical_static_interval iv;
    for (size_t k = 0; k <= n; k++) {
        const int got = k < n ? trical_static_push(&st, readings + 3 * k, has_gyro ? gyro + 3 * k : NULL, &iv)
                              : trical_static_finish(&st, &iv);
        if (!got) continue;
        if (found < capacity) intervals[found] = iv;
        found++;
        still += iv.count;
    }
    if (report) {
        report->intervals = found;
        report->still_samples = still;
        report->blocks = st.blocks;
        report->accel_floor = st.floor * st.scale * st.scale;
        report->gyro_floor = has_gyro ? st.gfloor * st.gscale * st.gscale : 0;
        report->motion = motion;
    }
    return TRICAL_OK;
}
