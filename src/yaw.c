/**
 * @file yaw.c
 * @brief The yaw model (trical_yaw.h): a magnetometer calibrated from turns about the vertical,
 *        with each reading's up direction and the field's dip.
 *
 * Frame: e3 = the readings' mean up direction, e1, e2 horizontal (trical_plane_basis); Rl, the rotation
 * with rows e1, e2, e3, takes the sensor's axes to it. The readings are scaled there, z_k = (Rl y_k - c) / s
 * (c their mean, s their horizontal RMS distance from it); the scaled calibrated reading is
 *
 *     m = M_L z - v,   M_L = [[a11, a12, a13], [a12, a22, a23], [a13 + d1, a23 + d2, g]],
 *                      g = (1 + gamma) sqrt(a11 a22 - a12^2)                                 (1)
 *
 * M_L symmetric but for d (DESIGN.md's symmetric canonical form, as the sphere's models have it; d is the
 * tilt between the magnetometer's vertical and the accelerometer's up, which a tilting log shows and no
 * symmetric M holds), v = M_L beta for the offset beta (the paper's n = H y - v, eq. 9: with b, a level
 * log's vertical gain and vertical offset would trade against each other, with v they do not), u_k =
 * Rl up_k / |up_k|, and the residuals of reading k (units of the field):
 *
 *     r_v = (u . m + sin(delta)) / (1 + gamma),      r_h = |m - (u . m) u| - cos(delta)      (2)
 *
 * (r_v over 1 + gamma: the vertical axis' noise, which the vertical gain scales, keeps its size, so that
 * a smaller gain does not lower the cost by shrinking the noise: in a level log the vertical reading
 * varies by little but its noise, and the gain would collapse, the degenerate minimum of NOTES.md in one
 * axis). theta = [a11 a12 a22 a13 a23 v1 v2 v3 d1 d2 gamma]; dm/dtheta: a11 (z1, 0, g_11 z3), a12 (z2, z1,
 * g_12 z3), a22 (0, z2, g_22 z3), a13 (z3, 0, z1), a23 (0, z3, z2), v_j -e_j, d1 (0, 0, z1), d2 (0, 0, z2),
 * gamma (0, 0, sqrt(det) z3), with g_11 = (1 + gamma) a22 / 2 sqrt(det), g_12 = -(1 + gamma) a12 /
 * sqrt(det), g_22 = (1 + gamma) a11 / 2 sqrt(det); dr_v = u . dm / (1 + gamma) (and less r_v / (1 + gamma)
 * in gamma), dr_h = (h / |h|) . dm (h the horizontal part of m, perpendicular to u).
 *
 * What only tilts show, d and gamma (the vertical gain's departure from the horizontal block's), has the
 * prior N(0, sigma_j^2) (trical_yaw.h: TRICAL_YAW_PRIOR_TILT_RAD, _GAIN): pseudo-residuals
 * w theta_j / sigma_j, w the residuals' noise (a MAP estimate, scaled by the noise variance). Levenberg-Marquardt (Marquardt's scaling of the diagonal) on
 * sum r_v^2 + r_h^2 + the prior's: first with the three held at 0 (the 8 parameters a level log
 * determines), then, where the log tilts (result.yaw.tilt_rms_deg at least TRICAL_YAW_TILTED_DEG), all
 * 11, the prior's weight from the last fit's noise, YAW_PRIOR_ROUNDS times, kept where they lower the
 * residuals by more than chi^2_3 at 1 - 1e-3 times the noise (result.yaw.vertical_calibrated). In a level
 * log the three are not only undetermined: the accelerometer's noise, which no gain scales, makes a
 * larger vertical gain look better (r_v's noise shrinks over 1 + gamma), and only tilts outweigh that, so
 * they stay held there, where a level compass does not need them. The start: the algebraic
 * fit of a conic to (z1, z2) (the ellipse the horizontal field traces; least squares of a x^2 + b xy +
 * c y^2 + d x + e y = 1), its 2 x 2 square root scaled to cos(delta), and v3 = sin(delta), which makes
 * (2)'s r_v zero on average.
 *
 * Unscaled: M = Rl^T M_L Rl / s, b = Rl^T (c + s M_L^-1 v). Standard errors: Cov(theta) = s2 f (J^T J +
 * prior)^-1, s2 = (the residuals' sum of squares) / (2N - 8), f = (1 + rho) / (1 - rho) for their lag-1
 * autocorrelation rho in time order (the median part's after its own correction, as consistency.c widens
 * the sphere's), mapped to M's and b's entries
 * through their derivatives in theta (db = M_L^-1 (dv - dM_L beta)). relative_se, which the verdict's
 * `undetermined` compares, is of the 8 a level log determines with the three others held where they are.
 * The heading error (heading.c's equation (1)) at an attitude: the field n = Q f(psi) in the device's
 * calibrated frame (f the level field at heading psi, Q a tilt), the reading z that calibrates to it,
 * e = sum_j dm/dtheta_j dtheta_j, dpsi = (east . e) / cos(delta); over 36 headings tilted by the log's
 * RMS tilt toward 8 directions (the worst also level and at its largest tilt). The parts of the log in time order: consistency.c's test, with
 * a v of its own per part (3 parameters, chi^2_3). Exact repeats of the reading before count once. No
 * memory per reading: passes over the readings, the normal equations (66 reals) on the stack.
 */
#include "config.h"
#include "judge.h"
#include "linalg.h"
#include "problem.h"
#include "settings.h"

#include <stdint.h>
#include <string.h>

#define YAW_P TRICAL_YAW_PARAMETERS
#define YAW_TRI (YAW_P * (YAW_P + 1) / 2)
#define YAW_V 5        /* theta[5 .. 7]: v */
#define YAW_PRIORED 8  /* theta[8 ..]: d1, d2, gamma, held near 0 by the prior */
#define YAW_PRIOR_ROUNDS 3 /* fits with the prior's weight from the last fit's noise */
#define YAW_SECTORS 36 /* headings of 10 degrees: result.yaw.arc_gap_deg */
#define YAW_PARTS_M 3  /* a part's own v: the consistency test's correction */

/* chi^2 quantiles, 3 degrees of freedom, at 1 - 1e-3 / S, S = 1 .. 8 (scipy.stats.chi2.isf). */
static const trical_real chi2_3[TRICAL_CONSISTENCY_MAX_PARTS] = {
    (trical_real)16.2662, (trical_real)17.7300, (trical_real)18.5835, (trical_real)19.1879,
    (trical_real)19.6561, (trical_real)20.0383, (trical_real)20.3612, (trical_real)20.6407};

