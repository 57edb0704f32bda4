"""The batch reader reads piece by piece (issue 25: memory bounded by what is kept).

:func:`trical.table.read_table` spools its input (:func:`trical.table._spooled`) and reads it
block by block (:func:`trical.table._table`); the whole-text reading of
``table_from_bytes(*_read_bytes(path))`` (one block) is the oracle here, and
every table and message of the streaming reader must be that reader's: on the example data, on
every synthetic log of :mod:`logshapes`, and on a few thousand generated texts read whole and
in small pieces (lines, CRLF pairs and byte-order marks cut between pieces). The peak memory
on a file of one endless line and on a file of text lines is measured in a subprocess.
"""

import glob
import inspect
import io
import os
import random
import stat
import subprocess
import sys

import numpy as np
import pytest

import logshapes
from trical import table as tb

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLES = os.path.join(HERE, "..", "..", "examples", "data")


def outcome(fn):
    """A table as comparable values, or the message of the InputFileError raised."""
    try:
        t = fn()
    except tb.InputFileError as exc:
        return ("error", str(exc))
    lines = dict(t.lines) if t.lines is not None else None  # the lines kept to quote (no longer every line)
    return ("table", t.source, t.names, t.values.shape, t.values.tobytes(), t.line_numbers.tolist(), t.numeric,
            t.delimiter, t.layout, t.skipped, t.blank, t.header_line, t.damaged, lines, t.cut, t.key, t.decimal,
            dict(t.garbled), dict(t.labels), t.records, t.text_columns)


def _head_guard(label, head):
    """The first 64 KiB's binary guard; UTF-16 (a byte-order mark) is judged by the text it decodes to
    (tb._utf16_head), which the guard on its bytes refused as binary before."""
    tb._binary_lines(label, np.frombuffer(tb._utf16_head(head), dtype=np.uint8))


def _read_stream(fh, label):
    """Everything fh holds, read piece by piece: its first 64 KiB checked for binary data as a
    file's are (before, every piece was, so that the same bytes read differently through a pipe)
    and more than tb.MAX_INPUT_BYTES refused as they arrive."""
    head = b""
    while len(head) < 65536:
        more = fh.read(65536 - len(head))
        if not more:
            break
        head += more
    _head_guard(label, head)
    pieces = [head]
    total = len(head)
    while True:
        piece = fh.read(tb._CHUNK_BYTES)
        if not piece:
            break
        total += len(piece)
        if total > tb.MAX_INPUT_BYTES:
            raise tb._too_long(label)
        pieces.append(piece)
    return b"".join(pieces)


def _read_bytes(source):
    """The bytes of a file, or of standard input for "-"; (label, data): the whole-text reader
    read_table had before it streamed, with the same guards (the oracle of these tests)."""
    if str(source) == "-":
        label = "<stdin>"
        if sys.stdin is None:
            raise tb.InputFileError(f"{label}: standard input is closed")
        try:
            stream = getattr(sys.stdin, "buffer", None)  # a text stream without one (a test's StringIO)
            data = _read_stream(stream, label) if stream is not None else sys.stdin.read().encode("utf-8")
        except tb.InputFileError:
            raise
        except (OSError, ValueError) as exc:
            raise tb.InputFileError(f"{label}: cannot read standard input ({exc})") from None
    else:
        label = str(source)
        if not os.path.exists(label):
            raise tb.InputFileError(f"{label}: no such file")
        if os.path.isdir(label):
            raise tb.InputFileError(f"{label}: is a directory, not a data file")
        try:
            with open(label, "rb") as fh:
                info = os.fstat(fh.fileno())
                if stat.S_ISREG(info.st_mode):
                    if info.st_size > tb.MAX_INPUT_BYTES:
                        raise tb._too_long(label)
                    head = fh.read(65536)  # binary is refused before the rest is read
                    _head_guard(label, head)
                    data = head + fh.read()  # sized from fstat (read(n) would allocate n bytes)
                    if len(data) > tb.MAX_INPUT_BYTES:  # grew while read
                        raise tb._too_long(label)
                else:  # a FIFO or a device (/dev/zero): piece by piece
                    data = _read_stream(fh, label)
        except OSError as exc:
            raise tb.InputFileError(f"{label}: cannot read ({exc.strerror or exc})") from None
    return label, data


