/**
 * @file test_model.c
 * @brief Reduced models (src/model.c, settings.model): what each estimates, with every solver.
 *
 *  1. DIAGONAL recovers a diagonal truth (a sensor with diagonal T: a scale per axis, an
 *     offset) on a full sphere with every solver (gn, ml, ellipsoid, paper; paper on a small N
 *     with a raised iteration cap): exactly (to the recovery tolerance) on noise-free
 *     readings, and to the noise level on noisy ones, where its off-diagonal entries stay
 *     exactly 0 and its standard errors are those the noise predicts.
 *  2. OFFSET recovers a sphere (T = r R: one radius, any rotation), the same way; M = I / r.
 *  3. FULL against DIAGONAL on a full-sphere sensor with cross-coupling, which a diagonal M
 *     cannot represent: the diagonal model's residual is larger by the misfit, the full
 *     model's is the noise, and AUTO picks full.
 *  4. The normal equations of each model, reduced and factored in place (test_factorize).
 *
 * Noise level. The readings carry sigma = 1 % of the field per axis (tk_readings: added to the
 * field). Linearised at the truth (T near I), the residual r = |H z - v| - 1 has derivatives
 * n_i^2 in H_ii and -n_i in v_i; over uniform directions E[n_i^4] = 1/5, E[n_i^2 n_j^2] = 1/15,
 * E[n_i^2] = 1/3. The 6 x 6 normal equations of the diagonal model then give
 * var(H_ii) = 6 sigma^2 / N and var(v_i) = 3 sigma^2 / N; the offset model (one radius)
 * var(r) = sigma^2 / N (E[(sum n_i^2)^2] = 1) and var(v_i) = 3 sigma^2 / N. So, relative to
 * M_ii and to the field, se(M_ii) ~ sigma sqrt(6 / N) (offset: sigma sqrt(1 / N)) and
 * se(b_i) ~ sigma sqrt(3 / N), to the few % by which T differs from I. The reported
 * uncertainty must match these within 25 % (its own sampling error at N = 300: the residual
 * variance to sqrt(2 / N) = 8 %, the design's moments to ~10 %), and every error must be
 * within 4 of these standard errors (each of the 6 or 4 is a ~normal variable: 4 sd is a
 * 6e-5 event; one fixed seed).
 */
#include "testkit.h"
#include "config.h"
#include "linalg.h"
#include "normal.h"
#include "model.h"
#include "descent.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define N_SAMPLES 300
#define N_PAPER 60 /* paper: gradient descent needs ~N^2 / something iterations, so a small N */
#define SIGMA 0.01

static trical_real y[3 * N_SAMPLES];
static trical_real workspace[6 * N_SAMPLES + 4 * TRICAL_X_SIZE(N_SAMPLES)];

static const trical_method solvers[4] = {TRICAL_METHOD_GN, TRICAL_METHOD_ML, TRICAL_METHOD_ELLIPSOID,
                                         TRICAL_METHOD_PAPER};

static trical_status run(const trical_real *data, size_t n, trical_sensor sensor, trical_method method,
                         trical_model model, trical_result *res) {
    trical_settings st = trical_settings_default(sensor, method);
    st.model = model;
    if (method == TRICAL_METHOD_PAPER) st.solver.max_iterations = 1000000; /* raised cap: see N_PAPER */
    return trical_calibrate(data, n, &st, workspace, sizeof workspace, NULL, res);
}

/* A sensor with a diagonal T (scale errors 0.9, 1.05, 1.12) and an offset, in counts. */
static void diagonal_sensor(tk_rng *r, tk_sensor *s) {
    memset(s, 0, sizeof *s);
    s->units = 1000;
    s->T[0][0] = 0.9;
    s->T[1][1] = 1.05;
    s->T[2][2] = 1.12;
    for (int i = 0; i < 3; i++) s->h[i] = 0.5 * tk_gauss(r);
}

/* A sphere: T = r R, R a random rotation (the data cannot see R), offset 2 fields. */
static void sphere_sensor(tk_rng *r, double radius, tk_sensor *s) {
    double R[3][3], d[3];
    memset(s, 0, sizeof *s);
    s->units = 48; /* uT per field, say */
    tk_rotation(r, R);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) s->T[i][j] = radius * R[i][j];
    tk_unit(r, d);
    for (int i = 0; i < 3; i++) s->h[i] = 2 * d[i];
}

