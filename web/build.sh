#!/usr/bin/env bash
# Builds web/trical.wasm.gz from the C core's sources (src/*.c, the same files every other build
# compiles) and the page's glue (web/src/trical_wasm.c, entry points only) with Debian's clang for
# WebAssembly: clang-14 (or clang), lld-14 (wasm-ld), wasi-libc and libclang-rt-14-dev-wasm32; no
# emscripten. The module is sent gzip'd whatever the server (python -m http.server compresses nothing)
# and the page inflates it (DecompressionStream, web/trical.js): 48 KB on the wire instead of 116 KB.
#
#   bash web/build.sh        prints the sizes of trical.wasm and trical.wasm.gz
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cc=${TRICAL_WASM_CC:-}
if [ -z "$cc" ]; then
    for c in clang-14 clang-15 clang-16 clang; do
        if command -v "$c" >/dev/null 2>&1; then cc=$c; break; fi
    done
fi
[ -n "$cc" ] || { echo "web/build.sh: no clang found (apt-get install clang-14)" >&2; exit 1; }
sysroot=${WASI_SYSROOT:-/usr}
if [ ! -f "$sysroot/lib/wasm32-wasi/libc.a" ]; then
    echo "web/build.sh: wasi-libc not found under $sysroot (apt-get install lld-14 wasi-libc libclang-rt-14-dev-wasm32)" >&2
    exit 1
fi
out="$root/web/trical.wasm.gz"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
# The core's own flags (CMakeLists.txt): no contraction into fused multiply-adds, and SIMD (so
# TRICAL_LANES is 8, as on x86 and Arm: the sums in the native build's order), so that the numbers
# are the native build's; every optional part built in, as in the Python package.
flags=(--target=wasm32-wasi --sysroot="$sysroot" -std=c99 -msimd128 -DTRICAL_UNROLL= -ffp-contract=off
       -fno-math-errno -fno-trapping-math -Wall -Wextra -I"$root/include" -I"$root/src")
# -Os, but -O2 for the three files where it pays. Measured with node 20, trical_calibrate of 20 000
# readings of the bundled magnetometer log (median of 21): this mix 18.5 ms and 48.2 KB gzip'd; all
# -Os 28.1 ms, 46.2 KB; all -O2 14.8 ms, 56.2 KB (-Oz: 42 ms, 42.7 KB).
fast=" solver_ml static coverage "
for c in "$root"/src/*.c "$root/web/src/trical_wasm.c"; do
    name=$(basename "$c" .c)
    level=-Os; [[ "$fast" == *" $name "* ]] && level=-O2
    "$cc" "${flags[@]}" "$level" -c "$c" -o "$work/$name.o" &
done
wait
for o in "$work"/*.o; do [ -s "$o" ] || { echo "web/build.sh: compiling failed" >&2; exit 1; }; done
# --strip-all drops the function names too, but also the target_features section (SIMD), which
# binaryen's wasm-opt needs where clang finds one and runs it after linking: --strip-debug then.
strip=--strip-all; command -v wasm-opt >/dev/null 2>&1 && strip=--strip-debug
"$cc" "${flags[@]}" -mexec-model=reactor -Wl,$strip -Wl,--gc-sections -Wl,-z,stack-size=1048576 \
    -Wl,--initial-memory=16777216 -o "$work/trical.wasm" "$work"/*.o
wasm="$work/trical.wasm"
gzip -9nc "$wasm" > "$out.tmp"   # -n: no name or time in the header, the same bytes every build
mv "$out.tmp" "$out"
rm -f "$root/web/trical.wasm"    # an earlier build's, which the page no longer loads
echo "web/build.sh: $(wc -c < "$wasm") bytes trical.wasm, $(wc -c < "$out") bytes web/trical.wasm.gz"
