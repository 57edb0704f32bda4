"""The Python API (DESIGN.md): calibrate(), Calibration, errors, and the thin binding under it."""

import dataclasses
import importlib.metadata
import threading
import types
from pathlib import Path

import numpy as np
import pytest

import trical
from trical import _trical
from conftest import run_trical, synthetic, upper_factor
from synthetic import directions

# Noise-free recovery, relative to the largest entry of the truth. What the C core reaches on
# these data: ~2e-10 for the gradient-descent methods (stopped by the gradient tolerance), ~1e-12
# for the others; the bounds leave a margin of about 50x.
RECOVERY_TOLERANCE = {"paper": 1e-8, "quartic": 1e-8, "ellipsoid": 1e-10, "gn": 1e-10, "ml": 1e-10}


def rel_err(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max()


# ---------------------------------------------------------------------- the module


def test_module_surface():
    assert trical.METHODS[:4] == ("paper", "quartic", "ellipsoid", "gn")
    assert trical.METHODS == tuple(_trical.method_name(i) for i in range(_trical.METHOD_COUNT))
    assert trical.DEFAULT_METHOD in trical.METHODS
    assert trical.SENSORS == ("accel", "mag")
    assert trical.CANONICAL_FORMS == ("symmetric", "upper_triangular")
    assert issubclass(trical.InputError, ValueError)
    assert issubclass(trical.CalibrationError, RuntimeError)
    assert trical.FORMAT == "trical-calibration" and trical.FORMAT_VERSION == 1
    assert set(trical.SETTINGS) == {
        "lambda_", "initial_step", "armijo_alpha", "backtrack_beta", "max_iterations", "max_backtracks",
        "relative_tolerance", "gradient_tolerance", "step_tolerance", "collapse_ratio", "min_spread",
        "coverage_gap_deg", "coverage_refuse_deg", "planar_ratio", "max_relative_se", "max_reading_se",
        "max_residual", "max_misfit_ratio", "outlier_kurtosis", "motion_window", "motion_threshold", "motion_min",
        "field_min", "field_max", "robust", "robust_constant", "consistency_parts", "consistency_flag",
        "consistency_refuse", "clipping_bias", "heading_dip_deg", "max_heading_error_deg", "heading_dip_source",
        "field_expected", "field_tolerance", "dip_expected_deg", "dip_measured_deg", "dip_tolerance_deg",
    }
    assert trical.MODELS == ("full", "diagonal", "offset", "auto", "yaw") and trical.DEFAULT_MODEL == "auto"
    assert issubclass(trical.RefusedError, trical.CalibrationError)


def test_the_package_says_it_is_typed():
    # PEP 561: the installed package carries py.typed (pyproject's wheel.packages copies it)
    assert (Path(trical.__file__).parent / "py.typed").is_file()


def test_version_matches_package_metadata():
    # One version: CMakeLists.txt (the wheel's metadata) and trical.h (compiled into the binding).
    assert trical.__version__ == importlib.metadata.version("trical")
    v = f"{_trical.VERSION_MAJOR}.{_trical.VERSION_MINOR}.{_trical.VERSION_PATCH}"
    assert trical.__version__ == v


# ------------------------------------------------------------------- recovery


@pytest.mark.parametrize("sensor", ["mag", "accel"])
@pytest.mark.parametrize("method", trical.METHODS)
def test_recovers_truth_noise_free(method, sensor):
    y, M, b = synthetic(n=300, sensor=sensor, seed=3)
    cal = trical.calibrate(y, sensor=sensor, method=method)
    tol = RECOVERY_TOLERANCE[method]
    assert cal.method == method and cal.sensor == sensor and cal.canonical == "symmetric"
    assert rel_err(cal.matrix, M) < tol
    assert np.abs(cal.offset - b).max() < tol * np.linalg.norm(np.linalg.inv(M), 2)
    assert cal.converged
    mags = np.linalg.norm(cal.apply(y), axis=1)
    assert np.abs(mags - 1).max() < 10 * tol


@pytest.mark.parametrize("method", trical.METHODS)
def test_upper_triangular_canonical(method):
    y, M, b = synthetic(n=300, sensor="accel", seed=4)
    cal = trical.calibrate(y, sensor="accel", method=method, canonical="upper_triangular")
    assert cal.canonical == "upper_triangular"
    assert np.all(np.tril(cal.matrix, -1) == 0)
    assert np.all(np.diag(cal.matrix) > 0)
    assert rel_err(cal.matrix, upper_factor(M)) < 2 * RECOVERY_TOLERANCE[method]


def test_field_and_units():
    y, M, b = synthetic(n=200, sensor="accel", seed=5)
    cal = trical.calibrate(y, sensor="accel", field=9.80665, input_unit="counts", output_unit="m/s^2")
    assert cal.field == 9.80665 and cal.input_unit == "counts" and cal.output_unit == "m/s^2"
    assert np.allclose(np.linalg.norm(cal.apply(y), axis=1), 9.80665, rtol=1e-9)
    # Defaults: "input units"; "field" when the output is in multiples of the field.
    cal1 = trical.calibrate(y, sensor="accel")
    assert (cal1.input_unit, cal1.output_unit) == ("input units", "field")
    assert trical.calibrate(y, sensor="accel", field=2.0).output_unit == "output units"
    # The field only scales the output.
    assert np.array_equal(cal.matrix, cal1.matrix) and np.array_equal(cal.offset, cal1.offset)


def test_result_fields(mag_data):
    y, _, _ = mag_data
    cal = trical.calibrate(y, sensor="mag", method="gn")
    assert cal.method == "gn" and isinstance(cal.converged, bool) and isinstance(cal.iterations, int)
    assert cal.stop_reason in ("relative_decrease", "gradient", "settled")
    assert cal.initial_estimate == "ellipsoid"
    assert trical.calibrate(y, sensor="accel").initial_estimate == "identity"
    assert set(cal.metrics) == {
        "samples", "magnitude_rms_before", "magnitude_rms_after", "condition_number", "singular_ratio",
        "growth_ratio", "direction_spread", "residual_kurtosis", "relative_se", "reading_se", "misfit_ratio",
        "planar_ratio", "motion", "unique_samples", "autocorrelation", "consistency", "noise", "motion_rms",
        "quantization", "clipping_bias",
    }
    assert cal.metrics["unique_samples"] == len(y) and not cal.robust
    assert cal.consistency["parts"] == 6 and cal.consistency["disagreement"] == 0
    assert cal.metrics["samples"] == len(y)
    assert cal.metrics["magnitude_rms_after"] < 0.02 < cal.metrics["magnitude_rms_before"]
    assert cal.final_cost > 0 and cal.scale > 0 and cal.center.shape == (3,)
    assert cal.elapsed_s is not None and cal.elapsed_s >= 0
    assert cal.trical_version == trical.__version__
    assert cal.settings["lambda"] == 1.0 and cal.settings["max_iterations"] >= 1
    assert cal.cost_trace is None and cal.cost_other_trace is None
    assert "method='gn'" in repr(cal)


@pytest.mark.parametrize("trace", [False, True])
def test_result_equals_the_checked_construction(mag_data, trace):
    """calibrate() builds its result without __post_init__'s checks: the checked constructor,
    given the same fields, must give the same values of the same types."""
    y, _, _ = mag_data
    for method in ("paper", "gn"):
        cal = trical.calibrate(y, method=method, trace=trace, max_iterations=50)
        checked = trical.Calibration(**{f.name: getattr(cal, f.name) for f in dataclasses.fields(cal)})
        for f in dataclasses.fields(cal):
            a, b = getattr(cal, f.name), getattr(checked, f.name)
            assert type(a) is type(b), f.name
            if isinstance(a, np.ndarray):
                assert a.dtype == b.dtype and a.flags.writeable is b.flags.writeable is False, f.name
                assert np.array_equal(a, b, equal_nan=True), f.name
            elif isinstance(a, types.MappingProxyType):
                assert dict(a) == dict(b) and all(type(a[k]) is type(b[k]) for k in a), f.name
            else:
                assert a == b, f.name


def test_default_method_is_used(mag_data):
    y, _, _ = mag_data
    assert trical.calibrate(y).method == trical.DEFAULT_METHOD == "ml"
    assert trical.calibrate(y).sensor == "mag"
    accel, _, _ = synthetic(n=300, sensor="accel", sigma=0.01, seed=3)
    assert trical.calibrate(accel, sensor="accel").method == trical.DEFAULT_METHODS["accel"] == "gn"
    assert trical.calibrate(accel, sensor="accel", method=None).method == "gn"


def test_settings_pass_through(mag_data):
    y, _, _ = mag_data
    cal = trical.calibrate(y, method="paper", lambda_=0.5, initial_step=0.25, max_iterations=7, force=True)
    assert cal.settings["lambda"] == 0.5 and cal.settings["initial_step"] == 0.25
    assert cal.iterations == 7 and not cal.converged and cal.stop_reason == "max_iterations"
    # numpy scalars are numbers too
    cal = trical.calibrate(y, method="paper", lambda_=np.float64(0.5), max_iterations=np.int64(3), force=True)
    assert cal.iterations == 3


def test_trace():
    y, _, _ = synthetic(n=100, sigma=0.005, seed=6)
    cal = trical.calibrate(y, method="paper", trace=True)
    assert cal.cost_trace.shape == (cal.iterations + 1,)
    assert cal.cost_trace[-1] == cal.final_cost
    assert np.all(np.diff(cal.cost_trace) <= 0)  # Armijo: every accepted step decreases J
    assert cal.cost_other_trace.shape == cal.cost_trace.shape  # J0 at the same iterates
    assert not cal.cost_trace.flags.writeable
    gn = trical.calibrate(y, method="gn", trace=True)
    assert gn.cost_trace.shape == (gn.iterations + 1,) and gn.cost_other_trace is None
    short = trical.calibrate(y, method="paper", trace=5)
    assert short.cost_trace.shape == (5,)
    assert np.array_equal(short.cost_trace, cal.cost_trace[:5])
    assert trical.calibrate(y, method="ellipsoid", trace=True).cost_trace.shape == (0,)


def test_numpy_and_lists_accepted():
    y, _, _ = synthetic(n=50, seed=7)
    a = trical.calibrate(y)
    assert np.array_equal(trical.calibrate(y.tolist()).matrix, a.matrix)
    assert np.array_equal(trical.calibrate(np.asfortranarray(y)).matrix, a.matrix)
    assert np.array_equal(trical.calibrate(y[::-1][::-1]).matrix, a.matrix)
    counts = np.round(y * 100).astype(np.int32)  # raw integer counts
    assert trical.calibrate(counts).converged


def test_calls_in_threads_agree():
    # The binding releases the GIL around trical_calibrate(); concurrent calls share nothing.
    y, _, _ = synthetic(n=200, sigma=0.01, seed=8)
    ref = trical.calibrate(y, method="paper")
    out = [None] * 4

    def run(i):
        out[i] = trical.calibrate(y, method="paper")

    threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for c in out:
        assert np.array_equal(c.matrix, ref.matrix) and c.iterations == ref.iterations


# ------------------------------------------------------------ independent oracle


def test_gn_agrees_with_scipy_least_squares(mag_data):
    """scipy.optimize.least_squares minimizing sum (|H y - v| - 1)^2 over symmetric H and v,
    on the raw (unscaled) readings from its own starting point, finds the same minimum as gn.

    The noise (0.5% of the field, N = 400) makes each estimate uncertain by about
    sigma / sqrt(N) ~ 3e-4 relative; both minimize the same function, so they must agree far
    inside that: to 1e-7, which is what both solvers' tolerances allow.
    """
    optimize = pytest.importorskip("scipy.optimize")
    y, M_true, b_true = mag_data

    def unpack(p):
        H = np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])
        return H, p[6:9]

    def residuals(p):
        H, v = unpack(p)
        return np.linalg.norm(y @ H.T - v, axis=1) - 1

    c0 = y.mean(axis=0)
    r0 = np.linalg.norm(y - c0, axis=1).mean()
    p0 = np.r_[np.full(3, 1 / r0), np.zeros(3), c0 / r0]
    sol = optimize.least_squares(residuals, p0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=10000)
    H, v = unpack(sol.x)
    b = np.linalg.solve(H, v)

    cal = trical.calibrate(y, sensor="mag", method="gn")
    assert rel_err(cal.matrix, H) < 1e-7
    assert np.abs(cal.offset - b).max() < 1e-7 * np.linalg.norm(np.linalg.inv(H), 2)
    assert cal.final_cost == pytest.approx(np.sum(sol.fun**2), rel=1e-8)
    # ... and both are near the truth, within the noise.
    sigma_rel = 0.005 / np.sqrt(len(y))
    assert rel_err(cal.matrix, M_true) < 20 * sigma_rel
    assert np.abs(cal.offset - b_true).max() < 20 * sigma_rel * 48


