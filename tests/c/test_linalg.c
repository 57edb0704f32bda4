/**
 * @file test_linalg.c
 * @brief The small linear algebra of the core (linalg.c) against known answers:
 *        products, determinant, inverse, symmetric eigen-decomposition, singular
 *        values, polar and upper-triangular factors, symmetric square root,
 *        Cholesky solve, the (H, v) <-> (T, h) map and the finiteness check.
 *
 * Tolerances: integer matrices whose every intermediate is an exactly representable
 * integer (or a power-of-two fraction) are checked exactly. Otherwise the bounds are the
 * standard ones of each algorithm, with c = 16..64 as a safety factor on the unit roundoff:
 * cyclic Jacobi is backward stable, |w_i - lambda_i| <= c eps |A|; anything computed
 * through the Gram matrix a^T a (singular values, polar factor) has its error amplified by
 * the squared condition number, c eps kappa^2.
 */
#include "testkit.h"
#include "config.h"
#include "linalg.h"
#include "descent.h"

#include <math.h>
#include <string.h>

#define EPS ((double)TRICAL_EPS)

static void to_real(const double a[3][3], trical_real out[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = (trical_real)a[i][j];
}

/* Frobenius |a - b| for two trical_real matrices. */
static double diff_rr(const trical_real a[3][3], const trical_real b[3][3]) {
    double s = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) s += ((double)a[i][j] - (double)b[i][j]) * ((double)a[i][j] - (double)b[i][j]);
    return sqrt(s);
}

/* Q diag(d) Q^T in double. */
static void sym_from(const double Q[3][3], const double d[3], double out[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[i][j] = Q[i][0] * d[0] * Q[j][0] + Q[i][1] * d[1] * Q[j][1] + Q[i][2] * d[2] * Q[j][2];
}

static void test_products(void) {
    const trical_real a[3][3] = {{1, 2, 3}, {4, 5, 6}, {7, 8, 10}}, b[3][3] = {{2, 0, 1}, {1, 3, 0}, {0, 1, 4}};
    const trical_real ab[3][3] = {{4, 9, 13}, {13, 21, 28}, {22, 34, 47}};
    trical_real out[3][3], t[3][3], x[3] = {1, -1, 2}, ax[3];
    trical_mat3_mul(a, b, out);
    TK_CHECK(memcmp(out, ab, sizeof out) == 0);
    memcpy(out, a, sizeof out);
    trical_mat3_mul(out, b, out); /* out may alias an input */
    TK_CHECK(memcmp(out, ab, sizeof out) == 0);
    trical_mat3_transpose(a, t);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) TK_CHECK(t[i][j] == a[j][i]);
    memcpy(t, a, sizeof t);
    trical_mat3_transpose(t, t);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) TK_CHECK(t[i][j] == a[j][i]);
    trical_mat3_vec(a, x, ax);
    TK_CHECK(ax[0] == 5 && ax[1] == 11 && ax[2] == 19);
    trical_mat3_vec(a, x, x); /* aliasing */
    TK_CHECK(x[0] == 5 && x[1] == 11 && x[2] == 19);
    trical_mat3_identity(t);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) TK_CHECK(t[i][j] == (i == j ? 1 : 0));
    TK_CHECK(trical_mat3_det(a) == -3);
}

