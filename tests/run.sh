#!/usr/bin/env bash
# The whole test suite: the C core in its four builds (double, float, double
# under AddressSanitizer + UndefinedBehaviorSanitizer, and the judged firmware's
# configuration under them too), then the Python package (installed with its
# test extras) under pytest.
#
#   bash tests/run.sh            everything
#   TRICAL_SKIP_PYTHON=1 ...     C only
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${TRICAL_BUILD_DIR:-"$root/build/test"}
jobs=$(nproc 2>/dev/null || echo 2)
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)

run_c() {
    local name=$1
    shift
    echo "== C core: $name"
    cmake -S "$root" -B "$build/$name" "${generator[@]}" "$@" >/dev/null
    cmake --build "$build/$name" -j "$jobs"
    ctest --test-dir "$build/$name" --output-on-failure -j "$jobs" ${ctest_only:+-R "$ctest_only"}
}
ctest_only=""

run_c double -DCMAKE_BUILD_TYPE=Release -DTRICAL_REAL=double
# The float build also takes the one-lane summation and the square root of a core without an FPU
# (trical_sqrtf, TRICAL_SOFT_SQRT), leaves out robust estimation and the motion
# measure (the microcontroller's settings: examples/firmware), and the unrolling (a firmware
# short of flash: README, "On a microcontroller").
run_c float -DCMAKE_BUILD_TYPE=Release -DTRICAL_REAL=float "-DCMAKE_C_FLAGS=-DTRICAL_LANES=1 -DTRICAL_UNROLL= -DTRICAL_SOFT_SQRT=1" \
    -DTRICAL_WITH_ROBUST=OFF -DTRICAL_WITH_MOTION=OFF
# The sanitizer build also takes the plain code path (no AVX variants, -O0).
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    run_c sanitize -DCMAKE_BUILD_TYPE=Debug -DTRICAL_SANITIZE=ON -DTRICAL_DISPATCH=OFF

# The judged firmware's build (robust estimation, the motion measure and the parts of
# src/config.h's "Compile-time options" left out: docs/c-and-firmware.md), under the sanitizers:
# test_options checks what such a build accepts and reports; the tests that do not use a part
# left out run too, and the fuzzers' corpora (settings unchecked but for memory safety).
ctest_only="^(test_options|test_heading|test_align|test_noise|test_recovery|test_coverage|test_stream|test_fit_unjudged|test_linalg|fuzz_corpus|fuzz_scan_corpus)$" \
    ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    run_c judged -DCMAKE_BUILD_TYPE=Debug -DTRICAL_SANITIZE=ON -DTRICAL_DISPATCH=OFF -DTRICAL_WITH_ROBUST=OFF \
    -DTRICAL_WITH_MOTION=OFF -DTRICAL_WITH_UPPER_TRIANGULAR=OFF \
    -DTRICAL_WITH_SMALL_MODELS=OFF -DTRICAL_WITH_CLIPPING=OFF -DTRICAL_WITH_SETTINGS_CHECK=OFF -DTRICAL_WITH_TRACE=OFF \
    -DTRICAL_WITH_HEADING=OFF

echo "== C core: the same bits from the optimised, vector-dispatched build and the plain -O0 one"
for name in double sanitize; do
    mkdir -p "$build/vectors-$name"
    "$build/$name/tests/c/make_vectors" write "$build/vectors-$name" >/dev/null
done
diff -r "$build/vectors-double" "$build/vectors-sanitize"
echo "ok: every vector file is identical"

echo "== C core: no heap, no printf in the library object"
if nm "$build/double/libtrical.a" | grep -E ' U (malloc|calloc|realloc|free|printf|fprintf|puts|putchar)$'; then
    echo "libtrical.a references allocation or printing" >&2
    exit 1
fi
echo "ok: libtrical.a references none of malloc/calloc/realloc/free/printf"

[ "${TRICAL_SKIP_PYTHON:-0}" = 1 ] && exit 0
echo "== Python package"
python3 -m pip install --quiet "$root[test]"
(cd "$root" && python3 -m pytest -q tests/python)
