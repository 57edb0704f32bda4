/**
 * @file trical_static.h
 * @brief Static-pose detection: the still intervals of a continuous log, each averaged into one reading.
 */
#ifndef TRICAL_TRICAL_STATIC_H
#define TRICAL_TRICAL_STATIC_H

#include "trical_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ================================================================ static-pose detection
 * (src/static.c) Find the intervals of a continuous log in which the sensor was still, and
 * average each into one reading: a static-pose calibration from a log recorded by hand.
 *
 * The log is cut into consecutive blocks of `window` readings. A block is still when the
 * summed per-axis variance of its readings (and, when there is a gyroscope, of its gyro
 * readings) is at most `*_factor` times the noise floor: the variance of the quietest block
 * (the data's own noise, learned as the log goes by) or a floor the caller gives. A run of
 * still blocks, less `edge_blocks` at each end, that spans at least `min_samples` readings
 * is one still interval. A block noisier than max_noise of its own magnitude is never still
 * (a log that never rests has no quiet block to learn from). A still block whose mean moved from the previous still block's by more
 * than the still threshold's standard deviation, sqrt(accel_factor * floor), starts a new
 * interval (another pose reached between two blocks). Memory: one trical_static_state (no heap, no buffer of readings),
 * so a device can run it reading by reading (trical_static_push); trical_static_detect is
 * the batch form, which first learns the floors from the whole log.
 */

/** Most blocks trical_static_settings.edge_blocks may drop at each end of a run. */
#define TRICAL_STATIC_MAX_EDGE 4

/** Settings of the static-pose detector. Start from trical_static_settings_default(). */
typedef struct {
    size_t window;              /**< readings per block (>= 2); 0.5 s of readings is a good choice */
    size_t min_samples;         /**< shortest still interval reported, in readings (>= 1) */
    size_t edge_blocks;         /**< still blocks dropped at each end of a run: they may hold the start or end of a motion (<= TRICAL_STATIC_MAX_EDGE) */
    trical_real accel_factor;   /**< still: block variance <= accel_factor * accel floor (> 1, dimensionless) */
    trical_real gyro_factor;    /**< still: gyro block variance <= gyro_factor * gyro floor (> 1, dimensionless) */
    trical_real accel_floor;    /**< noise floor, summed per-axis variance of a still block, (input units)^2; 0: learned */
    trical_real gyro_floor;     /**< the same for the gyroscope, (gyro units)^2; 0: learned */
    trical_real motion_threshold; /**< trical_static_motion() above this: the log holds motion, calibrate from its still intervals (> 1) */
    trical_real max_noise;      /**< a block whose per-axis RMS standard deviation exceeds this fraction of |its mean| is never still, nor the floor (in (0, 1]) */
} trical_static_settings;

/** One still interval: readings start .. start + count - 1, averaged. */
typedef struct {
    size_t start;               /**< index of its first reading (0-based, in readings pushed) */
    size_t count;               /**< readings averaged */
    trical_real mean[3];        /**< mean reading, input units */
    trical_real spread[3];      /**< per-axis standard deviation of its readings, input units */
} trical_static_interval;

/** What the batch detector measured over the whole log. */
typedef struct {
    size_t intervals;           /**< still intervals found (also those beyond the caller's capacity) */
    size_t still_samples;       /**< readings in them */
    size_t blocks;              /**< blocks judged */
    trical_real accel_floor;    /**< the accelerometer noise floor used, (input units)^2 (infinite where the
                                     square is beyond trical_real's range: a noise of 1e155 units and more) */
    trical_real gyro_floor;     /**< the gyro noise floor used, (gyro units)^2 (0 without gyro; infinite likewise) */
    trical_real motion;         /**< trical_static_motion() of the whole log (dimensionless) */
} trical_static_report;

/**
 * The detector's state: every field is private, but the struct is public so that a caller
 * can own it (a static variable on a device). Initialise with trical_static_init().
 */
typedef struct {
    size_t count;                         /* readings in the block */
    size_t start;                         /* index of its first reading */
    int nonfinite;                        /* the block holds a NaN or infinite reading */
    trical_real shift[3], sum[3], sq[3];  /* readings minus the block's first, their squares */
    trical_real gshift[3], gsum[3], gsq[3]; /* the same for the gyro */
    trical_real mshift, msum, msq;        /* |reading|, the same */
} trical_static_block;

typedef struct {
    trical_static_settings settings;
    int has_gyro;
    size_t index;                         /* readings pushed */
    trical_static_block block;            /* the block being filled */
    trical_static_block pending[TRICAL_STATIC_MAX_EDGE + 1]; /* the run's last still blocks, held back */
    size_t pending_count;
    size_t run_blocks;                    /* still blocks in the current run, the dropped ones counted */
    size_t run_start, run_count;          /* the run's readings kept so far */
    trical_real run_shift[3], run_sum[3], run_sq[3];
    trical_real run_max, run_gmax;        /* largest block variances in the run (pending included) */
    trical_real last_mean[3];             /* mean of the last still block, scaled */
    trical_real floor, gfloor, mfloor;    /* noise floors, scaled: fixed, or the quietest block so far (0: none yet) */
    int learn, glearn;
    trical_real scale, gscale;            /* powers of 2 the readings and the gyro readings are summed in */
    int scaled;                           /* bit 0: scale known, bit 1: gscale known (the first nonzero value) */
    size_t blocks;                        /* blocks judged */
    trical_real mvar_sum;                 /* sum of the blocks' variances of |reading| */
} trical_static_state;

/**
 * Defaults for blocks of `window` readings: min_samples 2 windows, edge_blocks 0,
 * accel_factor 4 (the quietest block's variance sits about 30 % below a typical still
 * block's for 0.5 s of readings; a block must be more than twice as noisy, in standard
 * deviation, to count as moving), gyro_factor 1000 (the quietest gyro block is the sensor at
 * rest; a hand holding a pose moves the gyro's variance up to about 400 times that while the
 * accelerometer stays at its noise, and motion moves it 10^4 to 10^5 times: MPU-6050 recording),
 * floors learned, motion_threshold 4.5, max_noise 0.1 (a still accelerometer's noise is 0.1-1 %
 * of 1 g, a noisy magnetometer's about 6 % of the field; a log that never rests, whose blocks
 * then all look alike, must not be taken for still).
 */
trical_static_settings trical_static_settings_default(size_t window);

/** Start a detection. has_gyro: 1 when gyro readings come with every reading, else 0. */
trical_status trical_static_init(trical_static_state *state, const trical_static_settings *settings, int has_gyro);

/**
 * Push one reading (3 values, input units) and, with has_gyro, its gyro reading (3 values;
 * NULL otherwise). Returns 1 when a still interval ended and was written to `out`, else 0.
 * A NaN or infinite value makes its block moving.
 */
int trical_static_push(trical_static_state *state, const trical_real reading[3], const trical_real *gyro,
                       trical_static_interval *out);

/** End of the log: returns 1 when the still interval in progress was long enough (written to out). */
int trical_static_finish(trical_static_state *state, trical_static_interval *out);

/**
 * How much the magnitude |reading| moves within a block, over the log so far: the RMS over the
 * blocks of the standard deviation of |reading| within each block, in units of that of the
 * quietest block (dimensionless; 1 for a log of still poses, large when the sensor is shaken or
 * carried: an accelerometer then measures motion on top of gravity). Poses that disagree with
 * each other (a miscalibrated sensor) do not raise it: it looks inside blocks only.
 * 0 before the first full block.
 */
trical_real trical_static_motion(const trical_static_state *state);

/**
 * Batch form: the still intervals of n readings (row-major, n x 3; gyro likewise or NULL).
 * Floors that are 0 in the settings are first learned from the whole log (the quietest
 * block), then every block is judged against them. Writes at most `capacity` intervals;
 * report (optional) says how many there were and what was measured.
 * A NaN or infinite value makes its block moving (as trical_static_push).
 */
trical_status trical_static_detect(const trical_real *readings, const trical_real *gyro, size_t n,
                                   const trical_static_settings *settings, trical_static_interval *intervals,
                                   size_t capacity, trical_static_report *report);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_STATIC_H */