def old_read(path):
    return outcome(lambda: tb.table_from_bytes(*_read_bytes(path)))


def new_read(path):
    return outcome(lambda: tb.read_table(path))


def via_stdin(monkeypatch, data, reader):
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data)))
    return reader("-")


# ---------------------------------------------------------------------------- generated texts

_PIECES = [
    b"1,2,3", b"-1.5,2e3,+.5", b"ax,ay,az", b"mx my mz", b"144 -270 415", b"Mx 144 My -270 Mz 415",
    b"ax=0.1 ay=0.2 az=9.8", b"((1, 2, 3), (4, 5, 6))", b"[1, 2, 3]", b"Raw:1,2,3,4,5,6,7,8,9",
    b"Uni:0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9", b"Cal2:1.01,0.02,0.03", b"---", b"x: 2.2e-05", b"  y: -4.1",
    b"header:", b"  stamp:", b"    secs: 16", b"    nsecs: 20", b"# comment", b"", b"   ", b"Fs,100",
    b">>> Type key when ready...", b"1,25;-3,5;16.384,5", b"1,25;2,5;3,75", b"16,384.25,-1,022.75",
    b"\"30,356.00\",\"31,375.10\",\"1.0\"", b"1.0,oops,3", b"4,,6", b"nan,nan,nan", b"1,2", b"1,2,3,4",
    b"1.2.3,4,5", b"\x00\x01garbage", b"\xff\xfe", b"caf\xc3\xa9 1 2 3", b"\xe9t\xe9 1,2,3", b"+X UP,1,2,3",
    b"1\t2\t3", b"a\tb\tc", b"12ab,3,4", b"inf,1,2", b"\x1b[32m1,2,3\x1b[0m", b"hello world this is not data",
]
_ENDS = [b"\n"] * 8 + [b"\r\n", b"\r", b"\n\r"]


def generated(seed):
    """A text made of pieces of the layouts the reader knows, its damage and its noise."""
    rng = random.Random(seed)
    lines = []
    kind = rng.random()
    if kind < 0.5:  # mostly one data layout, with noise
        row = rng.choice(_PIECES[:12] + [b"1,25;2,5;3,75", b"16,384.25,-1,022.75", b"1\t2\t3"])
        for _ in range(rng.randrange(0, 60)):
            lines.append(row if rng.random() < 0.8 else rng.choice(_PIECES))
    else:
        lines = [rng.choice(_PIECES) for _ in range(rng.randrange(0, 40))]
    if rng.random() < 0.05:
        lines.insert(rng.randrange(len(lines) + 1), b"1" * rng.choice([65535, 65536, 65537, 70000]))
    if rng.random() < 0.05:
        lines.insert(rng.randrange(len(lines) + 1), bytes(rng.randrange(256) for _ in range(rng.randrange(1, 30))))
    text = b"".join(line + rng.choice(_ENDS) for line in lines)
    if rng.random() < 0.3 and text:
        text = text[:-rng.randrange(1, 3)]  # no final line end, or a CR of a CRLF left
    if rng.random() < 0.1:
        text = b"\xef\xbb\xbf" + text
    if rng.random() < 0.02:
        text = text.decode("latin-1").encode("utf-16")
    return text


