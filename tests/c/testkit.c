/**
 * @file testkit.c
 * @brief Implementation of the shared test helpers (see testkit.h).
 */
#include "testkit.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#define TK_PI 3.14159265358979323846

int tk_checks = 0;
int tk_failures = 0;

/* ------------------------------------------------------------------ RNG */

void tk_rng_seed(tk_rng *r, uint64_t seed) {
    r->state = seed;
    r->has_spare = 0;
    r->spare = 0;
}

uint64_t tk_rng_u64(tk_rng *r) {
    uint64_t z = (r->state += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

double tk_uniform(tk_rng *r) {
    /* 53 random bits, offset by half an ulp: in (0, 1). */
    return ((double)(tk_rng_u64(r) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double tk_gauss(tk_rng *r) {
    if (r->has_spare) {
        r->has_spare = 0;
        return r->spare;
    }
    double u1 = tk_uniform(r), u2 = tk_uniform(r);
    double rad = sqrt(-2.0 * log(u1));
    r->spare = rad * sin(2.0 * TK_PI * u2);
    r->has_spare = 1;
    return rad * cos(2.0 * TK_PI * u2);
}

double tk_norm3(const double x[3]) { return sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]); }

void tk_unit(tk_rng *r, double n[3]) {
    double len;
    do {
        n[0] = tk_gauss(r);
        n[1] = tk_gauss(r);
        n[2] = tk_gauss(r);
        len = tk_norm3(n);
    } while (len < 1e-6);
    n[0] /= len;
    n[1] /= len;
    n[2] /= len;
}

void tk_unit_cap(tk_rng *r, const double axis[3], double half_angle, double n[3]) {
    if (half_angle >= TK_PI) {
        tk_unit(r, n);
        return;
    }
    /* Orthonormal basis (e1, e2, a) about the axis. */
    double a[3] = {axis[0], axis[1], axis[2]};
    double la = tk_norm3(a);
    a[0] /= la;
    a[1] /= la;
    a[2] /= la;
    double t[3] = {1, 0, 0};
    if (fabs(a[0]) > 0.9) t[0] = 0, t[1] = 1;
    double e1[3] = {a[1] * t[2] - a[2] * t[1], a[2] * t[0] - a[0] * t[2], a[0] * t[1] - a[1] * t[0]};
    double l1 = tk_norm3(e1);
    for (int i = 0; i < 3; i++) e1[i] /= l1;
    double e2[3] = {a[1] * e1[2] - a[2] * e1[1], a[2] * e1[0] - a[0] * e1[2], a[0] * e1[1] - a[1] * e1[0]};
    /* Uniform on the cap: cos(theta) uniform in [cos(half_angle), 1] (Archimedes). */
    double c = 1.0 - tk_uniform(r) * (1.0 - cos(half_angle));
    double s = sqrt(1.0 - c * c > 0 ? 1.0 - c * c : 0);
    double phi = 2.0 * TK_PI * tk_uniform(r);
    for (int i = 0; i < 3; i++) n[i] = c * a[i] + s * (cos(phi) * e1[i] + sin(phi) * e2[i]);
}

void tk_rotation(tk_rng *r, double R[3][3]) {
    double q[4], len;
    do {
        for (int i = 0; i < 4; i++) q[i] = tk_gauss(r);
        len = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    } while (len < 1e-6);
    double w = q[0] / len, x = q[1] / len, y = q[2] / len, z = q[3] / len;
    R[0][0] = 1 - 2 * (y * y + z * z);
    R[0][1] = 2 * (x * y - w * z);
    R[0][2] = 2 * (x * z + w * y);
    R[1][0] = 2 * (x * y + w * z);
    R[1][1] = 1 - 2 * (x * x + z * z);
    R[1][2] = 2 * (y * z - w * x);
    R[2][0] = 2 * (x * z - w * y);
    R[2][1] = 2 * (y * z + w * x);
    R[2][2] = 1 - 2 * (x * x + y * y);
}

/* ------------------------------------------------------- small algebra */

void tk_mat_mul(const double a[3][3], const double b[3][3], double out[3][3]) {
    double t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = t[i][j];
}

void tk_mat_vec(const double a[3][3], const double x[3], double out[3]) {
    double t[3];
    for (int i = 0; i < 3; i++) t[i] = a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2];
    for (int i = 0; i < 3; i++) out[i] = t[i];
}

void tk_mat_transpose(const double a[3][3], double out[3][3]) {
    double t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[i][j] = a[j][i];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = t[i][j];
}

void tk_mat_inverse(const double a[3][3], double out[3][3]) {
    double c[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            c[j][i] = a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]; /* adjugate = cofactor^T */
        }
    double det = a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = c[i][j] / det;
}

void tk_mat_polar(const double a[3][3], double P[3][3]) {
    /* Newton's iteration for the orthogonal polar factor, Q <- (Q + Q^-T) / 2 (Higham), then
     * P = Q^T a. Independent of the library's Jacobi-based polar factor; converges
     * quadratically for the well-conditioned matrices of the tests. */
    double Q[3][3], Qi[3][3], QiT[3][3], QT[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) Q[i][j] = a[i][j];
    for (int it = 0; it < 100; it++) {
        tk_mat_inverse(Q, Qi);
        tk_mat_transpose(Qi, QiT);
        double change = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double nq = 0.5 * (Q[i][j] + QiT[i][j]);
                change += fabs(nq - Q[i][j]);
                Q[i][j] = nq;
            }
        if (change < 1e-15) break;
    }
    tk_mat_transpose(Q, QT);
    tk_mat_mul(QT, a, P);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < i; j++) P[i][j] = P[j][i] = 0.5 * (P[i][j] + P[j][i]);
}

