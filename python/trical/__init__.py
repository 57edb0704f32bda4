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
from .calibration import *  # noqa: F401,F403 (the API; its names are calibration.__all__)
from .calibration import __all__ as _api
from .io import Readings, read_readings
from .static import StaticPoses, detect_static
from .stream import StreamCalibrator
from .table import InputFileError

#: The version of the package and of the C core it was built with (CMakeLists.txt, trical.h).
__version__ = _trical.VERSION

__all__ = [*_api, "StreamCalibrator", "InputFileError", "Readings", "read_readings", "StaticPoses",
           "detect_static", "__version__"]
