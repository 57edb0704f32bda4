/**
 * @file linalg.c
 * @brief The small dense linear algebra the solvers need: 3x3 products,
 *        inverse, symmetric eigen-decomposition, polar and triangular factors,
 *        and a Cholesky solve for the normal equations (m <= 12).
 */
#include "config.h"
#include "linalg.h"
#include "normal.h"

#include <string.h>

#if TRICAL_LANES == 1
void trical_mat3_vec(const trical_real a[3][3], const trical_real x[3], trical_real out[3]) {
    trical_mat3_vec_inline(a, x, out);
}
#endif

#if defined(TRICAL_USE_FLOAT) && TRICAL_SOFT_SQRT
/* sqrt(x) rounded to nearest, as IEEE 754 requires of sqrtf, from integer operations only: the
 * square root of the significand digit by digit (one bit a step, 25 of them: 24 and the rounding
 * bit), then round half up on that bit, or up when the remainder is not zero (a square root is
 * never exactly half way). NaN for x < 0 (no errno), x for 0, +inf and NaN. */
float trical_sqrtf(float x) {
    uint32_t ix;
    memcpy(&ix, &x, sizeof ix);
    if ((ix & 0x7f800000u) == 0x7f800000u) return x * x + x; /* inf: inf; NaN: NaN; -inf: NaN */
    if ((ix & 0x7fffffffu) == 0) return x;                  /* +-0 */
    if (ix & 0x80000000u) return (x - x) / (x - x);         /* negative: NaN */
    int32_t e = (int32_t)(ix >> 23);
    uint32_t m = ix & 0x007fffffu;
    if (e == 0) { /* subnormal: normalise */
        while (!(m & 0x00800000u)) {
            m <<= 1;
            e--;
        }
        e++;
        m &= 0x007fffffu;
    }
    e -= 127;
    m |= 0x00800000u; /* x = m 2^(e - 23), m in [2^23, 2^24) */
    if (e & 1) m <<= 1; /* an even exponent: x = m 2^(e - 1 - 23) */
    e = (e - (e & 1)) / 2;
    m <<= 1;
    uint32_t q = 0, s = 0, bit = 0x01000000u; /* 2^24: the root's 25 bits, the last one for rounding */
    while (bit) {
        const uint32_t t = s + bit;
        if (t <= m) {
            s = t + bit;
            m -= t;
            q += bit;
        }
        m <<= 1;
        bit >>= 1;
    }
    if (m != 0) q += q & 1u; /* a nonzero remainder beyond the rounding bit: round up on it */
    const uint32_t out = (q >> 1) + 0x3f000000u + ((uint32_t)e << 23);
    float r;
    memcpy(&r, &out, sizeof r);
    return r;
}
#endif

void trical_mat3_identity(trical_real a[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[i][j] = (trical_real)(i == j);
}

void trical_mat3_mul(const trical_real a[3][3], const trical_real b[3][3], trical_real out[3][3]) {
    trical_real t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = t[i][j];
}

void trical_mat3_transpose(const trical_real a[3][3], trical_real out[3][3]) {
    trical_real t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[i][j] = a[j][i];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = t[i][j];
}

trical_real trical_mat3_det(const trical_real a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

trical_status trical_mat3_inverse(const trical_real a[3][3], trical_real out[3][3]) {
    trical_real c[3][3];
    c[0][0] = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    c[0][1] = a[0][2] * a[2][1] - a[0][1] * a[2][2];
    c[0][2] = a[0][1] * a[1][2] - a[0][2] * a[1][1];
    c[1][0] = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    c[1][1] = a[0][0] * a[2][2] - a[0][2] * a[2][0];
    c[1][2] = a[0][2] * a[1][0] - a[0][0] * a[1][2];
    c[2][0] = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    c[2][1] = a[0][1] * a[2][0] - a[0][0] * a[2][1];
    c[2][2] = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    trical_real det = a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0];
    trical_real norm = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) norm = TRICAL_FABS(a[i][j]) > norm ? TRICAL_FABS(a[i][j]) : norm;
    /* |det| against the scale of the entries cubed: a relative singularity test. */
    if (!(TRICAL_FABS(det) > 64 * TRICAL_EPS * norm * norm * norm)) return TRICAL_ERROR_SINGULAR;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = c[i][j] / det;
    return TRICAL_OK;
}

/* |a_pq / d| below which a rotation's first-order form is exact to rounding: its relative
 * errors, (a_pq / d)^2 in t and 3 t^4 / 8 in c, stay under eps / 2. */
#define JACOBI_SMALL (TRICAL_SQRT(TRICAL_EPS / 2))

