/**
 * @file test_coverage.c
 * @brief The equal-area partition coverage is measured on (src/coverage.c), and its helpers.
 *
 *  1. Every cell index is in [0, TRICAL_COVERAGE_CELLS): random directions, the poles, the
 *     axes, the band edges and the cells' edges in longitude, +-0.
 *  2. Equal area, on deterministic grids uniform in (z, longitude): a grid uniform in z and in
 *     longitude is uniform in area (Archimedes), each point standing for the same area. On a
 *     grid aligned with the partition (the band edges z = 1 - m/53 and the longitude edges
 *     2 pi j / n on grid lines, the points half a step off) every cell holds exactly 1/106 of
 *     the points; on a grid that is not aligned, a cell of height h in z and n cells per band
 *     holds (h / dz +- 1)(N_phi / n +- 1) points: within dz / h + n / N_phi (+ their product)
 *     of 1/106 (the grid's resolution, per cell).
 *  3. Equal area, statistically: 10^6 uniform random directions, each cell's count within 4
 *     binomial standard deviations of 10^6 / 106 (sd = sqrt(N p (1 - p)) = 96.7, so +-387).
 *  4. trical_coverage_center(j) is a unit vector in cell j, for every j.
 *  5. trical_acos_deg within 0.005 degrees of acos (Abramowitz & Stegun 4.4.45: 6.7e-5 rad =
 *     0.0038 degrees, plus rounding: ~1e-5 degrees in float), on a fine grid and at -1, 0, 1
 *     (and clamped outside [-1, 1]).
 *  6. trical_coverage_measure on known directions: every cell centre (106 cells, no gap), one
 *     direction (one cell, gap near 180 degrees), a 60-degree cap (gap near 120 degrees).
 */
#include "testkit.h"
#include "config.h"
#include "judge.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define CELLS TRICAL_COVERAGE_CELLS

/* The partition's documented layout (coverage.c): cells per band, north to south. */
static const int band_cells[10] = {1, 6, 12, 16, 18, 18, 16, 12, 6, 1};

static int cell_of(double x, double y, double z) {
    const trical_real u[3] = {(trical_real)x, (trical_real)y, (trical_real)z};
    return trical_coverage_cell(u);
}

static void test_range(void) {
    int bad = 0;
    tk_rng r;
    tk_rng_seed(&r, 106);
    for (int k = 0; k < 200000; k++) {
        double n[3];
        tk_unit(&r, n);
        const int c = cell_of(n[0], n[1], n[2]);
        bad += c < 0 || c >= CELLS;
    }
    /* Special directions: poles, axes, signed zeros. */
    const double special[][3] = {{0, 0, 1},  {0, 0, -1}, {1, 0, 0},   {-1, 0, 0}, {0, 1, 0},
                                 {0, -1, 0}, {-0.0, -0.0, 1}, {-0.0, 0.0, -1}, {1, -0.0, 0}, {-1, -0.0, -0.0}};
    for (size_t k = 0; k < sizeof special / sizeof special[0]; k++) {
        const int c = cell_of(special[k][0], special[k][1], special[k][2]);
        bad += c < 0 || c >= CELLS;
    }
    TK_CHECK_INT(cell_of(0, 0, 1), 0);              /* the north cap is cell 0 */
    TK_CHECK_INT(cell_of(0, 0, -1), CELLS - 1);     /* the south cap the last */
    /* Band edges z = 1 - m/53 and longitude edges 2 pi j / n, exactly and a hair either side. */
    int first = 0, m = 0;
    for (int b = 0; b < 10; b++) {
        m += band_cells[b];
        const double zs[3] = {1 - 2.0 * m / CELLS, 1 - 2.0 * m / CELLS + 1e-12, 1 - 2.0 * m / CELLS - 1e-12};
        for (int j = 0; j < 18; j++) {
            const double phi = 2 * PI * j / (b == 0 || b == 9 ? 1 : band_cells[b]);
            for (int e = -1; e <= 1; e++)
                for (int zi = 0; zi < 3; zi++) {
                    const double z = fmax(-1, fmin(1, zs[zi])), rho = sqrt(1 - z * z), p = phi + e * 1e-12;
                    const int c = cell_of(rho * cos(p), rho * sin(p), z);
                    bad += c < 0 || c >= CELLS;
                }
        }
        first += band_cells[b];
    }
    TK_CHECK_INT(first, CELLS);
    TK_CHECK_INT(bad, 0);
}

