#!/usr/bin/env bash
# Builds the page to serve, web/dist/: trical.wasm.gz from the C core's sources (src/*.c, the same
# files every other build compiles) and the page's glue (web/src/trical_wasm.c, entry points only) with
# Debian's clang for WebAssembly: clang-14 (or clang), lld-14 (wasm-ld), wasi-libc and
# libclang-rt-14-dev-wasm32, no emscripten; and the page's files, its JS modules without their comments
# and blanks (rjsmin: pip install rjsmin; nothing renamed, the same statements).
#
# What a server sends is sent small whatever the server (python -m http.server compresses nothing): the
# module gzip'd, which the page inflates (DecompressionStream, web/trical.js), 48 KB instead of 116 KB;
# the modules a quarter smaller.
#
#   bash web/build.sh        prints the sizes; python3 -m http.server -d web/dist serves the page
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
python3 -c "import rjsmin" 2>/dev/null || { echo "web/build.sh: rjsmin not found (pip install rjsmin)" >&2; exit 1; }
dist="$root/web/dist"
work=$(mktemp -d); trap 'rm -rf "$work" "$dist.tmp"' EXIT
out="$work/trical.wasm.gz"
# The core's own flags (CMakeLists.txt): no contraction into fused multiply-adds, and SIMD (so
# TRICAL_LANES is 8, as on x86 and Arm: the sums in the native build's order), so that the numbers
# are the native build's; every optional part built in, as in the Python package.
flags=(--target=wasm32-wasi --sysroot="$sysroot" -std=c99 -msimd128 -DTRICAL_UNROLL= -ffp-contract=off
       -fno-math-errno -fno-trapping-math -Wall -Wextra -I"$root/include" -I"$root/src")
# -Os, but -O2 for the three files where it pays. Measured with node 20, trical_calibrate of 20 000
# readings of the bundled magnetometer log (median of 21): this mix 18.5 ms and 48.2 KB gzip'd; all
# -Os 28.1 ms, 46.2 KB; all -O2 14.8 ms, 56.2 KB (-Oz: 42 ms, 42.7 KB).
fast=" solver_ml static coverage "
jobs=()
for c in "$root"/src/*.c "$root/web/src/trical_wasm.c"; do
    name=$(basename "$c" .c)
    level=-Os; [[ "$fast" == *" $name "* ]] && level=-O2
    "$cc" "${flags[@]}" "$level" -c "$c" -o "$work/$name.o" &
    jobs+=("$!:$c")
done
failed=0
for job in "${jobs[@]}"; do
    wait "${job%%:*}" || { echo "web/build.sh: compiling ${job#*:} failed" >&2; failed=1; }
done
[ "$failed" = 0 ] || exit 1
# No -O at the link: clang then runs no wasm-opt (binaryen's, where installed), and the module is the
# same bytes on every machine with this clang and wasi-libc.
"$cc" "${flags[@]}" -mexec-model=reactor -Wl,--strip-all -Wl,--gc-sections -Wl,-z,stack-size=1048576 \
    -Wl,--initial-memory=16777216 -o "$work/trical.wasm" "$work"/*.o
wasm="$work/trical.wasm"
gzip -9nc "$wasm" > "$out"   # -n: no name or time in the header, the same bytes every build
rm -rf "$dist.tmp"
mkdir "$dist.tmp"
cp "$out" "$root/web/index.html" "$root/web/style.css" "$dist.tmp/"
python3 - "$root/web" "$dist.tmp" <<'PY'
import pathlib, re, sys, rjsmin
src, dst = map(pathlib.Path, sys.argv[1:])
for js in sorted(src.glob("*.js")):
    text = js.read_text(encoding="utf-8")
    # rjsmin takes a template literal inside another's ${} for the end of the outer one and squeezes
    # the blanks after it: the sources write no such nesting (concatenate instead)
    for number, line in enumerate(text.splitlines(), 1):
        if re.search(r"\$\{[^}]*`", line):
            sys.exit(f"web/build.sh: {js.name}, line {number}: a template literal inside another's ${{}}, which rjsmin breaks")
    (dst / js.name).write_text(rjsmin.jsmin(text), encoding="utf-8")
PY
rm -rf "$dist"
mv "$dist.tmp" "$dist"
rm -f "$root/web/trical.wasm" "$root/web/trical.wasm.gz"   # an earlier build's, beside the sources
echo "web/build.sh: trical.wasm $(wc -c < "$wasm") bytes, gzip'd $(wc -c < "$out"); web/dist: $(cat "$dist"/* | wc -c) bytes"