void tk_mat_upper(const double a[3][3], double U[3][3]) {
    /* Cholesky of G = a^T a = L L^T, U = L^T. */
    double G[3][3], L[3][3] = {{0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) G[i][j] = a[0][i] * a[0][j] + a[1][i] * a[1][j] + a[2][i] * a[2][j];
    for (int j = 0; j < 3; j++) {
        double d = G[j][j];
        for (int k = 0; k < j; k++) d -= L[j][k] * L[j][k];
        L[j][j] = sqrt(d);
        for (int i = j + 1; i < 3; i++) {
            double s = G[i][j];
            for (int k = 0; k < j; k++) s -= L[i][k] * L[j][k];
            L[i][j] = s / L[j][j];
        }
    }
    tk_mat_transpose(L, U);
}

double tk_mat_rel_err(const trical_real a[3][3], const double b[3][3]) {
    double num = 0, den = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double d = (double)a[i][j] - b[i][j];
            num += d * d;
            den += b[i][j] * b[i][j];
        }
    return sqrt(num / den);
}

double tk_vec_rel_err(const trical_real a[3], const double b[3]) {
    double d[3] = {(double)a[0] - b[0], (double)a[1] - b[1], (double)a[2] - b[2]};
    return tk_norm3(d) / tk_norm3(b);
}

/* ------------------------------------------------------ synthetic data */

const tk_coverage tk_full_sphere = {4.0 * TK_PI, {0, 0, 1}};

void tk_sensor_truth(const tk_sensor *s, trical_canonical canonical, double M[3][3], double b[3]) {
    double Ti[3][3];
    tk_mat_inverse(s->T, Ti);
    if (canonical == TRICAL_CANONICAL_UPPER_TRIANGULAR)
        tk_mat_upper(Ti, M);
    else
        tk_mat_polar(Ti, M);
    for (int i = 0; i < 3; i++) {
        b[i] = s->units * s->h[i];
        for (int j = 0; j < 3; j++) M[i][j] /= s->units;
    }
}

void tk_sensor_accel(tk_rng *r, double units, tk_sensor *s) {
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) s->T[i][j] = (i == j) ? 1.0 + 0.03 * tk_gauss(r) : 0.02 * tk_gauss(r);
        s->h[i] = 0.03 * tk_gauss(r);
    }
    s->units = units;
}

void tk_sensor_mag(tk_rng *r, double units, double hard_iron, tk_sensor *s) {
    double R1[3][3], R2[3][3], D[3][3] = {{0.7, 0, 0}, {0, 1.0, 0}, {0, 0, 1.4}}, t[3][3], dir[3];
    tk_rotation(r, R1);
    tk_rotation(r, R2);
    tk_mat_mul(R1, D, t);
    tk_mat_mul(t, R2, s->T);
    tk_unit(r, dir);
    for (int i = 0; i < 3; i++) s->h[i] = hard_iron * dir[i];
    s->units = units;
}

void tk_readings(tk_rng *r, const tk_sensor *s, const tk_coverage *cov, double sigma, size_t n,
                 const double rot[3][3], trical_real *out, double *dirs) {
    for (size_t k = 0; k < n; k++) {
        double d[3], f[3], y[3];
        tk_unit_cap(r, cov->axis, cov->half_angle, d);
        if (dirs)
            for (int i = 0; i < 3; i++) dirs[3 * k + i] = d[i];
        if (rot) tk_mat_vec(rot, d, d);
        for (int i = 0; i < 3; i++) f[i] = d[i] + (sigma > 0 ? sigma * tk_gauss(r) : 0);
        tk_mat_vec(s->T, f, y);
        for (int i = 0; i < 3; i++) out[3 * k + i] = (trical_real)(s->units * (y[i] + s->h[i]));
    }
}

double tk_fresh_rms(tk_rng *r, const trical_result *cal, const tk_sensor *s, double sigma, size_t n) {
    double sum = 0;
    for (size_t k = 0; k < n; k++) {
        trical_real y[3], out[3];
        tk_readings(r, s, &tk_full_sphere, sigma, 1, NULL, y, NULL);
        trical_apply(cal, 1, y, out);
        double m[3] = {(double)out[0], (double)out[1], (double)out[2]};
        double e = tk_norm3(m) - 1.0;
        sum += e * e;
    }
    return sqrt(sum / (double)n);
}

/* ------------------------------------------------------------ checks */

void tk_fail(const char *file, int line, const char *fmt, ...) {
    va_list ap;
    tk_failures++;
    fprintf(stderr, "%s:%d: FAIL: ", file, line);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

int tk_finish(const char *name) {
    printf("%s (%s): %d checks, %d failed: %s\n", name, TK_DOUBLE_BUILD ? "double" : "float", tk_checks,
           tk_failures, tk_failures ? "FAIL" : "ok");
    return tk_failures ? 1 : 0;
}
