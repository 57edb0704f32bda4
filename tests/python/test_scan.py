"""The line scanner (src/scan.c, the binding's scan_text) against the outputs recorded from the
scanner it replaced (the binding's own tokenizer): the same shapes and numbers, byte for byte.

The corpus: every bundled example CSV whole and line by line, the string literals of the
Python tests (golden/scan_lines.json, frozen: 415 strings holding a digit) alone, with CRLF
ends, without the last newline and with a NUL in them, and seeded random text over an
alphabet of the bytes the scanner decides on (digits, signs, dots, e/E, letters, blanks, CR,
LF, NUL, 0xFF) and over all bytes, a 200 kB line and the empty input. Each group's outputs are
hashed (sha256 over shape length, shapes and numbers of every input in order) and compared
with golden/scan_text.json. Regenerate only for an intended change of the scanner:
python tests/python/test_scan.py write
"""

import hashlib
import json
import random
import sys
from pathlib import Path

import pytest

from trical import _trical

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).parent / "golden"
ALPHABET = b"0123456789" * 3 + b"..++--eeEE" + b"axX_Zn" + b"  \t,;:=()[]" + b"\r\n\n\x00\xff\x0b#"


#: The bundled example files when the outputs were recorded (the scanner that recorded them is gone, so a
#: file bundled later has no recorded output: test_lines_scan_alone_as_in_the_text covers every file).
RECORDED_EXAMPLES = (
    "ckexplorer_acc/acc_log.csv",
    "ckexplorer_accmag/acc_mag_log.csv",
    "suarez_mpu6050_multipos/example_data_calibration.csv",
    "suarez_mpu6050_multipos/reference_calibrated_accel_avg_data.csv",
    "suarez_mpu6050_multipos/reference_static_intervals.csv",
    "suarez_qmc5883l_mag/filtered_raw_data.csv",
    "synthetic_imu/imu_log.csv",
)


def _examples():
    return [ROOT / "examples" / "data" / name for name in RECORDED_EXAMPLES]


def groups():
    """(name, list of inputs) in a fixed order."""
    files = [p.read_bytes() for p in _examples()]
    lines = [line for data in files for line in data.splitlines(keepends=True)]
    literals = [s.encode("latin-1") for s in json.loads((GOLDEN / "scan_lines.json").read_text())]
    variants = []
    for s in literals:
        variants += [s.replace(b"\n", b"\r\n"), s.rstrip(b"\n"), s[: len(s) // 2] + b"\x00" + s[len(s) // 2:]]
    rng = random.Random(22)
    alphabet = [ALPHABET[i:i + 1] for i in range(len(ALPHABET))]
    biased = [b"".join(rng.choices(alphabet, k=rng.randrange(0, 200))) for _ in range(5000)]
    raw = [bytes(rng.getrandbits(8) for _ in range(rng.randrange(0, 400))) for _ in range(1000)]
    long_line = b"".join(rng.choices(alphabet[:40], k=200_000)).replace(b"\n", b" ")
    return [
        ("example files", files),
        ("example lines", lines),
        ("test literals", literals),
        ("test literal variants", variants),
        ("random text", biased),
        ("random bytes", raw),
        ("edges", [b"", b"\n", long_line, long_line + b"\n1,2,3\n", b"\x00" * 1000, b"-" * 5, b"1e", b"e1",
                   b"+", b"1e+", b".", b"-.", b"-.5", b"+X"]),
    ]


def digest(inputs):
    h = hashlib.sha256()
    for data in inputs:
        shapes, numbers = _trical.scan_text(data)
        assert len(numbers) == len(data)
        h.update(len(shapes).to_bytes(8, "little"))
        h.update(shapes)
        h.update(numbers)
    return h.hexdigest()


def recorded():
    return json.loads((GOLDEN / "scan_text.json").read_text())


@pytest.mark.parametrize("name, inputs", groups(), ids=lambda x: x if isinstance(x, str) else "")
def test_same_outputs_as_recorded(name, inputs):
    want = recorded()[name]
    assert (len(inputs), sum(map(len, inputs))) == (want["inputs"], want["bytes"])
    assert digest(inputs) == want["sha256"]


def test_lines_scan_alone_as_in_the_text():
    # a live reader scans line by line, a file reader the whole file: the same shapes and numbers
    every = sorted((ROOT / "examples" / "data").rglob("*.csv"))
    for data in [p.read_bytes() for p in every] + [b"1,-2e5\n+X 3\n\n-.5x\r\n"]:
        lines = data.splitlines(keepends=True)
        parts = [_trical.scan_text(line) for line in lines]
        assert _trical.scan_text(data) == (b"".join(p[0] for p in parts), b"".join(p[1] for p in parts))


def test_any_buffer():
    text = b"a,1.5,-2\n"
    want = _trical.scan_text(text)
    assert _trical.scan_text(bytearray(text)) == want
    assert _trical.scan_text(memoryview(text)) == want
    with pytest.raises(TypeError):
        _trical.scan_text("a,1.5,-2\n")


if __name__ == "__main__" and sys.argv[1:] == ["write"]:
    out = {name: {"inputs": len(inputs), "bytes": sum(map(len, inputs)), "sha256": digest(inputs)}
           for name, inputs in groups()}
    (GOLDEN / "scan_text.json").write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