static void test_inverse(void) {
    /* det = 1 and integer cofactors: the inverse is exact. */
    const trical_real a[3][3] = {{1, 2, 3}, {0, 1, 4}, {5, 6, 0}};
    const trical_real inv[3][3] = {{-24, 18, 5}, {20, -15, -4}, {-5, 4, 1}};
    trical_real out[3][3];
    TK_CHECK_INT(trical_mat3_det(a), 1);
    TK_CHECK_STATUS(trical_mat3_inverse(a, out), TRICAL_OK);
    TK_CHECK(memcmp(out, inv, sizeof out) == 0);
    /* Exactly singular (det computed exactly as 0). */
    const trical_real s[3][3] = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
    TK_CHECK_STATUS(trical_mat3_inverse(s, out), TRICAL_ERROR_SINGULAR);
    const trical_real z[3][3] = {{0}};
    TK_CHECK_STATUS(trical_mat3_inverse(z, out), TRICAL_ERROR_SINGULAR);
    /* Rank two plus a perturbation delta of s[2][2]: det = -3 delta. The test is
     * |det| > 64 eps |a|_max^3 = 46656 eps: delta = 1024 eps (representable on 9) is
     * singular at working precision, delta = 65536 eps (det = 196608 eps) is not. */
    trical_real nearly[3][3];
    memcpy(nearly, s, sizeof nearly);
    nearly[2][2] += (trical_real)(1024 * EPS);
    TK_CHECK(nearly[2][2] != 9);
    TK_CHECK_STATUS(trical_mat3_inverse(nearly, out), TRICAL_ERROR_SINGULAR);
    nearly[2][2] = (trical_real)(9 + 65536 * EPS);
    TK_CHECK_STATUS(trical_mat3_inverse(nearly, out), TRICAL_OK);
    /* The test is relative: a well-conditioned matrix with tiny or huge entries is invertible. */
    const double scales[2] = {1e-12, 1e12};
    for (int k = 0; k < 2; k++) {
        trical_real sc[3][3], sinv[3][3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) sc[i][j] = (trical_real)((double)a[i][j] * scales[k]);
        TK_CHECK_STATUS(trical_mat3_inverse(sc, sinv), TRICAL_OK);
        /* cond(a) ~ 1e3 here: relative error <= c eps cond. */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                TK_CHECK_CLOSE((double)sinv[i][j] * scales[k], (double)inv[i][j], 64 * EPS * 1e3 * 24);
    }
    /* Random well-conditioned: a a^-1 = I. */
    tk_rng r;
    tk_rng_seed(&r, 5);
    for (int rep = 0; rep < 20; rep++) {
        double R[3][3], P[3][3], d[3] = {0.5 + tk_uniform(&r), 0.5 + tk_uniform(&r), 0.5 + tk_uniform(&r)};
        tk_rotation(&r, R);
        sym_from(R, d, P);
        trical_real m[3][3], mi[3][3], prod[3][3], I[3][3];
        to_real(P, m);
        TK_CHECK_STATUS(trical_mat3_inverse(m, mi), TRICAL_OK);
        trical_mat3_mul(m, mi, prod);
        trical_mat3_identity(I);
        TK_CHECK_LE(diff_rr(prod, I), 64 * EPS * 9); /* cond <= 3 */
    }
}

static void test_eigen(void) {
    /* Known: eigenvalues 1, 3, 3 (a repeated pair), eigenvector of 1 is (1, -1, 0)/sqrt(2). */
    const trical_real a[3][3] = {{2, 1, 0}, {1, 2, 0}, {0, 0, 3}};
    trical_real w[3], V[3][3];
    trical_sym3_eigen(a, w, V);
    TK_CHECK_CLOSE(w[0], 1, 16 * EPS * 3);
    TK_CHECK_CLOSE(w[1], 3, 16 * EPS * 3);
    TK_CHECK_CLOSE(w[2], 3, 16 * EPS * 3);
    TK_CHECK_CLOSE(fabs((double)V[0][0]), sqrt(0.5), 16 * EPS);
    TK_CHECK_CLOSE((double)V[0][0], -(double)V[1][0], 16 * EPS);
    TK_CHECK_CLOSE(V[2][0], 0, 16 * EPS);
    /* Already diagonal (the early exit) but unsorted: sorted with the columns moved. */
    const trical_real d[3][3] = {{3, 0, 0}, {0, 1, 0}, {0, 0, 2}};
    trical_sym3_eigen(d, w, V);
    TK_CHECK(w[0] == 1 && w[1] == 2 && w[2] == 3);
    TK_CHECK(V[1][0] == 1 && V[2][1] == 1 && V[0][2] == 1);
    /* Random rotations of known spectra, including a negative eigenvalue. */
    tk_rng r;
    tk_rng_seed(&r, 11);
    const double spectra[3][3] = {{0.5, 2, 7}, {-1.5, 0.25, 4}, {1e-3, 1, 1}};
    for (int k = 0; k < 3; k++)
        for (int rep = 0; rep < 10; rep++) {
            double Q[3][3], A[3][3];
            tk_rotation(&r, Q);
            sym_from(Q, spectra[k], A);
            trical_real Ar[3][3];
            to_real(A, Ar);
            trical_sym3_eigen(Ar, w, V);
            double norm = fabs(spectra[k][0]) > fabs(spectra[k][2]) ? fabs(spectra[k][0]) : fabs(spectra[k][2]);
            for (int i = 0; i < 3; i++) TK_CHECK_CLOSE(w[i], spectra[k][i], 16 * EPS * norm);
            /* V orthonormal and A V = V diag(w). */
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    double vtv = 0, av = 0;
                    for (int m = 0; m < 3; m++) {
                        vtv += (double)V[m][i] * (double)V[m][j];
                        av += A[i][m] * (double)V[m][j];
                    }
                    TK_CHECK_CLOSE(vtv, i == j ? 1.0 : 0.0, 16 * EPS);
                    TK_CHECK_CLOSE(av, (double)V[i][j] * (double)w[j], 16 * EPS * norm);
                }
        }
}

