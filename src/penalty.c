/**
 * @file penalty.c
 * @brief The two penalty functions and their gradients: J of eq. 11 (the
 *        paper's quadratic formulation) and J0 of eq. 7 (the quartic baseline).
 *
 * Gradients are the corrected ones of NOTES.md; with row-major vec(.) the
 * Kronecker factors of the printed dJ/dvec(H) swap (erratum 3):
 *   dJ/dH    =  2 sum_k r_k z_k^T,          r_k = H z_k - n_k - v
 *   dJ/dv    = -2 sum_k r_k
 *   dJ/dn_k  = -2 r_k + 4 lambda (|n_k|^2 - 1) n_k                  (erratum 1)
 *   dJ0/dT   = -2 sum_k e_k n_k^T,          e_k = z_k - T n_k - h
 *   dJ0/dh   = -2 sum_k e_k
 *   dJ0/dn_k = -2 T^T e_k + 4 lambda (|n_k|^2 - 1) n_k              (erratum 2)
 */
#include "linalg.h"
#include "problem.h"
#include "descent.h"

#include <string.h>

trical_real trical_cost_j(const trical_problem *p, trical_real lambda, const trical_real params[12],
                          const trical_real *n_dirs, trical_real *grad) {
    const trical_real *H = params, *v = params + 9;
    trical_real cost = 0;
    if (grad) memset(grad, 0, 12 * sizeof *grad);
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3], r[3];
        const trical_real *nk = n_dirs + 3 * k;
        trical_problem_scaled(p, k, z);
        for (int i = 0; i < 3; i++) r[i] = H[3 * i] * z[0] + H[3 * i + 1] * z[1] + H[3 * i + 2] * z[2] - nk[i] - v[i];
        trical_real c = nk[0] * nk[0] + nk[1] * nk[1] + nk[2] * nk[2] - 1;
        cost += r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + lambda * c * c;
        if (grad) {
            trical_real *gn = grad + 12 + 3 * k;
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) grad[3 * i + j] += 2 * r[i] * z[j];
                grad[9 + i] -= 2 * r[i];
                gn[i] = -2 * r[i] + 4 * lambda * c * nk[i];
            }
        }
    }
    return cost;
}

trical_real trical_cost_j0(const trical_problem *p, trical_real lambda, const trical_real params[12],
                           const trical_real *n_dirs, trical_real *grad) {
    const trical_real *T = params, *h = params + 9;
    trical_real cost = 0;
    if (grad) memset(grad, 0, 12 * sizeof *grad);
    for (size_t k = 0; k < p->n; k++) {
        trical_real z[3], e[3];
        const trical_real *nk = n_dirs + 3 * k;
        trical_problem_scaled(p, k, z);
        for (int i = 0; i < 3; i++) e[i] = z[i] - T[3 * i] * nk[0] - T[3 * i + 1] * nk[1] - T[3 * i + 2] * nk[2] - h[i];
        trical_real c = nk[0] * nk[0] + nk[1] * nk[1] + nk[2] * nk[2] - 1;
        cost += e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + lambda * c * c;
        if (grad) {
            trical_real *gn = grad + 12 + 3 * k;
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++) grad[3 * i + j] -= 2 * e[i] * nk[j];
                grad[9 + i] -= 2 * e[i];
            }
            for (int j = 0; j < 3; j++)
                gn[j] = -2 * (T[j] * e[0] + T[3 + j] * e[1] + T[6 + j] * e[2]) + 4 * lambda * c * nk[j];
        }
    }
    return cost;
}

trical_status trical_params_invert(const trical_real in[12], trical_real out[12]) {
    trical_real a[3][3], ainv[3][3];
    memcpy(a, in, sizeof a);
    trical_status st = trical_mat3_inverse(a, ainv);
    if (st != TRICAL_OK) return st;
    trical_real vec[3];
    trical_mat3_vec(ainv, in + 9, vec);
    memcpy(out, ainv, sizeof ainv);
    memcpy(out + 9, vec, sizeof vec);
    return TRICAL_OK;
}
