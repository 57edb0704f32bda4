"""Words for the verdict the C core reached (src/verdict.c): one message per reason that says
what to do. No judgment is made here: which reasons apply, and which refuse, is the core's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence, Tuple

import numpy as np

from . import _trical
from .fieldmodel import NANOTESLA_PER_UNIT

__all__ = ["DIP_SOURCES", "REASONS", "VERDICTS", "Reason", "direction_words", "gap_words", "heading_words", "reasons_of"]

#: The stable reason codes, in the C core's bit order.
REASONS: Tuple[str, ...] = tuple(_trical.reason_name(1 << i) for i in range(_trical.REASON_COUNT))

#: Verdict names by C code.
VERDICTS: Tuple[str, ...] = tuple(_trical.verdict_name(i) for i in range(3))

#: Where a heading estimate's dip comes from, by C code (trical_dip_source; "none": no estimate).
DIP_SOURCES = {_trical.DIP_NONE: "none", _trical.DIP_ASSUMED: "assumed", _trical.DIP_MEASURED: "measured",
               _trical.DIP_MODEL: "model"}


@dataclass(frozen=True)
class Reason:
    """One reason of a verdict: its stable ``code``, a ``message`` that says what to do, and
    whether it ``refuses`` the calibration."""

    code: str
    message: str
    refuses: bool = False

    def to_dict(self) -> dict:
        return {"code": self.code, "message": self.message, "refuses": self.refuses}


_AXES = ("x", "y", "z")


def direction_words(v: Sequence[float]) -> str:
    """A unit vector in the sensor's frame as axis words: '+z', '-x', 'between +x and -z'."""
    v = np.asarray(v, dtype=float)
    order = np.argsort(-np.abs(v), kind="stable")
    main = [i for i in order if abs(v[i]) >= 0.45 * abs(v[order[0]])][:2]
    words = [("+" if v[i] >= 0 else "-") + _AXES[i] for i in main]
    return words[0] if len(words) == 1 else f"between {words[0]} and {words[1]}"


def gap_words(r: Mapping[str, Any]) -> str:
    """The largest empty region of a result (the binding's keys) in words."""
    return f"no readings within {r['coverage_gap_deg']:.0f} degrees of {direction_words(r['coverage_gap_direction'])}"


def heading_words(heading: Mapping[str, Any]) -> str:
    """A calibration's expected heading error (its ``heading`` mapping) in words: '+-0.8 degrees RMS,
    2.1 worst, at an assumed dip of 60 degrees (...)'."""
    if heading["dip_source"] == "measured":
        dip = f"at the recording's dip of {heading['dip_deg']:.0f} degrees"
    elif heading["dip_source"] == "model":
        dip = f"at the field model's dip of {heading['dip_deg']:.0f} degrees at the place (--location)"
    else:
        dip = (f"at an assumed dip of {heading['dip_deg']:.0f} degrees (setting heading_dip_deg; no accelerometer "
               "measured it)")
    return f"+-{heading['rms_deg']:.2g} degrees RMS, {heading['worst_deg']:.2g} worst, {dip}"


def _turn(sensor: str, direction: str) -> str:
    """What to do so that calibrated readings point in direction ('+z', 'between +x and -z')."""
    what = f"its {direction} axis" if not direction.startswith("between") else f"the direction {direction}"
    if sensor == "accel":
        return f"hold the device still with {what} pointing up"
    return (f"turn the device so that {what} points along the magnetic field (north, and down in the "
            "northern hemisphere)")


def _robust_hint(r: Mapping[str, Any], what: str) -> str:
    """The advice to try robust estimation, where it was turned off (--no-robust; by default the
    core tries it where the evidence asks) and the method has it."""
    if r["settings"]["robust"] != 0 or _trical.method_name(r["method"]) not in ("gn", "ml", "ellipsoid"):
        return ""
    return f", or calibrate with robust estimation (--robust; robust=True in Python), which gives {what} weight 0"


