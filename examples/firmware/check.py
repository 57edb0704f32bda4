#!/usr/bin/env python3
"""The checks of run-qemu.sh (standard library only).

  check.py compare HOST.txt DEVICE.txt READINGS.c   the device's calibration against the host's
  check.py flash IMAGE.map                           bytes of the library's objects in an image

compare: for each sensor, the status must be the same, and every entry of M and b must agree
within a tenth of its standard error (or, where the data determine it better than float can
represent it, within float's resolution: 2^-16 of the largest entry of M, resp. 2^-16 of the
field magnitude in input units for b). The standard errors are those of the host's solution
for the residuals |M (y - b)| - 1 over a symmetric M: sigma^2 (J^T J)^-1 with sigma^2 the
residual variance, computed here from the readings (an oracle independent of the C code). A
difference below a tenth of what the readings determine is one no user can observe; float's
rounding in the sums over the readings (about sqrt(N) 2^-24 relative) and its coarser stopping
tolerances stay well below it on the example's data.
"""
import math
import re
import sys

FLOAT_RESOLUTION = 2.0**-16


def parse(path):
    values = {}
    with open(path) as f:
        for line in f:
            if " = " in line:
                key, value = line.rstrip("\n").split(" = ", 1)
                values[key] = value
    return values


def numbers(text):
    return [float(x) for x in text.split()]


def readings(path):
    """The arrays example_mag and example_accel of a generated readings_N.c."""
    arrays, name = {}, None
    with open(path) as f:
        for line in f:
            m = re.match(r"const float (example_\w+)\[", line)
            if m:
                name = m.group(1)
                arrays[name] = []
            elif name and line.strip().startswith("{"):
                arrays[name].append([float(x.rstrip("f")) for x in line.strip().strip("{},").split(", ")])
            elif line.startswith("}"):
                name = None
    return {"mag": arrays["example_mag"], "accel": arrays["example_accel"]}


def solve(A, b):
    """x = A^-1 b by Gaussian elimination with partial pivoting (A small and dense)."""
    n = len(b)
    M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(c + 1, n):
            f = M[r][c] / M[c][c]
            for k in range(c, n + 1):
                M[r][k] -= f * M[c][k]
    x = [0.0] * n
    for r in reversed(range(n)):
        x[r] = (M[r][n] - sum(M[r][k] * x[k] for k in range(r + 1, n))) / M[r][r]
    return x


def standard_errors(matrix, offset, ys):
    """Standard errors of [M11 M22 M33 M12 M13 M23 b1 b2 b3] (symmetric M)."""
    M = [matrix[0:3], matrix[3:6], matrix[6:9]]
    JtJ = [[0.0] * 9 for _ in range(9)]
    cost = 0.0
    for y in ys:
        d = [y[i] - offset[i] for i in range(3)]
        w = [sum(M[i][j] * d[j] for j in range(3)) for i in range(3)]
        norm = math.sqrt(sum(x * x for x in w))
        u = [x / norm for x in w]
        cost += (norm - 1) ** 2
        row = [u[0] * d[0], u[1] * d[1], u[2] * d[2], u[0] * d[1] + u[1] * d[0], u[0] * d[2] + u[2] * d[0],
               u[1] * d[2] + u[2] * d[1]]
        row += [-sum(M[i][j] * u[i] for i in range(3)) for j in range(3)]  # -M^T u
        for i in range(9):
            for j in range(9):
                JtJ[i][j] += row[i] * row[j]
    sigma2 = cost / (len(ys) - 9)
    se = []
    for i in range(9):
        e = [0.0] * 9
        e[i] = 1.0
        se.append(math.sqrt(sigma2 * solve(JtJ, e)[i]))
    return se