@pytest.mark.parametrize("block", [1, 3, 1 << 22])
def test_generated_texts_read_as_before(tmp_path, monkeypatch, block):
    """2000 texts, as files and on standard input, in pieces of 1 and 3 bytes and whole."""
    monkeypatch.setattr(tb, "_BLOCK_BYTES", block)
    monkeypatch.setattr(tb, "_CHUNK_BYTES", block if block > 1 else 2)
    path = str(tmp_path / "t.txt")
    kinds = set()
    for seed in range(2000 if block != 1 else 400):
        data = generated(seed)
        with open(path, "wb") as fh:
            fh.write(data)
        old, new = old_read(path), new_read(path)
        assert new == old, (seed, data[:200])
        kinds.add(old[0] if old[0] == "table" else old[1].split(":", 1)[-1][:30])
        assert via_stdin(monkeypatch, data, new_read) == via_stdin(monkeypatch, data, old_read), seed
    assert "table" in kinds and len(kinds) > 10  # the texts reach many of the reader's outcomes


def test_example_data_and_synthetic_logs_read_as_before(tmp_path, monkeypatch):
    files = [f for f in glob.glob(os.path.join(EXAMPLES, "**", "*"), recursive=True) if os.path.isfile(f)]
    for name, fn in inspect.getmembers(logshapes, inspect.isfunction):
        if fn.__module__ != "logshapes" or name.startswith("_") or name in ("mag_and_accel", "csv_lines"):
            continue
        folder = tmp_path / name
        folder.mkdir()
        files.append(fn(str(folder)))
        if "thousands" in inspect.signature(fn).parameters:
            files.append(fn(str(folder), thousands=True, name="thousands_too.csv"))
    assert len(files) > 20
    for block in (1 << 22, 1000):
        monkeypatch.setattr(tb, "_BLOCK_BYTES", block)
        for f in files:
            assert new_read(f) == old_read(f), f


def test_text_without_numbers_is_refused_in_pieces(tmp_path):
    """No number anywhere: refused by pass 1 with the whole-text reader's message."""
    cases = {b"hello world\n" * 5: "no numeric data rows", b"# a\n\n# b\n": "empty file",
             b"1" * 70000: "every line is damaged (line 1: longer than 65536 bytes)",
             b"# x\n" + b"2" * 70000 + b"\n\n": "every line is damaged (line 2: longer"}
    for data, message in cases.items():
        path = tmp_path / "t.txt"
        path.write_bytes(data)
        assert new_read(str(path)) == old_read(str(path))
        assert message in new_read(str(path))[1]


# ---------------------------------------------------------------------------- memory

_PEAK = """
import resource, sys
from trical import table
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
try:
    table.read_table(sys.argv[1])
except table.InputFileError as exc:
    print(exc, file=sys.stderr)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before)
"""


@pytest.mark.parametrize("shape", ["one endless line", "text lines"])
def test_memory_is_bounded_by_what_is_kept(tmp_path, shape):
    """30 MB that keep nothing (both are refused): the reader's peak memory above what the
    import holds stays below 32 MiB (eight of its 4 MiB pieces: a piece, its text, its shapes
    and numbers from the scanner, numpy's masks), whatever the size. The whole-text reader
    held the input several times: 90 MB above the import on the endless line, 150 MB on the
    text lines."""
    path = tmp_path / "big.txt"
    with open(path, "wb") as fh:
        if shape == "one endless line":
            fh.write(b"1" * 30_000_000)
        else:
            fh.write(b"hello world this is not data at all\n" * 830_000)
    out = subprocess.run([sys.executable, "-c", _PEAK, str(path)], capture_output=True, text=True, check=True)
    grown_kib = int(out.stdout.split()[-1])
    assert ("no data rows: every line is damaged" if shape == "one endless line" else
            "no numeric data rows (only text lines)") in out.stderr
    assert grown_kib < 32 * 1024, f"{grown_kib} KiB above the import"


