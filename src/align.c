/**
 * @file align.c
 * @brief The magnetometer aligned to the accelerometer (trical_align.h): the rotation R between
 *        the two calibrated frames and the field's dip, from the still poses of a log of both.
 *
 * Model (Kok et al. 2012, eq. 8; trical_align.h): at a still pose k, with g_k the calibrated
 * accelerometer's unit vector (up) and h_k the calibrated magnetometer's,
 *
 *     e_k = g_k . (R h_k) - mu,      mu = -sin(dip),
 *
 * and R, mu minimise sum w_k e_k^2 (w_k: the readings pose k averages, over their mean). R is
 * parameterised about the current estimate, R = exp([phi]x) R0; with u_k = R0 h_k,
 *
 *     de_k / dphi = u_k x g_k      (g . (phi x u) = phi . (u x g)),      de_k / dmu = -1,
 *
 * and Gauss-Newton takes the 4 x 4 normal equations (Levenberg's damping where a step does not
 * lower the cost). The start is the best of the 24 rotations that take axes to axes (a compass
 * module mounted turned by quarter turns, or not), each with its own best mu (the weighted mean of
 * g . R h), so that a misalignment of any size reaches the minimum it is near.
 *
 * Standard errors (Kok et al. sec. IV): Cov = s^2 (J^T W J)^-1 with s^2 = sum w e^2 / (P - 4),
 * P poses: phi's three in radians, then degrees; the dip's from mu's through d dip / d mu =
 * -1 / cos(dip). They describe the poses' noise; the two calibrations' own errors are common to every
 * pose and show only as far as they bend the poses' dot products.
 */
#include "config.h"
#include "linalg.h"
#include "normal.h"

#include <stdint.h>
#include <string.h>

#define ALIGN_P 4 /* phi (3), mu */
#define ALIGN_TRI (ALIGN_P * (ALIGN_P + 1) / 2)

trical_align_settings trical_align_settings_default(size_t window) {
    trical_align_settings s;
    s.still = trical_static_settings_default(window);
    s.min_poses = 6;
    /* A tilt-compensated heading errs by up to the misalignment: a rotation known to 1 degree or
     * better is worth applying; beyond it the poses say too little. */
    s.max_angle_se_deg = 1;
    s.max_iterations = 50;
    return s;
}

static int settings_valid(const trical_align_settings *s) {
    return s->min_poses >= 5 && s->max_angle_se_deg > 0 && s->max_iterations >= 1;
}

size_t trical_align_workspace_size(size_t n, const trical_align_settings *s) {
    if (!s) return 0;
    /* The intervals are disjoint and hold at least max(min_samples, 1) readings each. */
    const size_t per = s->still.min_samples > 0 ? s->still.min_samples : 1;
    const size_t capacity = n / per + 1;
    if (capacity > SIZE_MAX / (sizeof(trical_static_interval) + 7 * sizeof(trical_real))) return SIZE_MAX;
    /* The intervals, then up, field (3 each) and the weight of each pose. */
    return capacity * (sizeof(trical_static_interval) + 7 * sizeof(trical_real));
}

/* out = Q(phi) R0, Q the rotation of the unit quaternion (1, phi / 2) / |(1, phi / 2)|: to first
 * order exp([phi]x), exactly orthonormal to rounding, and without trigonometry. */
static void rotate_by(const trical_real phi[3], const trical_real R0[3][3], trical_real out[3][3]) {
    const trical_real x = phi[0] / 2, y = phi[1] / 2, z = phi[2] / 2, n2 = 1 + x * x + y * y + z * z;
    const trical_real c = 2 / n2; /* q = (1, x, y, z) / sqrt(n2) */
    const trical_real Q[3][3] = {{1 - c * (y * y + z * z), c * (x * y - z), c * (x * z + y)},
                                 {c * (x * y + z), 1 - c * (x * x + z * z), c * (y * z - x)},
                                 {c * (x * z - y), c * (y * z + x), 1 - c * (x * x + y * y)}};
    trical_mat3_mul(Q, R0, out);
}

/* x / |x| into u, scaled by its largest component first (no overflow of the squares for vectors
 * of 1e154, or 1e19 in float); 0 for the zero vector. */
