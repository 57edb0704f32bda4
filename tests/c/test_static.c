/**
 * @file test_static.c
 * @brief Static-pose detection (src/static.c) on synthetic logs with known still intervals.
 *
 * The log: an accelerometer at 100 Hz in counts (16384 per g, the MPU-6050's), white noise
 * sigma = 50 counts per axis (the MPU-6050 recording's still noise is 50-80). Eight poses of
 * 3 s, joined by 1.5 s moves: the direction turns smoothly from one pose to the next
 * (a raised-cosine profile) while a hand acceleration of 0.3 g peak (a half sine) adds to it.
 * The truth is exact: the still intervals and the directions are known.
 *
 * Tolerances, from the noise:
 *  - boundaries: blocks are 0.5 s (50 readings) and are judged whole, so a detected interval
 *    starts at most one block after the true start and ends at most one block before the true
 *    end; it never reaches into a move by more than the move's first and last few readings,
 *    where the motion is still below the noise (raised cosine and half sine start flat): 0.1 s.
 *  - means: the mean of n >= 100 readings of noise 50 counts has a standard error of
 *    50 / sqrt(n) <= 5 counts per axis; 4 standard errors (20 counts) bound it.
 *  - spreads: the sample standard deviation of n >= 100 readings is within 20 % of sigma
 *    (its relative standard error is 1 / sqrt(2 (n - 1)) <= 7 %; 3 of those).
 */
#include "testkit.h"
#include "config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define RATE 100
#define POSES 8
#define POSE_N (3 * RATE)
#define MOVE_N (3 * RATE / 2)
#define LOG_N (POSES * POSE_N + (POSES - 1) * MOVE_N)
#define COUNTS 16384.0
#define SIGMA 50.0
#define PI 3.14159265358979323846

static trical_real acc[3 * LOG_N], gyr[3 * LOG_N];
static double dirs[POSES][3];
static size_t true_start[POSES], true_end[POSES]; /* end exclusive */
static trical_static_interval found[64];

static void normalize(double v[3]) {
    double n = tk_norm3(v);
    for (int i = 0; i < 3; i++) v[i] /= n;
}

/* The log described in the file comment; gyro: the turn rate in counts (noise 10). */
static void make_log(tk_rng *r, double accel_peak_g) {
    size_t k = 0;
    for (int p = 0; p < POSES; p++) {
        tk_unit(r, dirs[p]);
        if (p > 0) { /* poses at least 45 degrees apart */
            double c = dirs[p][0] * dirs[p - 1][0] + dirs[p][1] * dirs[p - 1][1] + dirs[p][2] * dirs[p - 1][2];
            if (c > 0.7) {
                p--;
                continue;
            }
        }
    }
    for (int p = 0; p < POSES; p++) {
        true_start[p] = k;
        for (int j = 0; j < POSE_N; j++, k++)
            for (int i = 0; i < 3; i++) {
                acc[3 * k + i] = (trical_real)(COUNTS * dirs[p][i] + SIGMA * tk_gauss(r));
                gyr[3 * k + i] = (trical_real)(10.0 * tk_gauss(r));
            }
        true_end[p] = k;
        if (p == POSES - 1) break;
        for (int j = 0; j < MOVE_N; j++, k++) {
            double u = (double)(j + 1) / (MOVE_N + 1);
            double w = 0.5 - 0.5 * cos(PI * u); /* raised cosine from pose p to p + 1 */
            double d[3], push = accel_peak_g * sin(PI * u);
            for (int i = 0; i < 3; i++) d[i] = (1 - w) * dirs[p][i] + w * dirs[p + 1][i];
            normalize(d);
            for (int i = 0; i < 3; i++) {
                acc[3 * k + i] = (trical_real)(COUNTS * (d[i] + push * (i == 0 ? 1.0 : 0.5)) + SIGMA * tk_gauss(r));
                gyr[3 * k + i] = (trical_real)(3000.0 * sin(PI * u) + 10.0 * tk_gauss(r));
            }
        }
    }
}

