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
#include "trical_internal.h"

#include <string.h>

#define R(x) ((trical_real)(x))

enum { BANDS = 10 };
static const int band_cells[BANDS] = {1, 6, 12, 16, 18, 18, 16, 12, 6, 1};
/* The lower z of bands 0 .. 8 (band 9 reaches -1). */
static const trical_real band_floor[BANDS - 1] = {R(0.9811320754716981),  R(0.8679245283018868),  R(0.6415094339622642),
                                                 R(0.339622641509434),   R(0.0),                 R(-0.3396226415094339),
                                                 R(-0.6415094339622642), R(-0.8679245283018868), R(-0.9811320754716981)};

/* cos, sin of 2 pi j / n: the cells' western edges. */
static const trical_real ring6[6][2] = {
    {R(1.0), R(0.0)}, {R(0.5000000000000001), R(0.8660254037844386)}, {R(-0.4999999999999998), R(0.8660254037844387)},
    {R(-1.0), R(0.0)}, {R(-0.5000000000000004), R(-0.8660254037844384)}, {R(0.5000000000000001), R(-0.8660254037844386)}};
static const trical_real ring12[12][2] = {
    {R(1.0), R(0.0)}, {R(0.8660254037844387), R(0.49999999999999994)}, {R(0.5000000000000001), R(0.8660254037844386)},
    {R(0.0), R(1.0)}, {R(-0.4999999999999998), R(0.8660254037844387)}, {R(-0.8660254037844387), R(0.49999999999999994)},
    {R(-1.0), R(0.0)}, {R(-0.8660254037844388), R(-0.4999999999999997)}, {R(-0.5000000000000004), R(-0.8660254037844384)},
    {R(0.0), R(-1.0)}, {R(0.5000000000000001), R(-0.8660254037844386)}, {R(0.8660254037844384), R(-0.5000000000000004)}};
static const trical_real ring16[16][2] = {
    {R(1.0), R(0.0)}, {R(0.9238795325112867), R(0.3826834323650898)}, {R(0.7071067811865476), R(0.7071067811865475)},
    {R(0.38268343236508984), R(0.9238795325112867)}, {R(0.0), R(1.0)}, {R(-0.3826834323650897), R(0.9238795325112867)},
    {R(-0.7071067811865475), R(0.7071067811865476)}, {R(-0.9238795325112867), R(0.3826834323650899)}, {R(-1.0), R(0.0)},
    {R(-0.9238795325112868), R(-0.38268343236508967)}, {R(-0.7071067811865477), R(-0.7071067811865475)}, {R(-0.38268343236509034), R(-0.9238795325112865)},
    {R(0.0), R(-1.0)}, {R(0.38268343236509), R(-0.9238795325112866)}, {R(0.7071067811865474), R(-0.7071067811865477)},
    {R(0.9238795325112865), R(-0.3826834323650904)}};
static const trical_real ring18[18][2] = {
    {R(1.0), R(0.0)}, {R(0.9396926207859084), R(0.3420201433256687)}, {R(0.766044443118978), R(0.6427876096865393)},
    {R(0.5000000000000001), R(0.8660254037844386)}, {R(0.17364817766693041), R(0.984807753012208)}, {R(-0.1736481776669303), R(0.984807753012208)},
    {R(-0.4999999999999998), R(0.8660254037844387)}, {R(-0.7660444431189779), R(0.6427876096865395)}, {R(-0.9396926207859083), R(0.3420201433256689)},
    {R(-1.0), R(0.0)}, {R(-0.9396926207859084), R(-0.34202014332566866)}, {R(-0.7660444431189783), R(-0.6427876096865389)},
    {R(-0.5000000000000004), R(-0.8660254037844384)}, {R(-0.17364817766693033), R(-0.984807753012208)}, {R(0.17364817766692997), R(-0.9848077530122081)},
    {R(0.49999999999999933), R(-0.866025403784439)}, {R(0.7660444431189778), R(-0.6427876096865396)}, {R(0.9396926207859084), R(-0.3420201433256686)}};

static const trical_real (*ring_of(int n))[2] {
    return n == 6 ? ring6 : n == 12 ? ring12 : n == 16 ? ring16 : ring18;
}

/* A monotone stand-in for atan2(y, x) in [0, 4) (the "diamond angle"): no libm. */
static trical_real diamond(trical_real x, trical_real y) {
    const trical_real s = TRICAL_FABS(x) + TRICAL_FABS(y);
    if (!(s > 0)) return 0;
    if (y >= 0) return x >= 0 ? y / s : 1 - x / s;
    return x < 0 ? 2 - y / s : 3 + x / s;
}

int trical_coverage_cell(const trical_real u[3]) {
    int band = 0, first = 0;
    while (band < BANDS - 1 && u[2] <= band_floor[band]) first += band_cells[band++];
    const int n = band_cells[band];
    if (n == 1) return first;
    const trical_real(*ring)[2] = ring_of(n);
    const trical_real d = diamond(u[0], u[1]);
    int j = 0;
    while (j + 1 < n && d >= diamond(ring[j + 1][0], ring[j + 1][1])) j++;
    return first + j;
}