# ------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "samples, words",
    [
        (np.zeros((100, 2)), ["(N, 3)", "(100, 2)"]),
        (np.zeros(300), ["(N, 3)", "(300,)"]),
        (np.zeros((3, 100)), ["(N, 3)", "(3, 100)", "transpose"]),
        (np.zeros((10, 3, 1)), ["(N, 3)", "(10, 3, 1)"]),
        (np.array([["a", "b", "c"]] * 20), ["real numbers", "<U1"]),
        (np.ones((20, 3), dtype=complex), ["real numbers", "complex"]),
        (np.ones((20, 3), dtype=bool), ["real numbers", "bool"]),
        ([[1, 2, 3], [4, 5]], ["(N, 3)"]),
        ("1 2 3", ["(N, 3)", "str"]),
    ],
)
def test_shape_and_dtype_errors(samples, words):
    with pytest.raises(ValueError) as e:
        trical.calibrate(samples)
    for w in words:
        assert w in str(e.value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nonfinite_readings(bad):
    y, _, _ = synthetic(n=50, seed=9)
    y[17, 1] = bad
    with pytest.raises(trical.InputError, match=r"NaN or infinite.*row 17"):
        trical.calibrate(y)


def test_too_few_readings():
    """The fewest readings are the model's parameters (C: trical_model_parameters), exact repeats
    counted once: 3 for auto (whose smallest model, offset, has 4), 8 for the full model."""
    y, _, _ = synthetic(n=9, seed=10)
    with pytest.raises(trical.InputError, match="only 3 reading.*at least 4 .*the smallest model's 4") as e:
        trical.calibrate(y[:3])
    assert e.value.status == _trical.STATUS_ERROR_TOO_FEW_SAMPLES
    with pytest.raises(trical.InputError, match="only 8 reading.*at least 9 .*the full model's 9"):
        trical.calibrate(y[:8], model="full")
    with pytest.raises(trical.InputError, match="only 10 reading.*count once.*at least 9"):
        trical.calibrate(np.repeat(y[:5], 2, axis=0), model="full")
    assert trical.calibrate(y[:4], force=True).model == "offset"
    assert trical.calibrate(y, force=True).model in ("full", "diagonal", "offset")
    with pytest.raises(trical.InputError, match="only 0 reading"):
        trical.calibrate(np.zeros((0, 3)))


def test_planar_readings():
    rng = np.random.default_rng(0)
    d = directions(rng, 60)
    d[:, 2] = 0.3  # every reading in one plane
    with pytest.raises(trical.InputError, match="lie in a plane or on a line.*rotate the sensor") as e:
        trical.calibrate(d, sensor="accel")
    assert e.value.status == _trical.STATUS_ERROR_DEGENERATE_INPUT


@pytest.mark.parametrize("spike", [1e6, 1e300])
def test_a_spike_is_named_not_taken_for_a_plane(spike, tmp_path):
    """A full sphere with one corrupted reading far beyond it (1e6 or 1e300 on an axis, against a
    field of 300): refused naming that reading (FAR_READINGS), not as readings in a plane, which they
    were before; in the CLI exit 3 with the reading's number."""
    rng = np.random.default_rng(1)
    y = directions(rng, 500) * 300 + np.array([50.0, -20.0, 10.0]) + rng.normal(size=(500, 3))
    y[100, 0] = spike
    with pytest.raises(trical.InputError, match="lie so far from the rest.*reading 101 of 500") as e:
        trical.calibrate(y, sensor="mag")
    assert e.value.status == _trical.STATUS_ERROR_FAR_READINGS
    np.savetxt(tmp_path / "spike.csv", y, delimiter=",", header="mx,my,mz", comments="")
    r = run_trical("calibrate", tmp_path / "spike.csv", "--sensor", "mag")
    assert r.returncode == 3 and "reading 101 of 500" in r.stderr and "plane" not in r.stderr


def test_narrow_cone_is_refused_with_advice():
    """A cone of half-angle 37 degrees (the old collapse case): gn's full model collapses or is
    undetermined, and auto's smaller models cannot be trusted either: refused, with the
    calibration and its reasons on the exception; force=True returns it instead."""
    y, _, _ = synthetic(n=80, sigma=0.002, seed=12, cap_deg=36.87)
    with pytest.raises(trical.RefusedError, match="calibration refused") as e:
        trical.calibrate(y, method="gn", model="full")
    assert e.value.status == _trical.STATUS_ERROR_REFUSED
    assert e.value.calibration.verdict == "refused" and e.value.reasons
    assert {r.code for r in e.value.reasons if r.refuses} & {"collapsed", "undetermined", "coverage"}
    cal = trical.calibrate(y, method="gn", model="full", force=True)
    assert cal.verdict == "refused" and cal.reasons == e.value.reasons
    with pytest.raises(trical.CalibrationError, match="not an ellipsoid.*method 'gn'") as e2:
        trical.calibrate(y, method="ellipsoid", model="full")
    assert e2.value.status == _trical.STATUS_ERROR_NOT_ELLIPSOID


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        ({"sensor": "gyro"}, ValueError, ["sensor", "'accel', 'mag'", "'gyro'"]),
        ({"method": "newton"}, ValueError, ["method", "'paper'", "'newton'"]),
        ({"canonical": "lower"}, ValueError, ["canonical", "'symmetric'"]),
        ({"field": 0}, ValueError, ["field", "positive"]),
        ({"field": -9.8}, ValueError, ["field"]),
        ({"field": float("nan")}, ValueError, ["field"]),
        ({"field": "1"}, ValueError, ["field"]),
        ({"input_unit": 3}, ValueError, ["input_unit"]),
        ({"trace": -1}, ValueError, ["trace"]),
        ({"tolerance": 1e-3}, TypeError, ["unexpected keyword argument 'tolerance'", "lambda_"]),
        ({"lambda": 1.0}, TypeError, ["spell it lambda_"]),
        ({"lambda_": "big"}, TypeError, ["lambda_", "real number", "str"]),
        ({"max_iterations": 1.5}, TypeError, ["max_iterations", "integer", "float"]),
        ({"max_iterations": True}, TypeError, ["max_iterations", "integer", "bool"]),
        ({"max_iterations": 0}, ValueError, ["max_iterations", "[1, "]),
        ({"max_iterations": 10**12}, ValueError, ["max_iterations"]),
        ({"lambda_": -1.0}, trical.InputError, ["out of its range", "lambda_=-1.0", "lambda_ > 0"]),
        ({"armijo_alpha": 0.7}, trical.InputError, ["armijo_alpha in (0, 0.5)"]),
    ],
)
def test_argument_errors(kwargs, exc, words):
    y, _, _ = synthetic(n=50, seed=13)
    with pytest.raises(exc) as e:
        trical.calibrate(y, **kwargs)
    for w in words:
        assert w in str(e.value)