static void check_found(const char *what, const trical_static_interval *iv, size_t count) {
    TK_CHECK_MSG(count == POSES, "%s: %zu intervals found, %d poses", what, count, POSES);
    if (count != POSES) return;
    for (size_t p = 0; p < POSES; p++) {
        const size_t s = iv[p].start, e = iv[p].start + iv[p].count;
        TK_CHECK_MSG(s + 10 >= true_start[p] && s <= true_start[p] + 50, "%s pose %zu: start %zu, true %zu", what, p,
                     s, true_start[p]);
        TK_CHECK_MSG(e <= true_end[p] + 10 && e + 50 >= true_end[p], "%s pose %zu: end %zu, true %zu", what, p, e,
                     true_end[p]);
        for (int i = 0; i < 3; i++) {
            TK_CHECK_CLOSE(iv[p].mean[i], COUNTS * dirs[p][i], 20.0);
            TK_CHECK_CLOSE(iv[p].spread[i], SIGMA, 0.2 * SIGMA);
        }
    }
}

/* The log of seed 7 with 0.3 g pushes, and the settings the tests below detect it with. */
static trical_static_settings seven_log(void) {
    tk_rng r;
    tk_rng_seed(&r, 7);
    make_log(&r, 0.3);
    trical_static_settings s = trical_static_settings_default(RATE / 2);
    s.min_samples = RATE;
    return s;
}

static void test_batch_and_stream(void) {
    trical_static_settings s = seven_log();
    trical_static_report rep;
    for (int with_gyro = 0; with_gyro < 2; with_gyro++) {
        TK_CHECK_STATUS(trical_static_detect(acc, with_gyro ? gyr : NULL, LOG_N, &s, found, 64, &rep), TRICAL_OK);
        TK_CHECK_INT(rep.intervals, POSES);
        check_found(with_gyro ? "batch, gyro" : "batch", found, rep.intervals);
        size_t still = 0;
        for (size_t p = 0; p < rep.intervals && p < 64; p++) still += found[p].count;
        TK_CHECK_INT(rep.still_samples, still);
        TK_CHECK_INT(rep.blocks, LOG_N / (RATE / 2));
        /* the quietest block's summed variance: 3 sigma^2 times a chi-square factor near 1 */
        TK_CHECK_MSG(rep.accel_floor > 0.5 * 3 * SIGMA * SIGMA && rep.accel_floor < 3 * SIGMA * SIGMA,
                     "accel floor %g, 3 sigma^2 = %g", (double)rep.accel_floor, 3 * SIGMA * SIGMA);
        TK_CHECK(with_gyro ? rep.gyro_floor > 0 : rep.gyro_floor == 0);
        TK_CHECK_MSG(rep.motion > s.motion_threshold, "motion %g: the moves push 0.3 g", (double)rep.motion);
    }

    /* Streaming with the batch's floors gives the batch's intervals, bit for bit. */
    trical_static_settings fixed = s;
    fixed.accel_floor = rep.accel_floor;
    fixed.gyro_floor = rep.gyro_floor;
    trical_static_state st;
    TK_CHECK_STATUS(trical_static_init(&st, &fixed, 1), TRICAL_OK);
    trical_static_interval iv[64];
    size_t n = 0;
    for (size_t k = 0; k < LOG_N; k++)
        if (trical_static_push(&st, acc + 3 * k, gyr + 3 * k, &iv[n])) n++;
    if (trical_static_finish(&st, &iv[n])) n++;
    TK_CHECK_INT(n, rep.intervals);
    TK_CHECK(n == rep.intervals && memcmp(iv, found, n * sizeof iv[0]) == 0);

    /* Streaming that learns its floor as it goes finds the same poses (its floor can only be
     * higher early on: the log starts still here). */
    TK_CHECK_STATUS(trical_static_init(&st, &s, 1), TRICAL_OK);
    n = 0;
    for (size_t k = 0; k < LOG_N; k++)
        if (trical_static_push(&st, acc + 3 * k, gyr + 3 * k, &iv[n])) n++;
    if (trical_static_finish(&st, &iv[n])) n++;
    check_found("stream, learned floor", iv, n);
    TK_CHECK_CLOSE(trical_static_motion(&st), rep.motion, 1e-6 * rep.motion);

    /* Capacity: the report counts every interval, only `capacity` are written. */
    trical_static_interval two[2];
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, LOG_N, &s, two, 2, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, POSES);
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, LOG_N, &s, NULL, 0, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, POSES);
}

/* Extreme units: the log times 2^600 or 2^-600 (exact) gives the same intervals, the means and
 * spreads times the same factor bit for bit; times 1e200 or 1e-200 the same intervals (the sums'
 * squares would overflow and underflow in input units). */