static int unit(const trical_real *x, trical_real u[3]) {
    trical_real big = 0;
    for (int i = 0; i < 3; i++) big = TRICAL_FABS(x[i]) > big ? TRICAL_FABS(x[i]) : big;
    if (!(big > 0)) return 0;
    const trical_real s[3] = {x[0] / big, x[1] / big, x[2] / big};
    const trical_real n = TRICAL_SQRT(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int i = 0; i < 3; i++) u[i] = s[i] / n;
    return 1;
}

/* Pose k's unit vectors and weight (1 without weights). 0 when one of its vectors is 0. */
static int pose(const trical_real *up, const trical_real *field, const trical_real *weight, size_t k, trical_real g[3],
                trical_real h[3], trical_real *w) {
    *w = weight ? weight[k] : 1;
    return unit(up + 3 * k, g) && unit(field + 3 * k, h);
}

const char *trical_align_cause_name(trical_align_cause cause) {
    static const char *const names[] = {"determined", "few_poses", "uncertain", "parallel"};
    return (unsigned)cause < sizeof names / sizeof names[0] ? names[cause] : NULL;
}

typedef struct {
    const trical_real *up, *field, *weight;
    size_t poses;
    trical_real wmean; /* the weights' mean: they count relative to it */
} align_poses;

/* mu's best value for R (the weighted mean of g . R h) and the cost sum w (g . R h - mu)^2. */
static trical_real cost_of(const align_poses *P, const trical_real R[3][3], trical_real *mu) {
    trical_real sum = 0, wsum = 0;
    for (size_t k = 0; k < P->poses; k++) {
        trical_real g[3], h[3], u[3], w;
        pose(P->up, P->field, P->weight, k, g, h, &w);
        trical_mat3_vec(R, h, u);
        sum += w * (g[0] * u[0] + g[1] * u[1] + g[2] * u[2]);
        wsum += w;
    }
    *mu = sum / wsum;
    trical_real F = 0;
    for (size_t k = 0; k < P->poses; k++) {
        trical_real g[3], h[3], u[3], w;
        pose(P->up, P->field, P->weight, k, g, h, &w);
        trical_mat3_vec(R, h, u);
        const trical_real e = g[0] * u[0] + g[1] * u[1] + g[2] * u[2] - *mu;
        F += w / P->wmean * e * e;
    }
    return F;
}

/* The normal equations A = J^T W J (packed), gradient g = J^T W e and the cost at R, mu. */
static trical_real normal_at(const align_poses *P, const trical_real R[3][3], trical_real mu, trical_real A[ALIGN_TRI],
                             trical_real grad[ALIGN_P]) {
    memset(A, 0, ALIGN_TRI * sizeof *A);
    memset(grad, 0, ALIGN_P * sizeof *grad);
    trical_real F = 0;
    for (size_t k = 0; k < P->poses; k++) {
        trical_real g[3], h[3], u[3], w;
        pose(P->up, P->field, P->weight, k, g, h, &w);
        w /= P->wmean;
        trical_mat3_vec(R, h, u);
        const trical_real e = g[0] * u[0] + g[1] * u[1] + g[2] * u[2] - mu;
        const trical_real j[ALIGN_P] = {u[1] * g[2] - u[2] * g[1], u[2] * g[0] - u[0] * g[2], u[0] * g[1] - u[1] * g[0], -1};
        for (int a = 0, t = 0; a < ALIGN_P; a++) {
            grad[a] += w * j[a] * e;
            for (int b = a; b < ALIGN_P; b++, t++) A[t] += w * j[a] * j[b];
        }
        F += w * e * e;
    }
    return F;
}

/* The 24 rotations that take axes to axes: the signed permutation matrices of determinant +1. */
static void axis_rotation(int index, trical_real R[3][3]) {
    static const unsigned char perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    static const signed char parity[6] = {1, -1, -1, 1, 1, -1};
    const int p = index / 4, signs = index % 4; /* two signs free, the third fixed by det = +1 */
    const int s0 = signs & 1 ? -1 : 1, s1 = signs & 2 ? -1 : 1;
    const int sign[3] = {s0, s1, parity[p] * s0 * s1};
    memset(R, 0, 9 * sizeof(trical_real));
    for (int i = 0; i < 3; i++) R[i][perms[p][i]] = (trical_real)sign[i];
}

