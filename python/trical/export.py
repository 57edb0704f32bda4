"""A calibration as a C header for firmware: ``static const float`` arrays and the apply rule.

The header defines (for prefix ``trical_mag``)::

    static const float trical_mag_matrix[3][3];   /* 1/input unit, row-major */
    static const float trical_mag_offset[3];      /* input unit */
    static const float trical_mag_field;          /* output unit */

and shows in a comment the one line that applies them::

    out[i] = field * sum_j matrix[i][j] * (raw[j] - offset[j])

Each value is rounded to float once (numpy.float32) and printed with 9 significant digits,
so that the compiler reads back exactly that float.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Iterable

import numpy as np

from .verdict import heading_words

if TYPE_CHECKING:  # pragma: no cover
    from .align import Alignment
    from .result import Calibration

__all__ = ["c_header", "c_float", "joint_c_header", "line_text"]

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def c_float(x: float) -> str:
    """x as a C float literal that reads back as float32(x): %.9g, a '.' or exponent, 'f'."""
    with np.errstate(over="ignore"):
        f = np.float32(x)
    if not np.isfinite(f):
        raise ValueError(f"{x!r} does not fit in a C float")
    s = "%.9g" % float(f)
    if not any(c in s for c in ".eE"):
        s += ".0"
    return s + "f"


def line_text(s: object) -> str:
    """str(s) as one line of printable text, for a comment or a field of a generated file (C
    header, .parm, PX4 script, CSV): every character that is not printable (a newline, a
    carriage return, a tab, another control character, a Unicode line or paragraph separator) is
    written as its Python escape (\\n, \\x1b, \\u2028), so that no text becomes a line of its own."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in str(s))


def _comment_text(s: object) -> str:
    """s made safe inside a /* */ comment: one line, no comment delimiters."""
    return line_text(s).replace("*/", "* /").replace("/*", "/ *")


def _row(values: Iterable[float]) -> str:
    """Values as C floats. One below float's normal range (1.2e-38; a denormal, which some FPUs
    flush or trap on) is written 0 when it is below float's precision (2^-24) of the row's
    largest, and refused otherwise (the whole row is out of float's range)."""
    xs = [float(v) for v in values]
    largest = max((abs(x) for x in xs), default=0.0)
    tiny = float(np.finfo(np.float32).tiny)
    out = []
    for x in xs:
        if x != 0 and abs(x) < tiny:
            if abs(x) > largest * 2.0 ** -24:
                raise ValueError(f"{x!r} is below the range of a C float (1.2e-38): give the readings in larger units")
            x = 0.0
        out.append(c_float(x))
    return "{" + ", ".join(out) + "}"


def _input_text(cal: "Calibration", p: str) -> str:
    """The comment lines that say which input columns raw[0], raw[1], raw[2] are, or ''."""
    if cal.input_columns is None:
        return ""
    cols = cal.input_columns["columns"]
    which = ", ".join(f"raw[{k}] = {c['axis']}: column {_comment_text(c['name']) + ' ' if c['name'] is not None else ''}"
                      f"#{c['index']}" for k, c in enumerate(cols))
    order = "" if [c["index"] for c in cols] == sorted(c["index"] for c in cols) else (
        " (not the file's order: put in x, y, z order by their names)")
    return (f" * Input: {which} of the log{order};\n"
            f" * the firmware passes its readings to {p}_offset and {p}_matrix in this order.\n")


def _check_prefix(prefix: object) -> str:
    if not isinstance(prefix, str) or not _IDENTIFIER.match(prefix):
        raise ValueError(f"prefix must be a C identifier (letters, digits, _; not starting with a digit), got {prefix!r}")
    return prefix


def _output_unit(cal: "Calibration") -> str:
    ou = _comment_text(cal.output_unit)
    if ou == "field":  # the default: the output is in multiples of the field
        ou = "units of the field (|out| = 1 on the sphere)" if cal.field == 1.0 else "field units"
    return ou


def _description(cal: "Calibration", p: str) -> str:
    """The comment lines that say what the calibration is, its units and how to apply it."""
    iu, ou = _comment_text(cal.input_unit), _output_unit(cal)
    m = cal.metrics
    quality = ""
    if "magnitude_rms_before" in m and "magnitude_rms_after" in m:
        quality = (
            f" * RMS of |calibrated| / field - 1: {100 * m['magnitude_rms_before']:.3g}% before, "
            f"{100 * m['magnitude_rms_after']:.3g}% after, over {m.get('samples', '?')} readings\n"
        )
    if cal.heading is not None:
        quality += f" * expected tilt-compensated heading error: {_comment_text(heading_words(cal.heading))}\n"
    iterations = f"{cal.iterations} iteration{'s' if cal.iterations != 1 else ''}"
    stop = f", stopped by {_comment_text(cal.stop_reason)}" if cal.stop_reason else ""
    return (
        f" * method: {_comment_text(cal.method)} ({'converged' if cal.converged else 'NOT converged'}, "
        f"{iterations}{stop}); matrix form: {_comment_text(cal.canonical)}\n"
        f"{quality}"
        f" *\n"
        f" * Units: raw readings and {p}_offset in {iu}; {p}_matrix in 1/({iu}),\n"
        f" * so that |{p}_matrix (raw - {p}_offset)| = 1 on the calibration sphere;\n"
        f" * {p}_field and the calibrated output in {ou}.\n"
        f"{_input_text(cal, p)}"
        f" *\n"
        f" * Apply:  out[i] = field * sum_j matrix[i][j] * (raw[j] - offset[j]), in C:\n"
        f" *   for (int i = 0; i < 3; i++) out[i] = {p}_field * ({p}_matrix[i][0] * (raw[0] - {p}_offset[0])"
        f" + {p}_matrix[i][1] * (raw[1] - {p}_offset[1]) + {p}_matrix[i][2] * (raw[2] - {p}_offset[2]));\n"
    )