static void test_extreme_units(void) {
    trical_static_settings s = seven_log();
    trical_static_report rep, ref;
    static trical_static_interval want[64];
    static trical_real scaled[3 * LOG_N], gscaled[3 * LOG_N];
    TK_CHECK_STATUS(trical_static_detect(acc, gyr, LOG_N, &s, want, 64, &ref), TRICAL_OK);
    const double factors[4] = {0x1p600, 0x1p-600, 1e200, 1e-200};
    for (int f = 0; f < (TRICAL_RANGE_EXP >= 600 ? 4 : 0); f++) {
        const trical_real k = (trical_real)factors[f];
        for (size_t i = 0; i < 3 * LOG_N; i++) {
            scaled[i] = acc[i] * k;
            gscaled[i] = gyr[i] * k;
        }
        TK_CHECK_STATUS(trical_static_detect(scaled, gscaled, LOG_N, &s, found, 64, &rep), TRICAL_OK);
        TK_CHECK_MSG(rep.intervals == ref.intervals, "x %g: %zu intervals, %zu at x 1", factors[f], rep.intervals,
                     ref.intervals);
        for (size_t p = 0; p < rep.intervals && p < ref.intervals; p++) {
            TK_CHECK_INT(found[p].start, want[p].start);
            TK_CHECK_INT(found[p].count, want[p].count);
            for (int i = 0; i < 3; i++) {
                if (f < 2) {
                    TK_CHECK(found[p].mean[i] == want[p].mean[i] * k && found[p].spread[i] == want[p].spread[i] * k);
                } else {
                    TK_CHECK_CLOSE(found[p].mean[i] / k, want[p].mean[i], 1e-9 * COUNTS);
                    TK_CHECK_CLOSE(found[p].spread[i] / k, want[p].spread[i], 1e-9 * COUNTS);
                }
            }
        }
        TK_CHECK_CLOSE(rep.motion, ref.motion, 1e-9 * ref.motion);
    }
}

/* Poses without moves between them, joined exactly at a block boundary (a log pasted from
 * pieces, as imucal's is): the jump in the mean starts a new interval. */
static void test_jump_between_blocks(void) {
    tk_rng r;
    tk_rng_seed(&r, 11);
    make_log(&r, 0.3);
    size_t k = 0;
    for (int p = 0; p < POSES; p++)
        for (int j = 0; j < POSE_N; j++, k++)
            for (int i = 0; i < 3; i++) acc[3 * k + i] = (trical_real)(COUNTS * dirs[p][i] + SIGMA * tk_gauss(&r));
    trical_static_settings s = trical_static_settings_default(RATE / 2);
    trical_static_report rep;
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, k, &s, found, 64, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, POSES);
    for (size_t p = 0; p < rep.intervals && p < POSES; p++) {
        TK_CHECK_INT(found[p].start, p * POSE_N);
        TK_CHECK_INT(found[p].count, POSE_N);
    }
    /* no moves: |reading| is as still inside every block as in the quietest one */
    TK_CHECK_MSG(rep.motion < 1.5, "motion %g of still poses", (double)rep.motion);
}

/* A log that starts moving: the streaming detector first takes the moving blocks for still
 * (it has no floor yet), then drops them when a quiet block shows the real floor. */
static void test_starts_moving(void) {
    tk_rng r;
    tk_rng_seed(&r, 13);
    make_log(&r, 0.3);
    /* start in the middle of the first move */
    const size_t skip = true_end[0] + MOVE_N / 4;
    trical_static_settings s = trical_static_settings_default(RATE / 2);
    trical_static_state st;
    TK_CHECK_STATUS(trical_static_init(&st, &s, 0), TRICAL_OK);
    trical_static_interval iv[64];
    size_t n = 0;
    for (size_t k = skip; k < LOG_N; k++)
        if (trical_static_push(&st, acc + 3 * k, NULL, &iv[n])) n++;
    if (trical_static_finish(&st, &iv[n])) n++;
    TK_CHECK_INT(n, POSES - 1);
    if (n > 0) TK_CHECK_MSG(iv[0].start + skip + 10 >= true_start[1], "first interval at %zu, pose 1 at %zu",
                            iv[0].start + skip, true_start[1]);
}

/* A log that starts on a vibrating table (same orientation, 8x the noise), then rests: the
 * stream takes the vibration for still until the first quiet block lowers its floor, and then
 * drops the run that held it. */