/* The smallest / largest eigenvalue of the scatter of the poses' up directions. */
static trical_real up_spread(const align_poses *P) {
    trical_real S[3][3] = {{0}}, w3[3], V[3][3];
    for (size_t k = 0; k < P->poses; k++) {
        trical_real g[3], h[3], w;
        pose(P->up, P->field, P->weight, k, g, h, &w);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) S[i][j] += g[i] * g[j];
    }
    trical_sym3_eigen(S, w3, V);
    return w3[2] > 0 ? (w3[0] > 0 ? w3[0] : 0) / w3[2] : 0;
}

/* The fit of R and mu to the poses (their unit vectors checked), into out (its standard errors from
 * the residual variance alone: set_errors() below), leaving J^T W J in A and the cost in *cost. */
static trical_status align_fit(const trical_real *up, const trical_real *field, const trical_real *weight, size_t poses,
                               const trical_align_settings *s, trical_alignment *out, trical_real A[ALIGN_TRI],
                               trical_real *cost, trical_real *mu_out) {
    memset(out, 0, sizeof *out);
    trical_mat3_identity(out->rotation);
    if (!up || !field || !s) return TRICAL_ERROR_NULL_ARGUMENT;
    if (!settings_valid(s)) return TRICAL_ERROR_INVALID_SETTINGS;
    out->poses = poses;
    if (poses < 5) return TRICAL_ERROR_TOO_FEW_SAMPLES;
    align_poses P = {up, field, weight, poses, 0};
    for (size_t k = 0; k < poses; k++) {
        trical_real g[3], h[3], w;
        if (!trical_all_finite(up + 3 * k, 3) || !trical_all_finite(field + 3 * k, 3)) return TRICAL_ERROR_NONFINITE_INPUT;
        if (weight && !(weight[k] > 0 && weight[k] < (trical_real)INFINITY)) return TRICAL_ERROR_NONFINITE_INPUT;
        if (!pose(up, field, weight, k, g, h, &w)) return TRICAL_ERROR_NUMERICAL; /* a zero vector: no direction */
        P.wmean += w / (trical_real)poses;
    }
    out->up_spread = up_spread(&P);

    /* The start: the best of the axis-to-axis rotations. */
    trical_real R[3][3], mu = 0, F = (trical_real)INFINITY;
    for (int i = 0; i < 24; i++) {
        trical_real Ri[3][3], mui;
        axis_rotation(i, Ri);
        const trical_real Fi = cost_of(&P, Ri, &mui);
        if (Fi < F) {
            F = Fi;
            mu = mui;
            memcpy(R, Ri, sizeof R);
        }
    }

    /* Gauss-Newton with Levenberg's damping (lambda relative to A's diagonal). */
    trical_real grad[ALIGN_P], lambda = 0;
    F = normal_at(&P, R, mu, A, grad);
    int it = 0;
    for (; it < s->max_iterations; it++) {
        trical_real D[ALIGN_TRI], step[ALIGN_P];
        memcpy(D, A, sizeof D);
        for (int a = 0; a < ALIGN_P; a++) D[trical_tri(ALIGN_P, a, a)] *= 1 + lambda;
        if (trical_cholesky_solve(D, ALIGN_P, grad, step) != TRICAL_OK) return TRICAL_ERROR_SINGULAR;
        const trical_real phi[3] = {-step[0], -step[1], -step[2]};
        trical_real Rn[3][3], An[ALIGN_TRI], gn[ALIGN_P];
        rotate_by(phi, R, Rn);
        const trical_real mun = mu - step[3];
        const trical_real Fn = normal_at(&P, Rn, mun, An, gn);
        const trical_real size = TRICAL_SQRT(step[0] * step[0] + step[1] * step[1] + step[2] * step[2] + step[3] * step[3]);
        if (Fn <= F) {
            memcpy(R, Rn, sizeof R);
            memcpy(A, An, ALIGN_TRI * sizeof *A);
            memcpy(grad, gn, sizeof grad);
            mu = mun;
            const int settled = F - Fn <= 100 * TRICAL_EPS * F || size <= 10 * TRICAL_EPS;
            F = Fn;
            lambda /= 10;
            if (settled) {
                it++;
                break;
            }
        } else {
            lambda = lambda > 0 ? lambda * 10 : (trical_real)1e-3;
            if (lambda > (trical_real)1e6) break; /* no step lowers the cost: at its minimum to rounding */
        }
    }
    out->iterations = it;
    memcpy(out->rotation, R, sizeof R);

    *cost = F;
    *mu_out = mu;
    /* R's angle: atan2(|R - R^T| / 2, (tr R - 1) / 2). */
    const trical_real vx = R[2][1] - R[1][2], vy = R[0][2] - R[2][0], vz = R[1][0] - R[0][1];
    out->angle_deg = trical_atan2(TRICAL_SQRT(vx * vx + vy * vy + vz * vz) / 2, (R[0][0] + R[1][1] + R[2][2] - 1) / 2) * TRICAL_DEG_PER_RAD;
    return TRICAL_OK;
}