void trical_coverage_center(int cell, trical_real c[3]) {
    int band = 0, first = 0;
    while (band < BANDS - 1 && cell >= first + band_cells[band]) first += band_cells[band++];
    const trical_real top = band == 0 ? 1 : band_floor[band - 1], bottom = band == BANDS - 1 ? -1 : band_floor[band];
    const int n = band_cells[band], j = cell - first;
    c[2] = (top + bottom) / 2; /* the band's middle in z: half its area on either side */
    if (n == 1) {
        c[0] = c[1] = 0;
        c[2] = band == 0 ? 1 : -1;
        return;
    }
    const trical_real(*ring)[2] = ring_of(n);
    const trical_real mx = ring[j][0] + ring[(j + 1) % n][0], my = ring[j][1] + ring[(j + 1) % n][1];
    const trical_real rho = TRICAL_SQRT(1 - c[2] * c[2]) / TRICAL_SQRT(mx * mx + my * my);
    c[0] = mx * rho;
    c[1] = my * rho;
}

trical_real trical_acos_deg(trical_real x) {
    /* Abramowitz & Stegun 4.4.45: |error| <= 6.7e-5 rad (0.004 degrees). */
    const trical_real a = x < 0 ? -x : x > 1 ? 1 : x;
    const trical_real t = a > 1 ? 0 : TRICAL_SQRT(1 - a) *
        (R(1.5707288) + a * (R(-0.2121144) + a * (R(0.0742610) + a * R(-0.0187293))));
    const trical_real rad = x < 0 ? R(3.14159265358979323846) - t : t;
    return rad * R(57.295779513082320876798);
}

void trical_coverage_measure(const trical_real *samples, size_t n, const trical_real M[3][3],
                             const trical_real b[3], trical_coverage *c) {
    memset(c, 0, sizeof *c);
    trical_real sum[3] = {0, 0, 0}, S[3][3] = {{0}}, r2 = 0, r4 = 0;
    for (size_t k = 0; k < n; k++) {
        const trical_real *y = samples + 3 * k;
        const trical_real d[3] = {y[0] - b[0], y[1] - b[1], y[2] - b[2]};
        trical_real m[3];
        trical_mat3_vec(M, d, m);
        const trical_real norm = TRICAL_SQRT(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        const trical_real r = norm - 1, rr = r * r;
        r2 += rr;
        r4 += rr * rr;
        if (!(norm > 0)) continue;
        const trical_real u[3] = {m[0] / norm, m[1] / norm, m[2] / norm};
        const int cell = trical_coverage_cell(u);
        c->hit[cell / 32] |= (uint32_t)1 << (cell % 32);
        for (int i = 0; i < 3; i++) {
            sum[i] += u[i];
            for (int j = i; j < 3; j++) S[i][j] += u[i] * u[j];
        }
    }
    const trical_real inv_n = 1 / (trical_real)n;
    c->residual_rms = TRICAL_SQRT(r2 * inv_n);
    c->residual_kurtosis = r2 > 0 ? r4 * (trical_real)n / (r2 * r2) : 0;
    c->direction_spread = 1 - TRICAL_SQRT(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]) * inv_n;

    /* Flatness: the scatter of the unit directions about their mean. */
    trical_real mean[3] = {sum[0] * inv_n, sum[1] * inv_n, sum[2] * inv_n}, C[3][3], w[3], V[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++) C[i][j] = C[j][i] = S[i][j] * inv_n - mean[i] * mean[j];
    trical_sym3_eigen(C, w, V);
    c->planar_ratio = w[2] > 0 ? (w[0] > 0 ? w[0] / w[2] : 0) : 0;
    for (int i = 0; i < 3; i++) c->planar_normal[i] = V[i][0];

    trical_coverage_gap(c->hit, &c->cells_hit, &c->gap_deg, c->gap_direction);
}

void trical_coverage_gap(const uint32_t hit[], int *cells_hit, trical_real *gap_deg, trical_real gap_direction[3]) {
    /* The largest empty region: the cell farthest from every hit cell. */
    trical_real worst = 2; /* cosine of the largest gap so far */
    *cells_hit = 0;
    gap_direction[0] = gap_direction[1] = gap_direction[2] = 0;
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++) {
        if (hit[j / 32] >> (j % 32) & 1) {
            ++*cells_hit;
            continue;
        }
        trical_real cj[3], nearest = -1;
        trical_coverage_center(j, cj);
        for (int i = 0; i < TRICAL_COVERAGE_CELLS; i++) {
            if (!(hit[i / 32] >> (i % 32) & 1)) continue;
            trical_real ci[3];
            trical_coverage_center(i, ci);
            const trical_real dot = ci[0] * cj[0] + ci[1] * cj[1] + ci[2] * cj[2];
            if (dot > nearest) nearest = dot;
        }
        if (nearest < worst) {
            worst = nearest;
            memcpy(gap_direction, cj, sizeof cj);
        }
    }
    *gap_deg = worst > 1 ? 0 : trical_acos_deg(worst);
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
            const trical_real *y = samples + 3 * k;
            const trical_real d[3] = {y[0] - b[0], y[1] - b[1], y[2] - b[2]};
            trical_real m[3];
            trical_mat3_vec(M, d, m);
            const trical_real norm = TRICAL_SQRT(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
            if (!(norm > 0)) continue;
            trical_real u[3] = {m[0] / norm, m[1] / norm, m[2] / norm};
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
