/**
 * @file trical_stream.h
 * @brief The stream calibrator: readings one at a time into a fixed buffer, calibrated on demand.
 */
#ifndef TRICAL_TRICAL_STREAM_H
#define TRICAL_TRICAL_STREAM_H

#include "trical_calibrate.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * The stream calibrator (stream.c): readings go in one at a time, a fixed buffer in the
 * caller's memory keeps a subset spread over the directions (even over the equal-area cells)
 * and over the whole recording in time (each cell a uniform sample of all it saw), in the order
 * the readings came; coverage is known at every step, and trical_stream_calibrate() calibrates
 * the subset on demand, with its verdict. Memory does not grow with the recording.
 */
typedef struct trical_stream trical_stream;

/** The memory a firmware gives a magnetometer's stream by default: 4 KiB. */
#define TRICAL_STREAM_DEFAULT_BYTES 4096

/** Most readings a stream holds (its per-cell counts are 16 bits). */
#define TRICAL_STREAM_MAX_CAPACITY 65535u

/** Fewest readings a stream holds (its memory must take this many). */
#define TRICAL_STREAM_MIN_CAPACITY 20

/** Bytes of the stream's state at the start of its memory (an upper bound, checked at build time). */
#define TRICAL_STREAM_STATE_BYTES 512

/** Bytes of memory for a stream of capacity readings, as a constant expression (for static arrays):
 *  the state, then per reading its 3 values, its cell (a byte) and its key (two bytes). */
#define TRICAL_STREAM_BYTES(capacity) (TRICAL_STREAM_STATE_BYTES + (capacity) * (3 * sizeof(trical_real) + 3))

/** TRICAL_STREAM_BYTES(capacity), or 0 above TRICAL_STREAM_MAX_CAPACITY. */
size_t trical_stream_bytes(size_t capacity);

/** Readings a stream in bytes of memory holds (at most TRICAL_STREAM_MAX_CAPACITY). */
size_t trical_stream_capacity(size_t bytes);

/**
 * Lay a stream out in the caller's memory (aligned for trical_real and size_t; at least
 * trical_stream_bytes(TRICAL_STREAM_MIN_CAPACITY) bytes); *stream points into it.
 */
trical_status trical_stream_init(void *memory, size_t bytes, trical_stream **stream);

/** Add one reading (input units); TRICAL_ERROR_NONFINITE_INPUT leaves the stream as it was. */
trical_status trical_stream_add(trical_stream *stream, const trical_real reading[3]);

/** Readings held (at most the capacity), and readings added so far. */
size_t trical_stream_count(const trical_stream *stream);
size_t trical_stream_seen(const trical_stream *stream);

/** The readings held, trical_stream_count() rows of x, y, z. */
const trical_real *trical_stream_readings(const trical_stream *stream);

/**
 * Coverage of the held readings' directions about the current sphere-fit centre: the fraction
 * of the TRICAL_COVERAGE_CELLS cells hit, the largest empty region's radius (degrees) and centre.
 * Any output may be NULL.
 */
void trical_stream_coverage(const trical_stream *stream, trical_real *fraction, trical_real *gap_deg,
                            trical_real gap_direction[3]);

/** trical_calibrate() on the held readings (workspace as trical_workspace_size(count, method)). */
trical_status trical_stream_calibrate(const trical_stream *stream, const trical_settings *settings,
                                      void *workspace, size_t workspace_bytes, trical_result *result);

/**
 * The stream's settle rule (trical capture --until good, the browser page): 1 when the later
 * calibration differs from the earlier one (say, of the readings held some seconds before) by at
 * most tolerance of the later one's standard errors in every entry of the matrix and the offset,
 * both are calibrations (verdict not refused) of one model, and the later one's coverage leaves
 * no part of the sphere empty beyond its settings' judgment.coverage_gap_deg; else 0. NULL: 0.
 */
int trical_stream_settled(const trical_result *earlier, const trical_result *later, const trical_settings *settings,
                          trical_real tolerance);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_STREAM_H */
