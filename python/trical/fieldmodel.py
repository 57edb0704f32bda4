"""The Earth's magnetic field expected at a place and date, from the World Magnetic Model (WMM), as
the check of a magnetometer's calibration (reason ``field_mismatch``, judged in the C core:
src/verdict.c) and as the dip of its heading estimate (``dip_source`` "model").

The model is NOAA NCEI / BGS's WMM (WMM-2025, valid 2025.0-2030.0; Chulliat et al., "The US/UK World
Magnetic Model for 2025-2030", NOAA NCEI / BGS technical report), computed by the optional package
pygeomag (``pip install 'trical[field]'``: MIT license, pure Python, no dependencies). Its stated
uncertainty (the WMM2025 error model, one standard deviation over the globe) is 138 nT in the total
intensity F and 0.20 degrees in the inclination I, far below what the tolerances here allow for a
raw sensor (below).

Nothing is judged here: this module looks the field up and turns it into the C core's settings
(field_expected and field_tolerance in the readings' unit, dip_expected_deg and dip_tolerance_deg
in degrees, heading_dip_deg with heading_dip_source "model").
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union

from . import _trical

__all__ = ["DIP_TOLERANCE_DEG", "FIELD_TOLERANCE", "NANOTESLA_PER_UNIT", "LocalField", "FieldModelError",
           "decimal_year", "heading_dip", "local_field", "parse_location"]

#: nT in one of each magnetic unit of ``--units`` (trical.units.UNITS): only these are compared in strength.
NANOTESLA_PER_UNIT: Dict[str, float] = {"nT": 1.0, "uT": 1000.0, "mG": 100.0, "gauss": 100000.0}

#: The strength's tolerance, a fraction of the model's field, given to the core in the readings' unit:
#: a raw magnetometer's fitted field is the local field times its gain, whose tolerance (datasheet
#: sensitivities, soft iron) is up to about 30 % (the same allowance as trical.units' plausible ranges);
#: a unit mix-up is a factor 10 or more, and a disturbed place (steel in a building) often 30 % or more.
FIELD_TOLERANCE = 0.3

#: The dip's tolerance, degrees: a measured dip (trical align) against the model's. The WMM's inclination
#: is good to 0.2 degrees and align's dip to about 0.1-0.5 (its dip_se_deg); the calibrations leave a few
#: tenths; indoors, iron and reinforced concrete turn the field by several degrees.
DIP_TOLERANCE_DEG = 5.0

_EXTRA = "pip install 'trical[field]'"


class FieldModelError(ValueError):
    """The field model cannot answer: the extra is not installed, the date is outside the model's
    life span, or the place is not on the Earth."""


def heading_dip(dip_deg: float, source: int) -> Dict[str, Any]:
    """The settings of the heading estimate's dip (heading_dip_deg, heading_dip_source) for a dip of
    either sign: its size, inside the setting's range [0, 90)."""
    return {"heading_dip_deg": min(abs(float(dip_deg)), 89.9), "heading_dip_source": source}


