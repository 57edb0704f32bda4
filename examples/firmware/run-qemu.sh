#!/usr/bin/env bash
# The firmware example under QEMU: builds trical for a Cortex-M4F (hard float) and a Cortex-M0+
# (soft float) with only the on-device path, runs the example and the budget programs on
# QEMU's boards (-M mps2-an386, -M microbit) with a time limit, checks each device's
# calibration against the host's double build on the same readings (check.py compare), and
# prints the measured budget, last:
#
#   flash_bytes=... ram_bytes=... stack_bytes=... instructions=...
#
# for the magnetometer calibration (ellipsoid start + gn) on 300 readings on the Cortex-M4F:
#   flash_bytes   text + rodata + data of libtrical.a's objects in the image (from the link map)
#   ram_bytes     the library's static data + bss (none) + the caller-owned memory of the call
#                 (reading buffer, workspace, settings, result)
#   stack_bytes   the peak below the caller, measured on a painted stack
#   instructions  executed by the call: QEMU -icount shift=0 (1 ns of virtual time per
#                 instruction) read from SysTick (resolution 40 instructions on the M4F)
#
# Installs nothing: needs cmake, a host C compiler, arm-none-eabi-gcc with newlib, and
# qemu-system-arm (Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi
# qemu-system-arm), and python3. Exit status 0 when every run passed and agreed with the
# host, 1 on a mismatch or a failed run, 2 when a tool is missing.
#
#   examples/firmware/run-qemu.sh               build in build/firmware, run, check, measure
#   examples/firmware/run-qemu.sh --profile     also the instructions by function (QEMU's exec log)
#   examples/firmware/run-qemu.sh --solvers     only the flash of each solver linked alone
#   examples/firmware/run-qemu.sh --options     only what each compile-time option saves (M4F, 300
#                                               readings; docs/c-and-firmware.md "Compile-time options")
#   TRICAL_FIRMWARE_BUILD_DIR=DIR ...           elsewhere
#   QEMU_TIME_LIMIT=SECONDS ...                 per run (default 120)
set -euo pipefail
mode=${1:-}
case "$mode" in
"" | --profile | --solvers | --options) ;;
*)
    echo "usage: run-qemu.sh [--profile | --solvers | --options]" >&2
    exit 2
    ;;
esac
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${TRICAL_FIRMWARE_BUILD_DIR:-"$root/build/firmware"}
limit=${QEMU_TIME_LIMIT:-120}
for tool in cmake cc arm-none-eabi-gcc qemu-system-arm python3 timeout; do
    if ! command -v "$tool" >/dev/null 2>&1; then
        echo "run-qemu.sh: $tool not found (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)" >&2
        exit 2
    fi
done
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
boards=("mps2-an386 cortex-m4f" "microbit cortex-m0plus")

# configure DIR BOARD CPU [CMAKE ARGS...]: a float build for a Cortex-M board.
configure() {
    local dir=$1 board=$2 cpu=$3
    shift 3
    # Warnings are errors in the library's own flags (-Werror); -Wdouble-promotion is added here.
    CFLAGS="-Wdouble-promotion" cmake -S "$here" -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=MinSizeRel \
        -DCMAKE_TOOLCHAIN_FILE="$root/cmake/arm-none-eabi.cmake" -DTRICAL_ARM_CPU="$cpu" -DTRICAL_REAL=float \
        -DEXAMPLE_BOARD="$board" "$@" >/dev/null
}

if [ "$mode" = --solvers ]; then
    echo "== flash of the library's objects with one solver linked (text + rodata + data, bytes)"
    printf '%-12s %-14s %-10s %s\n' board cpu method flash_bytes
    for entry in "${boards[@]}"; do
        read -r board cpu <<<"$entry"
        for method in ellipsoid gn ml paper quartic; do
            dir="$build/solvers/$board-$method"
            configure "$dir" "$board" "$cpu" -DEXAMPLE_METHOD=$method -DEXAMPLE_BUDGET_READINGS=100 -DEXAMPLE_MOTION=OFF
            cmake --build "$dir" -j 2 --target trical_budget_100 >/dev/null
            sizes=$(python3 "$here/check.py" flash "$dir/trical_budget_100.map")
            printf '%-12s %-14s %-10s %s\n' "$board" "$cpu" "$method" "$(sed -n 's/.*flash_bytes=\([0-9]*\).*/\1/p' <<<"$sizes")"
        done
    done
    exit 0