/* Counts per cell on an Nz x Nphi grid uniform in z and in longitude (points at half steps). */
static void grid_counts(int nz, int nphi, double phase, long counts[CELLS]) {
    memset(counts, 0, CELLS * sizeof *counts);
    for (int i = 0; i < nz; i++) {
        const double z = -1 + (i + 0.5) * 2.0 / nz, rho = sqrt(1 - z * z);
        for (int j = 0; j < nphi; j++) {
            const double phi = (j + 0.5 + phase) * 2 * PI / nphi;
            counts[cell_of(rho * cos(phi), rho * sin(phi), z)]++;
        }
    }
}

static void test_grid_equal_area(void) {
    long counts[CELLS];
    /* Aligned: 1060 = 10 x 106 rows (band edges on grid lines), 1440 = lcm(6, 12, 16, 18) x 10
     * columns (longitude edges on grid lines): every cell exactly 1060 x 1440 / 106 = 14400 points. */
    grid_counts(1060, 1440, 0, counts);
    long lo = counts[0], hi = counts[0];
    for (int c = 0; c < CELLS; c++) {
        lo = counts[c] < lo ? counts[c] : lo;
        hi = counts[c] > hi ? counts[c] : hi;
        TK_CHECK_MSG(counts[c] == 14400, "aligned grid: cell %d holds %ld points, want 14400", c, counts[c]);
    }
    printf("  aligned grid 1060 x 1440: cells hold %ld .. %ld points (exact: 14400)\n", lo, hi);

    /* Not aligned: 997 x 1001 points (primes-ish), longitudes shifted by a third of a step. */
    const int nz = 997, nphi = 1001;
    grid_counts(nz, nphi, 1.0 / 3, counts);
    const double expected = (double)nz * nphi / CELLS, dz = 2.0 / nz;
    double worst = 0; /* the largest deviation over its own bound */
    int c = 0;
    for (int b = 0; b < 10; b++) {
        const int n = band_cells[b];
        const double h = 2.0 * n / CELLS;                      /* the band's height in z */
        const double dn = n == 1 ? 0 : (double)n / nphi;       /* a polar cap spans every longitude */
        const double bound = dz / h + dn + dz / h * dn;        /* the grid's resolution for this cell */
        for (int j = 0; j < n; j++, c++) {
            const double dev = fabs((double)counts[c] / expected - 1);
            worst = fmax(worst, dev / bound);
            TK_CHECK_MSG(dev <= bound, "grid %d x %d: cell %d (band %d) holds %ld points, %.4f off 1/106 (bound %.4f)",
                         nz, nphi, c, b, counts[c], dev, bound);
        }
    }
    TK_CHECK_INT(c, CELLS);
    printf("  grid %d x %d: worst cell deviation from 1/106 = %.2f of its resolution bound\n", nz, nphi, worst);
}

static void test_random_equal_area(void) {
    enum { N = 1000000 };
    static long counts[CELLS];
    tk_rng r;
    tk_rng_seed(&r, 20240106);
    for (int k = 0; k < N; k++) {
        double n[3];
        tk_unit(&r, n);
        counts[cell_of(n[0], n[1], n[2])]++;
    }
    const double p = 1.0 / CELLS, mean = N * p, sd = sqrt(N * p * (1 - p));
    double worst = 0;
    for (int c = 0; c < CELLS; c++) {
        const double z = fabs((double)counts[c] - mean) / sd;
        worst = fmax(worst, z);
        TK_CHECK_MSG(z <= 4, "cell %d holds %ld of %d uniform directions: %.2f sd off %.1f", c, counts[c], N, z, mean);
    }
    printf("  10^6 uniform directions: every cell within %.2f binomial sd of %.1f (bound 4)\n", worst, mean);
}

static void test_centers(void) {
    double worst_norm = 0;
    for (int c = 0; c < CELLS; c++) {
        trical_real u[3];
        trical_coverage_center(c, u);
        const double n = sqrt((double)u[0] * u[0] + (double)u[1] * u[1] + (double)u[2] * u[2]);
        worst_norm = fmax(worst_norm, fabs(n - 1));
        TK_CHECK_MSG(trical_coverage_cell(u) == c, "centre of cell %d falls in cell %d", c, trical_coverage_cell(u));
    }
    /* Unit to rounding: a few eps. */
    TK_CHECK_LE(worst_norm, 8 * (double)TRICAL_EPS);
}