@dataclass(frozen=True)
class LocalField:
    """The Earth's field at a place and date (the WMM's): strength in nT, inclination (dip, positive
    down: the northern hemisphere) and declination (east of true north) in degrees, with the model's
    stated uncertainty of each."""

    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    year: float  # decimal year
    model: str  # "WMM-2025"
    strength_nT: float
    inclination_deg: float
    declination_deg: float
    strength_se_nT: float
    inclination_se_deg: float
    declination_se_deg: float

    def strength_in(self, unit: Optional[str]) -> Optional[float]:
        """The strength in a magnetic unit of :data:`NANOTESLA_PER_UNIT` (uT, ...), None in any other
        (counts: a raw sensor's unit has no known size)."""
        per = NANOTESLA_PER_UNIT.get(unit or "")
        return None if per is None else self.strength_nT / per

    def settings(self, unit: Optional[str], *, measured_dip_deg: Optional[float] = None) -> Dict[str, Any]:
        """The C core's settings for this place, readings in ``unit``: the strength compared where the
        unit is magnetic (field_expected, field_tolerance: :data:`FIELD_TOLERANCE` of it), the dip
        compared with a measured one (measured_dip_deg, from trical align: heading_dip_source
        measured, tolerance :data:`DIP_TOLERANCE_DEG`), else the model's dip for the heading estimate."""
        out: Dict[str, Any] = {"dip_expected_deg": self.inclination_deg}
        strength = self.strength_in(unit)
        if strength is not None:
            out.update(field_expected=strength, field_tolerance=FIELD_TOLERANCE * strength)
        if measured_dip_deg is None:
            out.update(heading_dip(self.inclination_deg, _trical.DIP_MODEL))
        else:
            out.update(heading_dip(measured_dip_deg, _trical.DIP_MEASURED), dip_measured_deg=float(measured_dip_deg),
                       dip_tolerance_deg=DIP_TOLERANCE_DEG)
        return out

    def to_dict(self) -> Dict[str, Any]:
        return {"model": self.model, "latitude_deg": self.latitude_deg, "longitude_deg": self.longitude_deg,
                "altitude_m": self.altitude_m, "year": self.year, "strength_uT": self.strength_nT / 1000,
                "inclination_deg": self.inclination_deg, "declination_deg": self.declination_deg,
                "strength_se_uT": self.strength_se_nT / 1000, "inclination_se_deg": self.inclination_se_deg,
                "declination_se_deg": self.declination_se_deg}

    def words(self) -> str:
        """'WMM-2025 at 52.0000, 4.0000, 0 m, 2026.00: 49.2 uT, dip 66.9, declination 2.1 degrees'."""
        return (f"{self.model} at {self.latitude_deg:.4f}, {self.longitude_deg:.4f}, {self.altitude_m:.0f} m, "
                f"{self.year:.2f}: {self.strength_nT / 1000:.1f} +- {self.strength_se_nT / 1000:.2f} uT, dip "
                f"{self.inclination_deg:.2f} +- {self.inclination_se_deg:.2f}, declination {self.declination_deg:.2f} "
                f"+- {self.declination_se_deg:.2f} degrees")


def decimal_year(date: Union[datetime.date, float]) -> float:
    """A date as a decimal year (2026-07-02: 2026.5), the WMM's time; a number is taken as one."""
    if isinstance(date, datetime.date):
        start = datetime.date(date.year, 1, 1)
        days = (datetime.date(date.year + 1, 1, 1) - start).days
        return date.year + ((date if not isinstance(date, datetime.datetime) else date.date()) - start).days / days
    return float(date)


def local_field(latitude_deg: float, longitude_deg: float, altitude_m: float = 0.0,
                date: Union[datetime.date, float, None] = None) -> LocalField:
    """The WMM's field at a place (geodetic latitude and longitude, degrees; altitude above the WGS 84
    ellipsoid, metres) and date (a date or a decimal year; None: today). Raises FieldModelError
    without pygeomag (the extra ``trical[field]``), for a date outside the model's life span, or a
    place off the Earth."""
    try:
        from pygeomag import GeoMag  # the optional extra trical[field]
    except ImportError:
        raise FieldModelError(f"the Earth's field model needs pygeomag: {_EXTRA}") from None
    if not (-90 <= latitude_deg <= 90 and -180 <= longitude_deg <= 360):
        raise FieldModelError(f"latitude must be in [-90, 90] and longitude in [-180, 360] degrees; got "
                              f"{latitude_deg:g}, {longitude_deg:g}")
    if not -1000 <= altitude_m <= 850000:
        raise FieldModelError(f"altitude must be in [-1000, 850000] m (the WMM's range); got {altitude_m:g}")
    year = decimal_year(datetime.date.today() if date is None else date)
    try:
        geo = GeoMag(base_year=year)
        lon = longitude_deg - 360 if longitude_deg > 180 else longitude_deg
        r = geo.calculate(glat=latitude_deg, glon=lon, alt=altitude_m / 1000, time=year)
        u = r.calculate_uncertainty()
    except ValueError as exc:  # no coefficients for the year, or beyond the model's 5-year life span
        raise FieldModelError(f"the field model has no field for {year:.2f} ({' '.join(str(exc).split())}); "
                              f"the WMM of pygeomag covers {_life_span()}") from None
    return LocalField(latitude_deg, longitude_deg, altitude_m, year, geo.model, r.f, r.i, r.d, u.f, u.i, u.d)


def _life_span() -> str:
    from pygeomag import GeoMag  # the optional extra, installed (local_field imported it)

    return f"2010.0-{GeoMag().life_span[1]:.1f}"


def parse_location(text: str) -> Tuple[float, float, float]:
    """'LAT,LON[,ALT_M]' (degrees, degrees, metres) as three numbers; ValueError names what is wrong."""
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise ValueError(f"expected LAT,LON or LAT,LON,ALT_M (degrees, degrees, metres), got {text!r}")
    return values[0], values[1], values[2] if len(values) == 3 else 0.0
