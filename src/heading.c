/**
 * @file heading.c
 * @brief The expected tilt-compensated heading error of a magnetometer calibration (issue 23,
 *        "Heading accuracy"; DESIGN.md "Judging a calibration"), propagated from the
 *        calibration's parameter covariance and the residual misfit. Compiled out with
 *        TRICAL_WITH_HEADING=0 (config.h).
 *
 * A tilt-compensated compass levels the calibrated field m with the gravity direction (from an
 * accelerometer) and takes the heading psi = atan2(-m_E, m_N) of its horizontal part. At an
 * attitude where the true field is F n (n a unit vector in the calibrated frame, F the field)
 * with dip delta, the horizontal field is H = F cos(delta) along north; an error F e of the
 * calibrated field turns the horizontal part by
 *
 *     dpsi = atan2(e . u, cos(delta) + e . north) ~ (e . u) / cos(delta)          (1)
 *
 * u the unit vector perpendicular to n in the horizontal plane ("east"), e in units of the field
 * (the first-order expansion of atan2 in e; the compass error analysis of Caruso, "Applications of
 * magnetoresistive sensors in navigation systems", SAE 970602, 1997, and of Gebre-Egziabher et al.,
 * "Calibration of strapdown magnetometers in magnetic field domain", J. Aerosp. Eng. 19(2), 2006:
 * an error's horizontal component across the field over H). Only e's
 * component along u counts; u is perpendicular to n, and over the headings at one n it turns
 * through the whole plane perpendicular to n. An attitude is the pair (n, u); attitudes uniform over
 * every orientation are n uniform on the sphere and u uniform on the circle perpendicular to it.
 *
 * Two parts of e (independent, so their variances add):
 *
 * (a) The calibration's errors. In the scaled problem (problem.c) the calibrated direction of the
 *     scaled reading z is n = H z - v, so a step (dH, dv) of the estimate gives e = dH z - dv with
 *     z = H^-1 (n + v) the reading that calibrates to n. The estimate's covariance is
 *     s2 S S^T (uncertainty.c: S = P R^-1 column by column, s2 its widened residual variance),
 *     so e's covariance at n is
 *
 *         C(n) = s2 sum_c e_c(n) e_c(n)^T,   e_c(n) = dH_c z - dv_c,  (dH_c, dv_c) column c of S.
 *
 *     The symmetric gauge fixes the rotation of M the data do not determine (DESIGN.md): that
 *     rotation is no error of the calibrated field's magnitude, and the rotation between the
 *     magnetometer's and the accelerometer's frames (misalignment, a joint calibration's) is not
 *     included. The upper-triangular form differs from the symmetric by a rotation the data fix
 *     (through M), whose error is likewise a misalignment: the same C(n) is used for both.
 * (b) The residual misfit: what the model leaves in one reading (noise, distortion it lacks).
 *     The magnitude residual r = |n_hat| - 1 is the error's radial component; an isotropic error
 *     (a sensor's noise on each axis, mapped by M, which is near a multiple of I) has the same
 *     variance in each component, so the heading's component u . e has the residual variance
 *     sigma2 = F / (N - p) too. Noise averaged by a filter shrinks this part; it is one reading's.
 *
 * With (1) the heading error's variance at (n, u) is (u^T C(n) u + sigma2) / cos^2(delta). Over u
 * on the circle perpendicular to n (orthonormal basis u1, u2; C's 2 x 2 block [[a, b], [b, c]])
 * its mean is (a + c) / 2 and its largest value (a + c) / 2 + sqrt(((a - c) / 2)^2 + b^2) (the
 * block's eigenvalues). n runs over the centres of coverage.c's equal-area partition (106 cells):
 * each cell an equal share of the sphere, so their mean is the midpoint rule of the uniform mean
 * (tests/c/test_heading.c: within 1 % of the closed form). Reported: rms_deg, the square root of the
 * mean over attitudes; worst_deg, the largest over the cells of the worst heading's RMS (a
 * standard deviation at one attitude, not a bound of the error there).
 * Cost: 106 cells x the model's columns (9 at most) x one triangular solve (model.c); no memory but
 * a few reals of stack.
 */
#include "config.h"
#include "judge.h"
#include "linalg.h"
#include "model.h"

#include <string.h>


trical_status trical_heading_measure(const trical_model_factor *f, trical_model model, const trical_estimate *e,
                                     trical_real calibration_variance, trical_real misfit_variance,
                                     trical_real dip_deg, trical_dip_source dip_source, trical_result_heading *h) {
    memset(h, 0, sizeof *h);
    trical_real Hinv[3][3];
    const trical_status st = trical_mat3_inverse(e->H, Hinv);
    if (st != TRICAL_OK) return st;
    /* The covariance root's columns as steps of the estimate (dH, dv): the same at every attitude. */
    trical_estimate steps[TRICAL_NORMAL_P];
    for (int col = 0; col < f->m; col++) {
        trical_real s[TRICAL_NORMAL_P];
        trical_model_root_column(f, model, col, s);
        trical_estimate_from_q(s, &steps[col]);
    }
    trical_real mean = 0, worst = 0; /* of u^T C(n) u / s2: over the attitudes, the largest at one */
    for (int cell = 0; cell < TRICAL_COVERAGE_CELLS; cell++) {
        trical_real n[3], z[3], u1[3], u2[3], w[3];
        trical_coverage_center(cell, n);
        for (int i = 0; i < 3; i++) w[i] = n[i] + e->v[i];
        trical_mat3_vec(Hinv, w, z); /* the scaled reading that calibrates to n */
        trical_plane_basis(n, u1, u2);
        trical_real a = 0, b = 0, c = 0; /* C(n)'s block in the plane perpendicular to n, per s2 */
        for (int col = 0; col < f->m; col++) {
            trical_real err[3];
            trical_mat3_vec(steps[col].H, z, err);
            for (int i = 0; i < 3; i++) err[i] -= steps[col].v[i];
            const trical_real p1 = u1[0] * err[0] + u1[1] * err[1] + u1[2] * err[2];
            const trical_real p2 = u2[0] * err[0] + u2[1] * err[1] + u2[2] * err[2];
            a += p1 * p1;
            b += p1 * p2;
            c += p2 * p2;
        }
        const trical_real half = (a + c) / 2, diff = (a - c) / 2;
        mean += half;
        const trical_real top = half + TRICAL_SQRT(diff * diff + b * b);
        worst = top > worst ? top : worst;
    }
    mean /= TRICAL_COVERAGE_CELLS;
    const trical_real horizontal = trical_cos_small(dip_deg / TRICAL_DEG_PER_RAD); /* H / F */
    const trical_real to_deg = TRICAL_DEG_PER_RAD / horizontal;
    h->calibration_deg = TRICAL_SQRT(calibration_variance * mean) * to_deg;
    h->misfit_deg = TRICAL_SQRT(misfit_variance) * to_deg;
    h->rms_deg = TRICAL_SQRT(calibration_variance * mean + misfit_variance) * to_deg;
    h->worst_deg = TRICAL_SQRT(calibration_variance * worst + misfit_variance) * to_deg;
    h->dip_deg = dip_deg;
    h->dip_source = dip_source;
    return TRICAL_OK;
}
