/*
 * The alignment (src/align.c): the rotation between the calibrated magnetometer's and the
 * accelerometer's frames and the dip, against a synthetic truth; its standard errors against the
 * spread of the estimates over seeds; trical_atan2 against libm's; the refusals.
 */
#include "config.h"
#include "linalg.h"
#include "testkit.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define POSES 24
#define PI 3.14159265358979323846
#define SEEDS 200

/* A rotation of `deg` degrees about a random axis. */
static void small_rotation(tk_rng *rng, double deg, double R[3][3]) {
    double a[3];
    tk_unit(rng, a);
    const double t = deg * PI / 180, c = cos(t), s = sin(t), v = 1 - c;
    const double x = a[0], y = a[1], z = a[2];
    const double Q[3][3] = {{c + x * x * v, x * y * v - z * s, x * z * v + y * s},
                            {y * x * v + z * s, c + y * y * v, y * z * v - x * s},
                            {z * x * v - y * s, z * y * v + x * s, c + z * z * v}};
    memcpy(R, Q, sizeof Q);
}

/* Poses: up directions at random, the field at dip `dip` in the world (north, up), seen by the
 * accelerometer as g = up and by the magnetometer as h = R^T f (its own frame), with noise sigma
 * on each unit vector's components. */
static void poses(tk_rng *rng, const double R[3][3], double dip_deg, double sigma, trical_real *up, trical_real *field) {
    const double dip = dip_deg * PI / 180;
    for (int k = 0; k < POSES; k++) {
        double W[3][3]; /* the device's attitude: world = W device */
        tk_rotation(rng, W);
        const double up_w[3] = {0, 0, 1}, f_w[3] = {cos(dip), 0, -sin(dip)};
        double g[3], f[3], h[3], Rt[3][3];
        double Wt[3][3];
        tk_mat_transpose(W, Wt);
        tk_mat_vec(Wt, up_w, g); /* in the accelerometer's frame */
        tk_mat_vec(Wt, f_w, f);
        tk_mat_transpose(R, Rt);
        tk_mat_vec(Rt, f, h); /* h_accel = R h_mag */
        for (int i = 0; i < 3; i++) {
            up[3 * k + i] = (trical_real)(g[i] + sigma * tk_gauss(rng));
            field[3 * k + i] = (trical_real)(h[i] + sigma * tk_gauss(rng));
        }
    }
}

/* The small rotation taking a to b: vee(b a^T - a b^T) / 2 to first order (radians). */
static void rotation_error(const trical_real a[3][3], const double b[3][3], double e[3]) {
    double D[3][3]; /* b a^T */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            D[i][j] = 0;
            for (int k = 0; k < 3; k++) D[i][j] += b[i][k] * (double)a[j][k];
        }
    e[0] = (D[2][1] - D[1][2]) / 2;
    e[1] = (D[0][2] - D[2][0]) / 2;
    e[2] = (D[1][0] - D[0][1]) / 2;
}

