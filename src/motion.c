/**
 * @file motion.c
 * @brief Did the accelerometer move while it was recorded (DESIGN.md, reason `motion`)?
 *
 * An accelerometer measures gravity plus the acceleration of its own motion; only gravity has the
 * same magnitude in every orientation. Once calibrated, a sensor that only turned (however fast: a
 * tumble about its own centre) reads |M (y - b)| = 1 up to its noise, and what the calibration does
 * not fit (a nonlinearity, a rail) depends on the direction alone. A sensor that moved (held in a
 * hand, at the end of a lever arm, waved) reads the motion on top, and differently each time it
 * passes the same direction. So the measure is the spread of the calibrated magnitude among the
 * readings of one direction: the pooled within-cell standard deviation over the equal-area cells of
 * coverage.c (misfit varies little within a 20-degree cell, motion as much as anywhere), against
 * the sensor's noise, the standard deviation of the calibrated magnitude in the quietest block of
 * `window` consecutive readings (about 0.5 s: too short for a hand to move it much, and at least the
 * spread the quantisation step alone gives: result.quantization). Blocks without any spread (a stuck
 * sensor) say nothing of the noise; without a block that has one (fewer readings than a block),
 * there is no measure.
 *
 *     motion = spread / noise                        (about 1 for a sensor that only turned)
 *     motion_rms = sqrt(max(0, spread^2 - noise^2))  (fraction of the field)
 *
 * verdict.c gives the reason when both exceed their settings: a slow tumble's calibrated magnitude
 * can vary a few times its noise (the hand is not perfectly still) by a fraction of a percent, which
 * a calibration takes in its stride; a hand-held log varies by several percent.
 *
 * The residuals are those after each part's own correction (consistency.c): a sensor whose state
 * changed between parts of the log (reason inconsistent) also reads differently at one direction,
 * but not from one moment to the next. Readings that repeat the reading before exactly count
 * once, and readings of zero robust weight not at all (a robust fit of still poses joined by
 * handling leaves the handling out: reason outliers, and the calibration is the poses'). One
 * pass; the cells' sums (3 numbers a cell) are on the stack.
 */
#include "config.h"
#include "problem.h"
#include "judge.h"

#include <string.h>

void trical_motion_measure(const trical_problem *p, const trical_estimate *e, const trical_parts *parts,
                           size_t window, trical_result *r) {
    r->motion.ratio = r->motion.rms = r->motion.noise = 0;
    if (window < 2) return;
    trical_real cell_sum[TRICAL_COVERAGE_CELLS], cell_sq[TRICAL_COVERAGE_CELLS];
    size_t cell_n[TRICAL_COVERAGE_CELLS];
    memset(cell_sum, 0, sizeof cell_sum);
    memset(cell_sq, 0, sizeof cell_sq);
    memset(cell_n, 0, sizeof cell_n);
    trical_real block_sum = 0, block_sq = 0, quietest = (trical_real)INFINITY, first = 0;
    size_t in_block = 0;
    trical_parts_cursor at = {0, 0};
    for (size_t k = 0; k < p->n; k++) {
        trical_real res, u[3];
        if (!(trical_parts_residual(p, e, parts, k, &at, &res, u) > 0)) continue;
        const int cell = trical_coverage_cell(u);
        cell_n[cell]++; /* residuals are near 0: plain sums keep their digits */
        cell_sum[cell] += res;
        cell_sq[cell] += res * res;
        if (in_block == 0) first = res;
        block_sum += res - first;
        block_sq += (res - first) * (res - first);
        if (++in_block < window) continue;
        const trical_real var = (block_sq - block_sum * block_sum / (trical_real)window) / (trical_real)(window - 1);
        if (var > 0 && var < quietest) quietest = var;
        block_sum = block_sq = 0;
        in_block = 0;
    }
    trical_real within = 0;
    size_t dof = 0;
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++) {
        if (cell_n[j] < 2) continue;
        const trical_real v = cell_sq[j] - cell_sum[j] * cell_sum[j] / (trical_real)cell_n[j];
        within += v > 0 ? v : 0;
        dof += cell_n[j] - 1;
    }
    if (dof == 0 || !isfinite(quietest)) return; /* no block with a spread: no noise to judge against */
    within /= (trical_real)dof;
    trical_real noise2 = quietest;
    noise2 = noise2 > r->residuals.quantization * r->residuals.quantization ? noise2 : r->residuals.quantization * r->residuals.quantization;
    if (!(noise2 > 0)) return;
    r->motion.noise = TRICAL_SQRT(noise2);
    r->motion.ratio = TRICAL_SQRT(within / noise2);
    r->motion.rms = within > noise2 ? TRICAL_SQRT(within - noise2) : 0;
}