def _definitions(cal: "Calibration", p: str) -> str:
    """The arrays: PREFIX_matrix, PREFIX_offset, PREFIX_field."""
    iu, ou = _comment_text(cal.input_unit), _output_unit(cal)
    matrix_rows = ",\n".join("    " + _row(row) for row in cal.matrix)
    return (
        f"/* M, row-major, 1/({iu}) */\n"
        f"static const float {p}_matrix[3][3] = {{\n"
        f"{matrix_rows}\n"
        f"}};\n"
        f"\n"
        f"/* b, {iu} */\n"
        f"static const float {p}_offset[3] = {_row(cal.offset)};\n"
        f"\n"
        f"/* output magnitude, {ou} */\n"
        f"static const float {p}_field = {c_float(cal.field)};\n"
    )


def _version(cal: "Calibration") -> str:
    return f" {_comment_text(cal.trical_version)}" if cal.trical_version else ""


def c_header(cal: "Calibration", prefix: str = "trical_mag") -> str:
    """The C header text of a calibration (see the module docstring)."""
    p = _check_prefix(prefix)
    guard = p.upper() + "_H"
    return (
        f"/*\n"
        f" * {p}.h: {_comment_text(cal.sensor)} calibration generated by trical{_version(cal)}.\n"
        f" *\n"
        f"{_description(cal, p)}"
        f" */\n"
        f"#ifndef {guard}\n"
        f"#define {guard}\n"
        f"\n"
        f"{_definitions(cal, p)}"
        f"\n"
        f"#endif /* {guard} */\n"
    )


def joint_c_header(accel: "Calibration", mag: "Calibration", alignment: "Alignment", prefix: str = "trical") -> str:
    """The C header of an accelerometer, a magnetometer and the rotation between their calibrated
    frames (trical.align): PREFIX_accel_*, PREFIX_mag_*, PREFIX_mag_to_accel[3][3] (R) and
    PREFIX_mag_matrix_aligned[3][3] (R PREFIX_mag_matrix: the magnetometer calibrated straight into
    the accelerometer's frame)."""
    p = _check_prefix(prefix)
    guard = p.upper() + "_H"
    a = alignment
    rotation_rows = ",\n".join("    " + _row(row) for row in a.rotation)
    aligned_rows = ",\n".join("    " + _row(row) for row in a.rotation @ np.asarray(mag.matrix, dtype=np.float64))
    mu = _comment_text(mag.input_unit)
    return (
        f"/*\n"
        f" * {p}.h: accelerometer and magnetometer calibrations, and the rotation between their\n"
        f" * calibrated frames, generated by trical{_version(mag)}.\n"
        f" *\n"
        f" * Accelerometer ({p}_accel_*):\n"
        f"{_description(accel, p + '_accel')}"
        f" *\n"
        f" * Magnetometer ({p}_mag_*):\n"
        f"{_description(mag, p + '_mag')}"
        f" *\n"
        f" * Alignment: the calibrated magnetometer is turned {a.angle_deg:.3f} +- {a.angle_se_deg:.3f} degrees\n"
        f" * from the accelerometer (dip {a.dip_deg:.3f} +- {a.dip_se_deg:.3f} degrees, {a.poses} still poses).\n"
        f" * In the accelerometer's frame: mag_out = {p}_mag_to_accel mag_out, or at once\n"
        f" *   out[i] = {p}_mag_field * sum_j {p}_mag_matrix_aligned[i][j] * (raw[j] - {p}_mag_offset[j]).\n"
        f" */\n"
        f"#ifndef {guard}\n"
        f"#define {guard}\n"
        f"\n"
        f"{_definitions(accel, p + '_accel')}"
        f"\n"
        f"{_definitions(mag, p + '_mag')}"
        f"\n"
        f"/* R: the calibrated magnetometer's output into the accelerometer's frame, row-major */\n"
        f"static const float {p}_mag_to_accel[3][3] = {{\n"
        f"{rotation_rows}\n"
        f"}};\n"
        f"\n"
        f"/* R M: the magnetometer calibrated into the accelerometer's frame, row-major, 1/({mu}) */\n"
        f"static const float {p}_mag_matrix_aligned[3][3] = {{\n"
        f"{aligned_rows}\n"
        f"}};\n"
        f"\n"
        f"#endif /* {guard} */\n"
    )
