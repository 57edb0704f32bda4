"""trical._trical: the thin binding of the trical C core (python/binding/). Use the trical package
instead; these are its functions and constants as the package calls them."""

from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
from _typeshed import ReadableBuffer, WriteableBuffer

# Readings, gyro rates and directions: a C-contiguous (N, 3) buffer of native doubles (numpy float64;
# numpy's arrays are named too: before Python 3.12 they are not a typing Buffer).
_Readings = Union[ReadableBuffer, np.ndarray[Any, Any]]
_Vector3 = Tuple[float, float, float]
_Matrix3 = Tuple[_Vector3, _Vector3, _Vector3]
# A settings dict as default_settings() returns it: field name -> int (codes, counts) or float.
_Settings = Dict[str, Union[int, float]]
# What calibrate() returns: the trical_result field names plus status, settings, trace_length,
# trace_cost and trace_cost_other (bytes of native doubles); floats, ints, bools, tuples, bytes.
_Result = Dict[str, Any]

class Error(Exception):
    """A C status other than STATUS_OK: args are (status_code, message). calibrate() also sets
    status (the code) and result (the partial result dict)."""

    status: int
    result: _Result

CANONICAL_SYMMETRIC: int
CANONICAL_UPPER_TRIANGULAR: int
COVERAGE_CELLS: int
DIP_ASSUMED: int
DIP_MEASURED: int
DIP_MODEL: int
DIP_NONE: int
INIT_ELLIPSOID: int
INIT_IDENTITY: int
INIT_SPHERE: int
LANES: int
METHOD_COUNT: int
METHOD_ELLIPSOID: int
METHOD_GN: int
METHOD_ML: int
METHOD_PAPER: int
METHOD_QUARTIC: int
MIN_SAMPLES: int
MODEL_AUTO: int
MODEL_YAW: int
YAW_MAX_TILT_DEG: int
YAW_MAX_DIP_DEG: int
MODEL_COUNT: int
MODEL_DIAGONAL: int
MODEL_FULL: int
MODEL_OFFSET: int
RANGE_EXP: int
REASON_COUNT: int
SENSOR_ACCEL: int
SENSOR_MAG: int
STATIC_MAX_EDGE: int
STATUS_ERROR_CANCELLED: int
STATUS_ERROR_COLLAPSED: int
STATUS_ERROR_DEGENERATE_INPUT: int
STATUS_ERROR_FAR_READINGS: int
STATUS_ERROR_INVALID_SETTINGS: int
STATUS_ERROR_NONFINITE_INPUT: int
STATUS_ERROR_NOT_ELLIPSOID: int
STATUS_ERROR_NULL_ARGUMENT: int
STATUS_ERROR_NUMERICAL: int
STATUS_ERROR_OUT_OF_RANGE: int
STATUS_ERROR_REFUSED: int
STATUS_ERROR_SINGULAR: int
STATUS_ERROR_TOO_FEW_SAMPLES: int
STATUS_ERROR_WORKSPACE_MISALIGNED: int
STATUS_ERROR_WORKSPACE_TOO_SMALL: int
STATUS_OK: int
STOP_CANCELLED: int
STOP_CLOSED_FORM: int
STOP_GRADIENT: int
STOP_MAX_ITERATIONS: int
STOP_RELATIVE_DECREASE: int
STOP_SETTLED: int
STOP_STALLED: int
STREAM_DEFAULT_BYTES: int
STREAM_MAX_CAPACITY: int
STREAM_MIN_CAPACITY: int
STREAM_STATE_BYTES: int
VERDICT_GOOD: int
VERDICT_REFUSED: int
VERDICT_USABLE: int
VERSION_MAJOR: int
VERSION_MINOR: int
VERSION_PATCH: int
REAL: str
VERSION: str

def calibrate(
    samples: _Readings,
    settings: Mapping[str, Union[int, float, bool]],
    trace_capacity: int = 0,
    progress: Optional[Callable[[int, int], object]] = None,
    up: Optional[_Readings] = None,
    dip_deg: float = 0.0,
) -> _Result: ...
def default_settings(sensor: int, method: int, /) -> _Settings: ...
def workspace_size(n: int, method: int, /) -> int: ...
def rejected(
    samples: _Readings,
    matrix: Sequence[float],
    offset: Sequence[float],
    robust_cut: float,
    rail_value: Sequence[float],
    /,
) -> bytes: ...
def method_available(method: int, /) -> bool: ...
def method_robust(method: int, /) -> bool: ...
def default_method(sensor: int, /) -> int: ...
def setting_ranges() -> Tuple[Tuple[str, str, float, bool, float, bool, Optional[str]], ...]: ...
def method_name(method: int, /) -> Optional[str]: ...
def method_from_name(name: str, /) -> int: ...
def model_name(model: int, /) -> Optional[str]: ...
def model_parameters(model: int, /) -> int: ...
def reason_name(bit: int, /) -> Optional[str]: ...
def verdict_name(verdict: int, /) -> Optional[str]: ...
def stop_reason_name(reason: int, /) -> str: ...
def status_str(status: int, /) -> str: ...
def coverage_cells(directions: _Readings, /) -> bytes: ...
def stream_bytes(capacity: int, /) -> int: ...
def stream_init(memory: WriteableBuffer, /) -> int: ...
def stream_add(memory: WriteableBuffer, readings: _Readings, /) -> None: ...
def stream_state(memory: WriteableBuffer, /) -> Dict[str, Any]: ...
def stream_settled(
    earlier: Mapping[str, Any], later: Mapping[str, Any], coverage_gap_deg: float, tolerance: float, /
) -> bool: ...
def static_default_settings(window: int, /) -> _Settings: ...
def static_detect(
    readings: _Readings, gyro: Optional[_Readings], settings: Mapping[str, Union[int, float]], /
) -> Tuple[List[Tuple[int, int, _Vector3, _Vector3]], Dict[str, Union[int, float]]]: ...
def scan_text(data: ReadableBuffer, /) -> Tuple[bytes, bytes]: ...
def align_default_settings(window: int, /) -> Dict[str, Union[int, float]]: ...
def align(
    accel: _Readings,
    mag: _Readings,
    accel_calibration: _Readings,
    mag_calibration: _Readings,
    still: Mapping[str, Union[int, float]],
    min_poses: int,
    max_angle_se_deg: float,
    max_iterations: int,
    /,
) -> Dict[str, Any]: ...