static void test_singular_polar_upper(void) {
    tk_rng r;
    tk_rng_seed(&r, 23);
    const double s[3] = {0.6, 1.1, 1.9};
    const double kappa = 1.9 / 0.6;
    for (int rep = 0; rep < 20; rep++) {
        double Q[3][3], R[3][3], P[3][3], a[3][3];
        tk_rotation(&r, Q);
        tk_rotation(&r, R);
        sym_from(Q, s, P);
        if (rep % 2) /* an improper orthogonal factor: the polar factor is still P */
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) R[i][j] = -R[i][j];
        tk_mat_mul(R, P, a);
        trical_real ar[3][3], sv[3], Pr[3][3], U[3][3];
        to_real(a, ar);
        trical_mat3_singular_values(ar, sv);
        for (int i = 0; i < 3; i++) TK_CHECK_CLOSE(sv[i], s[i], 16 * EPS * kappa * kappa * s[2]);
        trical_mat3_polar(ar, Pr);
        TK_CHECK_LE(tk_mat_rel_err(Pr, P), 64 * EPS * kappa * kappa);
        /* In place, as calibrate.c calls it. */
        trical_real inplace[3][3];
        memcpy(inplace, ar, sizeof inplace);
        trical_mat3_polar(inplace, inplace);
        TK_CHECK(memcmp(inplace, Pr, sizeof inplace) == 0);

        /* Upper: a = Q' U with known U (positive diagonal) and a rotation Q'. */
        double Uk[3][3] = {{0.9 + 0.2 * tk_uniform(&r), 0.1 * tk_gauss(&r), 0.1 * tk_gauss(&r)},
                           {0, 1.2 + 0.2 * tk_uniform(&r), 0.1 * tk_gauss(&r)},
                           {0, 0, 0.7 + 0.2 * tk_uniform(&r)}};
        double b[3][3];
        tk_mat_mul(Q, Uk, b);
        trical_real br[3][3];
        to_real(b, br);
        trical_mat3_upper(br, U);
        TK_CHECK_LE(tk_mat_rel_err(U, Uk), 64 * EPS * 4);
        for (int i = 0; i < 3; i++) {
            TK_CHECK(U[i][i] > 0);
            for (int j = 0; j < i; j++) TK_CHECK(U[i][j] == 0);
        }
        /* In place, as calibrate.c calls it for TRICAL_CANONICAL_UPPER_TRIANGULAR. */
        memcpy(inplace, br, sizeof inplace);
        trical_mat3_upper(inplace, inplace);
        TK_CHECK_MSG(diff_rr(inplace, U) == 0, "trical_mat3_upper(a, a) differs from trical_mat3_upper(a, out) by %.3g",
                     diff_rr(inplace, U));
    }
}

static void test_sqrt(void) {
    tk_rng r;
    tk_rng_seed(&r, 31);
    const double w[3] = {1, 4, 9}, rw[3] = {1, 2, 3};
    for (int rep = 0; rep < 10; rep++) {
        double Q[3][3], A[3][3], S[3][3];
        tk_rotation(&r, Q);
        sym_from(Q, w, A);
        sym_from(Q, rw, S);
        trical_real Ar[3][3], out[3][3];
        to_real(A, Ar);
        TK_CHECK_STATUS(trical_sym3_sqrt(Ar, out), TRICAL_OK);
        TK_CHECK_LE(tk_mat_rel_err(out, S), 64 * EPS * 9);
    }
    const trical_real indefinite[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, 2}};
    const trical_real flat[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, (trical_real)(EPS)}};
    trical_real out[3][3];
    TK_CHECK_STATUS(trical_sym3_sqrt(indefinite, out), TRICAL_ERROR_NOT_ELLIPSOID);
    TK_CHECK_STATUS(trical_sym3_sqrt(flat, out), TRICAL_ERROR_NOT_ELLIPSOID);
}

