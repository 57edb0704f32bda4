/**
 * @file coverage.c
 * @brief Where the calibrated directions fall (DESIGN.md, "Judging a calibration"):
 *        the cells of an equal-area partition of the sphere that are hit, the largest
 *        empty region, how flat the directions are, and the residuals' moments, in one
 *        pass over the readings with the final calibration.
 *
 * The partition: 10 bands of z (equal area on the sphere is equal height in z,
 * Archimedes), holding 1, 6, 12, 16, 18, 18, 16, 12, 6, 1 cells of equal longitude
 * width: TRICAL_COVERAGE_CELLS = 106 cells of 4 pi / 106 sr each, about 20 x 20 degrees,
 * the two polar caps 11 degrees in radius. Band b spans z in (z[b], z[b-1]] with
 * z[b] = 1 - 2 (cells in bands 0..b) / 106; cell j of a band spans longitudes
 * [2 pi j / n, 2 pi (j + 1) / n) measured from +x toward +y.
 */
#include "config.h"
#include "linalg.h"
#include "problem.h"
#include "judge.h"

#include <string.h>

#define R(x) ((trical_real)(x))

enum { BANDS = 10 };
static const int band_cells[BANDS] = {1, 6, 12, 16, 18, 18, 16, 12, 6, 1};
/* The lower z of bands 0 .. 8 (band 9 reaches -1). */
static const trical_real band_floor[BANDS - 1] = {R(0.9811320754716981),  R(0.8679245283018868),  R(0.6415094339622642),
                                                 R(0.339622641509434),   R(0.0),                 R(-0.3396226415094339),
                                                 R(-0.6415094339622642), R(-0.8679245283018868), R(-0.9811320754716981)};

/* Every cell's centre (a unit vector: the band's middle z, the cell's middle longitude) in Q15
 * (times 32767, rounded: each entry within 1.5e-5, the direction within 0.002 degrees), half
 * the flash of floats, and the gap search's dot products in integers; then the western edges of
 * the cells of a band of n cells, j = 1 .. n - 1, as diamond angles (below) of 2 pi j / n.
 * Generated in double (cos, sin) and rounded once. */