static void test_starts_vibrating(void) {
    tk_rng r;
    tk_rng_seed(&r, 29);
    const size_t shaky = 3 * RATE / 2, n = shaky + 3 * RATE;
    for (size_t k = 0; k < n; k++)
        for (int i = 0; i < 3; i++)
            acc[3 * k + i] = (trical_real)((i == 2 ? COUNTS : 0) + (k < shaky ? 8 : 1) * SIGMA * tk_gauss(&r));
    trical_static_settings s = trical_static_settings_default(RATE / 2);
    trical_static_state st;
    TK_CHECK_STATUS(trical_static_init(&st, &s, 0), TRICAL_OK);
    trical_static_interval iv[4];
    size_t got = 0;
    for (size_t k = 0; k < n && got < 4; k++)
        if (trical_static_push(&st, acc + 3 * k, NULL, &iv[got])) got++;
    if (got < 4 && trical_static_finish(&st, &iv[got])) got++;
    TK_CHECK_INT(got, 1);
    if (got == 1) {
        TK_CHECK_INT(iv[0].start, shaky);
        TK_CHECK_INT(iv[0].count, n - shaky);
    }
}

/* The gyro sees a turn the accelerometer cannot: about the gravity axis. */
static void test_gyro_sees_a_yaw_turn(void) {
    tk_rng r;
    tk_rng_seed(&r, 17);
    const size_t n = 6 * RATE;
    for (size_t k = 0; k < n; k++)
        for (int i = 0; i < 3; i++) {
            acc[3 * k + i] = (trical_real)((i == 2 ? COUNTS : 0) + SIGMA * tk_gauss(&r));
            const int turning = k >= 2 * RATE && k < 4 * RATE;
            gyr[3 * k + i] = (trical_real)((i == 2 && turning ? 5000.0 : 0) * sin(PI * (double)(k % RATE) / RATE) +
                                           10.0 * tk_gauss(&r));
        }
    trical_static_settings s = trical_static_settings_default(RATE / 2);
    trical_static_report rep;
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, n, &s, found, 64, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, 1); /* the accelerometer alone: one still interval */
    TK_CHECK_STATUS(trical_static_detect(acc, gyr, n, &s, found, 64, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, 2); /* with the gyro: before and after the turn */
    if (rep.intervals == 2) {
        TK_CHECK_INT(found[0].start + found[0].count, 2 * RATE);
        TK_CHECK_INT(found[1].start, 4 * RATE);
    }
}

static void test_bad_input(void) {
    trical_static_settings s = trical_static_settings_default(50);
    trical_static_state st;
    trical_static_report rep;
    TK_CHECK_STATUS(trical_static_init(NULL, &s, 0), TRICAL_ERROR_NULL_ARGUMENT);
    TK_CHECK_STATUS(trical_static_detect(NULL, NULL, 10, &s, found, 64, &rep), TRICAL_ERROR_NULL_ARGUMENT);
    trical_static_settings bad[7];
    for (int i = 0; i < 7; i++) bad[i] = s;
    bad[0].window = 1;
    bad[1].accel_factor = 1;
    bad[2].gyro_factor = (trical_real)NAN;
    bad[3].accel_floor = -1;
    bad[4].edge_blocks = TRICAL_STATIC_MAX_EDGE + 1;
    bad[5].motion_threshold = (trical_real)0.5;
    bad[6].max_noise = 0;
    for (int i = 0; i < 7; i++) {
        TK_CHECK_STATUS(trical_static_init(&st, &bad[i], 0), TRICAL_ERROR_INVALID_SETTINGS);
        TK_CHECK_STATUS(trical_static_detect(acc, NULL, 100, &bad[i], found, 64, &rep),
                        TRICAL_ERROR_INVALID_SETTINGS);
    }
    /* NaN: the stream and the batch take its block for moving (a still run ends there) */
    tk_rng r;
    tk_rng_seed(&r, 19);
    const size_t n = 10 * 50;
    for (size_t k = 0; k < 3 * n; k++) acc[k] = (trical_real)((k % 3 == 2 ? COUNTS : 0) + SIGMA * tk_gauss(&r));
    acc[3 * 260 + 1] = (trical_real)NAN;
    s.min_samples = 100;
    TK_CHECK_STATUS(trical_static_init(&st, &s, 0), TRICAL_OK);
    size_t got = 0;
    for (size_t k = 0; k < n; k++)
        if (trical_static_push(&st, acc + 3 * k, NULL, &found[got])) got++;
    if (trical_static_finish(&st, &found[got])) got++;
    TK_CHECK_INT(got, 2);
    if (got == 2) {
        TK_CHECK_INT(found[0].start + found[0].count, 250); /* up to the block holding the NaN */
        TK_CHECK_INT(found[1].start, 300);
    }
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, n, &s, found, 64, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, 2);
    TK_CHECK_INT(found[0].start + found[0].count, 250);
    TK_CHECK_INT(found[1].start, 300);
    /* fewer readings than a block: nothing found, no error */
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, 20, &s, found, 64, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, 0);
    TK_CHECK(rep.motion == 0);
}

