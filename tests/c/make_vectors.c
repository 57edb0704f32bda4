/**
 * @file make_vectors.c
 * @brief The shared test vectors: synthetic readings with known truth and what
 *        the C library returns on them for every method, as JSON files in
 *        tests/vectors/ that the Python tests (tests/python/test_vectors.py)
 *        compare the binding against.
 *
 *   make_vectors write DIR   (re)generate DIR/<case>.json
 *   make_vectors check DIR   recompute and compare with DIR/<case>.json: every
 *                            number within 1e-12 relative (to the largest number
 *                            on its line), everything else identical (ctest
 *                            vectors_match)
 *
 * Each method's entry holds the status and its message, and, when a calibration was
 * computed (TRICAL_OK, or TRICAL_ERROR_REFUSED: the result is filled in and its verdict
 * says why), the calibration, its solver report and its judgment: model (what AUTO
 * chose), verdict, reasons and refusing (lists of reason codes, in bit order),
 * field_magnitude, uncertainty_matrix, uncertainty_offset, coverage_fraction and
 * coverage_gap_deg.
 *
 * When the library's results change on purpose (a solver is added or changed),
 * regenerate the files with `make_vectors write tests/vectors` and commit them.
 *
 * The readings come from a generator that needs no libm (splitmix64, uniform
 * directions by rejection, Gaussian noise as a sum of 12 uniforms), so they are
 * the same bits on every IEEE-754 machine. Only the public API is used.
 */
#include "trical.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_SAMPLES 400
#define TOLERANCE 1e-12

/* ---------------------------------------------------------- generator */