# ---------------------------------------------------------- Calibration misuse


@pytest.fixture
def cal(mag_data):
    return trical.calibrate(mag_data[0])


def test_calibration_is_immutable(cal):
    with pytest.raises(dataclasses.FrozenInstanceError):
        cal.field = 2.0
    with pytest.raises(ValueError):
        cal.matrix[0, 0] = 1.0
    with pytest.raises(ValueError):
        cal.offset[:] = 0
    with pytest.raises(TypeError):
        cal.metrics["samples"] = 1


def test_apply(cal, mag_data):
    y = mag_data[0]
    out = cal.apply(y)
    assert out.shape == y.shape and out.dtype == np.float64
    assert np.allclose(out, cal.field * ((y - cal.offset) @ cal.matrix.T), rtol=1e-14, atol=1e-15)
    # The same bits for a reading whatever batch it comes in.
    for k in range(0, len(y), 37):
        assert np.array_equal(cal.apply(y[k : k + 5]), out[k : k + 5])
    one = cal.apply(y[5])
    assert one.shape == (3,) and np.array_equal(one, out[5])
    assert np.array_equal(cal.apply(y.tolist()), out)
    assert np.array_equal(cal.apply(y[:1]), out[:1])
    assert cal.apply(np.zeros((0, 3))).shape == (0, 3)