typedef struct {
    const trical_real *samples, *up;
    size_t n;
    trical_real Rl[3][3]; /* rows e1, e2, e3 = mean up: the sensor's axes to the level frame */
    trical_real c[3];     /* the readings' mean in the level frame, input units */
    trical_real s, inv_s; /* input units per scaled unit: their horizontal RMS distance from c */
    trical_real sin_dip, cos_dip;
    trical_real prior_w;  /* the residuals' noise the prior is weighed by: theta[YAW_PRIORED + j]'s weight is
                             prior_w / sigma[j] */
    trical_real sigma[YAW_P - YAW_PRIORED]; /* the prior's standard deviations of d1, d2 and gamma */
} yaw_problem;

/* M_L of theta and g's derivatives in (a11, a12, a22, gamma); 0 when the horizontal block is not positive
 * definite. */
static int level_matrix(const trical_real th[YAW_P], trical_real ML[3][3], trical_real dg[4]) {
    const trical_real det = th[0] * th[2] - th[1] * th[1];
    if (!(det > 0) || !(th[0] > 0)) return 0;
    const trical_real root = TRICAL_SQRT(det), f = 1 + th[10];
    const trical_real m[3][3] = {{th[0], th[1], th[3]}, {th[1], th[2], th[4]}, {th[3] + th[8], th[4] + th[9], root * f}};
    memcpy(ML, m, sizeof m);
    dg[0] = f * th[2] / (2 * root);
    dg[1] = -f * th[1] / root;
    dg[2] = f * th[0] / (2 * root);
    dg[3] = root;
    return 1;
}

/* dm/dtheta_j at the scaled reading z (the columns of a 3 x YAW_P). */
static void model_derivatives(const trical_real dg[4], const trical_real z[3], trical_real D[3][YAW_P]) {
    memset(D, 0, 3 * YAW_P * sizeof D[0][0]);
    D[0][0] = z[0];
    D[2][0] = dg[0] * z[2];
    D[0][1] = z[1];
    D[1][1] = z[0];
    D[2][1] = dg[1] * z[2];
    D[1][2] = z[1];
    D[2][2] = dg[2] * z[2];
    D[0][3] = z[2];
    D[2][3] = z[0];
    D[1][4] = z[2];
    D[2][4] = z[1];
    for (int i = 0; i < 3; i++) D[i][YAW_V + i] = -1;
    D[2][8] = z[0];
    D[2][9] = z[1];
    D[2][10] = dg[3] * z[2];
}

/* Reading k in the level frame: z scaled, u its unit up; 0 for an exact repeat of the reading before. */
static int level_reading(const yaw_problem *q, size_t k, trical_real z[3], trical_real u[3]) {
    const trical_real *y = q->samples + 3 * k, *a = q->up + 3 * k;
    if (k > 0 && y[0] == y[-3] && y[1] == y[-2] && y[2] == y[-1]) return 0;
    trical_real w[3], v[3];
    trical_mat3_vec(q->Rl, y, w);
    trical_mat3_vec(q->Rl, a, v);
    const trical_real inv = 1 / TRICAL_SQRT(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; i++) {
        z[i] = (w[i] - q->c[i]) * q->inv_s;
        u[i] = v[i] * inv;
    }
    return 1;
}

/* m = M_L z - v. */
static void calibrated(const trical_real ML[3][3], const trical_real th[YAW_P], const trical_real z[3], trical_real m[3]) {
    trical_mat3_vec(ML, z, m);
    for (int i = 0; i < 3; i++) m[i] -= th[YAW_V + i];
}

