"""The binding's C sources (python/binding/) use public CPython API only and keep no Python
objects in static storage (the module state holds them), so that they neither depend on
CPython's internals nor on one GIL being shared by every interpreter."""

import re
from pathlib import Path

import pytest

BINDING = Path(__file__).resolve().parents[2] / "python" / "binding"
SOURCES = sorted(BINDING.glob("*.[ch]"))


@pytest.mark.skipif(not SOURCES, reason="the binding's sources are not here (an installed package)")
def test_public_api_only_and_no_static_objects():
    for path in SOURCES:
        text = path.read_text()
        assert not re.findall(r"\b_Py[A-Za-z]\w*", text), path.name
        statics = re.findall(r"(?m)^\s*static\s+PyObject\s*\*\s*\w+\s*(?:\[[^\]]*\])?\s*(?:=[^;]*)?;", text)
        assert not statics, (path.name, statics)


def test_module_state_survives_gc():
    import gc

    from trical import _trical

    gc.collect()
    assert _trical.scan_text(b"1,2\n") == (b"0,0\n", b"1 2 ")
    d = _trical.default_settings(_trical.SENSOR_MAG, _trical.METHOD_GN)
    assert list(d)[:2] == ["sensor", "method"] and all(type(k) is str for k in d)