def _message(code: str, cause: str, value: float, limit: float, refuses: bool, r: Mapping[str, Any], sensor: str,
             unit: str) -> str:
    """The words for reason ``code``, which test ``cause`` fired by comparing ``value`` with ``limit``
    (the C core's record: trical_result.cause, cause_value, cause_limit)."""
    model = _trical.model_name(r["model"])
    if code == "coverage" and cause == "yaw_arc":
        beyond = "; beyond " + f"{limit:.0f} degrees is refused" if refuses else ""
        return (f"the vehicle turned through only {360 - value:.0f} degrees of heading ({value:.0f} degrees of headings "
                f"have no reading{beyond}): turn it through at least one whole circle (two, slowly, are better) and "
                "record again")
    if code == "yaw_only":
        vertical = (f"the vertical axis' gain and its coupling into the horizontal axes from the log's tilts "
                    f"({r['yaw_tilt_rms_deg']:.1f} degrees RMS)" if r["yaw_vertical_calibrated"] else
                    f"the vertical axis' gain taken as the horizontal's and its coupling into the horizontal axes as "
                    f"none (the log tilts {r['yaw_tilt_rms_deg']:.1f} degrees RMS, too little to show them)")
        return (f"the yaw model: the horizontal soft and hard iron from turns about the vertical, the vertical offset "
                f"from the field's dip of {r['yaw_dip_deg']:.0f} degrees, {vertical}: the calibration holds near the "
                f"log's attitudes (tilted up to {value:.0f} degrees), not for the device tumbled; to calibrate it "
                "fully, also tilt it (nose up and down, roll it on its side)")
    if code == "coverage":
        if cause in ("spread", "gap_refuse"):
            why = (f"their spread is {value:.2g}, below {limit:.2g}: 0 is one direction, 1 a balanced sphere"
                   if cause == "spread" else
                   f"no readings within {value:.0f} degrees of the opposite side; beyond {limit:.0f} degrees is refused")
            return (f"the calibrated directions point (nearly) one way ({why}): rotate the device through as many "
                    "different orientations as you can (ideally the whole sphere) and record again")
        ml = ("; for a continuous log, --method ml (method='ml') is the one to trust on part of the sphere: "
              "gn's fit drifts there (README, \"Methods\")"
              if sensor == "accel" and _trical.method_name(r["method"]) == "gn" else "")
        return (f"{gap_words(r)} ({100 * r['coverage_fraction']:.0f} % of the sphere covered): "
                f"{_turn(sensor, direction_words(r['coverage_gap_direction']))}, and record again{ml}")
    if code == "planar":
        axis = direction_words(r["planar_normal"]).replace("+", "").replace("-", "")
        about = f"its {axis} axis" if not axis.startswith("between") else f"an axis {axis}"
        vehicle = ("; a vehicle that cannot be tumbled calibrates with the yaw model: give each reading's up "
                   "direction and the field's dip (--up-columns or --level, with --location or --heading-dip; up= "
                   "and dip_deg= in Python)" if sensor == "mag" else "")
        return (f"the directions lie near one plane: the device was turned only about {about}; "
                f"also tilt it (nose up and down, roll it on its side) and record again{vehicle}")
    if code == "unchecked":
        return (f"{value:.0f} readings for the {model} model's {limit:.0f} parameters: the fit is exact, and nothing "
                "redundant checks it (its standard errors rest on no residual); record more readings or poses to "
                "have it checked")
    if code == "undetermined":
        smaller = {"full": " or choose a smaller model (--model diagonal or offset)",
                   "diagonal": " or choose the offset model (--model offset)"}.get(model, "")
        if cause == "misfit" and not refuses:
            return (f"the {model} model leaves {value:.3g}x the full model's magnitude error (more than "
                    f"{limit:.3g}x): the sensor has errors this model lacks (cross-coupling, or a scale per axis), "
                    "and they stay in the output; --model full (model='full') corrects them")
        if cause == "misfit":
            return (f"the readings do not determine the full model, and the {model} model leaves {value:.3g}x its "
                    f"magnitude error (more than {limit:.3g}x: the data need the parameters it lacks): record more "
                    "orientations")
        if cause == "few_readings":
            return (f"only {value:.0f} readings for the {model} model's parameters (fewer than {limit:.0f}, two a "
                    "parameter): too few to check the fit against the noise (its standard errors rest on few "
                    "residuals); record more readings")
        if cause == "poses":
            return (f"{value:.0f} static poses for the {model} model's {limit:.0f} parameters: each pose fixes one "
                    f"constraint, so they cannot determine it whatever their noise; hold at least {limit:.0f} "
                    f"different poses (twice as many checks them){smaller}")
        if model == "yaw" and cause in ("relative_se", "reading_se"):
            what = (f"its largest standard error is {100 * value:.2g} % (above {100 * limit:.2g} %)" if cause == "relative_se"
                    else f"its largest standard error is {value:.2g} per reading (above {limit:.2g})")
            return (f"the readings do not determine the yaw model: {what}, and the fit leaves "
                    f"{100 * r['magnitude_rms_after']:.2g} % of the field: record more turns, slowly, and check the "
                    "up direction and the dip (an assumed level on a vehicle that tilts, or a dip that is not the "
                    "place's, leaves more than the sensor's noise) and that the log is one sensor state (a current "
                    "switched on, another board, iron moved near it)")
        if cause == "relative_se" and not np.isfinite(value):
            return (f"the readings do not determine the {model} model (its normal equations are singular): record "
                    f"more orientations{smaller}")
        if cause == "relative_se":
            return (f"the readings do not determine the {model} model: its largest standard error is "
                    f"{100 * value:.2g} % (of |M| for the matrix, of the field for the offset; above {100 * limit:.2g} %): "
                    f"record more orientations{smaller}")
        return (f"the readings do not determine the {model} model: its largest standard error is {value:.2g} per "
                f"reading (above {limit:.2g}; pure noise gives about 1, the directions say too little): record more "
                f"orientations{smaller}")
    if code == "worse_than_raw" and cause == "residual_limit":
        return (f"the magnitude error after calibration is {100 * value:.3g} % of the field, above {100 * limit:.3g} %: "
                "the readings do not lie on an ellipsoid (a sensor that did not turn, the wrong columns, motion, or "
                "several sensors mixed); check the input and record again")
    if code == "worse_than_raw":
        return (f"the magnitude error after calibration ({100 * value:.3g} %) is larger than before "
                f"({100 * limit:.3g} %): this calibration makes the readings worse; record again through many more "
                "orientations")
    if code == "not_converged":
        return (f"the solver stopped ({_trical.stop_reason_name(r['stop_reason'])}) after {value:.0f} iterations "
                f"(of at most {limit:.0f}) without converging: the result may be poor; try --method gn or ml, or "
                "record more orientations")
    if code == "collapsed":
        moved = (f"smallest singular value shrank to {value:.2g}x its start, below {limit:.2g}x" if cause == "shrank"
                 else f"largest singular value grew to {value:.2g}x its start, above {limit:.2g}x")
        return (f"the solution collapsed toward a degenerate minimum (the matrix's {moved}): "
                "the readings cover too few orientations, or gross outliers (zero rows, overflow values) pull the fit; "
                "record again through many more" + _robust_hint(r, "outliers"))
    if code == "field_implausible":
        lo, hi = r["settings"]["field_min"], r["settings"]["field_max"]
        return (f"the fitted field is {value:.4g} {unit}, {'below' if cause == 'field_low' else 'above'} the "
                f"{lo:g}-{hi:g} {unit} plausible in {unit}: check --units (are the readings in another unit?)")
    if code == "outliers":
        tails = (f"the residuals are heavy-tailed (kurtosis {value:.3g}, above {limit:.3g}; normal noise gives 3)"
                 if cause == "kurtosis" else "")
        if r["rejected"] > 0:
            share = 100 * r["rejected"] / max(r["samples"], 1)
            what = (f"the robust fit gave {r['rejected']} readings ({share:.2g} %) weight 0 and calibrated from the "
                    "others" + (f"; among those, {tails}" if tails else ""))
            if sensor == "accel":
                return (f"{what}: some readings are disturbed (taken in motion, whose acceleration adds to gravity; "
                        "a bump; a glitch): the calibration holds for the others; --static calibrates from the still "
                        "intervals, and rejected_mask() (Python) marks the readings left out")
            return (f"{what}: some readings are disturbed (iron or a magnet nearby, a current switched on for a while, "
                    "a glitch): the calibration holds for the others; rejected_mask() (Python) marks the readings "
                    "left out")
        return (f"{tails}: some readings are disturbed (iron or a magnet nearby, a bump during a pose); remove them "
                "or record again" + _robust_hint(r, "them"))
    if code == "clipping" and cause == "pile":
        return (f"{value:.0f} readings sit at an axis' extreme value (the ADC's rails or an overflow marker): use a "
                "larger measuring range, or remove those readings" + _robust_hint(r, "them"))
    if code == "clipping":
        axis = ("+x", "-x", "+y", "-y", "+z", "-z")[r["clipping_axis"]]
        return (f"the readings near {axis} stop short of the fitted ellipsoid by {100 * value:.2g} % of the field on "
                f"average (above {100 * limit:.2g} %: an axis at its analog rail, or a compressing amplifier): use a "
                "larger measuring range, or remove those readings")
    if code == "motion":
        return (f"the accelerometer moved while recording: among readings of the same direction its calibrated "
                f"magnitude varies by {100 * r['motion_rms']:.2g} % of the field beyond its noise "
                f"({value:.3g}x the {100 * r['noise']:.2g} % of its quietest block; limits "
                f"{limit:g}x and {100 * r['settings']['motion_min']:g} %), and readings "
                "taken in motion hold the motion's acceleration as well as gravity: calibrate from the still "
                "intervals with --static ('trical poses' lists them), or trical.detect_static()")
    if code == "inconsistent":
        return _inconsistent(refuses, r, unit)
    if code == "heading" and cause == "heading_unbounded":
        return (f"the expected heading error is not estimated: auto fell back to the {model} model, which leaves "
                "out the soft iron these readings cannot determine, and its error on a compass's heading is not "
                "bounded by them; record more orientations for the full model")
    if code == "heading":
        source = DIP_SOURCES[r["heading_dip_source"]]
        dip = (f"an assumed dip of {r['heading_dip_deg']:.0f} degrees (--heading-dip; heading_dip_deg= in Python)"
               if source == "assumed" else f"the field model's dip of {r['heading_dip_deg']:.0f} degrees at the place"
               if source == "model" else f"the dip of {r['heading_dip_deg']:.0f} degrees")
        head = (f"a tilt-compensated compass from this calibration is expected to be {value:.2g} degrees off (RMS over "
                f"attitudes, at {dip}; above {limit:.2g} degrees): ")
        if cause == "heading_calibration":
            return (head + f"{r['heading_calibration_deg']:.2g} degrees of it come from what the readings leave "
                    "undetermined; record more readings through more orientations")
        return (head + f"{r['heading_misfit_deg']:.2g} degrees of it are one reading's misfit (the sensor's noise, or a "
                "distortion the ellipsoid model lacks): average several readings per heading, or keep the sensor "
                "away from iron and currents")
    if code == "field_mismatch":
        return _field_mismatch(cause, value, limit, r, unit)
    return code  # pragma: no cover (every code has a message above)


