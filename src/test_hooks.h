/**
 * @file test_hooks.h
 * @brief The residuals of gn and ml one reading at a time: the code their passes use, for the tests.
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_TEST_HOOKS_H
#define TRICAL_TEST_HOOKS_H

#include "config.h"

/**
 * gn's residual for one scaled reading z, q = [H11 H22 H33 H12 H13 H23 v1 v2 v3]
 * (symmetric H): returns r = |H z - v| - 1 and, when dr_dq is not NULL, its 9
 * derivatives (zeros where H z - v = 0). The code gn's normal equations use.
 */
trical_real trical_gn_residual(const trical_real q[9], const trical_real z[3], trical_real dr_dq[9]);

/** ml's move on the sphere: out = normalize(n + d[0] e1 + d[1] e2), [e1 e2] its tangent basis at the unit n. */
void trical_ml_retract(const trical_real n[3], const trical_real d[2], trical_real out[3]);

/**
 * ml's residual for one scaled reading z at the unit direction n,
 * q = [T11 T22 T33 T12 T13 T23 h1 h2 h3] (symmetric T): r = z - T n - h, its
 * Jacobian Jq = dr/dq and Jd = dr/dd at d = 0 for the direction moved by
 * trical_ml_retract(n, d). The code ml's passes use.
 */
void trical_ml_residual_jacobian(const trical_real q[9], const trical_real z[3], const trical_real n[3],
                                 trical_real r[3], trical_real Jq[3][9], trical_real Jd[3][2]);

#endif /* TRICAL_TEST_HOOKS_H */