#define Q15_ONE 32767
static const int16_t cell_center_q15[TRICAL_COVERAGE_CELLS][3] = {
    {0, 0, 32767}, {10815, 6244, 30294}, {0, 12488, 30294}, {-10815, 6244, 30294},
    {-10815, -6244, 30294}, {0, -12488, 30294}, {10815, -6244, 30294}, {20764, 5564, 24730},
    {15201, 15201, 24730}, {5564, 20764, 24730}, {-5564, 20764, 24730}, {-15201, 15201, 24730},
    {-20764, 5564, 24730}, {-20764, -5564, 24730}, {-15201, -15201, 24730}, {-5564, -20764, 24730},
    {5564, -20764, 24730}, {15201, -15201, 24730}, {20764, -5564, 24730}, {28005, 5570, 16074},
    {23741, 15863, 16074}, {15863, 23741, 16074}, {5570, 28005, 16074}, {-5570, 28005, 16074},
    {-15863, 23741, 16074}, {-23741, 15863, 16074}, {-28005, 5570, 16074}, {-28005, -5570, 16074},
    {-23741, -15863, 16074}, {-15863, -23741, 16074}, {-5570, -28005, 16074}, {5570, -28005, 16074},
    {15863, -23741, 16074}, {23741, -15863, 16074}, {28005, -5570, 16074}, {31801, 5607, 5564},
    {27965, 16146, 5564}, {20756, 24736, 5564}, {11044, 30344, 5564}, {0, 32291, 5564},
    {-11044, 30344, 5564}, {-20756, 24736, 5564}, {-27965, 16146, 5564}, {-31801, 5607, 5564},
    {-31801, -5607, 5564}, {-27965, -16146, 5564}, {-20756, -24736, 5564}, {-11044, -30344, 5564},
    {0, -32291, 5564}, {11044, -30344, 5564}, {20756, -24736, 5564}, {27965, -16146, 5564},
    {31801, -5607, 5564}, {31801, 5607, -5564}, {27965, 16146, -5564}, {20756, 24736, -5564},
    {11044, 30344, -5564}, {0, 32291, -5564}, {-11044, 30344, -5564}, {-20756, 24736, -5564},
    {-27965, 16146, -5564}, {-31801, 5607, -5564}, {-31801, -5607, -5564}, {-27965, -16146, -5564},
    {-20756, -24736, -5564}, {-11044, -30344, -5564}, {0, -32291, -5564}, {11044, -30344, -5564},
    {20756, -24736, -5564}, {27965, -16146, -5564}, {31801, -5607, -5564}, {28005, 5570, -16074},
    {23741, 15863, -16074}, {15863, 23741, -16074}, {5570, 28005, -16074}, {-5570, 28005, -16074},
    {-15863, 23741, -16074}, {-23741, 15863, -16074}, {-28005, 5570, -16074}, {-28005, -5570, -16074},
    {-23741, -15863, -16074}, {-15863, -23741, -16074}, {-5570, -28005, -16074}, {5570, -28005, -16074},
    {15863, -23741, -16074}, {23741, -15863, -16074}, {28005, -5570, -16074}, {20764, 5564, -24730},
    {15201, 15201, -24730}, {5564, 20764, -24730}, {-5564, 20764, -24730}, {-15201, 15201, -24730},
    {-20764, 5564, -24730}, {-20764, -5564, -24730}, {-15201, -15201, -24730}, {-5564, -20764, -24730},
    {5564, -20764, -24730}, {15201, -15201, -24730}, {20764, -5564, -24730}, {10815, 6244, -30294},
    {0, 12488, -30294}, {-10815, 6244, -30294}, {-10815, -6244, -30294}, {0, -12488, -30294},
    {10815, -6244, -30294}, {0, 0, -32767},
};
static const trical_real edges6[5] = {R(0.6339745962155612), R(1.3660254037844386), R(1.9999999999999998), R(2.633974596215561), R(3.366025403784439)};
static const trical_real edges12[11] = {R(0.3660254037844386), R(0.6339745962155612), R(1.0), R(1.3660254037844386), R(1.6339745962155614), R(1.9999999999999998), R(2.3660254037844384), R(2.633974596215561), R(3.0), R(3.366025403784439), R(3.633974596215561)};
static const trical_real edges16[15] = {R(0.2928932188134525), R(0.5), R(0.7071067811865475), R(1.0), R(1.2928932188134525), R(1.5), R(1.7071067811865475), R(1.9999999999999998), R(2.2928932188134525), R(2.5), R(2.707106781186547), R(3.0), R(3.2928932188134525), R(3.5), R(3.707106781186547)};
static const trical_real edges18[17] = {R(0.2668461709225007), R(0.456255668237038), R(0.6339745962155612), R(0.8501037691048549), R(1.149896230895145), R(1.3660254037844386), R(1.5437443317629618), R(1.7331538290774993), R(1.9999999999999998), R(2.2668461709225007), R(2.456255668237038), R(2.633974596215561), R(2.8501037691048547), R(3.149896230895145), R(3.3660254037844384), R(3.5437443317629618), R(3.7331538290774993)};

static const trical_real *edges_of(int n) {
    return n == 6 ? edges6 : n == 12 ? edges12 : n == 16 ? edges16 : edges18;
}

/* A monotone stand-in for atan2(y, x) in [0, 4) (the "diamond angle"): no libm. */
static trical_real diamond(trical_real x, trical_real y) {
    const trical_real s = TRICAL_FABS(x) + TRICAL_FABS(y);
    if (!(s > 0)) return 0;
    if (y >= 0) return x >= 0 ? y / s : 1 - x / s;
    return x < 0 ? 2 - y / s : 3 + x / s;
}

/* The first cell of each band. */
static const int band_first[BANDS] = {0, 1, 7, 19, 35, 53, 71, 87, 99, 105};

/* Inline for the coverage pass. The diamond angle d of a longitude is within about 0.3 cells of
 * d n / 4 cells, so the cell is found from that guess with one or two comparisons. */
