#!/usr/bin/env bash
# Builds web/trical.wasm from the C core's sources (src/*.c, the same files every other build compiles)
# and the page's glue (web/src/trical_wasm.c, entry points only) with Debian's clang for WebAssembly:
# clang-14 (or clang), lld-14 (wasm-ld), wasi-libc and libclang-rt-14-dev-wasm32; no emscripten.
#
#   bash web/build.sh        prints the size of trical.wasm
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
out="$root/web/trical.wasm"
# The core's own flags (CMakeLists.txt): no contraction into fused multiply-adds, and SIMD (so
# TRICAL_LANES is 8, as on x86 and Arm: the sums in the native build's order), so that the numbers
# are the native build's; every optional part built in, as in the Python package.
"$cc" --target=wasm32-wasi -mexec-model=reactor --sysroot="$sysroot" -std=c99 -Oz -msimd128 -DTRICAL_UNROLL= \
    -ffp-contract=off -fno-math-errno -fno-trapping-math -Wall -Wextra \
    -I"$root/include" -I"$root/src" \
    -Wl,--strip-all -Wl,--gc-sections -Wl,-z,stack-size=1048576 -Wl,--initial-memory=16777216 \
    -o "$out.tmp" "$root"/src/*.c "$root/web/src/trical_wasm.c"
mv "$out.tmp" "$out"
echo "web/build.sh: $(wc -c < "$out") bytes web/trical.wasm ($(gzip -9c "$out" | wc -c) gzip'd)"
