/**
 * @file clipping.c
 * @brief Readings stuck at an ADC's rails (DESIGN.md, reason `clipping`).
 *
 * A saturated axis reports its extreme value for every reading beyond it, so readings
 * pile up at exactly that value. Per axis and per extreme (its minimum and its maximum
 * over the readings): when at least TRICAL_CLIP_MIN readings equal the extreme exactly
 * and they outnumber the readings in the band within 1 % of the axis' range next to it,
 * they are counted as clipped. A continuous distribution has few readings at exactly its
 * extreme (quantised data: about one step's worth), fewer than in a band 1 % of the range
 * wide unless the data have under 100 distinct values across the range; a rail holds
 * every reading beyond it. One pass over the readings (the ranges come from problem.c's).
 */
#include "trical_internal.h"

#define TRICAL_CLIP_MIN 3

size_t trical_clipping_count(const trical_problem *p) {
    unsigned char rail[3][2];
    return trical_clipping_rails(p, rail);
}

size_t trical_clipping_rails(const trical_problem *p, unsigned char rail[3][2]) {
    const trical_real *lo = p->lo, *hi = p->hi;
    size_t at[3][2] = {{0}}, near[3][2] = {{0}};
    trical_real band[3], lo_band[3], hi_band[3];
    for (int i = 0; i < 3; i++) {
        band[i] = (hi[i] - lo[i]) / 100;
        lo_band[i] = lo[i] + band[i];
        hi_band[i] = hi[i] - band[i];
    }
    /* Most readings are inside both bands: two comparisons an axis. */
    for (size_t k = 0; k < p->n; k++)
        for (int i = 0; i < 3; i++) {
            const trical_real y = p->samples[3 * k + i];
            if (y <= lo_band[i]) {
                if (y == lo[i])
                    at[i][0]++;
                else
                    near[i][0]++;
            }
            if (y >= hi_band[i]) {
                if (y == hi[i])
                    at[i][1]++;
                else
                    near[i][1]++;
            }
        }
    size_t clipped = 0;
    for (int i = 0; i < 3; i++)
        for (int s = 0; s < 2; s++) {
            rail[i][s] = band[i] > 0 && at[i][s] >= TRICAL_CLIP_MIN && at[i][s] > near[i][s];
            if (rail[i][s]) clipped += at[i][s];
        }
    return clipped;
}
