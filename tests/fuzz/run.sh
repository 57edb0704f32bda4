#!/usr/bin/env bash
# libFuzzer over the C API (clang, ASan + UBSan), with the library instrumented for coverage
# (-fsanitize=fuzzer-no-link) so that libFuzzer sees which branches of the core an input reaches.
#   bash tests/fuzz/run.sh [seconds] [harness ...]
#                                        seconds default 60, for each harness: calibrate (fuzz_calibrate.c,
#                                        the calibration API; tests/fuzz/corpus) and scan (fuzz_scan.c, the
#                                        line scanner; tests/fuzz/corpus_scan), both by default. The fuzzing
#                                        runs on a copy of the corpus; a crash or a failed invariant goes to
#                                        tests/fuzz/crashes (crashes_scan for the scanner).
#   TRICAL_FUZZ_MERGE=1 bash ...         also merge the inputs that reach new features back into the
#                                        corpus (commit both: ctest fuzz_corpus and fuzz_scan_corpus
#                                        replay them in every build).
# The compiler: $CC when set, else clang, else the newest clang-N (Debian installs clang-14 so).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-60}
shift || true
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=(calibrate scan)
build=${TRICAL_BUILD_DIR:-"$root/build/test"}/fuzz

cc=${CC:-}
if [ -z "$cc" ]; then
    for candidate in clang clang-19 clang-18 clang-17 clang-16 clang-15 clang-14; do
        if command -v "$candidate" >/dev/null 2>&1; then
            cc=$candidate
            break
        fi
    done
fi
[ -n "$cc" ] || { echo "fuzz: no clang found (install clang, or set CC)" >&2; exit 1; }

flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -O1 -g"
CC=$cc cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DTRICAL_FUZZ=ON -DTRICAL_DISPATCH=OFF \
    -DCMAKE_C_FLAGS="$flags" >/dev/null

for harness in "${harnesses[@]}"; do
    case $harness in
        calibrate) suffix= ;;
        scan) suffix=_scan ;;
        *) echo "fuzz: no harness '$harness' (calibrate, scan)" >&2; exit 2 ;;
    esac
    cmake --build "$build" --target "fuzz_$harness" -j 2 >/dev/null

    corpus="$build/corpus$suffix" artifacts="$build/artifacts$suffix"
    rm -rf "$corpus" "$artifacts"
    mkdir -p "$corpus" "$artifacts" "$root/tests/fuzz/corpus$suffix" "$root/tests/fuzz/crashes$suffix"
    cp "$root"/tests/fuzz/corpus$suffix/* "$corpus"/ 2>/dev/null || true
    log="$build/fuzz$suffix.log"
    set +e
    "$build/tests/fuzz/fuzz_$harness" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
        -artifact_prefix="$artifacts/" -print_final_stats=1 "$corpus" >"$log" 2>&1
    status=$?
    set -e
    echo "fuzz: fuzz_$harness, $cc, the library instrumented; $(ls "$root/tests/fuzz/corpus$suffix" | wc -l) corpus inputs at the start"
    # Coverage (cov: edges reached, ft: features) at the start, every doubling of the runs, and the end.
    grep -E "^#[0-9]+[[:space:]]+(INITED|pulse|DONE)|^(stat::number_of_executed_units|stat::average_exec_per_sec)|==[0-9]+==ERROR|invariant failed|SUMMARY" "$log" || true
    if [ "$status" -ne 0 ] || ls "$artifacts" | grep -q .; then
        cp "$artifacts"/* "$root/tests/fuzz/crashes$suffix/" 2>/dev/null || true
        echo "fuzz: crash or failed invariant (exit $status), the input in tests/fuzz/crashes$suffix; the log: $log" >&2
        exit 1
    fi
    echo "fuzz: fuzz_$harness: no crash, no failed invariant in $seconds s"
    if [ "${TRICAL_FUZZ_MERGE:-0}" = 1 ]; then
        "$build/tests/fuzz/fuzz_$harness" -merge=1 "$root/tests/fuzz/corpus$suffix" "$corpus" >"$build/merge$suffix.log" 2>&1
        echo "fuzz: $(ls "$root/tests/fuzz/corpus$suffix" | wc -l) corpus inputs after the merge"
    fi
done