/* The off-diagonal entries the model fixes at 0, and the diagonal one the offset model ties. */
static void check_shape(const trical_result *res, trical_model model, const char *what) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (i != j) {
                TK_CHECK_MSG(res->matrix[i][j] == 0, "%s: M[%d][%d] = %g in a %s model", what, i, j,
                             (double)res->matrix[i][j], trical_model_name(model));
                TK_CHECK(res->uncertainty.matrix[i][j] == 0);
            }
    if (model == TRICAL_MODEL_OFFSET) {
        /* One radius: the three diagonal entries equal to rounding. */
        TK_CHECK_CLOSE(res->matrix[1][1], res->matrix[0][0], 8 * (double)TRICAL_EPS * fabs((double)res->matrix[0][0]));
        TK_CHECK_CLOSE(res->matrix[2][2], res->matrix[0][0], 8 * (double)TRICAL_EPS * fabs((double)res->matrix[0][0]));
    }
}

static void recover(const char *what, trical_model model, const tk_sensor *s, trical_sensor sensor) {
    double M[3][3], b[3];
    tk_sensor_truth(s, TRICAL_CANONICAL_SYMMETRIC, M, b);
    /* Noise-free: exact recovery, to the tolerance of test_recovery.c. */
    for (int m = 0; m < 4; m++) {
        tk_rng r;
        tk_rng_seed(&r, 4242);
        const size_t n = solvers[m] == TRICAL_METHOD_PAPER ? N_PAPER : N_SAMPLES;
        tk_readings(&r, s, &tk_full_sphere, 0, n, NULL, y, NULL);
        trical_result res;
        TK_CHECK_STATUS(run(y, n, sensor, solvers[m], model, &res), TRICAL_OK);
        TK_CHECK_INT(res.model, model);
        double db[3];
        for (int i = 0; i < 3; i++) db[i] = ((double)res.offset[i] - b[i]) / s->units;
        const double em = tk_mat_rel_err(res.matrix, M), eb = tk_norm3(db), tol = tk_recovery_tolerance(solvers[m]);
        printf("  %-9s %-9s noise-free N %3zu: |dM|/|M| = %.2e, |db|/field = %.2e (tol %.0e), %d iterations\n", what,
               trical_method_name(solvers[m]), n, em, eb, tol, res.report.iterations);
        TK_CHECK_LE(em, tol);
        TK_CHECK_LE(eb, tol);
        TK_CHECK(res.report.converged);
        check_shape(&res, model, what);
    }
    /* Noisy: within 4 standard errors, and the standard errors the noise predicts. */
    const double se_m = SIGMA * sqrt((model == TRICAL_MODEL_OFFSET ? 1.0 : 6.0) / N_SAMPLES);
    const double se_b = SIGMA * sqrt(3.0 / N_SAMPLES);
    for (int m = 0; m < 4; m++) {
        tk_rng r;
        tk_rng_seed(&r, 4343);
        const size_t n = solvers[m] == TRICAL_METHOD_PAPER ? N_PAPER : N_SAMPLES;
        tk_readings(&r, s, &tk_full_sphere, SIGMA, n, NULL, y, NULL);
        trical_result res;
        TK_CHECK_STATUS(run(y, n, sensor, solvers[m], model, &res), TRICAL_OK);
        TK_CHECK_INT(res.model, model);
        check_shape(&res, model, what);
        const double scale_n = sqrt((double)N_SAMPLES / (double)n); /* paper's smaller N: larger errors */
        double worst_err = 0, worst_se = 0;
        for (int i = 0; i < 3; i++) {
            const double em = fabs((double)res.matrix[i][i] - M[i][i]) / M[i][i];
            /* The noise is added to the field, so a reading's noise is T sigma g: per field
             * along axis i, T_ii sigma (the offset's se scales with it; sphere: |T e_i| = r). */
            const double t_ii = tk_norm3((const double[3]){s->T[i][0], s->T[i][1], s->T[i][2]});
            const double eb = fabs((double)res.offset[i] - b[i]) / (s->units * t_ii);
            const double rse_m = (double)res.uncertainty.matrix[i][i] / M[i][i];
            const double rse_b = (double)res.uncertainty.offset[i] / (s->units * t_ii);
            worst_err = fmax(worst_err, fmax(em / (se_m * scale_n), eb / (se_b * scale_n)));
            worst_se = fmax(worst_se, fmax(fabs(rse_m / (se_m * scale_n) - 1), fabs(rse_b / (se_b * scale_n) - 1)));
            TK_CHECK_MSG(em <= 4 * se_m * scale_n, "%s %s: M[%d][%d] off by %.3g relative (4 se = %.3g)", what,
                         trical_method_name(solvers[m]), i, i, em, 4 * se_m * scale_n);
            TK_CHECK_MSG(eb <= 4 * se_b * scale_n, "%s %s: b[%d] off by %.3g (per T_ii field; 4 se = %.3g)", what,
                         trical_method_name(solvers[m]), i, eb, 4 * se_b * scale_n);
            TK_CHECK_MSG(fabs(rse_m / (se_m * scale_n) - 1) <= 0.25, "%s %s: se(M[%d][%d]) = %.3g relative, noise says %.3g",
                         what, trical_method_name(solvers[m]), i, i, rse_m, se_m * scale_n);
            TK_CHECK_MSG(fabs(rse_b / (se_b * scale_n) - 1) <= 0.25, "%s %s: se(b[%d]) = %.3g (per T_ii field), noise says %.3g", what,
                         trical_method_name(solvers[m]), i, rse_b, se_b * scale_n);
        }
        printf("  %-9s %-9s sigma 1 %%, N %3zu: largest error %.2f se (bound 4), se off the noise's by <= %.0f %% "
               "(bound 25 %%), verdict %s\n",
               what, trical_method_name(solvers[m]), n, worst_err, 100 * worst_se, trical_verdict_name(res.verdict));
    }
}

