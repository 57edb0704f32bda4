/**
 * @file normal.h
 * @brief Normal equations summed lane by lane over the readings (9 parameters, packed).
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_NORMAL_H
#define TRICAL_NORMAL_H

#include "config.h"

#define TRICAL_NORMAL_P 9 /* parameters of gn and of the ellipsoid fit */
#define TRICAL_NORMAL_TRI (TRICAL_NORMAL_P * (TRICAL_NORMAL_P + 1) / 2)

/** Sums of d d^T (upper triangle, row by row) and of d r, lane by lane. */
typedef struct {
    trical_real dd[TRICAL_NORMAL_TRI][TRICAL_LANES];
    trical_real dr[TRICAL_NORMAL_P][TRICAL_LANES];
} trical_normal;

/** Adds one block: rows d[.][l] with right-hand sides r[l] (zeros in unused lanes). */

static inline void trical_normal_add(trical_normal *ne, const trical_real d[TRICAL_NORMAL_P][TRICAL_LANES],
                                     const trical_real r[TRICAL_LANES]) {
    TRICAL_UNROLL
    for (int i = 0, t = 0; i < TRICAL_NORMAL_P; i++) {
        for (int l = 0; l < TRICAL_LANES; l++) ne->dr[i][l] += d[i][l] * r[l];
        TRICAL_UNROLL
        for (int j = i; j < TRICAL_NORMAL_P; j++, t++)
            for (int l = 0; l < TRICAL_LANES; l++) ne->dd[t][l] += d[i][l] * d[j][l];
    }
}

/**
 * Adds two blocks (rows d, right-hand sides r; then e, s) in one sweep over the sums: on a
 * one-lane microcontroller build each sum is loaded and stored once for two readings
 * (measured under QEMU: a fifth fewer instructions for gn's pass than two trical_normal_add()).
 */
static inline void trical_normal_add2(trical_normal *ne, const trical_real d[TRICAL_NORMAL_P][TRICAL_LANES],
                                      const trical_real r[TRICAL_LANES],
                                      const trical_real e[TRICAL_NORMAL_P][TRICAL_LANES],
                                      const trical_real s[TRICAL_LANES]) {
    TRICAL_UNROLL
    for (int i = 0, t = 0; i < TRICAL_NORMAL_P; i++) {
        for (int l = 0; l < TRICAL_LANES; l++) {
            const trical_real sum = ne->dr[i][l] + d[i][l] * r[l]; /* two multiply-adds, one load and store */
            ne->dr[i][l] = sum + e[i][l] * s[l];
        }
        TRICAL_UNROLL
        for (int j = i; j < TRICAL_NORMAL_P; j++, t++)
            for (int l = 0; l < TRICAL_LANES; l++) {
                const trical_real sum = ne->dd[t][l] + d[i][l] * d[j][l];
                ne->dd[t][l] = sum + e[i][l] * e[j][l];
            }
    }
}

/** The lanes added: A = sum d d^T (9x9, packed) and b = sum d r. */
void trical_normal_sum(const trical_normal *ne, trical_real A[TRICAL_NORMAL_TRI], trical_real b[TRICAL_NORMAL_P]);

/** Sum of the lanes of x. */
static inline trical_real trical_lanes_sum(const trical_real x[TRICAL_LANES]) {
    trical_real s = 0;
    for (int l = 0; l < TRICAL_LANES; l++) s += x[l];
    return s;
}

#endif /* TRICAL_NORMAL_H */