void trical_sym3_eigen(const trical_real a_in[3][3], trical_real w[3], trical_real V[3][3]) {
    trical_real a[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[i][j] = (trical_real)0.5 * (a_in[i][j] + a_in[j][i]);
    trical_mat3_identity(V);
    for (int sweep = 0; sweep < 50; sweep++) {
        trical_real off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        trical_real diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (off <= TRICAL_EPS * TRICAL_EPS * diag || off == 0) break;
        for (int p = 0; p < 2; p++) {
            for (int q = p + 1; q < 3; q++) {
                /* Rotation that zeroes a[p][q] (Golub & Van Loan, sym. Schur 2x2): t = tan(phi) is
                 * the smaller root of t^2 + 2 theta t - 1 = 0, theta = d / (2 a_pq), d = a_qq - a_pp,
                 * i.e. t = sgn(d) 2 a_pq / (|d| + r) with r = (d^2 + 4 a_pq^2)^(1/2); then
                 * c = (1 + t^2)^(-1/2) = u / w and s = t c = sgn(d) 2 a_pq / w with u = |d| + r,
                 * w = (u^2 + 4 a_pq^2)^(1/2): two square roots and one division in the chain of
                 * dependent operations (theta's form takes three divisions). Entries below
                 * 1e150 (double) or 1e18 (float) in magnitude: the squares do not overflow. An
                 * a_pq whose square underflows is left (it is zero against any diagonal). */
                const trical_real apq = a[p][q], d = a[q][q] - a[p][p], apq2 = 4 * apq * apq;
                if (apq2 == 0) continue;
                trical_real c, s;
                if (TRICAL_FABS(apq) <= JACOBI_SMALL * TRICAL_FABS(d)) {
                    /* Nearly diagonal (the last sweep): t = (a_pq / d) (1 - O((a_pq / d)^2)) and
                     * c = 1 - t^2 / 2 + O(t^4), both exact to rounding for |a_pq / d| below
                     * JACOBI_SMALL: one division, no square root. */
                    const trical_real t = apq / d;
                    c = 1 - t * t / 2;
                    s = t * c;
                } else {
                    const trical_real u = TRICAL_FABS(d) + TRICAL_SQRT(d * d + apq2);
                    const trical_real iw = 1 / TRICAL_SQRT(u * u + apq2);
                    c = u * iw;
                    s = (d >= 0 ? 2 : -2) * apq * iw;
                }
                for (int k = 0; k < 3; k++) {
                    trical_real akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    trical_real apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    trical_real vkp = V[k][p], vkq = V[k][q];
                    V[k][p] = c * vkp - s * vkq;
                    V[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    for (int i = 0; i < 3; i++) w[i] = a[i][i];
    /* Sort ascending, moving eigenvector columns along. */
    for (int i = 0; i < 2; i++) {
        int m = i;
        for (int j = i + 1; j < 3; j++)
            if (w[j] < w[m]) m = j;
        if (m != i) {
            trical_real t = w[i];
            w[i] = w[m];
            w[m] = t;
            for (int k = 0; k < 3; k++) {
                t = V[k][i];
                V[k][i] = V[k][m];
                V[k][m] = t;
            }
        }
    }
}

/* a^T a. */
static void gram(const trical_real a[3][3], trical_real g[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) g[i][j] = a[0][i] * a[0][j] + a[1][i] * a[1][j] + a[2][i] * a[2][j];
}

void trical_mat3_singular_values(const trical_real a[3][3], trical_real s[3]) {
    trical_real g[3][3], V[3][3];
    gram(a, g);
    trical_sym3_eigen(g, s, V);
    for (int i = 0; i < 3; i++) s[i] = s[i] > 0 ? TRICAL_SQRT(s[i]) : 0;
}

/* V diag(f) V^T, exactly symmetric: one triangle computed, mirrored. */
static void sym_from_eigen(const trical_real V[3][3], const trical_real f[3], trical_real out[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++)
            out[i][j] = out[j][i] = V[i][0] * f[0] * V[j][0] + V[i][1] * f[1] * V[j][1] + V[i][2] * f[2] * V[j][2];
}

trical_status trical_sym3_sqrt(const trical_real a[3][3], trical_real out[3][3]) {
    trical_real w[3], V[3][3];
    trical_sym3_eigen(a, w, V);
    /* Positive definite, and not so elongated that the smallest axis is lost in rounding. */
    if (!(w[0] > 16 * TRICAL_EPS * w[2])) return TRICAL_ERROR_NOT_ELLIPSOID;
    for (int i = 0; i < 3; i++) w[i] = TRICAL_SQRT(w[i]);
    sym_from_eigen(V, w, out);
    return TRICAL_OK;
}

int trical_mat3_is_spd(const trical_real a[3][3]) {
    if (!(a[0][1] == a[1][0] && a[0][2] == a[2][0] && a[1][2] == a[2][1])) return 0;
    trical_real A[6] = {a[0][0], a[0][1], a[0][2], a[1][1], a[1][2], a[2][2]}, inv[3]; /* packed */
    return trical_cholesky_factor(A, 3, inv) == TRICAL_OK;
}

void trical_mat3_polar(const trical_real a[3][3], trical_real P[3][3]) {
    /* P = (a^T a)^(1/2), computed through a's Gram matrix; a is well conditioned here (a calibration). */
    trical_real g[3][3], w[3], V[3][3];
    gram(a, g);
    trical_sym3_eigen(g, w, V);
    for (int i = 0; i < 3; i++) w[i] = w[i] > 0 ? TRICAL_SQRT(w[i]) : 0;
    sym_from_eigen(V, w, P);
}

void trical_mat3_upper(const trical_real a_in[3][3], trical_real R[3][3]) {
    /* Modified Gram-Schmidt on the columns of a: a = Q R, R = Q^T a. R may alias a_in. */
    trical_real a[3][3], q[3][3]; /* q[j] = column j of Q */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[i][j] = a_in[i][j];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) R[i][j] = 0;
    for (int j = 0; j < 3; j++) {
        trical_real col[3] = {a[0][j], a[1][j], a[2][j]};
        for (int i = 0; i < j; i++) {
            trical_real d = q[i][0] * col[0] + q[i][1] * col[1] + q[i][2] * col[2];
            R[i][j] = d;
            for (int k = 0; k < 3; k++) col[k] -= d * q[i][k];
        }
        /* Re-orthogonalise once ("twice is enough") for accuracy in float. */
        for (int i = 0; i < j; i++) {
            trical_real d = q[i][0] * col[0] + q[i][1] * col[1] + q[i][2] * col[2];
            R[i][j] += d;
            for (int k = 0; k < 3; k++) col[k] -= d * q[i][k];
        }
        trical_real norm = TRICAL_SQRT(col[0] * col[0] + col[1] * col[1] + col[2] * col[2]);
        R[j][j] = norm;
        for (int k = 0; k < 3; k++) q[j][k] = norm > 0 ? col[k] / norm : 0;
    }
}

trical_status trical_cholesky_factor(trical_real *A, int m, trical_real inv[]) {
    trical_real maxdiag = 0;
    for (int i = 0; i < m; i++) maxdiag = A[trical_tri(m, i, i)] > maxdiag ? A[trical_tri(m, i, i)] : maxdiag;
    if (!(maxdiag > 0)) return TRICAL_ERROR_SINGULAR;
    /* Row by row of the packed triangle, each row contiguous: row j becomes R's row j (its pivot's
     * root, the rest divided by it), then every row below loses its product with row j. Every
     * entry receives the same subtractions in the same order as in the dot-product form
     * R_ji = (A_ji - sum_k R_kj R_ki) / R_jj, so the same bits, with no strided access. */
    trical_real *row = A;
    for (int j = 0; j < m; j++) {
        const int len = m - j; /* entries (j, j) .. (j, m - 1) */
        trical_real d = row[0];
        if (!(d > 16 * TRICAL_EPS * maxdiag)) return TRICAL_ERROR_SINGULAR;
        d = TRICAL_SQRT(d);
        row[0] = d;
        const trical_real inv_d = 1 / d; /* one division per row: the factorisation is latency-bound */
        inv[j] = inv_d;
        for (int i = 1; i < len; i++) row[i] *= inv_d;
        trical_real *below = row + len; /* row j + k, entries (j + k, j + k) .. */
        for (int k = 1; k < len; below += len - k, k++) {
            const trical_real r = row[k];
            for (int i = k; i < len; i++) below[i - k] -= r * row[i];
        }
        row += len;
    }
    return TRICAL_OK;
}

void trical_cholesky_upper_solve(const trical_real *R, const trical_real inv[], int m, const trical_real *y,
                                 trical_real *x) {
    for (int i = m - 1; i >= 0; i--) {
        trical_real s = y[i];
        for (int k = i + 1; k < m; k++) s -= R[trical_tri(m, i, k)] * x[k];
        x[i] = s * inv[i];
    }
}

void trical_cholesky_apply(const trical_real *R, const trical_real inv[], int m, const trical_real *b,
                           trical_real *x) {
    /* R^T y = b, y into x, R's rows in turn (contiguous): x[k] is final once the rows above have
     * been subtracted, then leaves its share in the entries after it (the same operations, in the
     * same order, as y_i = (b_i - sum_k R_ki y_k) / R_ii). x may alias b. */
    if (x != b)
        for (int i = 0; i < m; i++) x[i] = b[i];
    const trical_real *row = R;
    for (int k = 0; k < m; row += m - k, k++) {
        x[k] *= inv[k];
        for (int i = k + 1; i < m; i++) x[i] -= row[i - k] * x[k];
    }
    trical_cholesky_upper_solve(R, inv, m, x, x); /* R x = y */
}

trical_status trical_cholesky_solve(trical_real *A, int m, const trical_real *b, trical_real *x) {
    trical_real inv[TRICAL_CHOLESKY_MAX]; /* 1 / R_jj, for the two triangular solves */
    const trical_status st = trical_cholesky_factor(A, m, inv);
    if (st != TRICAL_OK) return st;
    trical_cholesky_apply(A, inv, m, b, x);
    return TRICAL_OK;
}

trical_real trical_tri_quadratic(const trical_real *A, int m, const trical_real *x) {
    trical_real sum = 0;
    for (int i = 0; i < m; i++) {
        trical_real row = 0; /* the off-diagonal entries of row i count twice */
        for (int j = i + 1; j < m; j++) row += A[trical_tri(m, i, j)] * x[j];
        sum += x[i] * (A[trical_tri(m, i, i)] * x[i] + 2 * row);
    }
    return sum;
}

int trical_all_finite(const trical_real *x, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

void trical_normal_sum(const trical_normal *ne, trical_real A[TRICAL_NORMAL_TRI], trical_real b[TRICAL_NORMAL_P]) {
    for (int i = 0; i < TRICAL_NORMAL_P; i++) b[i] = trical_lanes_sum(ne->dr[i]);
    for (int t = 0; t < TRICAL_NORMAL_TRI; t++) A[t] = trical_lanes_sum(ne->dd[t]);
}

/* atan(z) for |z| <= 1: two half-angle steps, atan z = 2 atan(z / (1 + sqrt(1 + z^2))), take |z| to
 * at most tan(pi / 16) = 0.199, where the series z - z^3 / 3 + z^5 / 5 - ... to z^23 errs by less
 * than 0.199^25 / 25 (1e-19): double's rounding. */
static trical_real atan_unit(trical_real z) {
    for (int i = 0; i < 2; i++) z = z / (1 + TRICAL_SQRT(1 + z * z));
    const trical_real z2 = z * z;
    trical_real sum = 0;
    for (int k = 11; k >= 0; k--) sum = (k % 2 ? -1 : 1) / (trical_real)(2 * k + 1) + z2 * sum;
    return 4 * z * sum;
}

trical_real trical_atan2(trical_real y, trical_real x) {
    const trical_real pi = (trical_real)3.14159265358979323846;
    /* tan(t / 2) = y / (r + x) = (r - x) / y, t = atan2(y, x), r = |(x, y)|: the first for x > 0, where
     * it is at most 1 in size, and t = sign(y) pi - 2 atan(y / (r - x)) otherwise. */
    if (y == 0) return x < 0 ? pi : 0;
    const trical_real ax = TRICAL_FABS(x), ay = TRICAL_FABS(y), big = ax > ay ? ax : ay;
    const trical_real u = x / big, v = y / big, r = TRICAL_SQRT(u * u + v * v); /* scaled: no overflow */
    if (u > 0) return 2 * atan_unit(v / (r + u));
    return (v > 0 ? pi : -pi) - 2 * atan_unit(v / (r - u));
}

/* cos x for x in [0, pi / 2] without libm (DESIGN.md: no libm beyond sqrt): the Taylor series to
 * x^18, |error| < (pi / 2)^20 / 20! = 3e-15. */
trical_real trical_cos_small(trical_real x) {
    const trical_real x2 = x * x;
    trical_real sum = 1, term = 1;
    for (int k = 1; k <= 9; k++) {
        term *= -x2 / (trical_real)((2 * k - 1) * (2 * k));
        sum += term;
    }
    return sum;
}

/* A unit vector u1 perpendicular to the unit vector n, and u2 = n x u1. */
void trical_plane_basis(const trical_real n[3], trical_real u1[3], trical_real u2[3]) {
    int k = 0; /* the axis least along n */
    for (int i = 1; i < 3; i++)
        if (TRICAL_FABS(n[i]) < TRICAL_FABS(n[k])) k = i;
    trical_real a[3] = {0, 0, 0};
    a[k] = 1;
    const trical_real d = n[k];
    for (int i = 0; i < 3; i++) u1[i] = a[i] - d * n[i];
    const trical_real inv = 1 / TRICAL_SQRT(u1[0] * u1[0] + u1[1] * u1[1] + u1[2] * u1[2]);
    for (int i = 0; i < 3; i++) u1[i] *= inv;
    u2[0] = n[1] * u1[2] - n[2] * u1[1];
    u2[1] = n[2] * u1[0] - n[0] * u1[2];
    u2[2] = n[0] * u1[1] - n[1] * u1[0];
}
