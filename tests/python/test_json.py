"""The parameters file (DESIGN.md: JSON, format version 1): content, exact round trip, refusals."""

import json
import math

import numpy as np
import pytest

import trical
from conftest import synthetic


@pytest.fixture(params=["gn", "paper"])
def cal(request):
    y, _, _ = synthetic(n=150, sigma=0.01, seed=21)
    return trical.calibrate(y, method=request.param, field=48.0, input_unit="uT", output_unit="uT")


@pytest.fixture
def raw():
    return synthetic(n=500, sigma=0.01, seed=22)[0]


def test_content_follows_design(cal, tmp_path):
    path = tmp_path / "params.json"
    cal.save(path)
    d = json.loads(path.read_text())
    assert d["format"] == "trical-calibration" and d["version"] == 1
    assert (d["sensor"], d["method"], d["canonical"]) == ("mag", cal.method, "symmetric")
    assert d["matrix"] == cal.matrix.tolist()  # row-major
    assert d["offset"] == cal.offset.tolist()
    assert d["field"] == 48.0
    assert d["converged"] is cal.converged and d["iterations"] == cal.iterations
    m = d["metrics"]
    assert m["samples"] == 150
    assert m["magnitude_rms_before"] == cal.metrics["magnitude_rms_before"]
    assert m["magnitude_rms_after"] == cal.metrics["magnitude_rms_after"]
    for key in ("condition_number", "singular_ratio", "direction_spread"):
        assert key in m
    # Extras, whose meaning never changes.
    assert d["input_unit"] == "uT" and d["output_unit"] == "uT"
    assert d["stop_reason"] == cal.stop_reason and d["trical_version"] == trical.__version__
    assert d["settings"]["lambda"] == 1.0
    # calibrated = field * matrix @ (raw - offset), exactly what the file says
    y = np.array([[10.0, -20.0, 30.0]])
    expected = d["field"] * (np.array(d["matrix"]) @ (y[0] - np.array(d["offset"])))
    assert np.allclose(cal.apply(y)[0], expected, rtol=1e-14)


def test_round_trip_bit_for_bit(cal, raw, tmp_path):
    path = tmp_path / "params.json"
    cal.save(str(path))
    loaded = trical.Calibration.load(str(path))
    assert np.array_equal(loaded.matrix, cal.matrix)
    assert np.array_equal(loaded.offset, cal.offset)
    assert loaded.field == cal.field
    a, b = cal.apply(raw), loaded.apply(raw)
    assert a.tobytes() == b.tobytes()  # bit for bit, not just equal
    # and the whole file content survives
    assert loaded.to_dict() == cal.to_dict()
    for name in ("sensor", "method", "canonical", "converged", "iterations", "stop_reason", "input_unit",
                 "output_unit", "initial_estimate", "trical_version", "final_cost", "scale"):
        assert getattr(loaded, name) == getattr(cal, name), name
    assert dict(loaded.metrics) == dict(cal.metrics)
    assert dict(loaded.coverage) == dict(cal.coverage)  # the gap's direction a tuple in both
    assert loaded.elapsed_s is None and loaded.cost_trace is None
    assert trical.Calibration.from_dict(cal.to_dict()).to_dict() == cal.to_dict()


def test_floats_round_trip_exactly():
    # repr-based JSON floats: the hardest doubles come back as the same bits.
    values = [0.1, 1 / 3, 2.0**-1074, 1.7976931348623157e308, -0.0, 5e-324, 123456789.12345679,
              np.nextafter(1.0, 2.0), 9.80665]
    for v in values:
        assert json.loads(json.dumps(v)) == v
    m = np.array([[1 / 3, 1e-300, -2.0**-1074], [np.nextafter(1.0, 2.0), 7.1, -0.0], [5e-324, 0.1, 2 / 3]])
    c = trical.Calibration(sensor="accel", method="gn", canonical="symmetric", matrix=m, offset=[0.1, 0.2, 0.3],
                           field=9.80665)
    back = trical.Calibration.from_dict(json.loads(c.to_json()))
    assert back.matrix.tobytes() == c.matrix.tobytes() and back.offset.tobytes() == c.offset.tobytes()