def test_memory_is_a_multiple_of_the_readings_kept(tmp_path):
    """A file of 60 000 readings among as many long comment lines and twice as many blank lines
    (11 MB): the read's peak allocation stays below 8 times the readings' bytes (float64 x 3
    columns: the values, their line numbers, the values while their blocks are joined, the
    skipped lines' numbers, which an accepted file has at most as many as rows) plus 32 MiB for
    the blocks in hand (1 MiB of text each: its shapes, numbers and masks), however long or
    many the other lines are. The whole-text reader held every line: about 8 times the text."""
    import tracemalloc

    rng = np.random.default_rng(5)
    rows = rng.normal(size=(60_000, 3)) * 400
    comment = b"# " + b"a comment that is long, as a logger's banner or a status line can be " * 2 + b"\n"
    with open(tmp_path / "log.csv", "wb") as fh:
        fh.write(b"mx,my,mz\n")
        fh.write(b"".join(b"%.3f,%.3f,%.3f\n%s\n\n" % (x, y, z, comment) for x, y, z in rows.tolist()))
    tracemalloc.start()
    try:
        t = tb.read_table(str(tmp_path / "log.csv"))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert t.rows == 60_000 and len(t.skipped) == 60_000 and t.blank == 120_000
    assert np.array_equal(t.values, np.round(rows, 3))
    readings = t.values.nbytes
    assert peak < 8 * readings + (32 << 20), f"{peak >> 20} MiB at the peak for {readings >> 20} MiB of readings"


def test_an_echo_is_read_block_by_block(tmp_path):
    """A ROS echo of 30 000 records (12 lines each: 11 MB) is turned into rows block by block
    (records.RecordRows, through a spooled text), not whole: the read's peak allocation stays below
    8 times the readings' bytes (5 columns: the stamp, seq, x, y, z) plus 32 MiB for the blocks in
    hand, as for any text. Read whole (the text and its rows at once) it was about 80 MiB. The
    rows are the same as the whole-text conversion's (records_as_rows)."""
    import tracemalloc

    from logshapes import rostopic_echo_mag
    from trical.records import records_as_rows

    path, tesla = rostopic_echo_mag(tmp_path, n=30_000)
    tracemalloc.start()
    try:
        t = tb.read_table(str(path))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert t.records == "ROS echo" and t.rows == 30_000
    readings = t.values.nbytes
    assert peak < 8 * readings + (32 << 20), f"{peak >> 20} MiB at the peak for {readings >> 20} MiB of readings"
    with open(path, "rb") as fh:
        raw = fh.read()
    assert records_as_rows(raw) is not None
    whole = tb.table_from_bytes(str(path), raw)  # held whole: records_as_rows of the text
    assert np.array_equal(t.values, whole.values) and t.names == whole.names


def test_a_pipe_and_a_file_of_the_same_bytes_read_the_same(tmp_path):
    """2 MiB of readings with a burst of 80 KB of binary noise in the second MiB (a serial line's
    glitch): from a file and through a pipe the outcome is the same, the noise's lines garbled and
    the readings kept. Before, a pipe's every 1 MiB piece was judged for binary data alone, and
    this one was refused as not text."""
    import subprocess
    import sys

    rng = np.random.default_rng(8)
    rows = rng.normal(size=(90_000, 3)) * 400
    text = b"mx,my,mz\n" + b"".join(b"%.3f,%.3f,%.3f\n" % tuple(r) for r in rows.tolist())
    cut = text.index(b"\n", 1_300_000) + 1
    noise = bytes(rng.integers(0, 32, 80_000, dtype=np.uint8)) + b"\n"
    data = text[:cut] + noise + text[cut:]
    (tmp_path / "glitch.csv").write_bytes(data)
    code = ("import sys, trical.table as tb\n"
            "t = tb.read_table(sys.argv[1])\n"
            "print(t.rows, len(t.garbled))\n")
    from_file = subprocess.run([sys.executable, "-c", code, str(tmp_path / "glitch.csv")], capture_output=True, text=True)
    from_pipe = subprocess.run([sys.executable, "-c", code, "-"], input=data, capture_output=True)
    assert from_file.returncode == 0, from_file.stderr
    assert from_pipe.returncode == 0, from_pipe.stderr
    assert from_file.stdout == from_pipe.stdout.decode()
    assert from_file.stdout.split()[0] == "90000"