static uint64_t splitmix64(uint64_t *s) {
    uint64_t z = (*s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

/* Uniform in [-1, 1). */
static double uniform_pm1(uint64_t *s) { return (double)(splitmix64(s) >> 11) * 0x1.0p-52 - 1.0; }

/* Approximately standard normal (Irwin-Hall, 12 terms: mean 0, variance 1). */
static double gauss(uint64_t *s) {
    double sum = 0;
    for (int i = 0; i < 12; i++) sum += 0.5 * (uniform_pm1(s) + 1.0);
    return sum - 6.0;
}

typedef enum { COVER_SPHERE, COVER_CAP, COVER_PLANE } coverage;

/* A unit direction: uniform on the sphere, on the cap z >= zmin, or on the circle z = 0. */
static void direction(uint64_t *s, coverage c, double zmin, double n[3]) {
    for (;;) {
        double x = uniform_pm1(s), y = uniform_pm1(s), z = c == COVER_PLANE ? 0.0 : uniform_pm1(s);
        double r2 = x * x + y * y + z * z;
        if (r2 > 1.0 || r2 < 1e-6) continue;
        double r = sqrt(r2);
        n[0] = x / r;
        n[1] = y / r;
        n[2] = z / r;
        if (c == COVER_CAP && n[2] < zmin) continue;
        return;
    }
}

/* ------------------------------------------------------------- cases */

typedef struct {
    const char *name;
    const char *description;
    trical_sensor sensor;
    trical_canonical canonical;
    size_t n;
    uint64_t seed;
    coverage cover;
    double zmin;          /* COVER_CAP: smallest z of a direction */
    double T[3][3];       /* y = T n + h + sigma e */
    double h[3];
    double sigma;
    /* Overrides of trical_settings_default (0 = keep the default). */
    double lambda, initial_step;
    int max_iterations;
} vector_case;

static const vector_case cases[] = {
    {"mag_uT", "magnetometer in uT: soft and hard iron, full sphere, noise 0.3 uT (0.6% of the field)",
     TRICAL_SENSOR_MAG, TRICAL_CANONICAL_SYMMETRIC, 200, 1, COVER_SPHERE, 0,
     {{55.2, 3.84, -1.92}, {1.44, 44.16, 2.88}, {-2.4, 0.96, 50.4}}, {12.5, -31.0, 7.25}, 0.3, 0, 0, 0},
    {"accel_counts", "accelerometer in counts (16384 per g): scale, cross-axis and bias, 60 random poses, "
                     "noise 20 counts; upper-triangular canonical form",
     TRICAL_SENSOR_ACCEL, TRICAL_CANONICAL_UPPER_TRIANGULAR, 60, 2, COVER_SPHERE, 0,
     {{16711.68, 163.84, -81.92}, {0.0, 16056.32, 196.608}, {0.0, 0.0, 16547.84}}, {150.0, -220.0, 310.0}, 20.0,
     0, 0, 0},
    {"mag_counts_cap", "magnetometer in counts: offset larger than the field, directions with z >= -0.3 only, "
                       "noise 5 counts; lambda 0.5, initial_step 0.5, at most 3000 iterations",
     TRICAL_SENSOR_MAG, TRICAL_CANONICAL_SYMMETRIC, 150, 3, COVER_CAP, -0.3,
     {{1400.0, 200.0, 0.0}, {100.0, 800.0, 50.0}, {0.0, 50.0, 1000.0}}, {800.0, -400.0, 1500.0}, 5.0, 0.5, 0.5,
     3000},
    {"mag_narrow_cap", "magnetometer turned through a narrow cone only (z >= 0.9): too few orientations; "
                       "at most 2000 iterations",
     TRICAL_SENSOR_MAG, TRICAL_CANONICAL_SYMMETRIC, 80, 4, COVER_CAP, 0.9,
     {{50.0, 0.0, 0.0}, {0.0, 45.0, 0.0}, {0.0, 0.0, 55.0}}, {5.0, -3.0, 8.0}, 0.2, 0, 0, 2000},
    {"planar", "accelerometer readings in one plane (z = 0): degenerate",
     TRICAL_SENSOR_ACCEL, TRICAL_CANONICAL_SYMMETRIC, 40, 5, COVER_PLANE, 0,
     {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}, {0.01, -0.02, 0.0}, 0.0, 0, 0, 0},
    {"too_few", "three readings: one fewer than TRICAL_MIN_SAMPLES (the offset model's four parameters)",
     TRICAL_SENSOR_MAG, TRICAL_CANONICAL_SYMMETRIC, 3, 6, COVER_SPHERE, 0,
     {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}, {0.0, 0.0, 0.0}, 0.01, 0, 0, 0},
};

#define CASE_COUNT (sizeof cases / sizeof cases[0])

static void make_samples(const vector_case *c, double *y) {
    uint64_t s = c->seed;
    for (size_t k = 0; k < c->n; k++) {
        double n[3];
        direction(&s, c->cover, c->zmin, n);
        for (int i = 0; i < 3; i++) {
            double v = c->h[i];
            for (int j = 0; j < 3; j++) v += c->T[i][j] * n[j];
            y[3 * k + i] = c->sigma > 0 ? v + c->sigma * gauss(&s) : v;
        }
    }
}

static trical_settings case_settings(const vector_case *c, trical_method method) {
    trical_settings s = trical_settings_default(c->sensor, method);
    s.canonical = c->canonical;
    if (c->lambda > 0) s.solver.lambda = c->lambda;
    if (c->initial_step > 0) s.solver.initial_step = c->initial_step;
    if (c->max_iterations > 0) s.solver.max_iterations = c->max_iterations;
    return s;
}

/* ------------------------------------------------------------ writing */

static void write_row(FILE *f, const double *x) { fprintf(f, "[%.17g, %.17g, %.17g]", x[0], x[1], x[2]); }

/* A 3x3 matrix as three rows. */
static void write_matrix(FILE *f, const double m[3][3]) {
    fputc('[', f);
    for (int i = 0; i < 3; i++) {
        write_row(f, m[i]);
        fputs(i < 2 ? ", " : "", f);
    }
    fputc(']', f);
}

/* The codes of the reason bits set in `bits`, as a JSON list of strings, in bit order. */
static void write_reasons(FILE *f, unsigned bits) {
    const char *sep = "";
    fputc('[', f);
    for (int i = 0; i < TRICAL_REASON_COUNT; i++)
        if (bits & (1u << i)) {
            fprintf(f, "%s\"%s\"", sep, trical_reason_name((trical_reason)(1u << i)));
            sep = ", ";
        }
    fputc(']', f);
}

static int write_case(FILE *f, const vector_case *c) {
    static double y[3 * MAX_SAMPLES];
    if (c->n > MAX_SAMPLES) return -1;
    make_samples(c, y);
    fprintf(f, "{\n");
    fprintf(f, "  \"format\": \"trical-test-vectors\",\n");
    fprintf(f, "  \"version\": 1,\n");
    fprintf(f, "  \"case\": \"%s\",\n", c->name);
    fprintf(f, "  \"description\": \"%s\",\n", c->description);
    fprintf(f, "  \"generator\": \"tests/c/make_vectors.c\",\n");
    fprintf(f, "  \"sensor\": \"%s\",\n", c->sensor == TRICAL_SENSOR_MAG ? "mag" : "accel");
    fprintf(f, "  \"canonical\": \"%s\",\n",
            c->canonical == TRICAL_CANONICAL_SYMMETRIC ? "symmetric" : "upper_triangular");
    fprintf(f, "  \"settings\": {");
    const char *sep = "";
    if (c->lambda > 0) {
        fprintf(f, "%s\"lambda\": %.17g", sep, c->lambda);
        sep = ", ";
    }
    if (c->initial_step > 0) {
        fprintf(f, "%s\"initial_step\": %.17g", sep, c->initial_step);
        sep = ", ";
    }
    if (c->max_iterations > 0) fprintf(f, "%s\"max_iterations\": %d", sep, c->max_iterations);
    fprintf(f, "},\n");
    fprintf(f, "  \"truth\": {\"T\": [");
    for (int i = 0; i < 3; i++) {
        write_row(f, c->T[i]);
        fputs(i < 2 ? ", " : "", f);
    }
    fprintf(f, "], \"h\": ");
    write_row(f, c->h);
    fprintf(f, ", \"sigma\": %.17g},\n", c->sigma);
    fprintf(f, "  \"samples\": [\n");
    for (size_t k = 0; k < c->n; k++) {
        fprintf(f, "    ");
        write_row(f, y + 3 * k);
        fputs(k + 1 < c->n ? ",\n" : "\n", f);
    }
    fprintf(f, "  ],\n");
    fprintf(f, "  \"results\": {\n");
    for (int m = 0; m < TRICAL_METHOD_COUNT; m++) {
        trical_settings s = case_settings(c, (trical_method)m);
        size_t bytes = trical_workspace_size(c->n, (trical_method)m);
        void *work = bytes ? malloc(bytes) : NULL;
        if (bytes && !work) return -1;
        trical_result r;
        trical_status st = trical_calibrate(y, c->n, &s, work, bytes, NULL, &r);
        free(work);
        fprintf(f, "    \"%s\": {\n", trical_method_name((trical_method)m));
        fprintf(f, "      \"status\": %d,\n", (int)st);
        fprintf(f, "      \"message\": \"%s\"", trical_status_str(st));
        /* A refused calibration is computed and filled in too (its verdict says why). */
        if (st == TRICAL_OK || st == TRICAL_ERROR_REFUSED) {
            fprintf(f, ",\n      \"matrix\": ");
            write_matrix(f, r.matrix);
            fprintf(f, ",\n      \"offset\": ");
            write_row(f, r.offset);
            fprintf(f, ",\n      \"iterations\": %d,\n", r.report.iterations);
            fprintf(f, "      \"converged\": %s,\n", r.report.converged ? "true" : "false");
            fprintf(f, "      \"stop_reason\": \"%s\",\n", trical_stop_reason_name(r.report.stop_reason));
            fprintf(f, "      \"final_cost\": %.17g,\n", r.report.final_cost);
            fprintf(f, "      \"magnitude_rms_before\": %.17g,\n", r.residuals.magnitude_rms_before);
            fprintf(f, "      \"magnitude_rms_after\": %.17g,\n", r.residuals.magnitude_rms_after);
            fprintf(f, "      \"model\": \"%s\",\n", trical_model_name(r.model));
            fprintf(f, "      \"verdict\": \"%s\",\n", trical_verdict_name(r.verdict));
            fprintf(f, "      \"reasons\": ");
            write_reasons(f, r.reasons);
            fprintf(f, ",\n      \"refusing\": ");
            write_reasons(f, r.refusing);
            fprintf(f, ",\n      \"field_magnitude\": %.17g,\n", r.field_magnitude);
            fprintf(f, "      \"uncertainty_matrix\": ");
            write_matrix(f, r.uncertainty.matrix);
            fprintf(f, ",\n      \"uncertainty_offset\": ");
            write_row(f, r.uncertainty.offset);
            fprintf(f, ",\n      \"coverage_fraction\": %.17g,\n", r.coverage.fraction);
            fprintf(f, "      \"coverage_gap_deg\": %.17g", r.coverage.gap_deg);
        }
        fprintf(f, "\n    }%s\n", m + 1 < TRICAL_METHOD_COUNT ? "," : "");
    }
    fprintf(f, "  }\n}\n");
    return ferror(f) ? -1 : 0;
}

/* ---------------------------------------------------------- comparing */

static char *read_all(FILE *f, size_t *length) {
    size_t cap = 1 << 16, len = 0;
    char *buf = malloc(cap + 1);
    if (!buf) return NULL;
    size_t got;
    while ((got = fread(buf + len, 1, cap - len, f)) > 0) {
        len += got;
        if (len == cap) {
            char *bigger = realloc(buf, 2 * cap + 1);
            if (!bigger) {
                free(buf);
                return NULL;
            }
            buf = bigger;
            cap *= 2;
        }
    }
    buf[len] = '\0';
    *length = len;
    return buf;
}

static int starts_number(const char *p) {
    return (*p >= '0' && *p <= '9') || (*p == '-' && ((p[1] >= '0' && p[1] <= '9') || p[1] == '.'));
}

/* Largest |number| on a line (outside strings). */
static double line_scale(const char *p, const char *end) {
    double scale = 0;
    int in_string = 0;
    while (p < end) {
        if (*p == '"') in_string = !in_string;
        if (!in_string && starts_number(p)) {
            char *after;
            double v = strtod(p, &after);
            if (fabs(v) > scale) scale = fabs(v);
            p = after;
            continue;
        }
        p++;
    }
    return scale;
}

/* 0 when the lines agree: strings and punctuation exactly, numbers within TOLERANCE. */
static int compare_line(const char *a, const char *a_end, const char *b, const char *b_end, double *worst) {
    const double scale = line_scale(b, b_end);
    int in_string = 0;
    while (a < a_end && b < b_end) {
        if (!in_string && starts_number(a) && starts_number(b)) {
            char *a_after, *b_after;
            double x = strtod(a, &a_after), y = strtod(b, &b_after);
            double ref = fabs(x) > fabs(y) ? fabs(x) : fabs(y);
            if (scale > ref) ref = scale;
            double diff = fabs(x - y);
            if (ref > 0 && diff / ref > *worst) *worst = diff / ref;
            if (diff > TOLERANCE * ref) return 1;
            a = a_after;
            b = b_after;
            continue;
        }
        if (*a != *b) return 1;
        if (*a == '"') in_string = !in_string;
        a++;
        b++;
    }
    return a != a_end || b != b_end;
}

/* Number of differing lines (printed, the first few) between generated and committed text. */
static int compare_text(const char *name, const char *got, const char *want, double *worst) {
    int line = 1, bad = 0;
    const char *a = got, *b = want;
    while (*a || *b) {
        const char *a_end = strchr(a, '\n'), *b_end = strchr(b, '\n');
        if (!a_end) a_end = a + strlen(a);
        if (!b_end) b_end = b + strlen(b);
        if (compare_line(a, a_end, b, b_end, worst)) {
            if (bad < 5)
                fprintf(stderr, "%s.json line %d differs:\n  now:       %.*s\n  committed: %.*s\n", name, line,
                        (int)(a_end - a), a, (int)(b_end - b), b);
            bad++;
        }
        a = *a_end ? a_end + 1 : a_end;
        b = *b_end ? b_end + 1 : b_end;
        line++;
    }
    return bad;
}

static int path_of(char *out, size_t size, const char *dir, const char *name) {
    int len = snprintf(out, size, "%s/%s.json", dir, name);
    return len > 0 && (size_t)len < size ? 0 : -1;
}

static int write_all(const char *dir) {
    for (size_t i = 0; i < CASE_COUNT; i++) {
        char path[4096];
        FILE *f;
        if (path_of(path, sizeof path, dir, cases[i].name) < 0 || !(f = fopen(path, "w"))) {
            fprintf(stderr, "make_vectors: cannot write %s/%s.json\n", dir, cases[i].name);
            return 1;
        }
        int rc = write_case(f, &cases[i]);
        if (fclose(f) != 0 || rc < 0) {
            fprintf(stderr, "make_vectors: failed writing %s\n", path);
            return 1;
        }
        printf("wrote %s\n", path);
    }
    return 0;
}

static int check_all(const char *dir) {
    int failed = 0;
    double worst = 0;
    for (size_t i = 0; i < CASE_COUNT; i++) {
        char path[4096];
        FILE *committed, *now = tmpfile();
        if (!now) {
            fprintf(stderr, "make_vectors: no temporary file\n");
            return 1;
        }
        if (path_of(path, sizeof path, dir, cases[i].name) < 0 || !(committed = fopen(path, "r"))) {
            fprintf(stderr, "make_vectors: %s/%s.json is missing\n", dir, cases[i].name);
            fclose(now);
            failed++;
            continue;
        }
        size_t got_len = 0, want_len = 0;
        char *got = NULL, *want = read_all(committed, &want_len);
        fclose(committed);
        if (write_case(now, &cases[i]) == 0 && fseek(now, 0, SEEK_SET) == 0) got = read_all(now, &got_len);
        fclose(now);
        if (!got || !want) {
            fprintf(stderr, "make_vectors: cannot compare %s\n", path);
            failed++;
        } else {
            int bad = compare_text(cases[i].name, got, want, &worst);
            if (bad) {
                fprintf(stderr, "%s: %d line(s) differ from the committed vectors\n", path, bad);
                failed++;
            } else {
                printf("ok: %s\n", path);
            }
        }
        free(got);
        free(want);
    }
    printf("largest relative difference: %.3g (tolerance %.0e)\n", worst, TOLERANCE);
    if (failed) {
        fprintf(stderr,
                "%d vector file(s) do not match the library. If the change is intended, regenerate them with\n"
                "  make_vectors write %s\nand commit them (the Python tests compare the binding against them).\n",
                failed, dir);
        return 1;
    }
    return 0;
}

int main(int argc, char **argv) {
    if (argc == 3 && strcmp(argv[1], "write") == 0) return write_all(argv[2]);
    if (argc == 3 && strcmp(argv[1], "check") == 0) return check_all(argv[2]);
    fprintf(stderr, "usage: make_vectors write DIR | make_vectors check DIR\n");
    return 2;
}