static inline int coverage_cell(const trical_real u[3]) {
    int band = 0;
    while (band < BANDS - 1 && u[2] <= band_floor[band]) band++;
    const int n = band_cells[band];
    if (n == 1) return band_first[band];
    const trical_real *edges = edges_of(n); /* edges[j - 1]: the western edge of cell j */
    const trical_real d = diamond(u[0], u[1]);
    int j = (int)(d * (trical_real)n * (trical_real)0.25);
    j = j < 0 ? 0 : j > n - 1 ? n - 1 : j;
    while (j > 0 && d < edges[j - 1]) j--;
    while (j + 1 < n && d >= edges[j]) j++;
    return band_first[band] + j;
}

int trical_coverage_cell(const trical_real u[3]) { return coverage_cell(u); }

void trical_coverage_center(int cell, trical_real c[3]) {
    const int16_t *q = cell_center_q15[cell];
    const trical_real x = q[0], y = q[1], z = q[2], inv = 1 / TRICAL_SQRT(x * x + y * y + z * z);
    c[0] = x * inv; /* unit to rounding */
    c[1] = y * inv;
    c[2] = z * inv;
}

trical_real trical_acos_deg(trical_real x) {
    /* Abramowitz & Stegun 4.4.45: |error| <= 6.7e-5 rad (0.004 degrees). */
    const trical_real a = x < 0 ? -x : x > 1 ? 1 : x;
    const trical_real t = a > 1 ? 0 : TRICAL_SQRT(1 - a) *
        (R(1.5707288) + a * (R(-0.2121144) + a * (R(0.0742610) + a * R(-0.0187293))));
    const trical_real rad = x < 0 ? R(3.14159265358979323846) - t : t;
    return rad * R(57.295779513082320876798);
}

/* The calibrated direction of reading y: u = M (y - b) / |M (y - b)|; returns |M (y - b)|
 * (u untouched when it is 0). */