static void test_cholesky(void) {
    /* A = R^T R with integer R: every step is exact. A packed: its upper triangle, row by row. */
    trical_real A[6] = {4, 12, -16, 37, -43, 98};
    const trical_real R[3][3] = {{2, 6, -8}, {0, 1, 5}, {0, 0, 3}};
    trical_real b[3] = {-68, -191, 364}, x[3];
    TK_CHECK_STATUS(trical_cholesky_solve(A, 3, b, x), TRICAL_OK);
    TK_CHECK(x[0] == 1 && x[1] == -2 && x[2] == 3);
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++) TK_CHECK(A[trical_tri(3, i, j)] == R[i][j]);
    TK_CHECK(trical_tri_quadratic((const trical_real[6]){4, 12, -16, 37, -43, 98}, 3, x) == 1 * 4 + 4 * 37 + 9 * 98 + 2 * (12 * -2 + -16 * 3 + -43 * -6));
    trical_real A2[6] = {4, 12, -16, 37, -43, 98};
    TK_CHECK_STATUS(trical_cholesky_solve(A2, 3, b, b), TRICAL_OK); /* x aliases b */
    TK_CHECK(b[0] == 1 && b[1] == -2 && b[2] == 3);

    trical_real indefinite[3] = {1, 2, 1}, zero[3] = {0, 0, 0}, rhs[2] = {1, 1}, sol[2];
    TK_CHECK_STATUS(trical_cholesky_solve(indefinite, 2, rhs, sol), TRICAL_ERROR_SINGULAR);
    TK_CHECK_STATUS(trical_cholesky_solve(zero, 2, rhs, sol), TRICAL_ERROR_SINGULAR);

    /* 12 x 12 (the largest size allowed): A = B^T B + I, residual |A x - b| <= c m eps |A| |x|. */
    tk_rng r;
    tk_rng_seed(&r, 41);
    enum { M = 12 };
    double B[M][M], Ad[M][M], bd[M];
    for (int i = 0; i < M; i++)
        for (int j = 0; j < M; j++) B[i][j] = tk_gauss(&r) / sqrt((double)M);
    for (int i = 0; i < M; i++) {
        bd[i] = tk_gauss(&r);
        for (int j = 0; j < M; j++) {
            double sum = i == j ? 1.0 : 0.0;
            for (int k = 0; k < M; k++) sum += B[k][i] * B[k][j];
            Ad[i][j] = sum;
        }
    }
    trical_real Ar[M * (M + 1) / 2], br[M], xr[M];
    for (int i = 0; i < M; i++) {
        br[i] = (trical_real)bd[i];
        for (int j = i; j < M; j++) Ar[trical_tri(M, i, j)] = (trical_real)Ad[i][j];
    }
    TK_CHECK_STATUS(trical_cholesky_solve(Ar, M, br, xr), TRICAL_OK);
    double res = 0, anorm = 0, xnorm = 0;
    for (int i = 0; i < M; i++) {
        double s = -(double)br[i];
        for (int j = 0; j < M; j++) {
            s += (double)(trical_real)Ad[i][j] * (double)xr[j];
            anorm += Ad[i][j] * Ad[i][j];
        }
        res += s * s;
        xnorm += (double)xr[i] * (double)xr[i];
    }
    TK_CHECK_LE(sqrt(res), 16 * M * EPS * sqrt(anorm) * sqrt(xnorm));
}

