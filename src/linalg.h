/**
 * @file linalg.h
 * @brief Small linear algebra: 3x3 matrices, packed symmetric matrices and their Cholesky factors.
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_LINALG_H
#define TRICAL_LINALG_H

#include "config.h"

void trical_mat3_identity(trical_real a[3][3]);
void trical_mat3_mul(const trical_real a[3][3], const trical_real b[3][3], trical_real out[3][3]);
/** out = a x (out may alias x). With lanes (TRICAL_LANES > 1, a target with vector instructions) it
 *  is inlined into the passes over the readings that the compiler vectorises; a one-lane build (a
 *  microcontroller's, short of flash) calls one copy (linalg.c), not one per file (-Os keeps a copy
 *  in each). */
#if TRICAL_LANES > 1
#define trical_mat3_vec trical_mat3_vec_inline
#else
void trical_mat3_vec(const trical_real a[3][3], const trical_real x[3], trical_real out[3]);
#endif
static inline void trical_mat3_vec_inline(const trical_real a[3][3], const trical_real x[3], trical_real out[3]) {
    trical_real t0 = a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2];
    trical_real t1 = a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2];
    trical_real t2 = a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2];
    out[0] = t0;
    out[1] = t1;
    out[2] = t2;
}
/** a . b, and |a|. */
static inline trical_real trical_vec3_dot(const trical_real a[3], const trical_real b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline trical_real trical_vec3_norm(const trical_real a[3]) { return TRICAL_SQRT(trical_vec3_dot(a, a)); }
void trical_mat3_transpose(const trical_real a[3][3], trical_real out[3][3]);
trical_real trical_mat3_det(const trical_real a[3][3]);
/** Inverse; returns TRICAL_ERROR_SINGULAR when |det| is negligible against the entries. */
trical_status trical_mat3_inverse(const trical_real a[3][3], trical_real out[3][3]);
/** Eigen-decomposition of a symmetric matrix (cyclic Jacobi): a = V diag(w) V^T, w ascending, V columns. */
void trical_sym3_eigen(const trical_real a[3][3], trical_real w[3], trical_real V[3][3]);
/** Singular values of a, ascending. */
void trical_mat3_singular_values(const trical_real a[3][3], trical_real s[3]);
/** 1 when a is exactly symmetric and positive definite at working precision (its own polar factor). */
int trical_mat3_is_spd(const trical_real a[3][3]);
/** Symmetric positive definite polar factor P = sqrt(a^T a), so that a = R P. */
void trical_mat3_polar(const trical_real a[3][3], trical_real P[3][3]);
/** Upper-triangular R with positive diagonal, R = Q^T a (Householder-free Gram-Schmidt on a's columns). */
void trical_mat3_upper(const trical_real a[3][3], trical_real R[3][3]);
/** Symmetric square root of a symmetric positive definite matrix; TRICAL_ERROR_NOT_ELLIPSOID if not PD. */
trical_status trical_sym3_sqrt(const trical_real a[3][3], trical_real out[3][3]);

/* Symmetric matrices are stored as their upper triangle, row by row ("packed"): m (m + 1) / 2
 * reals, entry (i, j), i <= j, at trical_tri(m, i, j). Normal equations keep half the memory. */
#define TRICAL_CHOLESKY_MAX 12 /* the largest m the Cholesky functions take */
#if defined(__GNUC__)
__attribute__((always_inline)) /* an index: inlined even at -Os, where a call per entry costs more */
#endif
static inline int trical_tri(int m, int i, int j) { return i * m - i * (i - 1) / 2 + (j - i); }

/**
 * Cholesky factor A = R^T R of the m x m symmetric positive definite A (packed, m <= 12),
 * in place: A receives the upper-triangular R, inv[j] = 1 / R_jj. TRICAL_ERROR_SINGULAR when
 * A is not positive definite at working precision (a pivot below 16 eps of the largest diagonal).
 */
trical_status trical_cholesky_factor(trical_real *A, int m, trical_real inv[]);

/** x = (R^T R)^-1 b for the factor of trical_cholesky_factor(); x may alias b. */
void trical_cholesky_apply(const trical_real *R, const trical_real inv[], int m, const trical_real *b,
                           trical_real *x);

/** x = R^-1 y (back substitution) for the factor of trical_cholesky_factor(); x may alias y. */
void trical_cholesky_upper_solve(const trical_real *R, const trical_real inv[], int m, const trical_real *y,
                                 trical_real *x);

/** Factor and apply: solves A x = b (A packed, destroyed: it receives R). x may alias b. */
trical_status trical_cholesky_solve(trical_real *A, int m, const trical_real *b, trical_real *x);

/** Degrees per radian. */
#define TRICAL_DEG_PER_RAD ((trical_real)57.295779513082320876798)

/** atan2(y, x) in radians, in (-pi, pi], to rounding, from sqrt alone (no libm beyond it): 0 for (0, 0). */
trical_real trical_atan2(trical_real y, trical_real x);

/** cos x for x in [0, pi / 2] without libm (DESIGN.md: no libm beyond sqrt): |error| < 3e-15. */
trical_real trical_cos_small(trical_real x);

/** A unit vector u1 perpendicular to the unit vector n, and u2 = n x u1 (a right-handed u1, u2, n). */
void trical_plane_basis(const trical_real n[3], trical_real u1[3], trical_real u2[3]);

/** x^T A x of the packed symmetric m x m A. */
trical_real trical_tri_quadratic(const trical_real *A, int m, const trical_real *x);

/** 1 when every entry of the n-vector is finite. */
int trical_all_finite(const trical_real *x, size_t n);

#endif /* TRICAL_LINALG_H */
