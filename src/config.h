/**
 * @file config.h
 * @brief The build's configuration: trical_real's epsilon and functions, the optional parts
 *        (TRICAL_WITH_*), and the pass attributes (lanes, dispatch, unrolling, inlining).
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_CONFIG_H
#define TRICAL_CONFIG_H

#include "trical.h"

#include <float.h>
#include <math.h>
#include <stdint.h>

#if defined(TRICAL_USE_FLOAT)
#define TRICAL_EPS FLT_EPSILON
/* A core without a floating-point unit (Cortex-M0/M0+, soft float): the C library's sqrtf sets
 * errno for a negative argument, and newlib's errno brings a 1 KB reentrancy block into RAM;
 * trical_sqrtf (linalg.c) is the same correctly rounded square root without errno. With an FPU
 * (-fno-math-errno, cmake/arm-none-eabi.cmake) sqrtf is one instruction. TRICAL_SOFT_SQRT=0 or 1
 * overrides the choice. */
#ifndef TRICAL_SOFT_SQRT
#if defined(__arm__) && !defined(__ARM_FP)
#define TRICAL_SOFT_SQRT 1
#else
#define TRICAL_SOFT_SQRT 0
#endif
#endif
#if TRICAL_SOFT_SQRT
float trical_sqrtf(float x);
#define TRICAL_SQRT trical_sqrtf
#else
#define TRICAL_SQRT sqrtf
#endif
#define TRICAL_FABS fabsf
#else
#define TRICAL_EPS DBL_EPSILON
#define TRICAL_SQRT sqrt
#define TRICAL_FABS fabs
#endif

/* ------------------------------------------------------- optional parts */

/* Parts of the pipeline a firmware may leave out (CMake options of the same names; 1 by default).
 * What each saves on the Cortex-M4F, in bytes and instructions, is in docs/c-and-firmware.md
 * ("Compile-time options"), measured by examples/firmware/run-qemu.sh --options.
 *   TRICAL_WITH_ROBUST  robust estimation (weights.c); without it settings.robust.mode = 1 is
 *                       TRICAL_ERROR_INVALID_SETTINGS, and no pass tests for weights
 *   TRICAL_WITH_MOTION  the accelerometer log's motion measure (static.c) in trical_calibrate;
 *                       without it result.motion is 0 and the reason `motion` is never given
 *                       (the static detector itself is still there for the firmware that calls it)
 *   TRICAL_WITH_UPPER_TRIANGULAR  the upper-triangular canonical form; without it settings
 *                       canonical = 1 is TRICAL_ERROR_INVALID_SETTINGS (the symmetric form only)
 *   TRICAL_WITH_SMALL_MODELS  the diagonal and offset models; without it settings model is full
 *                       or auto (= full: a log that does not determine the full model is refused
 *                       as undetermined, where auto would have taken a smaller model)
 *   TRICAL_WITH_CLIPPING  the reason `clipping` (clipping.c: readings piled at a rail, the inward
 *                       bias of a rail without a pile); without it result.clipping is 0 and a
 *                       clipped log reads good where it would read usable (clipping never refuses)
 *   TRICAL_WITH_SETTINGS_CHECK  trical_calibrate checks every setting's range and rule; without it
 *                       only what memory safety needs (the enumerations, the method held, the
 *                       number of parts, robust.mode): the firmware passes settings made by
 *                       trical_settings_default and changed knowingly
 *   TRICAL_WITH_TRACE   the cost trace (trical_calibrate's trace argument); without it it stays empty
 *   TRICAL_WITH_HEADING the magnetometer's expected heading error (heading.c) in trical_calibrate;
 *                       without it result.heading is 0 (dip_source TRICAL_DIP_NONE) and the reason
 *                       `heading` is never given
 * Each is tested as a constant, so the compiler drops what it guards and the linker the files
 * only it calls. */
#ifndef TRICAL_WITH_ROBUST
#define TRICAL_WITH_ROBUST 1
#endif
#ifndef TRICAL_WITH_MOTION
#define TRICAL_WITH_MOTION 1
#endif
#ifndef TRICAL_WITH_UPPER_TRIANGULAR
#define TRICAL_WITH_UPPER_TRIANGULAR 1
#endif
#ifndef TRICAL_WITH_SMALL_MODELS
#define TRICAL_WITH_SMALL_MODELS 1
#endif
#ifndef TRICAL_WITH_CLIPPING
#define TRICAL_WITH_CLIPPING 1
#endif
#ifndef TRICAL_WITH_SETTINGS_CHECK
#define TRICAL_WITH_SETTINGS_CHECK 1
#endif
#ifndef TRICAL_WITH_TRACE
#define TRICAL_WITH_TRACE 1
#endif

/** The model a computation uses: model itself, or the full model in a build without the small ones
 *  (TRICAL_WITH_SMALL_MODELS 0, where settings model is full or auto): a constant there, so that the
 *  diagonal and offset models' branches are not compiled. */
#define TRICAL_MODEL_HELD(model) (TRICAL_WITH_SMALL_MODELS ? (model) : TRICAL_MODEL_FULL)
#ifndef TRICAL_WITH_HEADING
#define TRICAL_WITH_HEADING 1
#endif

/* Passes over the readings go in blocks of TRICAL_LANES (trical.h), reading k0 + l in lane l. */
#if TRICAL_LANES < 1
#error "TRICAL_LANES must be at least 1"
#endif

/* A pass over the readings: also compiled for AVX2 and AVX-512, the variant picked when the
 * library loads, where CMake found target_clones (TRICAL_DISPATCH). Same bits in every variant. */
#if defined(TRICAL_HAVE_TARGET_CLONES)
#define TRICAL_PASS __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define TRICAL_PASS
#endif

/* A function kept out of line, so that its stack frame is live only while it runs (calibrate.c:
 * the estimate's and the judgment's locals are not on the stack at once). */
#if defined(__GNUC__)
#define TRICAL_NOINLINE __attribute__((noinline))
#else
#define TRICAL_NOINLINE
#endif

/* A short loop of a pass, unrolled by GCC even at -Os: on a one-lane microcontroller build its
 * body then runs without loop overhead (measured under QEMU: a third fewer instructions for gn's
 * normal-equation update, and the blocks' and the coverage sums' three axes). A firmware short
 * of flash builds with -DTRICAL_UNROLL= (empty): 1.1 KB less, 40 % more instructions (README). */
#if !defined(TRICAL_UNROLL)
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 8
#define TRICAL_UNROLL _Pragma("GCC unroll 9")
#else
#define TRICAL_UNROLL
#endif
#endif

/* The body of a pass shared by several TRICAL_PASS functions: inlined into each (and so
 * compiled for each of their instruction sets), not called. */
#if defined(__GNUC__)
#define TRICAL_PASS_BODY static inline __attribute__((always_inline))
#else
#define TRICAL_PASS_BODY static inline
#endif

#endif /* TRICAL_CONFIG_H */
