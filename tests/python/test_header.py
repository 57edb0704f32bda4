"""The C header export: it compiles with the system C compiler and holds the JSON's values as float."""

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

import trical
from trical.export import c_float
from conftest import synthetic

CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
needs_cc = pytest.mark.skipif(CC is None, reason="needs a C compiler (cc, gcc or clang on PATH) to compile a program against the exported C header")

MAIN = r"""
#include <stdio.h>
#include "%(prefix)s.h"
int main(void) {
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) printf("matrix %%d %%d %%.9g\n", i, j, (double)%(prefix)s_matrix[i][j]);
    for (i = 0; i < 3; i++) printf("offset %%d %%.9g\n", i, (double)%(prefix)s_offset[i]);
    printf("field %%.9g\n", (double)%(prefix)s_field);
    {
        const float raw[3] = {%(raw)s};
        float out[3];
%(apply)s
        for (i = 0; i < 3; i++) printf("out %%d %%.9g\n", i, (double)out[i]);
    }
    return 0;
}
"""


@pytest.fixture(scope="module")
def cal():
    y, _, _ = synthetic(n=200, sigma=0.01, seed=31)
    return trical.calibrate(y, method="gn", field=48.0, input_unit="uT", output_unit="uT")


def compile_and_run(tmp_path, header_text, prefix, raw):
    (tmp_path / f"{prefix}.h").write_text(header_text)
    apply_line = next(line for line in header_text.splitlines() if line.lstrip(" *").startswith("for (int i"))
    apply_code = "        " + apply_line.lstrip(" *").replace("for (int i", "for (i")
    src = MAIN % {"prefix": prefix, "raw": ", ".join(c_float(v) for v in raw), "apply": apply_code}
    (tmp_path / "main.c").write_text(src)
    exe = tmp_path / "main"
    cmd = [CC, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I", str(tmp_path), str(tmp_path / "main.c"),
           "-o", str(exe)]
    build = subprocess.run(cmd, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
    values = {}
    for line in run.stdout.splitlines():
        *key, value = line.split()
        values[" ".join(key)] = float(value)
    return values


@needs_cc
@pytest.mark.parametrize("prefix", ["trical_mag", "imu0_accel"])
def test_header_compiles_and_equals_json(cal, tmp_path, prefix):
    cal.save(tmp_path / "params.json")
    d = json.loads((tmp_path / "params.json").read_text())
    cal.save_c_header(tmp_path / "written.h", prefix=prefix)
    text = (tmp_path / "written.h").read_text()
    assert text == cal.to_c_header(prefix)
    raw = [10.0, -20.0, 30.0]
    got = compile_and_run(tmp_path, text, prefix, raw)
    for i in range(3):
        for j in range(3):
            assert np.float32(got[f"matrix {i} {j}"]) == np.float32(d["matrix"][i][j])
        assert np.float32(got[f"offset {i}"]) == np.float32(d["offset"][i])
    assert np.float32(got["field"]) == np.float32(d["field"])
    # The apply line of the comment computes the calibration (in float).
    out = np.array([got[f"out {i}"] for i in range(3)])
    assert np.allclose(out, cal.apply(raw), rtol=1e-5, atol=1e-5 * 48)


def test_header_content(cal):
    text = cal.to_c_header("trical_mag")
    assert text.count("#ifndef TRICAL_MAG_H") == 1 and "#define TRICAL_MAG_H" in text
    assert text.rstrip().endswith("#endif /* TRICAL_MAG_H */")
    assert "static const float trical_mag_matrix[3][3] = {" in text
    assert re.search(r"static const float trical_mag_offset\[3\] = \{[^}]+\};", text)
    assert "static const float trical_mag_field = 48.0f;" in text
    assert "out[i] = field * sum_j matrix[i][j] * (raw[j] - offset[j])" in text
    assert "method: gn" in text and "uT" in text and trical.__version__ in text
    assert "converged" in text


def test_float_literals():
    assert c_float(1.0) == "1.0f"
    assert c_float(-2) == "-2.0f"
    assert c_float(0.1) == "0.100000001f"
    assert c_float(1e-5) == "9.99999975e-06f"
    assert c_float(123456789.0) == "123456792.0f"
    for x in (1 / 3, 2.0**-140, 3.4e38, -1.17549435e-38, 0.0):
        s = c_float(x)
        assert s.endswith("f") and np.float32(float(s[:-1])) == np.float32(x)
    with pytest.raises(ValueError):
        c_float(1e39)  # does not fit in a float
    with pytest.raises(ValueError):
        c_float(float("nan"))


@pytest.mark.parametrize("prefix", ["", "1abc", "a-b", "x y", None, "trical.mag"])
def test_bad_prefix(cal, prefix):
    with pytest.raises(ValueError, match="C identifier"):
        cal.to_c_header(prefix)


@needs_cc
def test_hostile_units_stay_in_the_comment(tmp_path):
    y, _, _ = synthetic(n=100, sigma=0.01, seed=32)
    c = trical.calibrate(y, input_unit="counts */ int x = 1; /*", output_unit="m/s^2\n#error no")
    text = c.to_c_header("h")
    assert "*/ int x" not in text and "\n#error" not in text
    got = compile_and_run(tmp_path, text, "h", [1.0, 2.0, 3.0])
    assert np.float32(got["field"]) == np.float32(1.0)