static trical_real unit_direction(const trical_real M[3][3], const trical_real b[3], const trical_real *y,
                                         trical_real u[3]) {
    const trical_real d[3] = {y[0] - b[0], y[1] - b[1], y[2] - b[2]};
    trical_real m[3];
    trical_mat3_vec(M, d, m);
    const trical_real norm = TRICAL_SQRT(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    if (norm > 0)
        for (int i = 0; i < 3; i++) u[i] = m[i] / norm;
    return norm;
}

/* keep: NULL (every reading), or the problem whose readings of zero weight are left out (weights.c). */
static inline int kept(const trical_problem *keep, size_t k) {
    if (!TRICAL_WITH_ROBUST || !keep) return 1; /* without robust estimation every weight is 1 */
    trical_real z[3];
    trical_problem_scaled(keep, k, z);
    return trical_weights_reading(keep, keep->samples + 3 * k, z) > 0;
}

/* Readings within this angle of a pose's first are that pose (a still device's directions lie
 * within a fraction of a degree; the cells are 20 across). */
#define TRICAL_POSE_COS ((trical_real)0.9961947) /* cos 5 degrees */

/* The static poses among the directions (leader clustering: a reading more than 5 degrees from
 * every pose so far starts one), counted when fewer than TRICAL_COVERAGE_POSES_MAX cells are
 * hit; else cells_hit, and a continuous log needs no second pass. Out of line: its poses are on
 * the stack only while it runs. */
static TRICAL_NOINLINE int coverage_poses(const trical_real *samples, size_t n, const trical_real M[3][3], const trical_real b[3],
                          const trical_problem *keep, int cells_hit) {
    if (cells_hit >= TRICAL_COVERAGE_POSES_MAX) return cells_hit;
    trical_real pose[TRICAL_COVERAGE_POSES_MAX][3];
    int poses = 0;
    for (size_t k = 0; k < n && poses < TRICAL_COVERAGE_POSES_MAX; k++) {
        const trical_real *y = samples + 3 * k;
        trical_real u[3];
        if (!kept(keep, k) || !(unit_direction(M, b, y, u) > 0)) continue;
        int near = 0;
        for (int j = 0; j < poses && !near; j++)
            near = pose[j][0] * u[0] + pose[j][1] * u[1] + pose[j][2] * u[2] > TRICAL_POSE_COS;
        if (!near) memcpy(pose[poses++], u, sizeof u);
    }
    return poses;
}

static void coverage_add(trical_coverage_sums *a, const trical_real u[3], trical_real r) {
    const trical_real rr = r * r;
    a->used++;
    a->r2 += rr;
    a->r4 += rr * rr;
    if (!u) return;
    const int cell = coverage_cell(u);
    a->hit[cell / 32] |= (uint32_t)1 << (cell % 32);
    a->cell = cell;
    TRICAL_UNROLL
    for (int i = 0, t = 0; i < 3; i++) {
        a->sum[i] += u[i];
        TRICAL_UNROLL
        for (int j = i; j < 3; j++, t++) a->S[t] += u[i] * u[j];
    }
}

/* Flatness: the scatter of the unit directions about their mean, C = S / n - mean mean^T (inv_n = 1 / n),
 * its smallest over largest eigenvalue and the eigenvector of the smallest. Out of line: its matrices
 * are off the stack while the poses are counted. */
static TRICAL_NOINLINE void flatness(const trical_coverage_sums *a, trical_real inv_n, trical_coverage *c) {
    trical_real mean[3] = {a->sum[0] * inv_n, a->sum[1] * inv_n, a->sum[2] * inv_n}, C[3][3], w[3], V[3][3];
    for (int i = 0, t = 0; i < 3; i++)
        for (int j = i; j < 3; j++, t++) C[i][j] = C[j][i] = a->S[t] * inv_n - mean[i] * mean[j];
    trical_sym3_eigen(C, w, V);
    c->planar_ratio = w[2] > 0 ? (w[0] > 0 ? w[0] / w[2] : 0) : 0;
    for (int i = 0; i < 3; i++) c->planar_normal[i] = V[i][0];
}

void trical_coverage_finish(const trical_coverage_sums *a, const trical_real *samples, size_t readings,
                            const trical_problem *keep, trical_coverage *c) {
    memset(c, 0, sizeof *c);
    memcpy(c->hit, a->hit, sizeof c->hit);
    const size_t n = a->used > 0 ? a->used : 1;
    const trical_real inv_n = 1 / (trical_real)n;
    c->residual_rms = TRICAL_SQRT(a->r2 * inv_n);
    c->residual_kurtosis = a->r2 > 0 ? a->r4 * (trical_real)n / (a->r2 * a->r2) : 0;
    /* One-sidedness weighs places, not readings: the mean of the hit cells' centres (a log that
     * rests for most of its readings after turning through the sphere is not one-sided). */
    trical_real centres[3] = {0, 0, 0};
    int hit = 0;
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++) {
        if (!(c->hit[j / 32] >> (j % 32) & 1)) continue;
        trical_real cj[3];
        trical_coverage_center(j, cj);
        for (int i = 0; i < 3; i++) centres[i] += cj[i];
        hit++;
    }
    c->direction_spread = hit > 0 ? 1 - TRICAL_SQRT(centres[0] * centres[0] + centres[1] * centres[1] +
                                                    centres[2] * centres[2]) / (trical_real)hit
                                  : 0;

    flatness(a, inv_n, c);
    trical_coverage_gap(c->hit, &c->cells_hit, &c->gap_deg, c->gap_direction);
    c->poses = coverage_poses(samples, readings, a->M, a->b, keep, c->cells_hit);
}

void trical_coverage_begin(trical_coverage_sums *a, const trical_real M[3][3], const trical_real b[3]) {
    memset(a, 0, sizeof *a);
    a->M = M;
    a->b = b;
}

int trical_coverage_reading(trical_coverage_sums *a, const trical_real y[3]) {
    trical_real u[3];
    const trical_real norm = unit_direction(a->M, a->b, y, u);
    coverage_add(a, norm > 0 ? u : NULL, norm - 1);
    return norm > 0 ? a->cell : -1;
}

/* The pass: each reading's calibrated direction and residual |M (y - b)| - 1 into the sums. */
static void measure(const trical_real *samples, size_t n, const trical_real M[3][3], const trical_real b[3],
                    const trical_problem *keep, trical_coverage *c) {
    trical_coverage_sums a;
    trical_coverage_begin(&a, M, b);
    for (size_t k = 0; k < n; k++)
        if (kept(keep, k)) trical_coverage_reading(&a, samples + 3 * k);
    trical_coverage_finish(&a, samples, n, keep, c);
}

void trical_coverage_measure(const trical_real *samples, size_t n, const trical_real M[3][3],
                             const trical_real b[3], trical_coverage *c) {
    measure(samples, n, M, b, NULL, c);
}