static void test_full_vs_diagonal(void) {
    tk_rng r;
    tk_rng_seed(&r, 777);
    tk_sensor s;
    tk_sensor_mag(&r, 1000.0, 1.0, &s); /* soft iron: axis ratio 2, rotated: strong cross-coupling */
    tk_readings(&r, &s, &tk_full_sphere, SIGMA, N_SAMPLES, NULL, y, NULL);
    /* The noise floor of the fit's own residual: sigma sqrt(1 - p / N) for p parameters. */
    const double floor9 = SIGMA * sqrt(1 - 9.0 / N_SAMPLES);
    for (int m = 0; m < 3; m++) {
        const trical_method method = solvers[m];
        trical_result full, diag, autom;
        TK_CHECK_STATUS(run(y, N_SAMPLES, TRICAL_SENSOR_MAG, method, TRICAL_MODEL_FULL, &full), TRICAL_OK);
        const trical_status sd = run(y, N_SAMPLES, TRICAL_SENSOR_MAG, method, TRICAL_MODEL_DIAGONAL, &diag);
        TK_CHECK_STATUS(run(y, N_SAMPLES, TRICAL_SENSOR_MAG, method, TRICAL_MODEL_AUTO, &autom), TRICAL_OK);
        printf("  cross-coupled sensor, %-9s: residual RMS full %.5f (floor %.5f), diagonal %.5f (verdict %s, reasons 0x%x), "
               "auto picks %s\n",
               trical_method_name(method), (double)full.residuals.magnitude_rms_after, floor9, (double)diag.residuals.magnitude_rms_after,
               trical_verdict_name(diag.verdict), diag.reasons, trical_model_name(autom.model));
        TK_CHECK(sd == TRICAL_OK || sd == TRICAL_ERROR_REFUSED); /* a diagonal calibration is computed */
        TK_CHECK_INT(full.model, TRICAL_MODEL_FULL);
        TK_CHECK_INT(diag.model, TRICAL_MODEL_DIAGONAL);
        TK_CHECK_INT(autom.model, TRICAL_MODEL_FULL);
        /* Full: the noise (within 10 %: the RMS of 300 residuals has a 4 % sampling error;
         * the algebraic fit is not least squares in these residuals: a few % above). */
        TK_CHECK_CLOSE(full.residuals.magnitude_rms_after, floor9, 0.10 * floor9);
        /* Diagonal cannot represent the cross-coupling: its residual holds the misfit too,
         * which for an axis ratio of 2 rotated at random is many times the noise. */
        TK_CHECK_LE(3 * full.residuals.magnitude_rms_after, diag.residuals.magnitude_rms_after);
    }
}

/* trical_model_factorize reduces P^T A P in place over A: against the product P^T A P formed
 * apart (double sums over P's 0/1 entries), the factor is the same to rounding; the square
 * root's columns s_c give P (P^T A P)^-1 P^T = sum s_c s_c^T, the steps for the unit
 * gradients; a step may overwrite its gradient. A = J^T J of random J (20 x 9). */