def test_minimal_file_from_design(tmp_path):
    # The example of DESIGN.md (with numbers), no extra keys: readable, with the documented defaults.
    text = """{
      "format": "trical-calibration", "version": 1,
      "sensor": "mag", "method": "paper", "canonical": "symmetric",
      "matrix": [[2, 0, 0], [0, 2, 0], [0, 0, 2]],
      "offset": [1, 2, 3],
      "field": 1.0,
      "converged": true, "iterations": 123,
      "metrics": {"samples": 500, "magnitude_rms_before": 0.21, "magnitude_rms_after": 0.004},
      "some_future_key": {"ignored": true}
    }"""
    p = tmp_path / "design.json"
    p.write_text(text)
    c = trical.Calibration.load(p)
    assert c.method == "paper" and c.iterations == 123 and c.converged
    assert (c.input_unit, c.output_unit) == ("input units", "field")
    assert np.array_equal(c.apply([2.0, 3.0, 4.0]), [2.0, 2.0, 2.0])
    assert c.matrix.dtype == np.float64


def _write(tmp_path, d):
    p = tmp_path / "p.json"
    p.write_text(json.dumps(d))
    return p


def test_refuses_unknown_version(cal, tmp_path):
    d = cal.to_dict()
    for version in (2, 0, "1", 1.0, True, None):
        d["version"] = version
        with pytest.raises(ValueError, match="version") as e:
            trical.Calibration.load(_write(tmp_path, d))
        assert "p.json" in str(e.value)
    d["version"] = 2
    with pytest.raises(ValueError, match="version 2 is not supported.*reads version 1"):
        trical.Calibration.from_dict(d)


def test_refuses_wrong_format(cal, tmp_path):
    d = cal.to_dict()
    d["format"] = "imucal"
    with pytest.raises(ValueError, match="not a trical parameters file.*'imucal'"):
        trical.Calibration.load(_write(tmp_path, d))
    del d["format"]
    with pytest.raises(ValueError, match="not a trical parameters file"):
        trical.Calibration.load(_write(tmp_path, d))


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda d: d.pop("matrix"), "lacks required key(s): matrix"),
        (lambda d: d.pop("metrics"), "metrics"),
        (lambda d: d["metrics"].pop("samples"), "'metrics' lacks samples"),
        (lambda d: d.update(matrix=[[1, 0, 0], [0, 1, 0]]), "'matrix' must be 3 rows of 3 numbers"),
        (lambda d: d.update(matrix=[[1, 0, 0], [0, 1, 0], [0, 0, "1"]]), "'matrix' must be 3 rows"),
        (lambda d: d.update(matrix=[[1, 0, 0], [0, True, 0], [0, 0, 1]]), "'matrix' must be 3 rows"),
        (lambda d: d.update(offset=[1, 2]), "'offset' must be a list of 3 numbers"),
        (lambda d: d.update(offset={"x": 1}), "'offset' must be a list of 3 numbers"),
        (lambda d: d.update(field=-1.0), "field"),
        (lambda d: d.update(field="1"), "field"),
        (lambda d: d.update(sensor="gyro"), "sensor"),
        (lambda d: d.update(canonical="diagonal"), "canonical"),
        (lambda d: d.update(converged="yes"), "converged"),
        (lambda d: d.update(iterations=-3), "iterations"),
        (lambda d: d.update(iterations=2.5), "iterations"),
        (lambda d: d.update(metrics=[1, 2]), "'metrics' must be an object"),
    ],
)
def test_refuses_malformed(cal, tmp_path, change, words):
    d = cal.to_dict()
    change(d)
    with pytest.raises(ValueError) as e:
        trical.Calibration.load(_write(tmp_path, d))
    assert words in str(e.value)
    assert "p.json" in str(e.value)


def test_refuses_non_json(tmp_path):
    for text in ("", "not json", "{\"format\": ", "[1, 2, 3]", "NaN"):
        p = tmp_path / "bad.json"
        p.write_text(text)
        with pytest.raises(ValueError, match="bad.json.*not a trical parameters file"):
            trical.Calibration.load(p)
    with pytest.raises(OSError):
        trical.Calibration.load(tmp_path / "missing.json")


def test_file_is_strict_json(cal, tmp_path):
    # No NaN/Infinity tokens ever (other JSON readers refuse them): non-finite metrics become null.
    c = trical.Calibration(sensor="mag", method="gn", canonical="symmetric", matrix=np.eye(3), offset=np.zeros(3),
                           metrics={"samples": 10, "magnitude_rms_before": math.nan, "magnitude_rms_after": 0.1})
    p = tmp_path / "x.json"
    c.save(p)
    text = p.read_text()
    assert "NaN" not in text and '"magnitude_rms_before": null' in text
    json.loads(text, parse_constant=lambda s: pytest.fail(f"non-standard JSON constant {s}"))
    back = trical.Calibration.load(p)
    assert math.isnan(back.metrics["magnitude_rms_before"])