int main(void) {
    const trical_align_settings s = trical_align_settings_default(50);
    trical_real up[3 * POSES], field[3 * POSES];
    tk_rng rng;

    /* trical_atan2 against libm's atan2, every quadrant and the axes. */
    double worst = 0;
    tk_rng_seed(&rng, 1);
    for (int i = 0; i < 20000; i++) {
        const double y = tk_gauss(&rng) * pow(10, 4 * tk_uniform(&rng) - 2), x = tk_gauss(&rng);
        const double e = fabs((double)trical_atan2((trical_real)y, (trical_real)x) - atan2((double)(trical_real)y, (double)(trical_real)x));
        worst = e > worst ? e : worst;
    }
    TK_CHECK_MSG(worst < 8 * TRICAL_EPS, "trical_atan2 errs by %.3g rad", worst);
    TK_CHECK(trical_atan2(0, -1) == (trical_real)3.14159265358979323846 && trical_atan2(0, 1) == 0 && trical_atan2(0, 0) == 0);

    /* Noise-free: R and the dip to rounding, whatever the mounting (a quarter turn too). */
    for (int trial = 0; trial < 2; trial++) {
        double R[3][3];
        tk_rng_seed(&rng, 10 + (uint64_t)trial);
        small_rotation(&rng, trial == 0 ? 3.0 : 90.0, R);
        poses(&rng, R, 64, 0, up, field);
        trical_alignment a;
        TK_CHECK_INT(trical_align_poses(up, field, NULL, POSES, &s, &a), TRICAL_OK);
        double e[3];
        rotation_error(a.rotation, R, e);
        const double err = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) * 180 / PI;
        TK_CHECK_MSG(err < 1e4 * TRICAL_EPS, "noise-free rotation off by %.3g degrees", err);
        TK_CHECK_MSG(fabs((double)a.dip_deg - 64) < 1e4 * TRICAL_EPS, "noise-free dip %.9g", (double)a.dip_deg);
        TK_CHECK_MSG(fabs((double)a.angle_deg - (trial == 0 ? 3.0 : 90.0)) < 1e4 * TRICAL_EPS, "angle %.9g", (double)a.angle_deg);
        TK_CHECK(a.determined);
    }

    /* Noisy: the errors against the standard errors over seeds (z, each axis and the dip): their
     * RMS is 1 for honest errors; with 3 x 200 and 200 values it is within 0.85 .. 1.15 (the RMS of
     * 600 squared normals errs by about 1 / sqrt(2 x 600) = 3 %; the residual variance from 20
     * degrees of freedom adds about 16 % / sqrt(2) spread per set, which averages out). */
    double z2_rot = 0, z2_dip = 0;
    int within2 = 0;
    for (int seed = 0; seed < SEEDS; seed++) {
        double R[3][3];
        tk_rng_seed(&rng, 1000 + (uint64_t)seed);
        small_rotation(&rng, 0.5 + 4.5 * tk_uniform(&rng), R);
        const double dip = 20 + 60 * tk_uniform(&rng);
        poses(&rng, R, dip, 0.005, up, field);
        trical_alignment a;
        TK_CHECK_INT(trical_align_poses(up, field, NULL, POSES, &s, &a), TRICAL_OK);
        double e[3];
        rotation_error(a.rotation, R, e);
        double z2 = 0;
        for (int i = 0; i < 3; i++) {
            const double z = e[i] * 180 / PI / (double)a.rotation_se_deg[i];
            z2 += z * z;
        }
        z2_rot += z2;
        within2 += z2 <= 8.0249; /* chi^2 with 3 degrees of freedom at 0.954: "within 2 standard errors" */
        const double zd = ((double)a.dip_deg - dip) / (double)a.dip_se_deg;
        z2_dip += zd * zd;
    }
    const double rms_rot = sqrt(z2_rot / (3.0 * SEEDS)), rms_dip = sqrt(z2_dip / SEEDS);
    printf("test_align: %d seeds, z RMS rotation %.3f, dip %.3f; rotation within 2 standard errors in %d\n", SEEDS,
           rms_rot, rms_dip, within2);
    TK_CHECK_MSG(rms_rot > 0.85 && rms_rot < 1.15, "rotation z RMS %.3f", rms_rot);
    TK_CHECK_MSG(rms_dip > 0.8 && rms_dip < 1.2, "dip z RMS %.3f", rms_dip);
    TK_CHECK_MSG(within2 >= SEEDS * 90 / 100, "within 2 standard errors in %d of %d", within2, SEEDS);

    /* The field along gravity's line (dip 89.5 degrees): a rotation about it changes nothing the poses
     * show, and the linearised standard errors mean nothing: not determined (parallel). */
    {
        double R[3][3];
        tk_rng_seed(&rng, 77);
        small_rotation(&rng, 2.0, R);
        poses(&rng, R, 89.5, 0.002, up, field);
        trical_alignment a;
        TK_CHECK_INT(trical_align_poses(up, field, NULL, POSES, &s, &a), TRICAL_OK);
        TK_CHECK_INT(a.cause, TRICAL_ALIGN_PARALLEL);
        TK_CHECK(!a.determined);
        TK_CHECK(strcmp(trical_align_cause_name(a.cause), "parallel") == 0 && trical_align_cause_name((trical_align_cause)9) == NULL);
    }

    /* trical_align() on a raw log: 12 poses held 60 readings each, joined by 20 readings of motion,
     * the calibrations the identity; the workspace's contract (the size asked for, one byte less,
     * misaligned, none), and the rotation found through the still detection. */
    {
        enum { HOLD = 60, MOVE = 20, NP = 12, N = NP * (HOLD + MOVE) };
        static trical_real accel[3 * N], mag[3 * N], pup[3 * NP], pfield[3 * NP];
        static double work_mem[N * 8]; /* aligned for size_t and trical_real */
        double R[3][3];
        tk_rng_seed(&rng, 99);
        small_rotation(&rng, 3.0, R);
        for (int k = 0; k < NP; k++) {
            trical_real *pu = pup + 3 * k, *pf = pfield + 3 * k;
            poses(&rng, R, 60, 0, up, field); /* one fresh attitude: the first of the set */
            memcpy(pu, up, 3 * sizeof *pu);
            memcpy(pf, field, 3 * sizeof *pf);
            for (int j = 0; j < HOLD + MOVE; j++) {
                const int at = k * (HOLD + MOVE) + j;
                const double shake = j < HOLD ? 0 : 0.3;
                for (int i = 0; i < 3; i++) {
                    accel[3 * at + i] = (trical_real)((double)pu[i] + 0.002 * tk_gauss(&rng) + shake * tk_gauss(&rng));
                    mag[3 * at + i] = (trical_real)((double)pf[i] + 0.002 * tk_gauss(&rng));
                }
            }
        }
        trical_result identity;
        memset(&identity, 0, sizeof identity);
        trical_mat3_identity(identity.matrix);
        trical_align_settings ls = trical_align_settings_default(20);
        ls.still.min_samples = 40;
        const size_t need = trical_align_workspace_size(N, &ls);
        TK_CHECK(need > 0 && need <= sizeof work_mem);
        trical_alignment a;
        TK_CHECK_INT(trical_align(accel, mag, N, &identity, &identity, &ls, work_mem, need - 1, &a), TRICAL_ERROR_WORKSPACE_TOO_SMALL);
        TK_CHECK_INT(trical_align(accel, mag, N, &identity, &identity, &ls, (char *)work_mem + 4, need, &a),
                     TRICAL_ERROR_WORKSPACE_MISALIGNED);
        TK_CHECK_INT(trical_align(accel, mag, N, &identity, &identity, &ls, NULL, need, &a), TRICAL_ERROR_NULL_ARGUMENT);
        TK_CHECK_INT(trical_align(accel, mag, 0, &identity, &identity, &ls, work_mem, sizeof work_mem, &a),
                     TRICAL_ERROR_TOO_FEW_SAMPLES);
        TK_CHECK_INT(trical_align(accel, mag, N, &identity, &identity, &ls, work_mem, need, &a), TRICAL_OK);
        TK_CHECK_MSG(a.poses == NP, "%zu poses of %d", a.poses, (int)NP);
        double e[3];
        rotation_error(a.rotation, R, e);
        for (int i = 0; i < 3; i++)
            TK_CHECK_MSG(fabs(e[i]) * 180 / PI < 4 * (double)a.rotation_se_deg[i] + 1e-3, "axis %d off by %.4f degrees (se %.4f)", i,
                         fabs(e[i]) * 180 / PI, (double)a.rotation_se_deg[i]);
        TK_CHECK(a.determined && a.still_samples >= (size_t)(NP * 40));
        /* the same from the poses' own means: the detection found them */
        trical_alignment b;
        TK_CHECK_INT(trical_align_poses(pup, pfield, NULL, NP, &s, &b), TRICAL_OK);
        TK_CHECK(fabs((double)a.angle_deg - (double)b.angle_deg) < 0.05);
        /* a calibration that takes every pose to zero: no direction */
        trical_result zero;
        memset(&zero, 0, sizeof zero);
        TK_CHECK_INT(trical_align(accel, mag, N, &identity, &zero, &ls, work_mem, need, &a), TRICAL_ERROR_NUMERICAL);
    }

    /* Refusals: fewer than 5 poses; every pose up the same way (the rotation about it is free). */
    trical_alignment a;
    TK_CHECK_INT(trical_align_poses(up, field, NULL, 4, &s, &a), TRICAL_ERROR_TOO_FEW_SAMPLES);
    for (int k = 0; k < POSES; k++) {
        up[3 * k] = 0;
        up[3 * k + 1] = 0;
        up[3 * k + 2] = 1;
    }
    const trical_status st = trical_align_poses(up, field, NULL, POSES, &s, &a);
    TK_CHECK_MSG(st == TRICAL_ERROR_SINGULAR || (st == TRICAL_OK && !a.determined), "one up direction: status %d, determined %d",
                 (int)st, a.determined);
    trical_align_settings bad = s;
    bad.min_poses = 4;
    TK_CHECK_INT(trical_align_poses(up, field, NULL, POSES, &bad, &a), TRICAL_ERROR_INVALID_SETTINGS);
    TK_CHECK_INT(trical_align_poses(NULL, field, NULL, POSES, &s, &a), TRICAL_ERROR_NULL_ARGUMENT);
    return tk_finish("test_align");
}
