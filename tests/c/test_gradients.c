/**
 * @file test_gradients.c
 * @brief The analytic gradients of J (eq. 11, trical_cost_j) and J0 (eq. 7,
 *        trical_cost_j0), every block (the 9 matrix entries, the 3 vector
 *        entries, every n_k), against central finite differences.
 *
 * Error budget of the central difference D = (f(x + h) - f(x - h)) / (2h):
 *  - truncation: D - f' = h^2 / 6 f''' + O(h^4 f^(5)). Both penalties are quadratic in
 *    the matrix and vector blocks (r_k and e_k are linear in them), so there f''' = 0.
 *    In n_k only the penalty lambda (|n|^2 - 1)^2 is beyond quadratic; its third
 *    derivative along n_ki is 24 lambda n_ki and its fifth is 0, so the truncation error
 *    is exactly 4 lambda n_ki h^2 (we bound it with |n_ki| + h).
 *  - rounding: f is a sum of N non-negative terms of ~10 operations each, so each
 *    evaluation has absolute error <= (N + 10) eps J; the difference quotient then has
 *    error <= (N + 10) eps J / h. The analytic gradient's own rounding, ~N eps |g|, is
 *    negligible beside it.
 *  The tolerance is the sum of both bounds times a safety factor of 4, and h minimizes it:
 *  h = cbrt((N + 10) eps J / (8 lambda)) (about 2e-5 in double, 1e-2 in float), which
 *  gives relative errors of about 1e-9 (double) and 1e-3 (float) on O(1) gradients.
 *  A wrong factor or sign, a dropped lambda, a transposed block or the printed (wrong)
 *  forms of the paper's gradients are O(1) off and fail; that this test detects them is
 *  itself checked below on the printed dJ/dn_k and on a transposed dJ/dH.
 */
#include "testkit.h"
#include "config.h"
#include "problem.h"
#include "descent.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N_SAMPLES 20
#define X_SIZE TRICAL_X_SIZE(N_SAMPLES)

typedef struct {
    const trical_problem *p;
    trical_cost_fn cost;
    trical_real lambda;
} objective;

/* f(x) with x = [params (12), n_1..n_N]. */
static double eval(const objective *o, const trical_real *x) { return (double)o->cost(o->p, o->lambda, x, x + 12, NULL); }

/* Central difference along coordinate i, and the error bound of the header comment. */
static double central(const objective *o, trical_real *x, size_t i, double J, double *tol) {
    const double eps = (double)TRICAL_EPS;
    const double lam = (double)o->lambda;
    const double h = cbrt(((double)N_SAMPLES + 10) * eps * J / (8 * lam));
    const trical_real xi = x[i];
    trical_real xp = (trical_real)(xi + h), xm = (trical_real)(xi - h);
    const double step = (double)xp - (double)xm; /* the step actually taken */
    x[i] = xp;
    double fp = eval(o, x);
    x[i] = xm;
    double fm = eval(o, x);
    x[i] = xi;
    const double hh = step / 2;
    const double trunc = i >= 12 ? 4 * lam * (fabs((double)xi) + hh) * hh * hh : 0;
    const double round = ((double)N_SAMPLES + 10) * eps * J / hh;
    *tol = 4 * (trunc + round);
    return (fp - fm) / step;
}

/* Checks every coordinate of the analytic gradient; returns the largest error / tolerance. */
static double check_all(const char *name, const objective *o, trical_real *x) {
    trical_real g[X_SIZE];
    double J = (double)o->cost(o->p, o->lambda, x, x + 12, g);
    TK_CHECK(J > 0 && isfinite(J));
    double worst = 0;
    for (size_t i = 0; i < (size_t)X_SIZE; i++) {
        double tol, fd = central(o, x, i, J, &tol);
        double err = fabs(fd - (double)g[i]);
        if (err / tol > worst) worst = err / tol;
        TK_CHECK_MSG(err <= tol, "%s: d/dx[%zu] (%s block): analytic %.12g, central difference %.12g, |diff| %.3g > tol %.3g",
                     name, i, i < 9 ? "matrix" : i < 12 ? "vector" : "n_k", (double)g[i], fd, err, tol);
    }
    printf("  %s (lambda %.2f): worst |analytic - central| / tolerance = %.3g over %d coordinates\n", name,
           (double)o->lambda, worst, (int)X_SIZE);
    return worst;
}

/* A problem of N_SAMPLES magnetometer readings in counts, so that center and scale are non-trivial. */
static void make_problem(tk_rng *r, trical_problem *p, trical_real *y) {
    tk_sensor s;
    tk_sensor_mag(r, 1000.0, 2.0, &s);
    tk_readings(r, &s, &tk_full_sphere, 0.01, N_SAMPLES, NULL, y, NULL);
    TK_CHECK_STATUS(trical_problem_init(p, y, N_SAMPLES), TRICAL_OK);
}

/* A point away from any minimum: matrix I + 0.3 G, vector 0.2 G, n_k = z_k + 0.2 G (|n_k| != 1). */
static void make_point(tk_rng *r, const trical_problem *p, trical_real *x) {
    for (int i = 0; i < 9; i++) x[i] = (trical_real)((i % 4 == 0 ? 1.0 : 0.0) + 0.3 * tk_gauss(r));
    for (int i = 9; i < 12; i++) x[i] = (trical_real)(0.2 * tk_gauss(r));
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3];
        trical_problem_scaled(p, k, z);
        for (int i = 0; i < 3; i++) x[12 + 3 * k + i] = (trical_real)((double)z[i] + 0.2 * tk_gauss(r));
    }
}

