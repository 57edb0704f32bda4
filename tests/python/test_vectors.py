"""Shared test vectors: the Python binding gives the C library's results on the same readings.

tests/vectors/*.json are written by tests/c/make_vectors.c (ctest `vectors_match` checks that the
library still produces them); here the same readings go through trical.calibrate().
"""

import json
import math
import pathlib

import numpy as np
import pytest

import trical
from trical import _trical

VECTORS = pathlib.Path(__file__).resolve().parents[1] / "vectors"
FILES = sorted(VECTORS.glob("*.json"))
TOLERANCE = 1e-12  # relative to the largest entry of the array, as in make_vectors check

INPUT_ERRORS = {
    _trical.STATUS_ERROR_TOO_FEW_SAMPLES,
    _trical.STATUS_ERROR_NONFINITE_INPUT,
    _trical.STATUS_ERROR_DEGENERATE_INPUT,
    _trical.STATUS_ERROR_INVALID_SETTINGS,
}


def load(path):
    d = json.loads(path.read_text())
    assert d["format"] == "trical-test-vectors" and d["version"] == 1
    return d


def cases():
    for path in FILES:
        d = load(path)
        for method in d["results"]:
            yield pytest.param(path, method, id=f"{path.stem}-{method}")


def test_vector_files_exist():
    assert len(FILES) >= 5, f"no test vectors in {VECTORS}: run make_vectors write tests/vectors"
    methods = set(load(FILES[0])["results"])
    assert set(trical.METHODS) <= methods, "the vectors lack a method: regenerate them with make_vectors"


def close(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(np.abs(b).max(), np.abs(a).max())
    return np.abs(a - b).max() <= TOLERANCE * scale


def settings_of(d):
    return {("lambda_" if k == "lambda" else k): v for k, v in d["settings"].items()}


@pytest.mark.parametrize("path, method", list(cases()))
def test_python_equals_c(path, method):
    d = load(path)
    want = d["results"][method]
    samples = np.array(d["samples"], dtype=np.float64)
    call = dict(sensor=d["sensor"], method=method, canonical=d["canonical"], **settings_of(d))
    if want["status"] != _trical.STATUS_OK:
        expected = trical.InputError if want["status"] in INPUT_ERRORS else trical.CalibrationError
        with pytest.raises(expected) as e:
            trical.calibrate(samples, **call)
        assert e.value.status == want["status"], str(e.value)
        return
    cal = trical.calibrate(samples, **call)
    assert close(cal.matrix, want["matrix"]), (cal.matrix.tolist(), want["matrix"])
    assert close(cal.offset, want["offset"]), (cal.offset.tolist(), want["offset"])
    assert cal.iterations == want["iterations"]
    assert cal.converged == want["converged"]
    assert cal.stop_reason == want["stop_reason"]
    for key in ("magnitude_rms_before", "magnitude_rms_after"):
        assert close(cal.metrics[key], want[key]), key
    assert close(cal.final_cost, want["final_cost"])


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_apply_matches_c_apply(path):
    """Calibration.apply computes what trical_apply() computes, to the bit: the C core's
    magnitude_rms_after (RMS of |M (y - b)| - 1, summed reading by reading in coverage.c's one
    pass, times 1/N) comes out identical when recomputed from Calibration.apply the same way."""
    d = load(path)
    samples = np.array(d["samples"], dtype=np.float64)
    for method, want in d["results"].items():
        if want["status"] != _trical.STATUS_OK:
            continue
        cal = trical.calibrate(samples, sensor=d["sensor"], method=method, canonical=d["canonical"],
                               **settings_of(d))
        out = cal.apply(samples)
        norms = np.sqrt(out[:, 0] * out[:, 0] + out[:, 1] * out[:, 1] + out[:, 2] * out[:, 2]) - 1
        total = 0.0
        for r in norms.tolist():
            total += r * r
        assert math.sqrt(total * (1.0 / len(samples))) == cal.metrics["magnitude_rms_after"], method


SOLVED = [p for p in FILES if load(p)["results"]["gn"]["status"] == _trical.STATUS_OK]


@pytest.mark.parametrize("path", SOLVED, ids=[p.stem for p in SOLVED])
def test_vector_truth_is_recovered(path):
    """Sanity of the vectors themselves: gn lands near the generating truth, within the noise."""
    d = load(path)
    want = d["results"]["gn"]
    T = np.array(d["truth"]["T"])
    field = np.linalg.norm(T, 2)
    M = np.array(want["matrix"])
    # M T is a rotation when M is right: its singular values are 1 (to a few times the noise).
    sv = np.linalg.svd(M @ T, compute_uv=False)
    noise = d["truth"]["sigma"] / field
    assert np.abs(sv - 1).max() < 20 * noise + 1e-9
    assert np.abs(np.array(want["offset"]) - d["truth"]["h"]).max() < 20 * noise * field + 1e-9