/* The standard errors, the dip and the verdict of a fit: Cov = s^2 (J^T W J)^-1 (column by column
 * from one factor), s^2 the residual variance per unit weight, F / (P - 4), or the floor that the
 * readings' own noise gives a pose (trical_align: their spread within the poses), whichever is
 * larger. With a handful of poses F / (P - 4) rests on a few degrees of freedom and errs either
 * way by 30-50 %; the noise floor, from hundreds of readings, keeps an unlucky small one from
 * claiming a precision the readings do not have, and F / (P - 4) still speaks where the poses
 * disagree by more than noise (the calibrations' own errors). */
static trical_status set_errors(const trical_real A[ALIGN_TRI], trical_real F, trical_real mu, trical_real floor,
                                const trical_align_settings *s, trical_alignment *out) {
    const size_t poses = out->poses;
    const trical_real s2_fit = F / (trical_real)(poses - ALIGN_P), s2 = s2_fit > floor ? s2_fit : floor;
    trical_real var[ALIGN_P];
    for (int c = 0; c < ALIGN_P; c++) {
        trical_real D[ALIGN_TRI], e[ALIGN_P] = {0}, x[ALIGN_P];
        memcpy(D, A, sizeof D);
        e[c] = 1;
        if (trical_cholesky_solve(D, ALIGN_P, e, x) != TRICAL_OK) return TRICAL_ERROR_SINGULAR;
        var[c] = x[c] * s2;
    }
    trical_real total = 0;
    for (int i = 0; i < 3; i++) {
        out->rotation_se_deg[i] = TRICAL_SQRT(var[i] > 0 ? var[i] : 0) * TRICAL_DEG_PER_RAD;
        total += out->rotation_se_deg[i] * out->rotation_se_deg[i];
    }
    out->angle_se_deg = TRICAL_SQRT(total);
    const trical_real m = mu < -1 ? -1 : mu > 1 ? 1 : mu, c = TRICAL_SQRT(1 - m * m);
    out->dip_deg = trical_atan2(-m, c) * TRICAL_DEG_PER_RAD;
    out->dip_se_deg = c > 0 ? TRICAL_SQRT(var[3] > 0 ? var[3] : 0) / c * TRICAL_DEG_PER_RAD : (trical_real)INFINITY;
    /* The misfit as an angle: e = cos(angle) - mu, so the angle errs by e / sin(angle) = e / c (F is
     * per unit weight, the weights' mean 1: F / P is the mean square). */
    out->misfit_deg = c > 0 ? TRICAL_SQRT(F / (trical_real)poses) / c * TRICAL_DEG_PER_RAD : (trical_real)INFINITY;
    out->cause = poses < s->min_poses                                            ? TRICAL_ALIGN_FEW_POSES
                 : !(TRICAL_FABS(out->dip_deg) <= (trical_real)TRICAL_ALIGN_MAX_DIP_DEG) ? TRICAL_ALIGN_PARALLEL
                 : !(out->angle_se_deg <= s->max_angle_se_deg)                         ? TRICAL_ALIGN_UNCERTAIN
                                                                                       : TRICAL_ALIGN_DETERMINED;
    out->determined = out->cause == TRICAL_ALIGN_DETERMINED;
    return TRICAL_OK;
}

trical_status trical_align_poses(const trical_real *up, const trical_real *field, const trical_real *weight,
                                 size_t poses, const trical_align_settings *s, trical_alignment *out) {
    trical_real A[ALIGN_TRI], F, mu;
    if (!out) return TRICAL_ERROR_NULL_ARGUMENT;
    const trical_status st = align_fit(up, field, weight, poses, s, out, A, &F, &mu);
    return st != TRICAL_OK ? st : set_errors(A, F, mu, 0, s, out);
}