@pytest.mark.parametrize(
    "raw, words",
    [
        (np.zeros((4, 2)), ["(N, 3) or (3,)", "(4, 2)"]),
        (np.zeros(2), ["(2,)"]),
        (np.zeros((2, 3, 3)), ["(2, 3, 3)"]),
        (np.array([[1.0, np.nan, 2.0]]), ["NaN or infinite", "row 0"]),
        (np.array([1.0, 2.0, np.inf]), ["NaN or infinite"]),
        (np.array(["x", "y", "z"]), ["real numbers"]),
        (None, ["real numbers"]),
    ],
)
def test_apply_refuses_misuse(cal, raw, words):
    with pytest.raises(ValueError) as e:
        cal.apply(raw)
    for w in words:
        assert w in str(e.value)


def test_constructor_validates():
    good = dict(sensor="mag", method="gn", canonical="symmetric", matrix=np.eye(3), offset=np.zeros(3))
    c = trical.Calibration(**good)
    assert np.array_equal(c.apply([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])
    for key, value in [
        ("matrix", np.eye(2)),
        ("matrix", [[1, 0, 0], [0, np.nan, 0], [0, 0, 1]]),
        ("offset", [0, 0]),
        ("sensor", "baro"),
        ("canonical", "diag"),
        ("field", 0.0),
        ("method", ""),
        ("iterations", -1),
        ("converged", "yes"),
    ]:
        with pytest.raises(ValueError):
            trical.Calibration(**{**good, key: value})


# ------------------------------------------------------------------ the binding


def test_binding_default_settings():
    s = _trical.default_settings(_trical.SENSOR_MAG, _trical.METHOD_PAPER)
    assert list(s) == [
        "sensor", "method", "canonical", "model", "lambda", "initial_step", "armijo_alpha", "backtrack_beta",
        "max_iterations", "max_backtracks", "relative_tolerance", "gradient_tolerance", "step_tolerance",
        "collapse_ratio", "min_spread", "coverage_gap_deg", "coverage_refuse_deg", "planar_ratio",
        "max_relative_se", "max_reading_se", "max_residual", "max_misfit_ratio", "outlier_kurtosis",
        "motion_window", "motion_threshold", "motion_min", "field_min", "field_max", "robust", "robust_constant",
        "consistency_parts", "consistency_flag", "consistency_refuse", "clipping_bias",
        "heading_dip_deg", "max_heading_error_deg", "heading_dip_source",
        "field_expected", "field_tolerance", "dip_expected_deg", "dip_measured_deg", "dip_tolerance_deg",
    ]
    assert (s["sensor"], s["method"], s["canonical"]) == (1, 0, 0)
    assert (s["lambda"], s["initial_step"], s["armijo_alpha"], s["backtrack_beta"]) == (1.0, 1.0, 0.3, 0.5)
    with pytest.raises(ValueError):
        _trical.default_settings(2, 0)
    with pytest.raises(ValueError):
        _trical.default_settings(0, _trical.METHOD_COUNT)
    with pytest.raises(TypeError):
        _trical.default_settings("mag", 0)


def test_binding_calibrate_dict():
    y, _, _ = synthetic(n=60, sigma=0.01, seed=14)
    r = _trical.calibrate(y, {"method": _trical.METHOD_PAPER}, 10)
    for key in ("matrix", "offset", "method", "canonical", "initial_estimate", "stop_reason", "converged",
                "iterations", "final_cost", "scale", "center", "samples", "magnitude_rms_before",
                "magnitude_rms_after", "condition_number", "singular_ratio", "direction_spread", "status",
                "settings", "trace_length", "trace_cost", "trace_cost_other"):
        assert key in r
    assert r["status"] == _trical.STATUS_OK and r["trace_length"] == 10
    assert len(r["trace_cost"]) == 10 * 8 and len(r["trace_cost_other"]) == 10 * 8
    assert len(r["matrix"]) == 3 and all(len(row) == 3 for row in r["matrix"])
    assert _trical.stop_reason_name(r["stop_reason"]) in ("relative_decrease", "gradient", "max_iterations")
    r0 = _trical.calibrate(y, {}, 0)
    # no method: the core's default for the sensor (trical_default_method; mag: ml)
    assert r0["method"] == _trical.default_method(_trical.SENSOR_MAG) == _trical.METHOD_ML
    assert r0["trace_length"] == 0 and r0["trace_cost"] == b""


def test_binding_refuses_bad_arguments():
    y, _, _ = synthetic(n=60, seed=15)
    with pytest.raises(ValueError, match="format 'd'"):
        _trical.calibrate(y.astype(np.float32), {}, 0)
    with pytest.raises(ValueError, match=r"\(N, 3\).*\(60, 2\)"):
        _trical.calibrate(np.ascontiguousarray(y[:, :2]), {}, 0)
    with pytest.raises(ValueError, match="dimension"):
        _trical.calibrate(y.ravel(), {}, 0)
    with pytest.raises(TypeError, match="C-contiguous"):
        _trical.calibrate(np.asfortranarray(y), {}, 0)
    with pytest.raises(TypeError, match="C-contiguous"):
        _trical.calibrate(y.tolist(), {}, 0)
    with pytest.raises(TypeError, match="unknown setting 'lambda_'"):
        _trical.calibrate(y, {"lambda_": 1.0}, 0)
    with pytest.raises(TypeError, match="must be a dict"):
        _trical.calibrate(y, [("lambda", 1.0)], 0)
    with pytest.raises(TypeError, match="keys must be str"):
        _trical.calibrate(y, {1: 1.0}, 0)
    with pytest.raises(ValueError, match="method"):
        _trical.calibrate(y, {"method": 99}, 0)
    with pytest.raises(ValueError, match="trace_capacity"):
        _trical.calibrate(y, {}, -1)


def test_binding_error_carries_status():
    y, _, _ = synthetic(n=3, seed=16)
    with pytest.raises(_trical.Error) as e:
        _trical.calibrate(y, {}, 0)
    assert e.value.args == (_trical.STATUS_ERROR_TOO_FEW_SAMPLES, _trical.status_str(_trical.STATUS_ERROR_TOO_FEW_SAMPLES))
    assert e.value.status == _trical.STATUS_ERROR_TOO_FEW_SAMPLES
    assert e.value.result["samples"] == 3
    assert e.value.result["verdict"] == 2 and e.value.result["reasons"] == 0  # a failure never reads good


def test_binding_names():
    assert _trical.status_str(_trical.STATUS_OK) == "success"
    assert _trical.status_str(12345) == "unknown status"
    assert _trical.method_name(_trical.METHOD_GN) == "gn" and _trical.method_name(-1) is None
    assert _trical.method_from_name("quartic") == _trical.METHOD_QUARTIC
    with pytest.raises(ValueError):
        _trical.method_from_name("nope")
    assert _trical.stop_reason_name(_trical.STOP_GRADIENT) == "gradient"
    assert _trical.workspace_size(100, _trical.METHOD_PAPER) > 0


def test_force_is_a_bool():
    y, _, _ = synthetic(n=100, sensor="mag", sigma=0.01)
    for bad in ("no", 1, None):
        with pytest.raises(ValueError, match="force"):
            trical.calibrate(y, sensor="mag", force=bad)
    assert trical.calibrate(y, sensor="mag", force=np.bool_(True)).verdict
