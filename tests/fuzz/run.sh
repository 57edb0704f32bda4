#!/usr/bin/env bash
# libFuzzer over the C API (clang, ASan + UBSan, the library built with them too).
#   bash tests/fuzz/run.sh [seconds]     default 60; new corpus entries go to tests/fuzz/corpus,
#                                        crashes to tests/fuzz/crashes (commit both).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-60}
build=${TRICAL_BUILD_DIR:-"$root/build/test"}/fuzz
CC=clang cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DTRICAL_FUZZ=ON -DTRICAL_DISPATCH=OFF \
    -DCMAKE_C_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all -O1" >/dev/null
cmake --build "$build" --target fuzz_calibrate -j 2 >/dev/null
mkdir -p "$root/tests/fuzz/corpus" "$root/tests/fuzz/crashes"
"$build/tests/fuzz/fuzz_calibrate" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
    -artifact_prefix="$root/tests/fuzz/crashes/" -print_final_stats=1 "$root/tests/fuzz/corpus" 2>&1 |
    grep -E "^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::average_exec_per_sec|==[0-9]+==ERROR|SUMMARY)" || true
ls "$root/tests/fuzz/crashes" | grep -q . && { echo "fuzz: crashes in tests/fuzz/crashes" >&2; exit 1; }
echo "fuzz: no crash in $seconds s"