/* The test's power: the paper's printed dJ/dn_k (erratum 1) and a column-major dJ/dvec(H)
 * (erratum 3 with row-major storage) must both be rejected by the same tolerances.
 * Note: the printed dJ/dn_k, -2 (H y + n - v) + 4 lambda |n|^2 n, differs from the correct
 * -2 (H y - n - v) + 4 lambda (|n|^2 - 1) n by 4 (1 - lambda) n: it is wrong only for
 * lambda != 1, so this is checked at lambda = 3.7 (at the default lambda = 1 the two agree). */
static void check_errata_are_detected(const objective *o, trical_real *x) {
    const trical_real *H = x, *v = x + 9;
    double J = eval(o, x);
    /* Printed: dJ/dn_k = -2 (H y_k + n_k - v) + 4 lambda n_k |n_k|^2. */
    int rejected = 0;
    for (size_t k = 0; k < o->p->n; k++) {
        trical_real z[3];
        trical_problem_scaled(o->p, k, z);
        const trical_real *nk = x + 12 + 3 * k;
        double n2 = (double)(nk[0] * nk[0] + nk[1] * nk[1] + nk[2] * nk[2]);
        for (int i = 0; i < 3; i++) {
            double Hz = (double)(H[3 * i] * z[0] + H[3 * i + 1] * z[1] + H[3 * i + 2] * z[2]);
            double printed = -2 * (Hz + (double)nk[i] - (double)v[i]) + 4 * (double)o->lambda * (double)nk[i] * n2;
            double tol, fd = central(o, x, 12 + 3 * k + (size_t)i, J, &tol);
            if (fabs(fd - printed) > tol) rejected++;
        }
    }
    TK_CHECK_MSG(rejected == 3 * N_SAMPLES, "the printed dJ/dn_k passed the finite-difference check at %d of %d coordinates",
                 3 * N_SAMPLES - rejected, 3 * N_SAMPLES);
    /* Transposed matrix block: g[3j + i] in place of g[3i + j]. */
    trical_real g[X_SIZE];
    (void)o->cost(o->p, o->lambda, x, x + 12, g);
    rejected = 0;
    int offdiag = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            if (i == j) continue;
            offdiag++;
            double tol, fd = central(o, x, (size_t)(3 * i + j), J, &tol);
            if (fabs(fd - (double)g[3 * j + i]) > tol) rejected++;
        }
    TK_CHECK_MSG(rejected == offdiag, "a transposed dJ/dH passed the finite-difference check at %d of %d entries",
                 offdiag - rejected, offdiag);
}

int main(void) {
    tk_rng r;
    trical_real y[3 * N_SAMPLES], x[X_SIZE];
    trical_problem p;
    const trical_real lambdas[2] = {1, (trical_real)3.7}; /* 3.7: a dropped lambda would pass at 1 */

    for (uint64_t seed = 1; seed <= 3; seed++) {
        tk_rng_seed(&r, 1000 + seed);
        make_problem(&r, &p, y);
        for (int l = 0; l < 2; l++) {
            objective oj = {&p, trical_cost_j, lambdas[l]};
            objective oj0 = {&p, trical_cost_j0, lambdas[l]};
            make_point(&r, &p, x);
            (void)check_all("J  (eq. 11)", &oj, x);
            if (seed == 1 && l == 1) check_errata_are_detected(&oj, x);
            make_point(&r, &p, x);
            (void)check_all("J0 (eq. 7) ", &oj0, x);
        }
    }

    /* The value itself, against a direct evaluation in double at one point (the gradient
     * test alone would pass a cost that is off by a constant). */
    {
        tk_rng_seed(&r, 77);
        make_problem(&r, &p, y);
        make_point(&r, &p, x);
        const double lam = 2.5;
        double j = 0, j0 = 0;
        for (size_t k = 0; k < p.n; k++) {
            trical_real zr[3];
            trical_problem_scaled(&p, k, zr);
            const trical_real *nk = x + 12 + 3 * k;
            double c = (double)nk[0] * nk[0] + (double)nk[1] * nk[1] + (double)nk[2] * nk[2] - 1;
            for (int i = 0; i < 3; i++) {
                double r1 = -(double)nk[i] - (double)x[9 + i], e = (double)zr[i] - (double)x[9 + i];
                for (int m = 0; m < 3; m++) {
                    r1 += (double)x[3 * i + m] * (double)zr[m];
                    e -= (double)x[3 * i + m] * (double)nk[m];
                }
                j += r1 * r1;
                j0 += e * e;
            }
            j += lam * c * c;
            j0 += lam * c * c;
        }
        double got_j = (double)trical_cost_j(&p, (trical_real)lam, x, x + 12, NULL);
        double got_j0 = (double)trical_cost_j0(&p, (trical_real)lam, x, x + 12, NULL);
        /* Both sums have N terms of ~10 operations: relative rounding <= (N + 10) eps. */
        const double tol = 4 * (N_SAMPLES + 10) * (double)TRICAL_EPS;
        TK_CHECK_CLOSE(got_j / j, 1.0, tol);
        TK_CHECK_CLOSE(got_j0 / j0, 1.0, tol);
    }
    return tk_finish("test_gradients");
}
