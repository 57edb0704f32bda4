/**
 * @file solvers.c
 * @brief The solver table: which methods this build of the library holds.
 *
 * Firmware links only what it uses: a solver left out here is not referenced, so its
 * object file (and, for paper and quartic, descent.c and penalty.c) stays out of the
 * image. Choose at build time with TRICAL_WITH_<METHOD> = 0 or 1 (all 1 by default;
 * CMake options of the same names). A method left out is refused by trical_calibrate()
 * as TRICAL_ERROR_INVALID_SETTINGS, and trical_workspace_size() returns 0 for it. ml
 * calls gn's solve, so TRICAL_WITH_ML links solver_gn.c too.
 */
#include "solver.h"

#ifndef TRICAL_WITH_PAPER
#define TRICAL_WITH_PAPER 1
#endif
#ifndef TRICAL_WITH_QUARTIC
#define TRICAL_WITH_QUARTIC 1
#endif
#ifndef TRICAL_WITH_ELLIPSOID
#define TRICAL_WITH_ELLIPSOID 1
#endif
#ifndef TRICAL_WITH_GN
#define TRICAL_WITH_GN 1
#endif
#ifndef TRICAL_WITH_ML
#define TRICAL_WITH_ML 1
#endif

#if !(TRICAL_WITH_PAPER || TRICAL_WITH_QUARTIC || TRICAL_WITH_ELLIPSOID || TRICAL_WITH_GN || TRICAL_WITH_ML)
#error "every solver is left out (TRICAL_WITH_* = 0): keep at least one"
#endif

static const trical_solver *const solvers[] = {
#if TRICAL_WITH_PAPER
    &trical_solver_paper,
#endif
#if TRICAL_WITH_QUARTIC
    &trical_solver_quartic,
#endif
#if TRICAL_WITH_ELLIPSOID
    &trical_solver_ellipsoid,
#endif
#if TRICAL_WITH_GN
    &trical_solver_gn,
#endif
#if TRICAL_WITH_ML
    &trical_solver_ml,
#endif
};

const trical_solver *trical_solver_find(trical_method method) {
    for (size_t i = 0; i < sizeof solvers / sizeof solvers[0]; i++)
        if (solvers[i]->method == method) return solvers[i];
    return NULL;
}