/* Residuals (1) of a reading and (J not NULL) their gradients in theta; m its scaled calibrated reading. */
static void residuals(const yaw_problem *q, const trical_real th[YAW_P], const trical_real ML[3][3],
                      const trical_real dg[4], const trical_real z[3], const trical_real u[3], trical_real r[2],
                      trical_real J[2][YAW_P], trical_real m[3]) {
    calibrated(ML, th, z, m);
    const trical_real mv = u[0] * m[0] + u[1] * m[1] + u[2] * m[2];
    trical_real h[3];
    for (int i = 0; i < 3; i++) h[i] = m[i] - mv * u[i];
    const trical_real hn = TRICAL_SQRT(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    const trical_real f = 1 / (1 + th[10]);
    r[0] = (mv + q->sin_dip) * f;
    r[1] = hn - q->cos_dip;
    if (!J) return;
    trical_real D[3][YAW_P];
    model_derivatives(dg, z, D);
    const trical_real inv = hn > 0 ? 1 / hn : 0;
    for (int j = 0; j < YAW_P; j++) {
        J[0][j] = (u[0] * D[0][j] + u[1] * D[1][j] + u[2] * D[2][j]) * f;
        J[1][j] = (h[0] * D[0][j] + h[1] * D[1][j] + h[2] * D[2][j]) * inv;
    }
    J[0][10] -= r[0] * f;
}

/* The prior's weight on theta[j] (j >= YAW_PRIORED), squared. */
static trical_real prior_w2(const yaw_problem *q, int j) {
    const trical_real w = q->prior_w / q->sigma[j - YAW_PRIORED];
    return w * w;
}

/* The prior's share of the cost at theta. */
static trical_real prior_cost(const yaw_problem *q, const trical_real th[YAW_P]) {
    trical_real F = 0;
    for (int j = YAW_PRIORED; j < YAW_P; j++) F += prior_w2(q, j) * th[j] * th[j];
    return F;
}

/* The noise the prior is weighed by: the residuals' (of the fit at theta, cost F, count readings), and at
 * least what keeps the normal equations factorable where the readings say nothing of the three (a level
 * log, noise-free: their diagonal then the prior's alone, at least 64 eps of the data's, about count; in
 * float about 0.02 for 600 readings, a prior a few times tighter than in double). */
static trical_real prior_noise(const yaw_problem *q, const trical_real th[YAW_P], trical_real F, size_t count) {
    const trical_real w = TRICAL_SQRT((F - prior_cost(q, th)) / (trical_real)(2 * count - YAW_PRIORED));
    trical_real widest = 0;
    for (int j = 0; j < YAW_P - YAW_PRIORED; j++) widest = q->sigma[j] > widest ? q->sigma[j] : widest;
    const trical_real floor = 8 * TRICAL_SQRT(TRICAL_EPS * (trical_real)count) * widest;
    return w > floor ? w : floor;
}

/* One pass: the cost (the residuals' sum of squares and the prior's) at theta, and (A not NULL) the normal
 * equations A = J^T J (packed), g = J^T r; the readings that count into *count (not NULL). INFINITY for a
 * theta outside the model. */
static trical_real yaw_pass(const yaw_problem *q, const trical_real th[YAW_P], trical_real A[YAW_TRI],
                            trical_real g[YAW_P], size_t *count) {
    trical_real ML[3][3], dg[4];
    if (!level_matrix(th, ML, dg)) return (trical_real)INFINITY;
    if (A) {
        memset(A, 0, YAW_TRI * sizeof *A);
        memset(g, 0, YAW_P * sizeof *g);
    }
    trical_real F = 0;
    size_t counted = 0;
    for (size_t k = 0; k < q->n; k++) {
        trical_real z[3], u[3], r[2], J[2][YAW_P], m[3];
        if (!level_reading(q, k, z, u)) continue;
        counted++;
        residuals(q, th, ML, dg, z, u, r, A ? J : NULL, m);
        F += r[0] * r[0] + r[1] * r[1];
        if (!A) continue;
        for (int e = 0; e < 2; e++)
            for (int i = 0, t = 0; i < YAW_P; i++) {
                g[i] += J[e][i] * r[e];
                for (int c = i; c < YAW_P; c++, t++) A[t] += J[e][i] * J[e][c];
            }
    }
    if (count) *count = counted;
    if (A)
        for (int j = YAW_PRIORED; j < YAW_P; j++) { /* the prior's pseudo-residuals w theta_j */
            g[j] += prior_w2(q, j) * th[j];
            A[trical_tri(YAW_P, j, j)] += prior_w2(q, j);
        }
    return F + prior_cost(q, th);
}

/* The level frame (result.yaw.up, tilt_deg) and the scaling. TRICAL_ERROR_DEGENERATE_INPUT when an up
 * direction is zero or not finite, the up directions turn over, or the readings do not spread horizontally. */
static trical_status yaw_frame(yaw_problem *q, trical_result *r) {
    trical_real sum[3] = {0, 0, 0};
    for (size_t k = 0; k < q->n; k++) {
        const trical_real *a = q->up + 3 * k;
        const trical_real n2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        if (!trical_all_finite(a, 3) || !(n2 > 0) || !(n2 < (trical_real)INFINITY)) return TRICAL_ERROR_DEGENERATE_INPUT;
        const trical_real inv = 1 / TRICAL_SQRT(n2);
        for (int i = 0; i < 3; i++) sum[i] += a[i] * inv;
    }
    const trical_real len = TRICAL_SQRT(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
    if (!(len > (trical_real)q->n / 2)) return TRICAL_ERROR_DEGENERATE_INPUT; /* no one up: not a vehicle's */
    trical_real ubar[3], e1[3], e2[3];
    for (int i = 0; i < 3; i++) ubar[i] = sum[i] / len;
    trical_plane_basis(ubar, e1, e2);
    for (int i = 0; i < 3; i++) {
        q->Rl[0][i] = e1[i];
        q->Rl[1][i] = e2[i];
        q->Rl[2][i] = ubar[i];
    }
    memcpy(r->yaw.up, ubar, sizeof ubar);
    /* The smallest cosine of a reading's up with the mean; the mean squared sine, less the accelerometer's
     * noise: white noise of variance s^2 per tangent axis adds 2 s^2 to it and 4 s^2 to the mean squared
     * change between successive unit ups, of which a vehicle's slow tilt adds little, so half that mean
     * is taken off (the vehicle's own tilt, not the noise's, is what the vertical terms and the heading
     * estimate's attitudes are about). */
    trical_real lowest = 1, sine2 = 0, step2 = 0, mean[3] = {0, 0, 0}, last[3] = {0, 0, 0};
    for (size_t k = 0; k < q->n; k++) {
        const trical_real *a = q->up + 3 * k;
        const trical_real inv = 1 / TRICAL_SQRT(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        const trical_real unit[3] = {a[0] * inv, a[1] * inv, a[2] * inv};
        const trical_real cosine = unit[0] * ubar[0] + unit[1] * ubar[1] + unit[2] * ubar[2];
        lowest = cosine < lowest ? cosine : lowest;
        sine2 += 1 - cosine * cosine;
        if (k > 0)
            for (int i = 0; i < 3; i++) step2 += (unit[i] - last[i]) * (unit[i] - last[i]);
        memcpy(last, unit, sizeof last);
        trical_real w[3];
        trical_mat3_vec(q->Rl, q->samples + 3 * k, w);
        for (int i = 0; i < 3; i++) mean[i] += w[i];
    }
    r->yaw.tilt_deg = trical_acos_deg(lowest < -1 ? -1 : lowest);
    sine2 = sine2 / (trical_real)q->n - (q->n > 1 ? step2 / (trical_real)(2 * (q->n - 1)) : 0);
    sine2 = sine2 > 0 ? sine2 : 0;
    r->yaw.tilt_rms_deg = trical_acos_deg(TRICAL_SQRT(sine2 < 1 ? 1 - sine2 : 0));
    for (int i = 0; i < 3; i++) q->c[i] = mean[i] / (trical_real)q->n;
    trical_real spread = 0;
    for (size_t k = 0; k < q->n; k++) {
        trical_real w[3];
        trical_mat3_vec(q->Rl, q->samples + 3 * k, w);
        spread += (w[0] - q->c[0]) * (w[0] - q->c[0]) + (w[1] - q->c[1]) * (w[1] - q->c[1]);
    }
    q->s = TRICAL_SQRT(spread / (trical_real)q->n);
    if (!(q->s > 0) || !(q->s < (trical_real)INFINITY)) return TRICAL_ERROR_DEGENERATE_INPUT;
    q->inv_s = 1 / q->s;
    return TRICAL_OK;
}

/* The start: the conic through (z1, z2), its ellipse's centre z0 and 2 x 2 root A scaled to cos(delta)
 * (v_h = A z0), v3 = sin(delta). A conic that is no ellipse starts from the circle about the mean. */
static void yaw_start(const yaw_problem *q, trical_real th[YAW_P]) {
    trical_real A[15] = {0}, rhs[5] = {0}, x[5];
    for (size_t k = 0; k < q->n; k++) {
        trical_real z[3], u[3];
        if (!level_reading(q, k, z, u)) continue;
        const trical_real row[5] = {z[0] * z[0], z[0] * z[1], z[1] * z[1], z[0], z[1]};
        for (int i = 0, t = 0; i < 5; i++) {
            rhs[i] += row[i];
            for (int c = i; c < 5; c++, t++) A[t] += row[i] * row[c];
        }
    }
    memset(th, 0, YAW_P * sizeof *th);
    th[0] = th[2] = q->cos_dip;
    if (trical_cholesky_solve(A, 5, rhs, x) == TRICAL_OK) {
        const trical_real p = x[0], o = x[1] / 2, w = x[2], det = p * w - o * o;
        if (det > 0 && p > 0) {
            const trical_real x0 = -(w * x[3] - o * x[4]) / (2 * det), y0 = -(p * x[4] - o * x[3]) / (2 * det);
            const trical_real kappa = 1 + p * x0 * x0 + 2 * o * x0 * y0 + w * y0 * y0;
            if (kappa > 0) { /* (z - z0)^T (Q / kappa) (z - z0) = 1: the root of Q / kappa, times cos(delta) */
                const trical_real a = p / kappa, b = o / kappa, c = w / kappa, t = TRICAL_SQRT(a * c - b * b);
                const trical_real f = q->cos_dip / TRICAL_SQRT(a + c + 2 * t);
                th[0] = (a + t) * f;
                th[1] = b * f;
                th[2] = (c + t) * f;
                th[YAW_V] = th[0] * x0 + th[1] * y0;
                th[YAW_V + 1] = th[1] * x0 + th[2] * y0;
            }
        }
    }
    th[YAW_V + 2] = q->sin_dip; /* at the readings' mean, z = 0, m3 = -v3 = -sin(delta) */
}

/* Levenberg-Marquardt on the first m parameters of theta (the others held where they are); the normal
 * equations at the solution into A (packed, YAW_P), its cost returned. Adds to r's iterations; sets its
 * stop reason and convergence. */
static trical_real yaw_solve(const yaw_problem *q, const trical_settings *s, int m, trical_real th[YAW_P],
                             trical_real A[YAW_TRI], trical_result *r) {
    trical_real g[YAW_P];
    size_t count = 0;
    trical_real F = yaw_pass(q, th, A, g, &count), lambda = (trical_real)1e-3;
    /* gn's step rule (settings solver.step_tolerance): settled when the step is below that many standard
     * errors, step^T (J^T J) step <= tol^2 s2, s2 the residual variance. */
    const trical_real dof = (trical_real)(2 * count > YAW_PRIORED ? 2 * count - YAW_PRIORED : 1);
    const trical_real tol2 = s->solver.step_tolerance * s->solver.step_tolerance;
    int it = 0;
    r->report.stop_reason = TRICAL_STOP_MAX_ITERATIONS;
    while (it < s->solver.max_iterations) {
        if (!(F > 0)) { /* noise-free readings: exact */
            r->report.stop_reason = TRICAL_STOP_RELATIVE_DECREASE;
            break;
        }
        trical_real D[YAW_TRI], B[YAW_TRI], step[YAW_P] = {0}, trial[YAW_P];
        for (int i = 0; i < m; i++)
            for (int j = i; j < m; j++) B[trical_tri(m, i, j)] = A[trical_tri(YAW_P, i, j)];
        memcpy(D, B, sizeof D);
        for (int i = 0; i < m; i++) D[trical_tri(m, i, i)] *= 1 + lambda;
        for (int i = 0; i < m; i++) step[i] = -g[i];
        trical_real Ft = (trical_real)INFINITY;
        int settled = 0;
        if (trical_cholesky_solve(D, m, step, step) == TRICAL_OK) {
            for (int i = 0; i < YAW_P; i++) trial[i] = th[i] + step[i];
            Ft = yaw_pass(q, trial, NULL, NULL, NULL);
            settled = trical_tri_quadratic(B, m, step) <= tol2 * (F / dof);
        }
        it++;
        if (Ft < F) {
            const trical_real decrease = (F - Ft) / F;
            memcpy(th, trial, sizeof trial);
            F = yaw_pass(q, th, A, g, NULL);
            lambda = lambda / 10 > (trical_real)1e-12 ? lambda / 10 : (trical_real)1e-12;
            if (decrease <= s->solver.relative_tolerance || settled) {
                r->report.stop_reason = settled ? TRICAL_STOP_SETTLED : TRICAL_STOP_RELATIVE_DECREASE;
                break;
            }
        } else if (settled && lambda <= (trical_real)1e-3) { /* the undamped step is below the noise */
            r->report.stop_reason = TRICAL_STOP_SETTLED;
            break;
        } else if ((lambda *= 10) > (trical_real)1e12) { /* no step lowers the cost */
            r->report.stop_reason = TRICAL_STOP_STALLED;
            break;
        }
    }
    r->report.iterations += it;
    r->report.converged = r->report.stop_reason == TRICAL_STOP_RELATIVE_DECREASE || r->report.stop_reason == TRICAL_STOP_SETTLED;
    r->report.final_cost = F;
    return F;
}

/* The sector (0 .. YAW_SECTORS - 1) of the heading of the scaled calibrated reading m (level frame). */
static int sector_of(const trical_real m[3]) {
    const trical_real pi = (trical_real)3.14159265358979323846;
    const int k = (int)((trical_atan2(m[1], m[0]) + pi) * (YAW_SECTORS / (2 * pi)));
    return k < 0 ? 0 : k >= YAW_SECTORS ? YAW_SECTORS - 1 : k;
}

/* The widest run of empty sectors (circular), degrees. */
static trical_real arc_gap(uint64_t hit) {
    int best = 0;
    for (int start = 0; start < YAW_SECTORS; start++) {
        int run = 0;
        while (run < YAW_SECTORS && !(hit >> ((start + run) % YAW_SECTORS) & 1u)) run++;
        best = run > best ? run : best;
    }
    return (trical_real)best * (360 / YAW_SECTORS);
}

/* The consistency test's sums per part: a part's own v (dr / dv = J's columns YAW_V ..). */
typedef struct {
    int parts;
    size_t end[TRICAL_CONSISTENCY_MAX_PARTS]; /* readings that count before each part ends */
    size_t n[TRICAL_CONSISTENCY_MAX_PARTS];
    trical_real A[TRICAL_CONSISTENCY_MAX_PARTS][6], g[TRICAL_CONSISTENCY_MAX_PARTS][3], ssr[TRICAL_CONSISTENCY_MAX_PARTS];
    uint8_t visits[TRICAL_COVERAGE_CELLS]; /* bit q of cell j: part q's directions hit it */
} yaw_parts;

/* One pass at the solution: the headings' sectors (result.yaw.arc_gap_deg) and the parts' sums. */
static void yaw_measure(const yaw_problem *q, const trical_settings *s, const trical_real th[YAW_P], size_t count,
                        yaw_parts *pt, trical_result *r) {
    trical_real ML[3][3], dg[4], Rt[3][3];
    level_matrix(th, ML, dg);
    trical_mat3_transpose(q->Rl, Rt);
    memset(pt, 0, sizeof *pt);
    int parts = s->judgment.consistency_parts; /* parts of TRICAL_CONSISTENCY_PER_PART readings a parameter at least */
    while (parts >= 2 && count / (size_t)parts < (size_t)(TRICAL_CONSISTENCY_PER_PART * YAW_PARTS_M)) parts--;
    pt->parts = parts >= 2 ? parts : 0;
    for (int i = 0; i < pt->parts; i++) pt->end[i] = (size_t)(i + 1) * count / (size_t)pt->parts;
    uint64_t hit = 0;
    size_t counted = 0;
    int part = 0;
    for (size_t k = 0; k < q->n; k++) {
        trical_real z[3], u[3], res[2], J[2][YAW_P], m[3];
        if (!level_reading(q, k, z, u)) continue;
        residuals(q, th, ML, dg, z, u, res, J, m);
        hit |= (uint64_t)1 << sector_of(m);
        counted++;
        if (!pt->parts) continue;
        while (counted > pt->end[part]) part++;
        trical_real n_hat[3]; /* the calibrated direction in the sensor's axes: the part's cells */
        trical_mat3_vec(Rt, m, n_hat);
        const trical_real len = TRICAL_SQRT(n_hat[0] * n_hat[0] + n_hat[1] * n_hat[1] + n_hat[2] * n_hat[2]);
        if (len > 0) {
            for (int i = 0; i < 3; i++) n_hat[i] /= len;
            const int cell = trical_coverage_cell(n_hat);
            pt->visits[cell] |= (uint8_t)(1u << part);
        }
        for (int e = 0; e < 2; e++) {
            for (int i = 0, t = 0; i < 3; i++) {
                pt->g[part][i] += J[e][YAW_V + i] * res[e];
                for (int c = i; c < 3; c++, t++) pt->A[part][t] += J[e][YAW_V + i] * J[e][YAW_V + c];
            }
            pt->ssr[part] += res[e] * res[e];
        }
        pt->n[part]++;
    }
    r->yaw.arc_gap_deg = arc_gap(hit);
}

/* The residuals' lag-1 autocorrelation after each part's own correction x (r' = r - J_v x, the step that
 * lowers its residuals; a log not cut into parts: its own), the median part's, white noise's estimate (below
 * 2.5 / sqrt(2N)) taken as 0, at most TRICAL_CONSISTENCY_RHO_MAX: as
 * consistency.c measures it, so that a change of state between parts, which no correction of the whole
 * log fits, is not taken for correlated noise (it would widen the standard errors until the log read as
 * undetermined, and hide the disagreement the consistency test is for). */
static trical_real parts_autocorrelation(const yaw_problem *q, const trical_real th[YAW_P], const yaw_parts *pt,
                                         const trical_real x[][3], size_t count) {
    trical_real ML[3][3], dg[4], lag[TRICAL_CONSISTENCY_MAX_PARTS] = {0}, sq[TRICAL_CONSISTENCY_MAX_PARTS] = {0};
    trical_real prev[2] = {0, 0};
    const int parts = pt->parts ? pt->parts : 1; /* a log not cut into parts: one, without a correction */
    const size_t *end = pt->parts ? pt->end : &count;
    level_matrix(th, ML, dg);
    size_t counted = 0;
    int part = 0;
    for (size_t k = 0; k < q->n; k++) {
        trical_real z[3], u[3], res[2], J[2][YAW_P], m[3];
        if (!level_reading(q, k, z, u)) continue;
        residuals(q, th, ML, dg, z, u, res, J, m);
        const int first = counted == (part > 0 ? end[part - 1] : 0);
        counted++;
        for (int e = 0; pt->parts && e < 2; e++)
            for (int i = 0; i < 3; i++) res[e] -= J[e][YAW_V + i] * x[part][i];
        if (!first) lag[part] += res[0] * prev[0] + res[1] * prev[1]; /* pairs within a part */
        sq[part] += res[0] * res[0] + res[1] * res[1];
        prev[0] = res[0];
        prev[1] = res[1];
        if (counted == end[part] && part + 1 < parts) part++;
    }
    for (int i = 0; i < parts; i++) lag[i] = sq[i] > 0 ? lag[i] / sq[i] : 0;
    trical_real rho = trical_median(lag, parts);
    rho = rho > (trical_real)2.5 / TRICAL_SQRT((trical_real)(2 * count)) ? rho : 0;
    return rho < (trical_real)TRICAL_CONSISTENCY_RHO_MAX ? rho : (trical_real)TRICAL_CONSISTENCY_RHO_MAX;
}

/* The consistency test on the parts' sums (consistency.c's, with a v of its own per part): a part disagrees
 * where its own correction lowers its residuals by more than chi^2_3 at 1 - 1e-3 / S times the median part's
 * noise (widened for the autocorrelation, measured after the parts' corrections: it sets
 * result.uncertainty.autocorrelation), and other parts revisit its directions. */
static void yaw_consistency(const yaw_problem *q, const trical_real th[YAW_P], const yaw_parts *pt, size_t count,
                            trical_result *r) {
    trical_real Q[TRICAL_CONSISTENCY_MAX_PARTS], noise[TRICAL_CONSISTENCY_MAX_PARTS], x[TRICAL_CONSISTENCY_MAX_PARTS][3];
    for (int part = 0; part < pt->parts; part++) {
        trical_real A[6];
        memcpy(A, pt->A[part], sizeof A);
        for (int i = 0; i < 3; i++) A[trical_tri(3, i, i)] += (trical_real)TRICAL_CONSISTENCY_RIDGE * (trical_real)pt->n[part];
        Q[part] = 0;
        memset(x[part], 0, sizeof x[part]);
        if (trical_cholesky_solve(A, 3, pt->g[part], x[part]) == TRICAL_OK)
            for (int i = 0; i < 3; i++) Q[part] += pt->g[part][i] * x[part][i]; /* the decrease g^T A^-1 g */
        const size_t dof = 2 * pt->n[part] > YAW_PARTS_M ? 2 * pt->n[part] - YAW_PARTS_M : 1;
        noise[part] = (pt->ssr[part] - Q[part] > 0 ? pt->ssr[part] - Q[part] : 0) / (trical_real)dof;
    }
    const trical_real rho = parts_autocorrelation(q, th, pt, (const trical_real(*)[3])x, count);
    r->uncertainty.autocorrelation = rho;
    if (!pt->parts) return;
    r->consistency.parts = pt->parts;
    const trical_real inflation = (1 + rho) / (1 - rho);
    trical_real sigma2 = trical_median(noise, pt->parts);
    sigma2 = sigma2 > TRICAL_EPS ? sigma2 : TRICAL_EPS;
    trical_real worst = 0;
    int worst_part = -1;
    for (int part = 0; part < pt->parts; part++) {
        const trical_real floor = sigma2 * inflation;
        if (!(Q[part] > chi2_3[pt->parts - 1] * floor)) continue;
        if (!trical_parts_revisited(pt->visits, part)) continue;
        const trical_real excess = Q[part] - YAW_PARTS_M * floor;
        const trical_real size = TRICAL_SQRT((excess > 0 ? excess : 0) / (trical_real)pt->n[part]);
        if (size > worst) {
            worst = size;
            worst_part = part;
        }
    }
    if (worst_part < 0) return;
    r->consistency.misfit = worst;
    r->consistency.part = worst_part;
    /* Its own offset against the log's: v moves by -x (the step that lowers its residuals), b by
     * -s Rl^T M_L^-1 x (input units). */
    trical_real ML[3][3], dg[4], MLinv[3][3], db[3];
    if (!level_matrix(th, ML, dg) || trical_mat3_inverse(ML, MLinv) != TRICAL_OK) return;
    trical_mat3_vec(MLinv, x[worst_part], db);
    for (int i = 0; i < 3; i++)
        r->consistency.offset[i] = -q->s * (q->Rl[0][i] * db[0] + q->Rl[1][i] * db[1] + q->Rl[2][i] * db[2]);
}

/* The derivatives of M (input units) and b (input units) in theta: dM[j] = Rl^T dM_L Rl / s, column k of
 * dM_L / dtheta_j being dm / dtheta_j at z = e_k less its v part; db_j = s Rl^T M_L^-1 (dv_j - dM_L_j beta). */
static int unscaled_derivatives(const yaw_problem *q, const trical_real th[YAW_P], trical_real dM[YAW_P][3][3],
                                trical_real db[YAW_P][3]) {
    trical_real ML[3][3], dg[4], MLinv[3][3], Rt[3][3], beta[3], D[3][3][YAW_P];
    if (!level_matrix(th, ML, dg) || trical_mat3_inverse(ML, MLinv) != TRICAL_OK) return 0;
    trical_mat3_vec(MLinv, th + YAW_V, beta);
    trical_mat3_transpose(q->Rl, Rt);
    for (int k = 0; k < 3; k++) {
        const trical_real e[3] = {(trical_real)(k == 0), (trical_real)(k == 1), (trical_real)(k == 2)};
        model_derivatives(dg, e, D[k]);
    }
    for (int j = 0; j < YAW_P; j++) {
        const int is_v = j >= YAW_V && j < YAW_V + 3;
        trical_real dML[3][3], t[3][3], w[3], l[3];
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++) dML[i][k] = is_v ? 0 : D[k][i][j];
        trical_mat3_mul(Rt, dML, t);
        trical_mat3_mul(t, q->Rl, dM[j]);
        for (int i = 0; i < 9; i++) dM[j][i / 3][i % 3] *= q->inv_s;
        trical_mat3_vec(dML, beta, w);
        for (int i = 0; i < 3; i++) w[i] = (is_v && j - YAW_V == i ? 1 : 0) - w[i];
        trical_mat3_vec(MLinv, w, l);
        trical_mat3_vec(Rt, l, db[j]);
        for (int i = 0; i < 3; i++) db[j][i] *= q->s;
    }
    return 1;
}

/* The covariance's root of the first m parameters: S = U^-1 (columns) for the leading m x m block of
 * J^T J (A packed, YAW_P) = U^T U, so that their covariance is s2 S S^T. */
static trical_status covariance_root(const trical_real A[YAW_TRI], int m, trical_real S[YAW_P][YAW_P]) {
    trical_real B[YAW_TRI], inv[YAW_P];
    for (int i = 0; i < m; i++)
        for (int j = i; j < m; j++) B[trical_tri(m, i, j)] = A[trical_tri(YAW_P, i, j)];
    const trical_status st = trical_cholesky_factor(B, m, inv);
    if (st != TRICAL_OK) return st;
    memset(S, 0, YAW_P * YAW_P * sizeof S[0][0]);
    for (int c = 0; c < m; c++) {
        trical_real e[YAW_P] = {0};
        e[c] = 1;
        trical_cholesky_upper_solve(B, inv, m, e, e);
        for (int j = 0; j < m; j++) S[j][c] = e[j];
    }
    return TRICAL_OK;
}

/* The standard errors of M and b (result.uncertainty.matrix, offset) from the root S of every parameter's
 * covariance (the prior's where the log does not tilt); relative_se and reading_se from the root S8 of the
 * first YAW_PRIORED's with the others held, what the log determines. s2: the (widened) residual variance. */
static void yaw_uncertainty(const trical_real dM[YAW_P][3][3], const trical_real db[YAW_P][3],
                            const trical_real S[YAW_P][YAW_P], const trical_real S8[YAW_P][YAW_P], trical_real s2,
                            size_t count, trical_result *r) {
    trical_real se_M2 = 0, M2 = 0, worst_b = 0;
    for (int a = 0; a < 12; a++) { /* M's 9 entries, then b's 3 */
        trical_real var = 0, var8 = 0;
        for (int c = 0; c < YAW_P; c++) {
            trical_real d = 0, d8 = 0;
            for (int j = 0; j < YAW_P; j++) {
                const trical_real x = a < 9 ? dM[j][a / 3][a % 3] : db[j][a - 9];
                d += x * S[j][c];
                d8 += x * S8[j][c];
            }
            var += d * d;
            var8 += d8 * d8;
        }
        if (a < 9) {
            r->uncertainty.matrix[a / 3][a % 3] = TRICAL_SQRT(s2 * var);
            se_M2 += s2 * var8;
            M2 += r->matrix[a / 3][a % 3] * r->matrix[a / 3][a % 3];
        } else {
            r->uncertainty.offset[a - 9] = TRICAL_SQRT(s2 * var);
            const trical_real rel = TRICAL_SQRT(s2 * var8) / r->field_magnitude;
            worst_b = rel > worst_b ? rel : worst_b;
        }
    }
    const trical_real rel_M = TRICAL_SQRT(se_M2 / M2);
    r->uncertainty.relative_se = rel_M > worst_b ? rel_M : worst_b;
    r->uncertainty.reading_se = r->uncertainty.relative_se * TRICAL_SQRT((trical_real)count);
}

/* The tilt rotation by angle (cosine ct, sine st) about the horizontal unit axis (ax, ay, 0), Rodrigues. */
static void tilt_rotation(trical_real ct, trical_real st, trical_real ax, trical_real ay, trical_real Q[3][3]) {
    const trical_real k[3] = {ax, ay, 0}, v = 1 - ct;
    const trical_real K[3][3] = {{0, 0, ay}, {0, 0, -ax}, {-ay, ax, 0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) Q[i][j] = (i == j ? ct : 0) + st * K[i][j] + v * k[i] * k[j];
}

/* The heading error over the log's attitudes (result.heading): 36 headings, tilted toward 8 directions
 * by the log's RMS tilt (rms_deg: their mean), and level and by its largest tilt (worst_deg: the worst
 * of them all); calibration_variance scales S S^T, misfit_variance is one reading's (per field squared). */
static void yaw_heading(const yaw_problem *q, const trical_real th[YAW_P], const trical_real S[YAW_P][YAW_P],
                        trical_real calibration_variance, trical_real misfit_variance, const trical_settings *s,
                        trical_result *r) {
    trical_real ML[3][3], dg[4], MLinv[3][3];
    if (!level_matrix(th, ML, dg) || trical_mat3_inverse(ML, MLinv) != TRICAL_OK) return;
    const trical_real h = (trical_real)0.70710678118654752440; /* the 8 tilt directions */
    const trical_real dirs[8][2] = {{1, 0}, {h, h}, {0, 1}, {-h, h}, {-1, 0}, {-h, -h}, {0, -1}, {h, -h}};
    const trical_real step = (trical_real)(2 * 3.14159265358979323846 / YAW_SECTORS);
    trical_real mean = 0, worst = 0;
    for (int t = 0; t < 17; t++) {
        /* t 0: level; 1 .. 8: tilted by the RMS tilt (the mean's attitudes: their mean squared tilt is
         * the log's); 9 .. 16: by the largest (the worst's too) */
        const trical_real tilt = t == 0 ? 0 : t <= 8 ? r->yaw.tilt_rms_deg : r->yaw.tilt_deg;
        const trical_real ct = trical_cos_small(tilt / TRICAL_DEG_PER_RAD), st = TRICAL_SQRT(1 - ct * ct > 0 ? 1 - ct * ct : 0);
        trical_real Q[3][3];
        if (t == 0) trical_mat3_identity(Q);
        else tilt_rotation(ct, st, dirs[(t - 1) % 8][0], dirs[(t - 1) % 8][1], Q);
        for (int k = 0; k < YAW_SECTORS; k++) {
            /* psi = 10 k degrees: cos and sin from the first quadrant's by symmetry */
            const int quadrant = k / (YAW_SECTORS / 4), within = k % (YAW_SECTORS / 4);
            const trical_real c0 = trical_cos_small((trical_real)within * step), s0 = TRICAL_SQRT(1 - c0 * c0 > 0 ? 1 - c0 * c0 : 0);
            const trical_real cq[4] = {c0, -s0, -c0, s0}, sq[4] = {s0, c0, -s0, -c0};
            const trical_real fL[3] = {q->cos_dip * cq[quadrant], q->cos_dip * sq[quadrant], -q->sin_dip};
            const trical_real eL[3] = {-sq[quadrant], cq[quadrant], 0};
            trical_real n[3], east[3], w[3], z[3], D[3][YAW_P];
            trical_mat3_vec(Q, fL, n);
            trical_mat3_vec(Q, eL, east);
            for (int i = 0; i < 3; i++) w[i] = n[i] + th[YAW_V + i];
            trical_mat3_vec(MLinv, w, z); /* the reading that calibrates to n */
            model_derivatives(dg, z, D);
            trical_real var = 0;
            for (int c = 0; c < YAW_P; c++) {
                trical_real e = 0;
                for (int j = 0; j < YAW_P; j++) e += (east[0] * D[0][j] + east[1] * D[1][j] + east[2] * D[2][j]) * S[j][c];
                var += e * e;
            }
            if (t >= 1 && t <= 8) mean += var;
            worst = var > worst ? var : worst;
        }
    }
    mean /= (trical_real)(8 * YAW_SECTORS);
    const trical_real to_deg = TRICAL_DEG_PER_RAD / q->cos_dip;
    r->heading.calibration_deg = TRICAL_SQRT(calibration_variance * mean) * to_deg;
    r->heading.misfit_deg = TRICAL_SQRT(misfit_variance) * to_deg;
    r->heading.rms_deg = TRICAL_SQRT(calibration_variance * mean + misfit_variance) * to_deg;
    r->heading.worst_deg = TRICAL_SQRT(calibration_variance * worst + misfit_variance) * to_deg;
    r->heading.dip_deg = TRICAL_FABS(r->yaw.dip_deg);
    r->heading.dip_source = s->judgment.heading_dip_source == TRICAL_DIP_MODEL ? TRICAL_DIP_MODEL : TRICAL_DIP_ASSUMED;
}

/* The sphere's measures of the calibrated directions (what a tumbled device would be judged by; the
 * verdict judges the yaw model by its headings instead) and the magnitude error after. */
static void sphere_measures(const trical_real *samples, size_t n, trical_result *r) {
    trical_coverage cov;
    trical_coverage_measure(samples, n, r->matrix, r->offset, &cov);
    trical_coverage_result(&cov, &r->coverage);
    r->residuals.magnitude_rms_after = r->residuals.rms = cov.residual_rms;
    r->residuals.kurtosis = cov.residual_kurtosis;
    r->residuals.misfit_ratio = 1;
}

/* The yaw model's fit and judgment. */
static trical_status calibrate_yaw_model(const trical_real *samples, const trical_real *up, size_t n, trical_real dip_deg,
                                         const trical_settings *s, trical_result *r) {
    memset(r, 0, sizeof *r);
    r->verdict = TRICAL_VERDICT_REFUSED;
    r->samples = n;
    r->model = TRICAL_MODEL_YAW;
    r->report.method = s->method;
    r->report.canonical = s->canonical;
    r->report.initial_estimate = TRICAL_INIT_ELLIPSOID;
    r->yaw.dip_deg = dip_deg;
    /* The readings' checks and ranges (problem.c: finite, within range, the quantisation step, the raw
     * magnitude's error); a ring of readings is degenerate for the sphere, not for this model. */
    trical_problem p;
    trical_status st = trical_problem_init(&p, samples, n);
    if (st != TRICAL_OK && st != TRICAL_ERROR_DEGENERATE_INPUT) return st;
    r->residuals.magnitude_rms_before = p.raw_magnitude_rms;
    yaw_problem q;
    q.samples = samples;
    q.up = up;
    q.n = n;
    const trical_real c = trical_cos_small(TRICAL_FABS(dip_deg) / TRICAL_DEG_PER_RAD);
    q.cos_dip = c;
    q.sin_dip = (dip_deg < 0 ? -1 : 1) * TRICAL_SQRT(1 - c * c);
    st = yaw_frame(&q, r);
    if (st != TRICAL_OK) return st;
    r->report.scale = q.s;
    memcpy(r->report.center, q.c, sizeof q.c);

    /* First the 8 parameters a level log determines (the three others held at 0); then, where the log tilts, all 11,
     * kept where the data ask for them (below). */
    trical_real th[YAW_P], A[YAW_TRI];
    yaw_start(&q, th);
    q.sigma[0] = q.sigma[1] = (trical_real)TRICAL_YAW_PRIOR_TILT_RAD * q.cos_dip; /* M_L's scale is cos(delta) */
    q.sigma[2] = (trical_real)TRICAL_YAW_PRIOR_GAIN;
    q.prior_w = 0; /* the held three are 0: their prior costs nothing */
    trical_real F = yaw_solve(&q, s, YAW_PRIORED, th, A, r);
    size_t count = 0;
    yaw_pass(&q, th, NULL, NULL, &count);
    if (count <= YAW_P) return TRICAL_ERROR_TOO_FEW_SAMPLES;
    if (r->yaw.tilt_rms_deg >= (trical_real)TRICAL_YAW_TILTED_DEG) {
        /* The prior's weight is the residuals' noise over its standard deviations (a MAP estimate scaled by the
         * noise variance), re-estimated from each fit's residuals. The three are kept where they lower
         * the residuals' sum of squares by more than chi^2_3 at 1 - 1e-3 times the noise (the likelihood
         * ratio test of the held model): otherwise the fitted ones are noise (their variance costs the
         * horizontal terms more than their bias would), and the held fit stands. */
        const trical_real held_F = F - prior_cost(&q, th);
        trical_real held_th[YAW_P];
        memcpy(held_th, th, sizeof th);
        for (int round = 0; round < YAW_PRIOR_ROUNDS; round++) {
            q.prior_w = prior_noise(&q, th, F, count);
            F = yaw_solve(&q, s, YAW_P, th, A, r);
        }
        const trical_real free_F = F - prior_cost(&q, th), noise = free_F / (trical_real)(2 * count - YAW_P);
        r->yaw.vertical_calibrated = held_F - free_F > chi2_3[0] * noise;
        if (!r->yaw.vertical_calibrated) {
            memcpy(th, held_th, sizeof th);
            F = held_F;
        }
    }
    /* The normal equations at the solution with the prior at the noise's weight: the standard errors of
     * what the log does not show (held, or fitted loosely) are then the prior's, not the held fit's 0. */
    {
        trical_real g[YAW_P];
        q.prior_w = prior_noise(&q, th, F, count);
        F = yaw_pass(&q, th, A, g, NULL);
    }
    if (!trical_all_finite(th, YAW_P) || !(F < (trical_real)INFINITY)) return TRICAL_ERROR_NUMERICAL;

    /* Unscaled: M = Rl^T M_L Rl / s, b = Rl^T (c + s M_L^-1 v). */
    trical_real ML[3][3], dg[4], MLinv[3][3], Rt[3][3], t[3][3], bl[3];
    level_matrix(th, ML, dg);
    if (trical_mat3_inverse(ML, MLinv) != TRICAL_OK) return TRICAL_ERROR_SINGULAR;
    trical_mat3_transpose(q.Rl, Rt);
    trical_mat3_mul(Rt, ML, t);
    trical_mat3_mul(t, q.Rl, r->matrix);
    for (int i = 0; i < 9; i++) r->matrix[i / 3][i % 3] *= q.inv_s;
    trical_mat3_vec(MLinv, th + YAW_V, bl);
    for (int i = 0; i < 3; i++) bl[i] = q.c[i] + q.s * bl[i];
    trical_mat3_vec(Rt, bl, r->offset);
    trical_real sv[3];
    trical_mat3_singular_values(r->matrix, sv);
    r->field_magnitude = (1 / sv[0] + 1 / sv[1] + 1 / sv[2]) / 3;
    r->report.condition_number = sv[2] / sv[0];
    r->report.singular_ratio = r->report.growth_ratio = 1; /* no degenerate minimum: the dip fixes the scale */
    sphere_measures(samples, n, r);
    r->residuals.quantization = trical_quantization_rms(&p, r->matrix);

    if (TRICAL_WITH_CLIPPING) trical_clipping_yaw(&p, up, r->yaw.up, q.sin_dip, q.cos_dip, r);

    yaw_parts parts;
    yaw_measure(&q, s, th, count, &parts, r);
    yaw_consistency(&q, th, &parts, count, r);
    r->uncertainty.unique_samples = count;
    const trical_real rho = r->uncertainty.autocorrelation, widen2 = (1 + rho) / (1 - rho);
    const trical_real s2 = (F - prior_cost(&q, th)) / (trical_real)(2 * count - YAW_PRIORED);
    for (int i = 0; i < 9; i++) r->uncertainty.matrix[i / 3][i % 3] = (trical_real)INFINITY;
    for (int i = 0; i < 3; i++) r->uncertainty.offset[i] = (trical_real)INFINITY;
    r->uncertainty.relative_se = r->uncertainty.reading_se = (trical_real)INFINITY;
    trical_real S[YAW_P][YAW_P], S8[YAW_P][YAW_P], dM[YAW_P][3][3], db[YAW_P][3];
    if (covariance_root(A, YAW_P, S) == TRICAL_OK && covariance_root(A, YAW_PRIORED, S8) == TRICAL_OK &&
        unscaled_derivatives(&q, th, dM, db)) {
        yaw_uncertainty(dM, db, S, S8, s2 * widen2, count, r);
        if (TRICAL_WITH_HEADING) yaw_heading(&q, th, S, s2 * widen2, s2, s, r);
    }
    trical_verdict_judge(s, NULL, r->matrix, r->offset, r);
    return r->verdict == TRICAL_VERDICT_REFUSED ? TRICAL_ERROR_REFUSED : TRICAL_OK;
}

trical_status trical_calibrate_yaw(const trical_real *samples, const trical_real *up, size_t n, trical_real dip_deg,
                                   const trical_settings *settings, void *workspace, size_t workspace_bytes,
                                   trical_trace *trace, trical_result *result) {
    if (!result) return TRICAL_ERROR_NULL_ARGUMENT;
    memset(result, 0, sizeof *result);
    result->verdict = TRICAL_VERDICT_REFUSED;
    if (trace) trace->length = 0;
    if (!samples || !up || !settings) return TRICAL_ERROR_NULL_ARGUMENT;
    const trical_settings *s = settings;
    trical_status st = trical_settings_check(s);
    if (st != TRICAL_OK) return st;
    if (s->sensor != TRICAL_SENSOR_MAG || !(TRICAL_FABS(dip_deg) <= TRICAL_YAW_MAX_DIP_DEG))
        return TRICAL_ERROR_INVALID_SETTINGS;
    if (s->model != TRICAL_MODEL_YAW && s->model != TRICAL_MODEL_AUTO)
        return trical_calibrate(samples, n, s, workspace, workspace_bytes, trace, result);
    result->samples = n;
    st = n > YAW_P ? calibrate_yaw_model(samples, up, n, dip_deg, s, result) : TRICAL_ERROR_TOO_FEW_SAMPLES;
    /* AUTO: the yaw model for a yaw-only log (its up directions within TRICAL_YAW_MAX_TILT_DEG RMS of their
     * mean), trical_calibrate()'s models for any other. */
    if (s->model == TRICAL_MODEL_AUTO && !((st == TRICAL_OK || st == TRICAL_ERROR_REFUSED) &&
                                           result->yaw.tilt_rms_deg <= TRICAL_YAW_MAX_TILT_DEG))
        return trical_calibrate(samples, n, s, workspace, workspace_bytes, trace, result);
    if (st != TRICAL_OK && st != TRICAL_ERROR_REFUSED) {
        result->verdict = TRICAL_VERDICT_REFUSED;
        trical_verdict_clear(result);
    }
    return st;
}