static void test_acos(void) {
    double worst = 0;
    for (int k = 0; k <= 200000; k++) {
        const double x = -1 + k * 1e-5;
        const double xc = x > 1 ? 1 : x;
        const double e = fabs((double)trical_acos_deg((trical_real)xc) - acos((double)(trical_real)xc) * 180 / PI);
        worst = fmax(worst, e);
    }
    printf("  trical_acos_deg: largest error %.5f degrees on [-1, 1] (bound 0.005)\n", worst);
    TK_CHECK_LE(worst, 0.005);
    TK_CHECK_CLOSE(trical_acos_deg(1), 0, 0.005);
    TK_CHECK_CLOSE(trical_acos_deg(0), 90, 0.005);
    TK_CHECK_CLOSE(trical_acos_deg(-1), 180, 0.005);
    /* Outside [-1, 1] (rounding of a dot product of unit vectors): clamped. */
    TK_CHECK_CLOSE(trical_acos_deg((trical_real)1.0000001), 0, 0.005);
    TK_CHECK_CLOSE(trical_acos_deg((trical_real)-1.0000001), 180, 0.005);
}

static void test_measure(void) {
    static trical_real y[3 * 20000];
    const trical_real I[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, zero[3] = {0, 0, 0};
    trical_coverage c;
    /* Every cell's centre: all hit, nothing empty. */
    for (int k = 0; k < CELLS; k++) trical_coverage_center(k, y + 3 * k);
    trical_coverage_measure(y, CELLS, I, zero, &c);
    TK_CHECK_INT(c.cells_hit, CELLS);
    TK_CHECK_CLOSE(c.gap_deg, 0, 0);
    TK_CHECK_LE(c.residual_rms, 8 * (double)TRICAL_EPS); /* unit vectors: |M y| - 1 is rounding */
    TK_CHECK(c.direction_spread > 0.99);                 /* balanced: the mean direction is ~0 */

    /* One direction, repeated: one cell; the emptiest cell's centre is that cell's antipode,
     * about 180 degrees away less the cells' radius (the caps are 11 degrees: >= 160). */
    for (int k = 0; k < 100; k++) {
        y[3 * k] = (trical_real)0.6;
        y[3 * k + 1] = (trical_real)0.0;
        y[3 * k + 2] = (trical_real)0.8;
    }
    trical_coverage_measure(y, 100, I, zero, &c);
    TK_CHECK_INT(c.cells_hit, 1);
    TK_CHECK(c.gap_deg >= 160 && c.gap_deg <= 180);
    TK_CHECK_LE(c.direction_spread, 8 * (double)TRICAL_EPS);

    /* A 60-degree cap about +z, densely sampled: the largest empty cap is about 180 - 60 = 120
     * degrees in radius, measured between cell centres: within a cell's size (~20 degrees). */
    tk_rng r;
    tk_rng_seed(&r, 60);
    const double axis[3] = {0, 0, 1};
    for (int k = 0; k < 20000; k++) {
        double n[3];
        tk_unit_cap(&r, axis, 60 * PI / 180, n);
        for (int i = 0; i < 3; i++) y[3 * k + i] = (trical_real)(2 * n[i]); /* radius 2: M = I / 2 */
    }
    const trical_real half[3][3] = {{0.5, 0, 0}, {0, 0.5, 0}, {0, 0, 0.5}};
    trical_coverage_measure(y, 20000, half, zero, &c);
    printf("  60-degree cap: %d cells hit, largest gap %.1f degrees about (%.2f, %.2f, %.2f)\n", c.cells_hit,
           (double)c.gap_deg, (double)c.gap_direction[0], (double)c.gap_direction[1], (double)c.gap_direction[2]);
    TK_CHECK_CLOSE(c.gap_deg, 120, 20);
    TK_CHECK((double)c.gap_direction[2] < -0.95); /* the hole is around -z */
    /* A 60-degree cap holds (1 - cos 60) / 2 = 1/4 of the sphere: about 26.5 cells, more with
     * the cells its edge cuts (a ring of ~11 cells of the bands it crosses). */
    TK_CHECK(c.cells_hit >= 26 && c.cells_hit <= 26 + 18);
    TK_CHECK_LE(c.residual_rms, 8 * (double)TRICAL_EPS);
}

int main(void) {
    test_range();
    test_grid_equal_area();
    test_random_equal_area();
    test_centers();
    test_acos();
    test_measure();
    return tk_finish("test_coverage");
}