def _inconsistent(refuses: bool, r: Mapping[str, Any], unit: str) -> str:
    """The message of reason inconsistent: which part of the log disagrees, by how much, what changed."""
    parts, part, n = r["consistency_parts"], r["consistency_part"], r["samples"]
    first, last = part * n // parts + 1, (part + 1) * n // parts
    field = r["field_magnitude"]
    offset = float(np.linalg.norm(r["consistency_offset"]))
    gain = max(abs(g) for g in r["consistency_gain"])
    change = f"an offset {100 * offset / field:.2g} % of the field away" if field > 0 else "another offset"
    if gain >= 0.005:
        change += f" and gains up to {100 * gain:.2g} % apart"
    head = "the log is not one sensor state: " if refuses else ""
    return (f"{head}readings {first}-{last} (part {part + 1} of {parts}, in time order) want a calibration of their own: "
            f"it fits them {100 * r['consistency']:.2g} % of the field better than the whole log's (beyond their noise), "
            f"with {change}: the sensor's state changed during the recording (a current switched on, iron or a magnet "
            "moved near it, a temperature drift, two recordings in one file); record again without the change, or "
            "calibrate the readings of one state alone")


def _field_mismatch(cause: str, value: float, limit: float, r: Mapping[str, Any], unit: str) -> str:
    """The message of reason field_mismatch: how far the fitted field (or the measured dip) is from the
    Earth's field model at the place, and what that suggests (a unit, a disturbed place)."""
    settings = r["settings"]
    if cause == "dip":
        measured, expected = settings["dip_measured_deg"], settings["dip_expected_deg"]
        if measured * expected < 0:  # the other sign: an axis, not the place
            return (f"the field's dip measured with the accelerometer is {measured:.1f} degrees, the field model's at "
                    f"the place {expected:.1f}: the other sign, so a magnetometer axis is inverted (a left-handed "
                    "mounting: check the signs of its axes) or the accelerometer reads -1 g up at rest, or the "
                    "location is wrong")
        return (f"the field's dip measured with the accelerometer is {measured:.1f} degrees, the "
                f"field model's at the place {expected:.1f} ({value:+.1f} degrees, beyond "
                f"+-{limit:.2g}): the field here is not the Earth's (iron or steel nearby, inside a building or a "
                "vehicle), or the accelerometer's or magnetometer's calibration is off; a compass here points by the "
                "local field: calibrate and use it away from iron, or check both calibrations")
    expected = settings["field_expected"]
    fitted = expected + value
    head = (f"the fitted field is {fitted:.4g} {unit}, the field model's at the place {expected:.4g} {unit} "
            f"({value:+.3g} {unit}, beyond +-{limit:.3g} {unit})")
    ratio = fitted / expected if expected > 0 else 0.0
    # A ratio near a power of ten is a unit mix-up: readings in gauss declared as uT read 1/100 of the
    # field, so the readings' unit is the declared one over the ratio (nT per unit: NANOTESLA_PER_UNIT).
    per = NANOTESLA_PER_UNIT.get(unit)
    likely = [u for u, n in NANOTESLA_PER_UNIT.items() if per is not None and ratio > 0 and
              abs(np.log10(n * ratio / per)) < 0.15 and u != unit]
    if likely:
        return (f"{head}: {ratio:.3g} times the expected: the readings are likely in {likely[0]}, not {unit} "
                f"(--units {likely[0]})")
    return (f"{head}: the field here is disturbed (iron or steel nearby, inside a building or a vehicle), or the "
            "sensor's gain is far from its datasheet; the calibration corrects the sensor, but its output is not "
            "the Earth's field: calibrate and use it away from iron, and check --units")


def reasons_of(r: Mapping[str, Any], sensor: str, unit: str) -> Tuple[Reason, ...]:
    """The reasons of a C result dict (the binding's keys), in the core's order."""
    out = []
    for i, code in enumerate(REASONS):
        if r["reasons"] >> i & 1:
            refuses = bool(r["refusing"] >> i & 1)
            message = _message(code, r["cause"][i], r["cause_value"][i], r["cause_limit"][i], refuses, r, sensor, unit)
            out.append(Reason(code, message, refuses))
    return tuple(out)
