/**
 * @file testkit.h
 * @brief Shared helpers of the C tests: a deterministic RNG, random directions
 *        and rotations, synthetic sensors and readings, and tiny assertions.
 *
 * Everything synthetic is generated in double, whatever trical_real is, so the
 * truth (T, h, the directions) is exact to double and only the readings handed
 * to the library are rounded to trical_real.
 *
 * Assertions never abort: each failed check prints file:line, the expression
 * and the values, and counts; tk_finish() prints a closing line and returns the
 * exit status of the test binary (non-zero when any check failed).
 */
#ifndef TRICAL_TESTKIT_H
#define TRICAL_TESTKIT_H

#include "trical.h"

#include <stddef.h>
#include <stdint.h>

/* ------------------------------------------------------------------ RNG */

/** splitmix64 state (Steele, Lea & Flood 2014): 64 bits, any seed is good. */
typedef struct {
    uint64_t state;
    int has_spare; /**< Box-Muller makes Gaussians in pairs */
    double spare;
} tk_rng;

void tk_rng_seed(tk_rng *r, uint64_t seed);
uint64_t tk_rng_u64(tk_rng *r);
/** Uniform in (0, 1): never 0 (safe for log) and never 1. */
double tk_uniform(tk_rng *r);
/** Standard normal (Box-Muller). */
double tk_gauss(tk_rng *r);
/** Uniform on the unit sphere (normalized Gaussian 3-vector). */
void tk_unit(tk_rng *r, double n[3]);
/** Uniform on the spherical cap of the given half-angle (radians) about the unit axis. */
void tk_unit_cap(tk_rng *r, const double axis[3], double half_angle, double n[3]);
/** Uniform (Haar) random rotation, det = +1 (from a uniform unit quaternion). */
void tk_rotation(tk_rng *r, double R[3][3]);

/* ------------------------------------------------------- small algebra */

void tk_mat_mul(const double a[3][3], const double b[3][3], double out[3][3]);
void tk_mat_vec(const double a[3][3], const double x[3], double out[3]);
void tk_mat_transpose(const double a[3][3], double out[3][3]);
/** Inverse by cofactors (the test matrices are well conditioned). */
void tk_mat_inverse(const double a[3][3], double out[3][3]);
/** The symmetric positive definite P with P^T P = a^T a (polar factor of a), by Jacobi in double. */
void tk_mat_polar(const double a[3][3], double P[3][3]);
/** Upper-triangular U with positive diagonal and U^T U = a^T a (Cholesky of a^T a). */
void tk_mat_upper(const double a[3][3], double U[3][3]);
/** Frobenius norm of a - b over Frobenius norm of b; a is a trical_real matrix. */
double tk_mat_rel_err(const trical_real a[3][3], const double b[3][3]);
/** |a - b| / |b|; a is a trical_real vector. */
double tk_vec_rel_err(const trical_real a[3], const double b[3]);
double tk_norm3(const double x[3]);

/* ------------------------------------------------------ synthetic data */

/** A sensor y = T n + h + noise, in units where the field is 1, times `units` (counts per field). */
typedef struct {
    double T[3][3];
    double h[3];
    double units; /**< readings are units * (T n + h + noise): e.g. 1000 counts per field */
} tk_sensor;

/** The calibration trical should return for this sensor: M = canonical(T^-1) / units, b = units * h. */
void tk_sensor_truth(const tk_sensor *s, trical_canonical canonical, double M[3][3], double b[3]);

/**
 * Accelerometer: T = I + scale-factor errors (+-5 %, Gaussian 3 %) + cross-coupling
 * (Gaussian 2 %), bias h Gaussian 3 % of 1 g per axis.
 */
void tk_sensor_accel(tk_rng *r, double units, tk_sensor *s);

/**
 * Magnetometer with strong soft and hard iron: T = R1 diag(0.7, 1, 1.4) R2 (axis ratio 2, random
 * rotations R1, R2), hard iron h of length `hard_iron` field magnitudes in a random direction.
 */
void tk_sensor_mag(tk_rng *r, double units, double hard_iron, tk_sensor *s);

/** Where the true directions come from. */
typedef struct {
    double half_angle; /**< >= pi: full sphere; otherwise a cap about axis */
    double axis[3];
} tk_coverage;

extern const tk_coverage tk_full_sphere;

