"""The exceptions of :func:`trical.calibrate`: the readings or settings cannot be calibrated
(:class:`InputError`), the solver failed (:class:`CalibrationError`), or the data do not support
the calibration found (:class:`RefusedError`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional, Tuple

from . import _trical

if TYPE_CHECKING:  # pragma: no cover
    from .result import Calibration
    from .verdict import Reason

__all__ = ["InputError", "CalibrationError", "RefusedError"]


class InputError(ValueError):
    """The readings (or settings) cannot be calibrated as given: too few readings, NaN or
    infinite values, readings that do not cover enough orientations, a setting out of range.

    ``status`` is the C status code (``trical._trical.STATUS_*``) or None when the problem was
    found before the C core was called.
    """

    def __init__(self, message: str, status: Optional[int] = None):
        super().__init__(message)
        self.status = status


class CalibrationError(RuntimeError):
    """The solver failed on these readings: the fit is not an ellipsoid, the solution
    collapsed, a matrix became singular, or a value became non-finite.

    ``status`` is the C status code (``trical._trical.STATUS_*``).
    """

    def __init__(self, message: str, status: Optional[int] = None):
        super().__init__(message)
        self.status = status



class RefusedError(CalibrationError):
    """The readings do not support the calibration the solver found (verdict ``refused``).

    ``calibration`` is that calibration (its ``verdict`` is "refused"; pass ``force=True`` to
    :func:`calibrate` to have it returned instead), ``reasons`` its :class:`Reason` tuple.
    """

    def __init__(self, message: str, calibration: Optional["Calibration"], reasons: Tuple["Reason", ...]):
        super().__init__(message, _trical.STATUS_ERROR_REFUSED)
        self.calibration = calibration
        self.reasons = reasons

