/**
 * @file trical_yaw.h
 * @brief The yaw model: a magnetometer calibrated from a vehicle that turns about its vertical only
 *        (a car, a boat, a large drone, a ground robot), with the up direction of each reading (an
 *        accelerometer's, or an assumed level) and the field's dip at the place.
 */
#ifndef TRICAL_TRICAL_YAW_H
#define TRICAL_TRICAL_YAW_H

#include "trical_types.h"
#include "trical_calibrate.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ================================================================ the yaw model (src/yaw.c)
 * A log of turns about the vertical puts the readings on an ellipse: the sphere's calibration is
 * then undetermined (trical_calibrate() refuses it as planar). What the ellipse, the up direction
 * u_k of each reading and the field's dip delta determine (Gebre-Egziabher et al. 2006, sec. 4:
 * the horizontal "swinging" of a compass; Caruso 1997; the vertical offset from the known vertical
 * component, as ArduPilot's large-vehicle calibration takes the field from the World Magnetic
 * Model): with the calibrated reading m_k = M (y_k - b) in units of the field,
 *
 *     |m_k - (u_k . m_k) u_k| = cos(delta)       (the horizontal field)
 *      u_k . m_k             = -sin(delta)      (the vertical field, down for delta > 0)
 *
 * In the frame of the readings' mean up direction (e3, e1 and e2 horizontal) M is
 *
 *     M_L = [[a11, a12, a13], [a12, a22, a23], [a13 + d1, a23 + d2, g]],  g = (1 + gamma) sqrt(a11 a22 - a12^2)
 *
 * symmetric (the canonical form of DESIGN.md) but for d: the horizontal soft iron and scale (the 2 x 2
 * block; its rotation about the vertical is the gauge), the coupling between the vertical axis and the
 * horizontal ones (a13, a23), the tilt between the magnetometer's vertical and the up direction (d: a
 * misaligned accelerometer, a sensor mounted askew) and the vertical gain g; with the offset b,
 * TRICAL_YAW_PARAMETERS, by Levenberg-Marquardt on the two residuals of each reading. Turns about the
 * vertical show d and gamma only as far as the vehicle tilts: they have a prior
 * (TRICAL_YAW_PRIOR_TILT_RAD, _GAIN), and where the log's tilts do not show them (below
 * TRICAL_YAW_TILTED_DEG RMS, or a fit that does not lower the residuals significantly) they are held at
 * 0 (the vertical gain then the horizontal block's mean, result.yaw.vertical_calibrated 0). The
 * calibration is for attitudes near the log's (result.yaw.tilt_deg): reason yaw_only says so, and its
 * verdict is usable at best.
 */

/** A log whose up directions' RMS angle from their mean is at most this many degrees is a yaw-only log:
 *  AUTO fits the yaw model to it (beyond, trical_calibrate()'s models). A vehicle's roll and pitch of
 *  +-10 degrees give about 10 (7 each); an accelerometer turned over the sphere about 90. */
#define TRICAL_YAW_MAX_TILT_DEG 20

/** The prior on what only tilts show, 0 with these standard deviations: the tilt between the
 *  magnetometer's vertical and the accelerometer's up (d, radians: a board's assembly, a compass module
 *  mounted askew, 1-2 degrees; d is that angle times the block's scale, cos(dip) in the scaled units),
 *  and the vertical gain's ratio to the horizontal block's, minus 1 (gamma: a sensor's gain mismatch is
 *  a few percent, a vehicle's soft iron, axis ratios up to 2, tens of percent). They bound what the log
 *  does not show without deciding it; a log that tilts by 10 degrees determines them to about 0.01. */
#define TRICAL_YAW_PRIOR_TILT_RAD 0.035
#define TRICAL_YAW_PRIOR_GAIN 0.3

/** A log whose up directions' RMS angle from their mean is at least this (degrees) has the vertical
 *  axis' gain and coupling fitted (with the prior), and kept where they lower the residuals by more
 *  than chi^2_3 at 1 - 1e-3 times the noise (a likelihood-ratio test of the held model); otherwise
 *  they are held (result.yaw.vertical_calibrated 0). An accelerometer's noise alone reads as 0.2-1
 *  degrees, and makes a larger vertical gain look better in a level log: below this, nothing is fitted. */
#define TRICAL_YAW_TILTED_DEG 2

/** The largest |dip| the yaw model takes, degrees: beyond, the horizontal field is below 17 % of the
 *  field, and a heading from it is not worth calibrating for. */
#define TRICAL_YAW_MAX_DIP_DEG 80

/**
 * Calibrate a magnetometer from n readings and the up direction at each.
 *
 * settings->model: TRICAL_MODEL_YAW fits the yaw model; TRICAL_MODEL_AUTO fits it to a yaw-only log
 * (the up directions within TRICAL_YAW_MAX_TILT_DEG RMS of their mean: result.yaw.tilt_rms_deg) and
 * is trical_calibrate() for any other (a log that tilts is the sphere's); any other model is
 * trical_calibrate()'s (up and dip_deg unused). settings->sensor must be
 * TRICAL_SENSOR_MAG. The yaw model uses the settings' solver.max_iterations, relative_tolerance and
 * the judgment's thresholds (coverage_gap_deg and coverage_refuse_deg on result.yaw.arc_gap_deg);
 * its result.heading is over the log's attitudes (every heading, at the log's RMS tilt; worst_deg also
 * at its largest).
 *
 * @param samples  n magnetometer readings, row-major, input units
 * @param up       n up directions in the magnetometer's axes, row-major, any unit (only the
 *                 direction counts): the accelerometer read with each (at rest it reads +1 g
 *                 up), or one axis repeated for a device assumed level (0, 0, 1: +z up)
 * @param n        readings (>= TRICAL_YAW_PARAMETERS)
 * @param dip_deg  the field's dip (inclination) at the place, degrees, signed (positive: the field
 *                 points down, the northern hemisphere), |dip_deg| <= TRICAL_YAW_MAX_DIP_DEG: the
 *                 World Magnetic Model's, or measured
 * @param settings as for trical_calibrate() (not NULL)
 * @param workspace, workspace_bytes trical_workspace_size(n, settings->method) bytes (AUTO; YAW needs none)
 * @param trace    as for trical_calibrate() (the yaw model records none)
 * @param result   receives the calibration: model TRICAL_MODEL_YAW when the yaw model was fitted
 * @return TRICAL_OK, TRICAL_ERROR_REFUSED (the result is filled in), or the reason it failed:
 *         TRICAL_ERROR_INVALID_SETTINGS for a dip out of range or another sensor,
 *         TRICAL_ERROR_DEGENERATE_INPUT for a zero up direction or readings that do not turn
 */
trical_status trical_calibrate_yaw(const trical_real *samples, const trical_real *up, size_t n, trical_real dip_deg,
                                   const trical_settings *settings, void *workspace, size_t workspace_bytes,
                                   trical_trace *trace, trical_result *result);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_YAW_H */