/**
 * n readings y_k = units * (T (n_k + sigma g_k) + h), g_k standard normal 3-vectors, n_k drawn
 * from the coverage. sigma is the per-axis noise relative to the field, added to the field
 * itself (paper eq. 9: the error of H y adds directly to the specific force), so the calibrated
 * readings of a perfect calibration have isotropic noise sigma whatever T is. The true directions
 * are stored in dirs (3n doubles) when dirs is not NULL; when rot is not NULL the sensor sees
 * rot * n_k instead of n_k (the same n_k, rotated).
 */
void tk_readings(tk_rng *r, const tk_sensor *s, const tk_coverage *cov, double sigma, size_t n,
                 const double rot[3][3], trical_real *out, double *dirs);

/** RMS of |M (y - b)| - 1 over n readings of the sensor, freshly drawn (full sphere, noise sigma). */
double tk_fresh_rms(tk_rng *r, const trical_result *cal, const tk_sensor *s, double sigma, size_t n);

/* ------------------------------------------------------------ checks */

extern int tk_checks;
extern int tk_failures;

void tk_fail(const char *file, int line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/** Print the closing line of a test binary; returns its exit status. */
int tk_finish(const char *name);

#define TK_CHECK(cond)                                                                                         \
    do {                                                                                                       \
        tk_checks++;                                                                                           \
        if (!(cond)) tk_fail(__FILE__, __LINE__, "CHECK(%s) failed", #cond);                                  \
    } while (0)

/** Same as TK_CHECK with a printf-style explanation. */
#define TK_CHECK_MSG(cond, ...)                                                                                \
    do {                                                                                                       \
        tk_checks++;                                                                                           \
        if (!(cond)) tk_fail(__FILE__, __LINE__, __VA_ARGS__);                                                 \
    } while (0)

#define TK_CHECK_INT(a, b)                                                                                     \
    do {                                                                                                       \
        long tk_a_ = (long)(a), tk_b_ = (long)(b);                                                             \
        tk_checks++;                                                                                           \
        if (tk_a_ != tk_b_) tk_fail(__FILE__, __LINE__, "%s == %s failed: %ld != %ld", #a, #b, tk_a_, tk_b_);  \
    } while (0)

/** Status check that prints both status strings. */
#define TK_CHECK_STATUS(got, want)                                                                             \
    do {                                                                                                       \
        trical_status tk_g_ = (got), tk_w_ = (want);                                                           \
        tk_checks++;                                                                                           \
        if (tk_g_ != tk_w_)                                                                                    \
            tk_fail(__FILE__, __LINE__, "%s: got %d (%s), want %d (%s)", #got, (int)tk_g_,                     \
                    trical_status_str(tk_g_), (int)tk_w_, trical_status_str(tk_w_));                           \
    } while (0)

/** a <= b, NaN fails. */
#define TK_CHECK_LE(a, b)                                                                                      \
    do {                                                                                                       \
        double tk_a_ = (double)(a), tk_b_ = (double)(b);                                                       \
        tk_checks++;                                                                                           \
        if (!(tk_a_ <= tk_b_)) tk_fail(__FILE__, __LINE__, "%s <= %s failed: %.6g > %.6g", #a, #b, tk_a_, tk_b_); \
    } while (0)

/** |a - b| <= tol, NaN fails. */
#define TK_CHECK_CLOSE(a, b, tol)                                                                              \
    do {                                                                                                       \
        double tk_a_ = (double)(a), tk_b_ = (double)(b), tk_t_ = (double)(tol);                                \
        tk_checks++;                                                                                           \
        if (!(tk_a_ - tk_b_ <= tk_t_ && tk_b_ - tk_a_ <= tk_t_))                                               \
            tk_fail(__FILE__, __LINE__, "%s ~ %s failed: %.17g vs %.17g (diff %.3g > tol %.3g)", #a, #b, tk_a_,  \
                    tk_b_, tk_a_ - tk_b_, tk_t_);                                                              \
    } while (0)

/** Double precision of the build: 1 for double, 0 for float. */
#if defined(TRICAL_USE_FLOAT)
#define TK_DOUBLE_BUILD 0
#else
#define TK_DOUBLE_BUILD 1
#endif

/* Noise-free recovery tolerance of the issue (relative to |M_true|): the ellipsoid fit to
 * 1e-9, the iterative solvers to 1e-6 in double builds (where their stop rules leave them);
 * everything to 1e-4 in float. */
static inline double tk_recovery_tolerance(trical_method m) {
#if TK_DOUBLE_BUILD
    return m == TRICAL_METHOD_ELLIPSOID ? 1e-9 : 1e-6;
#else
    (void)m;
    return 1e-4;
#endif
}

#endif /* TRICAL_TESTKIT_H */
