"""trical: calibration of 3-axis accelerometers and magnetometers.

    import trical
    cal = trical.calibrate(samples, sensor="mag")   # samples: (N, 3) raw readings
    cal.matrix, cal.offset, cal.field, cal.converged, cal.iterations, cal.metrics
    calibrated = cal.apply(raw)                     # field * (raw - offset) @ matrix.T
    cal.save("params.json"); cal = trical.Calibration.load("params.json")
    cal.save_c_header("params.h", prefix="trical_mag")

The numbers come from the C99 core (include/trical.h) through the thin binding trical._trical.
"""

from . import _trical
from .align import Alignment, align
from .calibration import DEFAULT_METHOD, DEFAULT_METHODS, DEFAULT_MODEL, METHODS, SETTINGS, calibrate
from .errors import CalibrationError, InputError, RefusedError
from .fieldmodel import FieldModelError, LocalField, local_field
from .io import Readings, read_readings
from .persistence import FORMAT, FORMAT_VERSION
from .result import CANONICAL_FORMS, MODELS, SENSORS, Calibration
from .static import StaticPoses, detect_static
from .stream import StreamCalibrator
from .table import InputFileError
from .units import DEFAULT_INPUT_UNIT, DEFAULT_OUTPUT_UNIT, UNITS
from .verdict import REASONS, VERDICTS, Reason

#: The version of the package and of the C core it was built with (CMakeLists.txt, trical.h).
__version__ = _trical.VERSION

__all__ = [
    "Alignment",
    "CANONICAL_FORMS",
    "Calibration",
    "CalibrationError",
    "DEFAULT_INPUT_UNIT",
    "DEFAULT_METHOD",
    "DEFAULT_METHODS",
    "DEFAULT_MODEL",
    "DEFAULT_OUTPUT_UNIT",
    "FORMAT",
    "FORMAT_VERSION",
    "InputError",
    "FieldModelError",
    "LocalField",
    "local_field",
    "METHODS",
    "MODELS",
    "REASONS",
    "Reason",
    "RefusedError",
    "SENSORS",
    "SETTINGS",
    "UNITS",
    "VERDICTS",
    "align",
    "calibrate",
    "StreamCalibrator",
    "InputFileError",
    "Readings",
    "read_readings",
    "StaticPoses",
    "detect_static",
    "__version__",
]