trical_status trical_align(const trical_real *accel, const trical_real *mag, size_t n, const trical_result *accel_cal,
                           const trical_result *mag_cal, const trical_align_settings *s, void *workspace,
                           size_t workspace_bytes, trical_alignment *out) {
    if (!out) return TRICAL_ERROR_NULL_ARGUMENT;
    memset(out, 0, sizeof *out);
    trical_mat3_identity(out->rotation);
    if (!accel || !mag || !accel_cal || !mag_cal || !s) return TRICAL_ERROR_NULL_ARGUMENT;
    if (!settings_valid(s)) return TRICAL_ERROR_INVALID_SETTINGS;
    const size_t need = trical_align_workspace_size(n, s);
    if (need == SIZE_MAX || workspace_bytes < need) return TRICAL_ERROR_WORKSPACE_TOO_SMALL;
    if (!workspace) return TRICAL_ERROR_NULL_ARGUMENT;
    /* The intervals first (aligned for size_t and trical_real), then the poses' reals. */
    const size_t align = sizeof(size_t) > sizeof(trical_real) ? sizeof(size_t) : sizeof(trical_real);
    if ((uintptr_t)workspace % align != 0) return TRICAL_ERROR_WORKSPACE_MISALIGNED;
    const size_t capacity = need / (sizeof(trical_static_interval) + 7 * sizeof(trical_real));
    trical_static_interval *iv = (trical_static_interval *)workspace;
    trical_real *up = (trical_real *)(void *)(iv + capacity), *field = up + 3 * capacity, *weight = field + 3 * capacity;
    trical_static_report report;
    trical_status st = trical_static_detect(accel, NULL, n, &s->still, iv, capacity, &report);
    if (st != TRICAL_OK) return st;
    const size_t poses = report.intervals < capacity ? report.intervals : capacity;
    out->still_samples = report.still_samples;
    /* Each pose: both sensors' mean over its readings, calibrated (M (y - b); the field's scale is
     * the direction's business of neither). */
    for (size_t i = 0; i < poses; i++) {
        trical_real m[3] = {0, 0, 0};
        for (size_t k = iv[i].start; k < iv[i].start + iv[i].count; k++)
            for (int j = 0; j < 3; j++) m[j] += mag[3 * k + j];
        for (int j = 0; j < 3; j++) m[j] /= (trical_real)iv[i].count;
        trical_apply(accel_cal, 1, iv[i].mean, up + 3 * i);
        trical_apply(mag_cal, 1, m, field + 3 * i);
        weight[i] = (trical_real)iv[i].count;
    }
    trical_real A[ALIGN_TRI], F, mu;
    st = align_fit(up, field, weight, poses, s, out, A, &F, &mu);
    out->still_samples = report.still_samples;
    if (st != TRICAL_OK) return st;
    /* The noise floor of a pose of unit weight: the readings' g . R h about their pose's mean, pooled
     * (sum over the poses of their squared deviations, over sum (count - 1)), over the poses' mean
     * count (a pose's weight is its count over that mean: its variance is the readings' over its count). */
    trical_real ss = 0, counts = 0;
    size_t dof = 0;
    for (size_t i = 0; i < poses; i++) {
        trical_real sum = 0, sq = 0, first = 0;
        for (size_t k = iv[i].start; k < iv[i].start + iv[i].count; k++) {
            trical_real g[3], h[3], u[3];
            trical_apply(accel_cal, 1, accel + 3 * k, g);
            trical_apply(mag_cal, 1, mag + 3 * k, h);
            trical_mat3_vec(out->rotation, h, u);
            trical_real gu[3], uu[3];
            const trical_real d = unit(g, gu) && unit(u, uu) ? gu[0] * uu[0] + gu[1] * uu[1] + gu[2] * uu[2] : 0;
            if (k == iv[i].start) first = d; /* about the first: the sums keep their digits */
            sum += d - first;
            sq += (d - first) * (d - first);
        }
        const trical_real c = (trical_real)iv[i].count;
        ss += sq - sum * sum / c;
        dof += iv[i].count - 1;
        counts += c;
    }
    const trical_real floor = dof > 0 && ss > 0 ? ss / (trical_real)dof / (counts / (trical_real)poses) : 0;
    return set_errors(A, F, mu, floor, s, out);
}