/* A log that never rests (a new direction every reading): every block looks alike, so the
 * quietest one is no still block; max_noise refuses them all. */
static void test_never_still(void) {
    tk_rng r;
    tk_rng_seed(&r, 31);
    const size_t n = 20 * RATE;
    for (size_t k = 0; k < n; k++) {
        double d[3];
        tk_unit(&r, d);
        for (int i = 0; i < 3; i++) acc[3 * k + i] = (trical_real)(COUNTS * d[i] + SIGMA * tk_gauss(&r));
    }
    trical_static_settings s = trical_static_settings_default(RATE / 2);
    trical_static_report rep;
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, n, &s, found, 64, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, 0);
    TK_CHECK(rep.accel_floor == 0); /* no block could be the floor */
}

/* edge_blocks drops that many blocks at each end of every run. */
static void test_edge_blocks(void) {
    tk_rng r;
    tk_rng_seed(&r, 23);
    make_log(&r, 0.3);
    trical_static_settings s = trical_static_settings_default(RATE / 2);
    trical_static_report rep;
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, LOG_N, &s, found, 64, &rep), TRICAL_OK);
    trical_static_interval plain[POSES];
    const size_t n0 = rep.intervals;
    memcpy(plain, found, sizeof plain);
    s.edge_blocks = 1;
    TK_CHECK_STATUS(trical_static_detect(acc, NULL, LOG_N, &s, found, 64, &rep), TRICAL_OK);
    TK_CHECK_INT(rep.intervals, n0);
    for (size_t p = 0; p < rep.intervals && p < POSES; p++) {
        TK_CHECK_INT(found[p].start, plain[p].start + RATE / 2);
        TK_CHECK_INT(found[p].count, plain[p].count - RATE);
    }
}

/* The motion measure inside trical_calibrate (the reason `motion`), on the log that moves 0.3 g
 * between its poses, fitted plainly (the robust default gives the moving readings weight 0 and says
 * outliers instead; test_verdict.c has a log that moves throughout); none in a library built
 * without it (TRICAL_WITH_MOTION=0). */
static void test_calibrate_motion(void) {
    tk_rng r;
    tk_rng_seed(&r, 7);
    make_log(&r, 0.3);
    trical_settings st = trical_settings_default(TRICAL_SENSOR_ACCEL, TRICAL_METHOD_GN);
    st.robust.mode = TRICAL_ROBUST_OFF;
    st.judgment.motion_window = RATE / 2;
    trical_result res;
    const trical_status status = trical_calibrate(acc, LOG_N, &st, NULL, 0, NULL, &res);
    TK_CHECK_MSG(status == TRICAL_OK || status == TRICAL_ERROR_REFUSED, "%s", trical_status_str(status));
#if TRICAL_WITH_MOTION
    TK_CHECK_MSG(res.motion.ratio > st.judgment.motion_threshold, "motion %g in the calibration of a moving log", (double)res.motion.ratio);
    TK_CHECK(res.reasons & TRICAL_REASON_MOTION);
#else
    TK_CHECK(res.motion.ratio == 0);
    TK_CHECK(!(res.reasons & TRICAL_REASON_MOTION));
#endif
}

int main(void) {
    test_calibrate_motion();
    test_batch_and_stream();
    test_jump_between_blocks();
    test_starts_moving();
    test_starts_vibrating();
    test_gyro_sees_a_yaw_turn();
    test_bad_input();
    test_edge_blocks();
    test_never_still();
    test_extreme_units();
    return tk_finish("test_static");
}
