"""Parameter files as the ground stations load them, written and read from their documented
layouts.

``parm``: Mission Planner's and MAVProxy's parameter file (ArduPilot)::

    # a comment (a line starting with '#')
    COMPASS_OFS_X,-123.456

  Mission Planner (``ParamFile.loadParamFile``, MissionPlanner/Utilities/ParamFile.cs) skips lines
  starting with '#' and splits the others at spaces, commas and tabs into exactly two items, the
  value parsed in the invariant culture; MAVProxy (pymavlink's ``MAVParmDict.load``,
  pymavlink/mavparm.py) drops what follows a '#', turns commas into spaces and takes two items.

``qgc``: QGroundControl's ``.params`` (PX4 and ArduPilot; ``ParameterManager::readParametersFromStream``,
src/FactSystem/ParameterManager.cc; the layout its documentation gives as "Vehicle-Id
Component-Id Name Value Type", tab-separated)::

    # Onboard parameters for Vehicle 1
    #
    # Vehicle-Id Component-Id Name Value Type
    1<TAB>1<TAB>CAL_MAG0_XOFF<TAB>0.0123<TAB>9

  Lines starting with '#' are skipped; a line is five tab-separated fields; QGroundControl loads
  it only onto the vehicle whose system id is the first field, skips a parameter the vehicle does
  not have or whose type (MAVLink's MAV_PARAM_TYPE: 6 INT32, 9 REAL32, ...) differs from the
  vehicle's.

``shell``: PX4's shell (the MAVLink console, nsh scripts): ``param set NAME VALUE`` lines, '#'
comments.

Every value is rounded to float32 once (what the autopilots store) and printed with 9
significant digits, which read back as that float32 exactly; integers (ids) are printed as
integers. The readers parse only these layouts; :func:`read_params_file` reads any of them
(the vehicle's parameters for ``trical export --params``).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Dict, List, Mapping, Optional, Tuple

import numpy as np

from .autopilot import Export, Param, RangeError, ardupilot_export, px4_export
from .export import line_text

if TYPE_CHECKING:  # pragma: no cover
    from .result import Calibration

__all__ = ["FORMATS", "ParamFileError", "value_text", "write", "read_parm", "read_qgc", "read_shell",
           "read_text", "read_params_file", "export_file"]

#: --format name -> (autopilot, file layout)
FORMATS = {
    "ardupilot": ("ardupilot", "parm"), "ardupilot-parm": ("ardupilot", "parm"), "ardupilot-qgc": ("ardupilot", "qgc"),
    "px4": ("px4", "shell"), "px4-shell": ("px4", "shell"), "px4-qgc": ("px4", "qgc"),
}

_FLOAT32_MAX = float(np.finfo(np.float32).max)
_INTEGER_TYPES = {1, 2, 3, 4, 5, 6, 7, 8}  # MAV_PARAM_TYPE UINT8 .. INT64
_STACK = {"ardupilot": "ArduPilot", "px4": "PX4 Pro"}


class ParamFileError(ValueError):
    """A parameter file that is not one of the layouts (the message names the file and line)."""


def value_text(p: Param) -> str:
    """The value as the file holds it: an integer type as an integer, a float as its float32
    with 9 significant digits (reads back as that float32 exactly)."""
    if p.type in _INTEGER_TYPES:
        return str(int(p.value))
    if not abs(float(p.value)) <= _FLOAT32_MAX:
        raise RangeError(f"{p.name} would be {p.value:.9g}, beyond the autopilot's float32 parameters: the "
                         "calibration's matrix or offset is not a sensor's")
    return "%.9g" % float(np.float32(p.value))


def _comment(text: str) -> str:
    # One line; Mission Planner once showed any line containing "NOTE:" in a message box.
    # Every text (the version, file names, units) one line: what is not printable is escaped.
    return "# " + line_text(text).replace("NOTE:", "note:")


def write(export: Export, layout: str, head: List[str], system_id: int = 1, component_id: int = 1) -> str:
    """The file text of ``export`` in ``layout`` ("parm", "qgc", "shell"), ``head`` (lines of
    text) as comments first, then the autopilot's formula, the notes and warnings."""
    comments = [_comment(h) for h in head]
    comments.append(_comment(f"{'ArduPilot' if export.autopilot == 'ardupilot' else 'PX4'} applies: {export.applies}"))
    comments += [_comment(f"LOSSY: {export.loss}")] if export.loss else []
    comments += [_comment(f"note: {n}") for n in export.notes]
    comments += [_comment(f"WARNING: {w}") for w in export.warnings]
    if layout == "parm":
        lines = comments + [f"{p.name},{value_text(p)}" for p in export.params]
    elif layout == "shell":
        lines = comments + [f"param set {p.name} {value_text(p)}" for p in export.params]
    elif layout == "qgc":
        lines = ([f"# Onboard parameters for Vehicle {system_id}", "#", f"# Stack: {_STACK[export.autopilot]}"]
                 + comments + ["#", "# Vehicle-Id Component-Id Name Value Type"]
                 + [f"{system_id}\t{component_id}\t{p.name}\t{value_text(p)}\t{p.type}" for p in export.params])
    else:  # pragma: no cover (FORMATS)
        raise ValueError(f"unknown layout {layout!r}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- readers

def _number(text: str, where: str) -> float:
    try:
        if text.lower().startswith("0x"):
            return float(int(text, 16))
        value = float(text)
    except ValueError:
        raise ParamFileError(f"{where}: {text!r} is not a number") from None
    if not np.isfinite(value):
        raise ParamFileError(f"{where}: {text!r} is not a finite number")
    return value


def read_parm(text: str, source: str = "<parm>") -> Dict[str, float]:
    """NAME -> value of a Mission Planner / MAVProxy file: '#' lines skipped, two items split at
    spaces, commas and tabs (a line of another shape is an error, not skipped: a file trical
    reads must mean what it says)."""
    out: Dict[str, float] = {}
    for k, line in enumerate(text.splitlines(), 1):
        if line.startswith("#") or not line.strip():
            continue
        items = line.replace(",", " ").replace("\t", " ").split()
        if len(items) != 2:
            raise ParamFileError(f"{source}, line {k}: not 'NAME,VALUE' (Mission Planner's layout): {line.strip()[:60]!r}")
        out[items[0]] = _number(items[1], f"{source}, line {k}")
    return out


def read_qgc(text: str, source: str = "<params>") -> Dict[str, Tuple[float, int, int, int]]:
    """NAME -> (value, MAV_PARAM_TYPE, vehicle id, component id) of a QGroundControl .params
    file: '#' lines skipped, five tab-separated fields."""
    out: Dict[str, Tuple[float, int, int, int]] = {}
    for k, line in enumerate(text.splitlines(), 1):
        if line.startswith("#") or not line.strip():
            continue
        fields = line.split("\t")
        where = f"{source}, line {k}"
        if len(fields) != 5:
            raise ParamFileError(f"{where}: not five tab-separated fields (Vehicle-Id Component-Id Name Value Type)")
        try:
            vehicle, component, mav_type = int(fields[0]), int(fields[1]), int(fields[4])
        except ValueError:
            raise ParamFileError(f"{where}: the vehicle id, component id and type must be integers") from None
        out[fields[2]] = (_number(fields[3], where), mav_type, vehicle, component)
    return out


def read_shell(text: str, source: str = "<shell>") -> Dict[str, float]:
    """NAME -> value of 'param set NAME VALUE' lines ('#' comments and blank lines skipped)."""
    out: Dict[str, float] = {}
    for k, line in enumerate(text.splitlines(), 1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        if len(words) != 4 or words[:2] != ["param", "set"]:
            raise ParamFileError(f"{source}, line {k}: not 'param set NAME VALUE': {line.strip()[:60]!r}")
        out[words[2]] = _number(words[3], f"{source}, line {k}")
    return out


def layout_of(text: str) -> str:
    """Which layout the text is in: "qgc" (a data line of five tab-separated fields), "shell"
    ('param set' lines), else "parm"."""
    for line in text.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        if line.count("\t") == 4:
            return "qgc"
        if line.split()[:2] == ["param", "set"]:
            return "shell"
        return "parm"
    return "parm"


def read_text(text: str, source: str) -> Dict[str, float]:
    """NAME -> value of a parameter file in any of the layouts."""
    layout = layout_of(text)
    if layout == "qgc":
        return {name: v[0] for name, v in read_qgc(text, source).items()}
    if layout == "shell":
        return read_shell(text, source)
    return read_parm(text, source)


def read_params_file(path: str) -> Dict[str, float]:
    """The vehicle's parameters from a file it was saved to (QGroundControl .params, Mission
    Planner / MAVProxy .parm or .param, PX4 shell lines); ParamFileError (naming the file)
    otherwise."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(64 * 1024 * 1024 + 1)
    except OSError as exc:
        raise ParamFileError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > 64 * 1024 * 1024:
        raise ParamFileError(f"{path}: larger than 64 MiB: not a parameter file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ParamFileError(f"{path}: not text (a parameter file is text)") from None
    if "\x00" in text:
        raise ParamFileError(f"{path}: holds binary bytes: not a parameter file")
    params = read_text(text, os.fspath(path))
    if not params:
        raise ParamFileError(f"{path}: holds no parameters")
    return params


# ---------------------------------------------------------------------------- export

def export_file(cal: "Calibration", fmt: str, source: str = "", input_unit: Optional[str] = None,
                lossy: bool = False, orientation: Optional[str] = None, instance: Optional[int] = None,
                device_id: Optional[int] = None, vehicle: Optional[Mapping[str, float]] = None,
                system_id: int = 1) -> Tuple[str, Export]:
    """(file text, the export) of a calibration in --format ``fmt`` (:data:`FORMATS`): the
    autopilot's parameters (:func:`trical.autopilot.ardupilot_export` / ``px4_export``) in the
    file layout a ground station loads."""
    pilot, layout = FORMATS[fmt]
    with np.errstate(over="ignore", invalid="ignore"):  # a huge matrix: value_text says which value
        if pilot == "ardupilot":
            exp = ardupilot_export(cal, input_unit, orientation=orientation, instance=instance, lossy=lossy,
                                   vehicle=vehicle)
        else:
            exp = px4_export(cal, input_unit, instance=instance, device_id=device_id, lossy=lossy, vehicle=vehicle)
    unit = input_unit or cal.input_unit
    head = [f"trical {cal.trical_version or ''} {cal.sensor} calibration".replace("  ", " ")
            + (f" from {source}" if source else "") + f", verdict {cal.verdict or 'not recorded'}, readings in {unit}"]
    return write(exp, layout, head, system_id=system_id), exp
