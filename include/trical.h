/**
 * @file trical.h
 * @brief trical: calibration of 3-axis accelerometers and magnetometers.
 *
 * Model (Papafotis & Sotiriadis 2019, eq. 5):  y = T n + h + e,  |n| = 1.
 * trical estimates the correction that undoes it (eq. 9):
 *
 *     n_hat = M (y - b),   M = H = T^-1,   b = h,
 *
 * and a calibrated reading is field * M (y - b). b is in the input's units and
 * M maps input units to units of the field (|n_hat| = 1 on the sphere).
 *
 * C99, no heap, no global state, no I/O. Every buffer belongs to the caller:
 * ask trical_workspace_size() how many bytes a calibration needs, then pass a
 * buffer that big (aligned for trical_real) to trical_calibrate().
 *
 * The scalar type trical_real is chosen at build time with TRICAL_REAL
 * (double by default, float for microcontrollers). Define it identically when
 * building the library and when including this header.
 *
 * This header is the umbrella over one header per part: trical_types.h (the scalar and the
 * codes), trical_calibrate.h (a batch of readings), trical_stream.h (readings one at a time),
 * trical_static.h (static-pose detection), trical_fit.h (the ellipsoid fit alone, unjudged) and
 * trical_align.h (the magnetometer aligned to the accelerometer) and trical_yaw.h (a vehicle turned
 * about its vertical only).
 */
#ifndef TRICAL_H
#define TRICAL_H

#include "trical_types.h"
#include "trical_calibrate.h"
#include "trical_stream.h"
#include "trical_static.h"
#include "trical_fit.h"
#include "trical_align.h"
#include "trical_yaw.h"

#endif /* TRICAL_H */