void trical_coverage_measure_kept(const trical_problem *p, const trical_real M[3][3], const trical_real b[3],
                                  trical_coverage *c) {
    measure(p->samples, p->n, M, b, TRICAL_WEIGHTED(p) ? p : NULL, c);
}

void trical_coverage_gap(const uint32_t hit[], int *cells_hit, trical_real *gap_deg, trical_real gap_direction[3]) {
    /* The largest empty region: the cell farthest from every hit cell. */
    /* Cosines in Q30 (Q15 times Q15): |dot| <= 32767^2 (1 + 4e-5) < 2^31. */
    int32_t worst = INT32_MAX; /* the cosine of the largest gap so far (none yet) */
    *cells_hit = 0;
    gap_direction[0] = gap_direction[1] = gap_direction[2] = 0;
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++) {
        if (hit[j / 32] >> (j % 32) & 1) {
            ++*cells_hit;
            continue;
        }
        const int16_t *cj = cell_center_q15[j];
        int32_t nearest = INT32_MIN; /* no hit cell yet */
        /* Cells j - d and j + d, d = 1, 2, ...: near in index is near on the sphere (the same or
         * the next band), so a hit cell nearer than the worst gap (j is then not the largest
         * gap: the search stops) is usually found in the first few. */
        for (int d = 1; d < TRICAL_COVERAGE_CELLS && nearest < worst; d++)
            for (int side = 0; side < 2; side++) {
                const int i = side ? j + d : j - d;
                if (i < 0 || i >= TRICAL_COVERAGE_CELLS || !(hit[i / 32] >> (i % 32) & 1)) continue;
                const int16_t *ci = cell_center_q15[i];
                const int32_t dot = (int32_t)ci[0] * cj[0] + (int32_t)ci[1] * cj[1] + (int32_t)ci[2] * cj[2];
                if (dot > nearest) nearest = dot;
            }
        if (nearest < worst) {
            worst = nearest;
            trical_coverage_center(j, gap_direction);
        }
    }
    const trical_real cosine = (trical_real)worst / ((trical_real)Q15_ONE * Q15_ONE); /* every cell hit: 0 degrees */
    *gap_deg = worst == INT32_MAX ? 0 : trical_acos_deg(cosine < -1 ? -1 : cosine > 1 ? 1 : cosine);
}

trical_real trical_coverage_ring(const trical_real *samples, size_t n, const trical_real M[3][3],
                                 const trical_real b[3], const trical_real axis[3]) {
    trical_real sum[3] = {0, 0, 0};
    size_t count = 0;
    for (int pass = 0; pass < 2; pass++) {
        trical_real mean[3] = {0, 0, 0}, p2 = 0, p4 = 0;
        if (pass == 1) {
            if (count == 0) return 0;
            for (int i = 0; i < 3; i++) mean[i] = sum[i] / (trical_real)count;
        }
        for (size_t k = 0; k < n; k++) {
            trical_real u[3];
            if (!(unit_direction(M, b, samples + 3 * k, u) > 0)) continue;
            if (pass == 0) {
                for (int i = 0; i < 3; i++) sum[i] += u[i];
                count++;
                continue;
            }
            for (int i = 0; i < 3; i++) u[i] -= mean[i];
            const trical_real along = u[0] * axis[0] + u[1] * axis[1] + u[2] * axis[2];
            const trical_real rho2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2] - along * along;
            p2 += rho2;
            p4 += rho2 * rho2;
        }
        if (pass == 1) return p4 > 0 ? p2 * p2 / (p4 * (trical_real)count) : 0;
    }
    return 0;
}

void trical_coverage_result(const trical_coverage *c, trical_result_coverage *out) {
    out->direction_spread = c->direction_spread > 0 ? c->direction_spread : 0; /* float rounding: -1e-7 */
    out->cells_hit = c->cells_hit;
    out->poses = c->poses;
    out->fraction = (trical_real)c->cells_hit / TRICAL_COVERAGE_CELLS;
    out->gap_deg = c->gap_deg;
    memcpy(out->gap_direction, c->gap_direction, sizeof c->gap_direction);
    out->planar_ratio = c->planar_ratio;
    memcpy(out->planar_normal, c->planar_normal, sizeof c->planar_normal);
}