static void test_params_invert(void) {
    /* (H, v) -> (T, h) = (H^-1, H^-1 v) and back. */
    const trical_real in[12] = {1, 2, 3, 0, 1, 4, 5, 6, 0, 1, 1, 1};
    trical_real out[12], back[12];
    TK_CHECK_STATUS(trical_params_invert(in, out), TRICAL_OK);
    const trical_real want[12] = {-24, 18, 5, 20, -15, -4, -5, 4, 1, -1, 1, 0};
    TK_CHECK(memcmp(out, want, sizeof out) == 0);
    TK_CHECK_STATUS(trical_params_invert(out, back), TRICAL_OK);
    TK_CHECK(memcmp(back, in, sizeof back) == 0);
    const trical_real sing[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 0, 0, 0};
    TK_CHECK_STATUS(trical_params_invert(sing, out), TRICAL_ERROR_SINGULAR);
}

static void test_finite(void) {
    trical_real x[4] = {0, 1, -2, 3};
    TK_CHECK(trical_all_finite(x, 4));
    TK_CHECK(trical_all_finite(x, 0));
    x[3] = (trical_real)NAN;
    TK_CHECK(!trical_all_finite(x, 4));
    TK_CHECK(trical_all_finite(x, 3));
    x[3] = (trical_real)INFINITY;
    TK_CHECK(!trical_all_finite(x, 4));
    x[3] = -(trical_real)INFINITY;
    TK_CHECK(!trical_all_finite(x, 4));
}

/* trical_sqrtf, the square root of a core without an FPU (the float build here forces it with
 * TRICAL_SOFT_SQRT=1): the same bits as the C library's correctly rounded sqrtf on the special
 * values, the subnormals, every float of [1, 4) (both exponent parities) and 2^22 floats spread
 * over the whole range (an exhaustive check of all 2^32 found no difference when it was written). */
static void test_soft_sqrt(void) {
#if defined(TRICAL_USE_FLOAT) && TRICAL_SOFT_SQRT
    static const float special[] = {0.0f, -0.0f, 1.0f, 4.0f, 2.0f, FLT_MIN, FLT_MAX, 1.4e-45f /* the smallest subnormal */, INFINITY};
    for (size_t k = 0; k < sizeof special / sizeof *special; k++) {
        const float a = sqrtf(special[k]), b = trical_sqrtf(special[k]);
        TK_CHECK_MSG(memcmp(&a, &b, sizeof a) == 0, "sqrt(%a): %a, libm %a", (double)special[k], (double)b, (double)a);
    }
    TK_CHECK(isnan(trical_sqrtf(-1.0f)) && isnan(trical_sqrtf(NAN)) && isnan(trical_sqrtf(-INFINITY)));
    long mismatches = 0;
    for (uint64_t i = 0; i < ((uint64_t)1 << 24); i++) { /* [1, 4): 2^24 floats */
        const uint32_t u = 0x3f800000u + (uint32_t)i;
        float x, a, b;
        memcpy(&x, &u, sizeof x);
        a = sqrtf(x);
        b = trical_sqrtf(x);
        mismatches += memcmp(&a, &b, sizeof a) != 0;
    }
    for (uint32_t u = 1; u < 0x7f800000u; u += 509) { /* subnormals to the largest, 2^22 of them */
        float x, a, b;
        memcpy(&x, &u, sizeof x);
        a = sqrtf(x);
        b = trical_sqrtf(x);
        mismatches += memcmp(&a, &b, sizeof a) != 0;
    }
    TK_CHECK_MSG(mismatches == 0, "trical_sqrtf differs from sqrtf on %ld floats", mismatches);
#endif
}

/* TRICAL_REAL alone sets the precision: the float build (CMake defines only TRICAL_REAL=float)
 * takes float's epsilon and square root, the double build double's. */
static void test_precision(void) {
    TK_CHECK_MSG((sizeof(trical_real) == sizeof(float)) == ((double)TRICAL_EPS == (double)FLT_EPSILON),
                 "trical_real has %zu bytes, TRICAL_EPS %g", sizeof(trical_real), (double)TRICAL_EPS);
#if defined(TRICAL_USE_FLOAT)
    TK_CHECK(sizeof(trical_real) == sizeof(float));
#else
    TK_CHECK(sizeof(trical_real) == sizeof(double));
#endif
}

int main(void) {
    test_products();
    test_inverse();
    test_eigen();
    test_singular_polar_upper();
    test_sqrt();
    test_cholesky();
    test_params_invert();
    test_finite();
    test_soft_sqrt();
    test_precision();
    return tk_finish("test_linalg");
}
