"""The settings' one table: the C core's (trical_setting_info), read by the binding at import.

Every key of the binding's settings dict has a range entry and every entry a key; the table names
every field of trical_settings and of its groups in include/trical_calibrate.h (so a field added there and missed in
settings.c fails here as well as in tests/c/test_settings.c); the default method is C's rule.
"""
import pathlib
import re

import pytest

import trical
from trical import _trical
from trical import calibration

ROOT = pathlib.Path(__file__).resolve().parents[2]


# The groups of trical_settings: a member's Python key is its name, but for these.
GROUP_KEYS = {("robust", "mode"): "robust", ("robust", "constant"): "robust_constant"}


def struct_fields(text, name):
    """(type, field) of the typedef struct `name` in text, in order."""
    body = re.search(r"typedef struct \{([^{}]*?)\} " + name + ";", text, re.S)
    assert body, f"{name} not found in include/*.h"
    code = re.sub(r"/\*.*?\*/", "", body.group(1), flags=re.S)
    fields = []
    for line in code.splitlines():
        m = re.match(r"\s*([A-Za-z_][A-Za-z_0-9 *]*?)[ *]([A-Za-z_][A-Za-z_0-9]*)\s*(\[[^\]]*\])?\s*;", line)
        if m:
            fields.append((m.group(1).strip(), m.group(2)))
    return fields


def header_fields():
    """The Python keys of trical_settings' fields, its groups' (solver, judgment, robust) expanded,
    in the struct's order, from the public headers (None: not in this tree)."""
    include = ROOT / "include"
    if not include.is_dir():
        return None
    text = "\n".join(p.read_text() for p in sorted(include.glob("*.h")))
    fields = []
    for type_, field in struct_fields(text, "trical_settings"):
        if type_.endswith("_settings"):
            fields += [GROUP_KEYS.get((field, member), member) for _, member in struct_fields(text, type_)]
        else:
            fields.append(field)
    return fields


def test_every_setting_key_has_a_range():
    rows = _trical.setting_ranges()
    names = [row[0] for row in rows]
    assert len(names) == len(set(names))
    keys = list(_trical.default_settings(_trical.SENSOR_MAG, _trical.METHOD_GN))
    assert keys == names
    for row in rows:
        name, kind, lo, lo_open, hi, hi_open, rule = row
        assert kind in ("real", "int", "size", "enum")
        assert lo <= hi and isinstance(lo_open, bool) and isinstance(hi_open, bool)
        assert rule is None or isinstance(rule, str)


def test_table_names_every_struct_field():
    fields = header_fields()
    if fields is None:
        pytest.skip("include/ is not in this tree (an installed package without its sources)")
    values = [f for f in fields if f not in ("progress", "progress_context")]
    names = [row[0] for row in _trical.setting_ranges()]  # the Python keys' order, not the struct's
    assert len(values) == len(set(values))
    assert sorted(values) == sorted(names)


def test_python_settings_are_the_table():
    assert set(calibration._SETTING_RANGE_OF) == set(trical.SETTINGS)
    for name in trical.SETTINGS:
        assert calibration._range_text(name).startswith(name + " ")


def test_default_method_is_the_cores():
    for sensor, code in (("accel", _trical.SENSOR_ACCEL), ("mag", _trical.SENSOR_MAG)):
        assert trical.DEFAULT_METHODS[sensor] == calibration.METHODS[_trical.default_method(code)]
    assert trical.DEFAULT_METHODS == {"accel": "gn", "mag": "ml"}


def test_out_of_range_names_the_setting():
    rng = __import__("numpy").random.default_rng(1)
    d = rng.normal(size=(300, 3))
    d /= (d ** 2).sum(axis=1, keepdims=True) ** 0.5
    with pytest.raises(trical.InputError) as e:
        trical.calibrate(d * 50.0, armijo_alpha=0.7, method="paper")
    assert "armijo_alpha in (0, 0.5)" in str(e.value)