static void test_factorize(void) {
    enum { P = TRICAL_NORMAL_P, ROWS = 20 };
    const trical_model models[3] = {TRICAL_MODEL_FULL, TRICAL_MODEL_DIAGONAL, TRICAL_MODEL_OFFSET};
    tk_rng r;
    tk_rng_seed(&r, 37);
    double worst_factor = 0, worst_cov = 0;
    for (int trial = 0; trial < 200; trial++) {
        double J[ROWS][P], A[P][P];
        for (int k = 0; k < ROWS; k++)
            for (int i = 0; i < P; i++) J[k][i] = tk_gauss(&r);
        for (int i = 0; i < P; i++)
            for (int j = 0; j < P; j++) {
                A[i][j] = 0;
                for (int k = 0; k < ROWS; k++) A[i][j] += J[k][i] * J[k][j];
            }
        for (int mi = 0; mi < 3; mi++) {
            const trical_model model = models[mi];
            const int m = trical_model_parameters(model);
            double B[P][P] = {{0}}; /* P: parameter j moves these entries of q (model.c's layout) */
            for (int j = 0; j < m; j++) {
                if (model == TRICAL_MODEL_FULL) B[j][j] = 1;
                else if (model == TRICAL_MODEL_DIAGONAL) B[j < 3 ? j : j + 3][j] = 1;
                else if (j == 0) B[0][0] = B[1][0] = B[2][0] = 1;
                else B[5 + j][j] = 1;
            }
            trical_real reduced[TRICAL_NORMAL_TRI], inv[P], packed[TRICAL_NORMAL_TRI];
            for (int i = 0; i < m; i++)
                for (int j = i; j < m; j++) {
                    double sum = 0;
                    for (int a = 0; a < P; a++)
                        for (int b = 0; b < P; b++) sum += B[a][i] * A[a][b] * B[b][j];
                    reduced[trical_tri(m, i, j)] = (trical_real)sum;
                }
            for (int i = 0; i < P; i++)
                for (int j = i; j < P; j++) packed[trical_tri(P, i, j)] = (trical_real)A[i][j];
            TK_CHECK_STATUS(trical_cholesky_factor(reduced, m, inv), TRICAL_OK);
            trical_model_factor f;
            TK_CHECK_STATUS(trical_model_factorize(model, packed, &f), TRICAL_OK);
            for (int t = 0; t < m * (m + 1) / 2; t++)
                worst_factor = fmax(worst_factor, fabs((double)f.R[t] - (double)reduced[t]) / (fabs((double)reduced[t]) + 1));
            double C[P][P] = {{0}};
            for (int c = 0; c < m; c++) {
                trical_real s[P];
                trical_model_root_column(&f, model, c, s);
                for (int i = 0; i < P; i++)
                    for (int j = 0; j < P; j++) C[i][j] += (double)s[i] * (double)s[j];
            }
            for (int k = 0; k < P; k++) {
                trical_real g[P] = {0}, dq[P];
                g[k] = 1;
                trical_model_step(&f, model, g, dq);
                for (int i = 0; i < P; i++) worst_cov = fmax(worst_cov, fabs((double)dq[i] - C[i][k]) / (1 + fabs(C[i][k])));
                trical_model_step(&f, model, g, g); /* in place */
                TK_CHECK(memcmp(g, dq, sizeof dq) == 0);
            }
        }
    }
    /* A is well conditioned (20 Gaussian rows for 9 columns): rounding of a few hundred eps. */
    printf("  in-place reduction and factor: worst %.2g relative; S S^T against the steps %.2g\n", worst_factor, worst_cov);
    TK_CHECK_LE(worst_factor, 256 * (double)TRICAL_EPS);
    TK_CHECK_LE(worst_cov, 4096 * (double)TRICAL_EPS);
}

int main(void) {
    tk_rng r;
    tk_sensor s;
    test_factorize();
    tk_rng_seed(&r, 31);
    diagonal_sensor(&r, &s);
    recover("diagonal", TRICAL_MODEL_DIAGONAL, &s, TRICAL_SENSOR_MAG);
    recover("diagonal", TRICAL_MODEL_DIAGONAL, &s, TRICAL_SENSOR_ACCEL);
    sphere_sensor(&r, 0.93, &s);
    recover("offset", TRICAL_MODEL_OFFSET, &s, TRICAL_SENSOR_MAG);
    test_full_vs_diagonal();
    return tk_finish("test_model");
}
