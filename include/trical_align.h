/**
 * @file trical_align.h
 * @brief The magnetometer aligned to the accelerometer: the rotation between the two calibrated
 *        frames and the field's dip, from the still poses of a log of both sensors.
 */
#ifndef TRICAL_TRICAL_ALIGN_H
#define TRICAL_TRICAL_ALIGN_H

#include "trical_types.h"
#include "trical_calibrate.h"
#include "trical_static.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ================================================================ alignment (src/align.c)
 * Each sensor's calibration fixes its matrix only up to a rotation (the readings of one sensor
 * cannot see it): the magnetometer's calibrated frame and the accelerometer's differ by the
 * rotation R of the board's assembly or of a separate compass module, and a tilt-compensated
 * heading errs by up to its angle. Where both sensors are still, the angle between gravity and the
 * Earth's field is the same in every pose (the dip-angle invariance: Kok, Hol, Schon, Gustafsson &
 * Luinge 2012, "Calibration of a magnetometer in combination with inertial sensors", eq. 8; Li &
 * Li 2012): with g_k the calibrated accelerometer's unit vector (up, at rest) and h_k the
 * calibrated magnetometer's,
 *
 *     g_k . (R h_k) = mu = -sin(dip)      for every still pose k,
 *
 * which determines R (3 angles) and mu once the poses' up directions span the space. The still
 * poses are the accelerometer's still intervals (trical_static.h), each averaged for both
 * sensors; readings in motion get no weight (a moving accelerometer reads more than gravity).
 */

/** Settings of the alignment. Start from trical_align_settings_default(). */
typedef struct {
    trical_static_settings still;    /**< the still intervals of the accelerometer's readings: the poses */
    size_t min_poses;                /**< fewest still poses (>= 5: R and the dip are 4 parameters, and one checks them) */
    trical_real max_angle_se_deg;    /**< the rotation is determined when its standard error is at most this, degrees (> 0) */
    int max_iterations;              /**< Gauss-Newton steps on R and the dip (>= 1) */
} trical_align_settings;

/** The defaults, for still-detection blocks of `window` readings (0.5 s of readings is a good choice). */
trical_align_settings trical_align_settings_default(size_t window);

/** Why an alignment is not determined (trical_alignment.cause). */
typedef enum {
    TRICAL_ALIGN_DETERMINED = 0, /**< it is */
    TRICAL_ALIGN_FEW_POSES = 1,  /**< fewer still poses than settings min_poses */
    TRICAL_ALIGN_UNCERTAIN = 2,  /**< angle_se_deg above settings max_angle_se_deg: the poses' directions say too little */
    TRICAL_ALIGN_PARALLEL = 3    /**< the field within TRICAL_ALIGN_MAX_DIP_DEG of gravity's line (|dip| above it): a
                                      rotation about gravity leaves g . R h unchanged to first order, and the
                                      standard errors, a linearisation, mean nothing (the same sensor's columns
                                      given twice, or a place near a magnetic pole) */
} trical_align_cause;

/** Beyond this |dip| (degrees) the rotation is not determined (TRICAL_ALIGN_PARALLEL). */
#define TRICAL_ALIGN_MAX_DIP_DEG 85

/** The stable name of a cause ("determined", "few_poses", "uncertain", "parallel"), NULL for another value. */
const char *trical_align_cause_name(trical_align_cause cause);

/** What trical_align() finds. */
typedef struct {
    trical_real rotation[3][3];      /**< R, row-major: the calibrated magnetometer's reading in the accelerometer's
                                          frame is R times it (h_accel = R M_mag (y - b_mag)) */
    trical_real angle_deg;           /**< R's rotation angle: the misalignment, degrees */
    trical_real rotation_se_deg[3];  /**< one standard error of R's small rotations about the accelerometer's x, y, z, degrees */
    trical_real angle_se_deg;        /**< sqrt of the sum of their squares, degrees */
    trical_real dip_deg;             /**< the field's inclination below the horizontal, asin(-mu), degrees (positive in the
                                          northern hemisphere, where the field points down) */
    trical_real dip_se_deg;          /**< its standard error, degrees */
    trical_real misfit_deg;          /**< RMS over the poses of the angle between up and the field less its fitted value, degrees */
    trical_real up_spread;           /**< smallest / largest eigenvalue of the poses' up directions' scatter (0: one direction) */
    size_t poses;                    /**< still poses used */
    size_t still_samples;            /**< readings in them */
    int iterations;                  /**< Gauss-Newton steps taken */
    int determined;                  /**< 1: at least min_poses poses, angle_se_deg <= max_angle_se_deg and
                                          |dip_deg| <= TRICAL_ALIGN_MAX_DIP_DEG */
    trical_align_cause cause;        /**< why not, when not determined */
} trical_alignment;

/** Bytes of workspace trical_align() needs for n readings with these settings (the still intervals and
 *  their poses), aligned for size_t and trical_real. */
size_t trical_align_workspace_size(size_t n, const trical_align_settings *settings);

/**
 * The rotation and the dip from a log of both sensors recorded together: accel and mag are n raw
 * readings each (row-major, 3 per reading, reading k of both at one instant), accel_cal and mag_cal
 * their calibrations (trical_calibrate; any verdict the caller accepts). The poses are the still
 * intervals of accel, each averaged for both sensors, then calibrated. TRICAL_OK with
 * out->determined 0 when there are too few poses or they leave the rotation undetermined (their
 * standard errors say how far); TRICAL_ERROR_TOO_FEW_SAMPLES below 5 poses (nothing to check the
 * four parameters); TRICAL_ERROR_SINGULAR when the poses' up directions leave a rotation free;
 * TRICAL_ERROR_NUMERICAL when a calibration takes a pose to the zero vector (no direction).
 */
trical_status trical_align(const trical_real *accel, const trical_real *mag, size_t n, const trical_result *accel_cal,
                           const trical_result *mag_cal, const trical_align_settings *settings, void *workspace,
                           size_t workspace_bytes, trical_alignment *out);

/**
 * The same from poses already averaged and calibrated: up and field are `poses` vectors each
 * (row-major; normalised here), weight the readings each pose averages (NULL: 1 each).
 */
trical_status trical_align_poses(const trical_real *up, const trical_real *field, const trical_real *weight,
                                 size_t poses, const trical_align_settings *settings, trical_alignment *out);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_TRICAL_ALIGN_H */
