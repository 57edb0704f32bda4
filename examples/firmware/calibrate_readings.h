/*
 * The one function the firmware example calibrates with. Readings go in one at a time, as a
 * sensor driver delivers them, into memory the function owns; then one call calibrates.
 * Today that memory is a buffer of every reading (12 bytes each in float) and the call is
 * trical_calibrate() with the on-device path (the ellipsoid start for a magnetometer, then
 * gn). The bounded-memory stream calibrator replaces this function's body, not its callers.
 */
#ifndef CALIBRATE_READINGS_H
#define CALIBRATE_READINGS_H

#include <stddef.h>

#include "trical.h"

/** Readings the buffer holds (compile-time: EXAMPLE_CAPACITY). */
extern const size_t example_capacity;

/**
 * Calibrate from n readings (input units: counts, m/s^2, ...). memory_bytes receives the
 * bytes of caller-owned memory the calibration used besides the stack (the reading buffer,
 * workspace, settings and result). TRICAL_ERROR_WORKSPACE_TOO_SMALL when n exceeds the
 * capacity or the method needs more workspace than was reserved; otherwise
 * trical_calibrate()'s status.
 */
trical_status example_calibrate(trical_sensor sensor, const float (*readings)[3], size_t n, trical_result *result,
                                size_t *memory_bytes);

/**
 * The same through the stream calibrator: the readings go one at a time into a fixed block of
 * TRICAL_STREAM_BYTES(EXAMPLE_STREAM_CAPACITY) bytes, which keeps a spatially spread subset;
 * coverage receives the fraction of the sphere's cells covered. trical_stream_calibrate()'s
 * status (TRICAL_ERROR_REFUSED with the result filled in when the data do not support it).
 */
trical_status example_stream_calibrate(trical_sensor sensor, const float (*readings)[3], size_t n,
                                       trical_result *result, size_t *memory_bytes, trical_real *coverage);

#endif /* CALIBRATE_READINGS_H */