def compare(host_path, device_path, readings_path):
    host, device = parse(host_path), parse(device_path)
    data = readings(readings_path)
    ok = True
    sensors = [s for s in ("mag", "accel") if s + ".status_code" in host]  # the budget programs: mag only
    if not sensors:
        print(f"MISMATCH: {host_path} holds no calibration")
        ok = False
    for sensor in sensors:
        hs, ds = host.get(sensor + ".status_code"), device.get(sensor + ".status_code")
        if hs is None or hs != ds:
            print(f"MISMATCH {sensor}: status host {hs} device {ds}")
            ok = False
            continue
        if hs not in ("0", "12"):  # TRICAL_OK, TRICAL_ERROR_REFUSED: a calibration to compare
            print(f"{sensor}: both failed with status {hs}")
            continue
        for key in ("verdict", "model", "reasons"):
            if host.get(sensor + "." + key) != device.get(sensor + "." + key):
                print(f"MISMATCH {sensor}: {key} host {host.get(sensor + '.' + key)} device "
                      f"{device.get(sensor + '.' + key)}")
                ok = False
        Mh, Md = numbers(host[sensor + ".matrix"]), numbers(device[sensor + ".matrix"])
        bh, bd = numbers(host[sensor + ".offset"]), numbers(device[sensor + ".offset"])
        se = standard_errors(Mh, bh, data[sensor])
        symmetric = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
        m_floor = FLOAT_RESOLUTION * max(abs(x) for x in Mh)
        b_floor = FLOAT_RESOLUTION / min(abs(Mh[0]), abs(Mh[4]), abs(Mh[8]))  # ~ field in input units
        worst = 0.0
        for p in range(9):
            if p < 6:
                i, j = symmetric[p]
                name, h, d, floor = f"M[{i}][{j}]", Mh[3 * i + j], Md[3 * i + j], m_floor
            else:
                name, h, d, floor = f"b[{p - 6}]", bh[p - 6], bd[p - 6], b_floor
            tolerance = max(0.1 * se[p], floor)
            ratio = abs(d - h) / tolerance
            worst = max(worst, ratio)
            if ratio > 1:
                print(f"MISMATCH {sensor} {name}: host {h:.9g} device {d:.9g}, differ by {abs(d - h):.3g} "
                      f"> tolerance {tolerance:.3g} (0.1 standard error {0.1 * se[p]:.3g}, float floor {floor:.3g})")
                ok = False
        verdict = "agrees with" if worst <= 1 else "DIFFERS from"
        print(f"{sensor}: the device {verdict} the host: the largest difference is {worst:.3f} of its tolerance "
              f"(iterations host {host[sensor + '.iterations']}, device {device[sensor + '.iterations']})")
    return ok


def flash(map_path):
    """text + rodata + data of the members of libtrical.a kept in the image, and data + bss; and
    the data + bss of the C runtime's members (libc, libm, libgcc: newlib's errno block, which a
    libm function that sets errno brings) as runtime_ram_bytes."""
    text = data = bss = runtime_ram = 0
    section = None
    pending = None
    started = False
    entry = re.compile(r"^ (\S+)?\s+0x([0-9a-fA-F]+)\s+0x([0-9a-fA-F]+)\s+(\S+)\s*$")
    with open(map_path) as f:
        for line in f:
            if line.startswith("Linker script and memory map"):
                started = True
                continue
            if not started:
                continue
            if re.match(r"^\.\S+", line):
                section = line.split()[0]
                continue
            m = entry.match(line)
            if m is None:
                pending = line.split()[0] if re.match(r"^ \.\S+\s*$", line) else None
                continue
            where, size = m.group(4), int(m.group(3), 16)
            pending = None
            if re.search(r"/lib(c|m|g|gcc|c_nano|m_nano)\.a\(", where) and section in (".data", ".bss"):
                runtime_ram += size
            if "libtrical.a(" not in where:
                continue
            if section == ".text":
                text += size
            elif section == ".data":
                data += size
            elif section == ".bss":
                bss += size
    print(f"flash_bytes={text + data} ram_bytes={data + bss} runtime_ram_bytes={runtime_ram}")


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "compare":
        sys.exit(0 if compare(*sys.argv[2:]) else 1)
    if len(sys.argv) == 3 and sys.argv[1] == "flash":
        flash(sys.argv[2])
        sys.exit(0)
    print(__doc__.split("\n\n")[0], file=sys.stderr)
    sys.exit(2)