fi

# The judged build's parts left out (examples/firmware/CMakeLists.txt EXAMPLE_LEAVE_OUT): what a
# firmware may leave out and keep every refusing reason (docs/c-and-firmware.md).
judged="UPPER_TRIANGULAR;SMALL_MODELS;CLIPPING;SETTINGS_CHECK;TRACE;HEADING"

if [ "$mode" = --options ]; then
    echo "== the judged on-device path (ellipsoid start + gn, 300 magnetometer readings, M4F) with parts left out"
    printf '%-58s %12s %12s %12s\n' left_out flash_bytes instructions stack_bytes
    for leave in "" UPPER_TRIANGULAR SMALL_MODELS CLIPPING SETTINGS_CHECK TRACE HEADING "$judged"; do
        name=${leave//;/+}
        dir="$build/options/${name:-none}"
        configure "$dir" mps2-an386 cortex-m4f -DEXAMPLE_METHOD=gn -DEXAMPLE_MOTION=OFF -DEXAMPLE_BUDGET_READINGS=300 \
            "-DEXAMPLE_LEAVE_OUT=$leave"
        cmake --build "$dir" -j 2 --target trical_budget_300 >/dev/null
        out="$dir/budget_300.txt"
        rm -f "$out"
        timeout "$limit" qemu-system-arm -M mps2-an386 -display none -monitor none -serial none \
            -chardev "file,id=console,path=$out" -semihosting-config enable=on,target=native,chardev=console \
            -icount shift=0 -kernel "$dir/trical_budget_300.elf" || { echo "FAIL: $dir" >&2; exit 1; }
        flash=$(python3 "$here/check.py" flash "$dir/trical_budget_300.map" | sed -n 's/.*flash_bytes=\([0-9]*\).*/\1/p')
        printf '%-58s %12s %12s %12s\n' "${name:-(none)}" "$flash" "$(sed -n 's/^budget\.instructions = //p' "$out")" \
            "$(sed -n 's/^budget\.stack_bytes = //p' "$out")"
    done
    exit 0
fi

echo "== build: host (double, the reference)"
env -u CFLAGS cmake -S "$here" -B "$build/host" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DEXAMPLE_BOARD=host >/dev/null
cmake --build "$build/host" -j 2 >/dev/null
for entry in "${boards[@]}"; do
    read -r board cpu <<<"$entry"
    echo "== build: $board ($cpu, float, -Os, -Wall -Wextra -Wconversion -Wdouble-promotion -Werror)"
    configure "$build/$board" "$board" "$cpu" -DEXAMPLE_METHOD=gn
    cmake --build "$build/$board" -j 2 --target trical_example >/dev/null
    # The budget programs: a magnetometer's judged firmware, without the accelerometer's motion measure and
    # with the parts the judged build leaves out.
    configure "$build/$board-budget" "$board" "$cpu" -DEXAMPLE_METHOD=gn -DEXAMPLE_MOTION=OFF -DEXAMPLE_SMALL_STACK=ON \
        "-DEXAMPLE_LEAVE_OUT=$judged"
    cmake --build "$build/$board-budget" -j 2 >/dev/null
done

# run BOARD IMAGE OUT: the image under QEMU, its semihosting output into OUT.
run() {
    local board=$1 image=$2 out=$3 status=0
    rm -f "$out"
    timeout "$limit" qemu-system-arm -M "$board" -display none -monitor none -serial none \
        -chardev "file,id=console,path=$out" -semihosting-config enable=on,target=native,chardev=console \
        -icount shift=0 -kernel "$image" || status=$?
    if [ "$status" -ne 0 ]; then
        [ "$status" -eq 124 ] && echo "FAIL: $image on $board exceeded ${limit} s" >&2
        [ "$status" -ne 124 ] && echo "FAIL: $image on $board exited with $status" >&2
        [ -f "$out" ] && cat "$out" >&2
        return 1
    fi
}

failed=0
echo "== only the on-device path is linked (TRICAL_WITH_<METHOD>, --gc-sections)"
for entry in "${boards[@]}"; do
    read -r board cpu <<<"$entry"
    symbols=$(arm-none-eabi-nm "$build/$board/trical_example.elf")
    if ! grep -q ' trical_solver_gn$' <<<"$symbols"; then
        echo "FAIL: $board: gn's solver is not in the image" >&2
        failed=1
    fi
    for unused in trical_solver_paper trical_solver_quartic trical_solver_ml trical_solver_ellipsoid trical_descent \
        trical_cost_j trical_cost_j0 trical_weights_start trical_weights_solve; do
        if grep -q " $unused\$" <<<"$symbols"; then
            echo "FAIL: $board: $unused is linked, though only gn is called (TRICAL_WITH_ROBUST OFF)" >&2
            failed=1
        fi
    done
    if grep -q ' trical_motion_measure$' <<<"$(arm-none-eabi-nm "$build/$board-budget/trical_budget_300.elf")"; then
        echo "FAIL: $board: the motion measure is in the magnetometer's budget image (TRICAL_WITH_MOTION OFF)" >&2
        failed=1
    fi
done
[ "$failed" -eq 0 ] && echo "ok: gn's solver is in the images; paper, quartic, ml, the ellipsoid method, the descent and the robust weights are not, nor the motion measure in the magnetometer's"

echo "== what the library needs from the C runtime: sqrt and fabs of libm only"
for entry in "${boards[@]}"; do
    read -r board cpu <<<"$entry"
    # Undefined symbols of libtrical.a's objects, less those the archive defines itself; allowed:
    # sqrt/fabs (float and double forms), mem*/strcmp and the compiler's helpers (__aeabi_*, __*).
    needs=$(arm-none-eabi-nm -u "$build/$board/trical/libtrical.a" | awk 'NF == 2 { print $2 }' | sort -u)
    defined=$(arm-none-eabi-nm --defined-only "$build/$board/trical/libtrical.a" | awk 'NF == 3 { print $3 }' | sort -u)
    extra=$(comm -23 <(echo "$needs") <(echo "$defined") | grep -vE '^(sqrtf?|fabsf?|memcpy|memset|memmove|strcmp|__.*)$' || true)
    if [ -n "$extra" ]; then
        echo "FAIL: $board: libtrical.a needs $(echo $extra) from the C runtime (only sqrt and fabs of libm are allowed)" >&2
        failed=1
    else
        echo "ok: $board: $(comm -23 <(echo "$needs") <(echo "$defined") | grep -vE '^__' | tr '\n' ' ')"
    fi
done

"$build/host/trical_example" >"$build/host/example.txt"
for entry in "${boards[@]}"; do
    read -r board cpu <<<"$entry"
    echo "== $board: the example, against the host"
    run "$board" "$build/$board/trical_example.elf" "$build/$board/example.txt" || { failed=1; continue; }
    grep -E '^(board|(mag|accel)\.(matrix|offset|iterations|stop|verdict|status|stack_bytes))' "$build/$board/example.txt"
    python3 "$here/check.py" compare "$build/host/example.txt" "$build/$board/example.txt" \
        "$build/host/readings_300.c" || failed=1
done

echo "== the on-device path (ellipsoid start + gn), magnetometer readings: measured"
printf '%-12s %-14s %8s %12s %12s %13s %12s\n' board cpu readings instructions stack_bytes memory_bytes flash_bytes
last=""
batch_checks=()
for entry in "${boards[@]}"; do
    read -r board cpu <<<"$entry"
    for image in $(ls "$build/$board-budget"/trical_budget_*.elf | sort -t_ -k3 -n); do
        n=${image##*_budget_}
        n=${n%.elf}
        out="$build/$board-budget/budget_$n.txt"
        value() { sed -n "s/^budget\.$1 = //p" "$out"; }
        if ! run "$board" "$image" "$out"; then
            [ -f "$out" ] && [ "$(value measured)" = 0 ] &&
                echo "FAIL: budget on $board with $n readings: not measured (its stack overflowed, or the instruction counter wrapped)" >&2
            failed=1
            continue
        fi
        if [ "$(value status_code)" != 0 ] || [ "$(value measured)" != 1 ]; then
            echo "FAIL: budget on $board with $n readings: status $(value status_code), measured $(value measured)" >&2
            failed=1
            continue
        fi
        # The batch path's calibration against the host's (double) on the same readings.
        "$build/host/trical_budget_$n" >"$build/host/budget_$n.txt"
        if ! compared=$(python3 "$here/check.py" compare "$build/host/budget_$n.txt" "$out" "$build/host/readings_$n.c"); then
            echo "FAIL: budget on $board with $n readings: the batch path differs from the host's" >&2
            echo "$compared" >&2
            failed=1
            continue
        fi
        batch_checks+=("$board $n: $(sed -n 's/^mag: the device //p' <<<"$compared")")
        sizes=$(python3 "$here/check.py" flash "$build/$board-budget/trical_budget_$n.map")
        flash=$(sed -n 's/.*flash_bytes=\([0-9]*\).*/\1/p' <<<"$sizes")
        static_ram=$(sed -n 's/.* ram_bytes=\([0-9]*\).*/\1/p' <<<"$sizes")
        runtime_ram=$(sed -n 's/.*runtime_ram_bytes=\([0-9]*\).*/\1/p' <<<"$sizes")
        if [ "$runtime_ram" != 0 ]; then
            echo "FAIL: $board: the C runtime brings $runtime_ram bytes of RAM into the budget image (newlib's errno block?)" >&2
            failed=1
        fi
        printf '%-12s %-14s %8s %12s %12s %13s %12s\n' "$board" "$cpu" "$n" "$(value instructions)" \
            "$(value stack_bytes)" "$(value memory_bytes)" "$flash"
        if [ "$board" = mps2-an386 ] && [ "$n" = 300 ]; then
            last="flash_bytes=$flash ram_bytes=$((static_ram + $(value memory_bytes))) stack_bytes=$(value stack_bytes) instructions=$(value instructions)"
        fi
    done
done
echo "== the fit alone, unjudged (trical_fit_unjudged, 300 readings): NOT a judged calibration, nothing says whether to trust it"
printf '%-12s %-14s %12s %12s %12s\n' board cpu instructions stack_bytes flash_bytes
for entry in "${boards[@]}"; do
    read -r board cpu <<<"$entry"
    image="$build/$board-budget/trical_fit_unjudged_300.elf"
    out="$build/$board-budget/fit_unjudged_300.txt"
    fit() { sed -n "s/^fit\.$1 = //p" "$out"; }
    if ! run "$board" "$image" "$out" || [ "$(fit status_code)" != 0 ] || [ "$(fit measured)" != 1 ]; then
        echo "FAIL: the unjudged fit on $board" >&2
        failed=1
        continue
    fi
    if arm-none-eabi-nm "$image" | grep -qE ' trical_(calibrate|verdict_judge|uncertainty)$'; then
        echo "FAIL: $board: the unjudged fit's image links the judgment" >&2
        failed=1
    fi
    fit_flash=$(python3 "$here/check.py" flash "$build/$board-budget/trical_fit_unjudged_300.map" | sed -n 's/.*flash_bytes=\([0-9]*\).*/\1/p')
    printf '%-12s %-14s %12s %12s %12s\n' "$board" "$cpu" "$(fit instructions)" "$(fit stack_bytes)" "$fit_flash"
done
echo "== the batch path (budget programs) against the host's double build: verdict, model, reasons, M and b"
for line in "${batch_checks[@]}"; do echo "$line"; done
if [ "$mode" = --profile ]; then
    # One instruction per translation block (-singlestep), every block logged (-d exec,nochain)
    # with the function it is in: the instructions of each function, its callees not included,
    # for the whole budget program (the calibration, the stack painting and the printing).
    echo "== instructions by function: the budget program, magnetometer, 300 readings (QEMU -singlestep -d exec)"
    for entry in "${boards[@]}"; do
        read -r board cpu <<<"$entry"
        log=$(mktemp -u "$build/$board-budget/exec.XXXXXX")
        mkfifo "$log"
        awk -v board="$board" '{ count[$NF]++; total++ }
            END { for (f in count) printf "%-12s %10d %5.1f %%  %s\n", board, count[f], 100 * count[f] / total, f
                  printf "%-12s %10d 100.0 %%  (all)\n", board, total }' <"$log" | sort -k2,2 -n -r | head -16 &
        reader=$!
        timeout "$limit" qemu-system-arm -M "$board" -display none -monitor none -serial none \
            -chardev null,id=console -semihosting-config enable=on,target=native,chardev=console \
            -singlestep -d exec,nochain -D "$log" \
            -kernel "$build/$board-budget/trical_budget_300.elf" >/dev/null || failed=1
        wait "$reader" || failed=1
        rm -f "$log"
    done
fi
if [ "$failed" -ne 0 ]; then
    echo "run-qemu.sh: FAILED (see above)" >&2
    exit 1
fi
echo "$last"
