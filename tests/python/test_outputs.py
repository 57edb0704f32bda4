"""Every output a command writes is written whole or not at all, and never onto an input, whatever
path names it (``/dev/stdin``, ``/dev/fd/0``, ``/proc/self/fd/N``, a link, a hard link); an output
that is standard output (``-``, ``/dev/stdout``) works into a pipe, the summary then on stderr; a
closed standard input or output is a one-line error, exit 2.

The commands run in a subprocess, with their standard streams as a shell sets them up.
"""

import json
import os
import subprocess
import sys

import pytest

from conftest import run_trical
from test_cli import mag_csv, one_line_error  # noqa: F401 (fixture)


def _env():
    env = dict(os.environ)
    env.pop("TRICAL_DEBUG", None)
    env["MPLBACKEND"] = "Agg"
    return env


def _shell(command, **kwargs):
    """command run by sh (redirections as a user writes them); trical is python -m trical."""
    return subprocess.run(command.replace("trical ", f'"{sys.executable}" -m trical ', 1), shell=True,
                          capture_output=True, text=True, env=_env(), timeout=300, **kwargs)


def _params(mag_csv, tmp_path):
    p = tmp_path / "p.json"
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "--units", "uT", "--output", p).returncode == 0
    return p


@pytest.mark.parametrize("target", ["/dev/stdin", "/dev/fd/0", "/proc/self/fd/0"])
@pytest.mark.parametrize("command", ["calibrate - --sensor mag", "poses - --rate 100", "apply {params} -",
                                     "report - --sensor mag --output-dir {dir}"])
def test_output_onto_standard_input_is_refused(mag_csv, tmp_path, target, command):
    """The input is a file on standard input; --output names it through the standard input: it was
    replaced (exit 0). For report, a file of the output folder is a link to the input."""
    data = tmp_path / "in.csv"
    data.write_bytes(mag_csv.read_bytes())
    before = data.read_bytes()
    command = command.format(params=_params(mag_csv, tmp_path), dir=tmp_path / "r")
    if command.startswith("report"):
        (tmp_path / "r").mkdir()
        (tmp_path / "r" / "summary.txt").symlink_to(target)
        r = _shell(f"trical {command} < {data}")
    else:
        r = _shell(f"trical {command} --output {target} < {data}")
    one_line_error(r, 2, "same file", "standard input")
    assert data.read_bytes() == before


def test_output_onto_standard_input_in_a_pipe_is_refused(mag_csv, tmp_path):
    r = _shell(f"cat {mag_csv} | trical calibrate - --sensor mag --output /dev/stdin")
    one_line_error(r, 2, "same file")


def test_capture_output_onto_its_input_is_refused(mag_csv, tmp_path):
    data = tmp_path / "in.csv"
    data.write_bytes(mag_csv.read_bytes())
    r = _shell(f"trical capture --port - --sensor mag --log {tmp_path / 'new.log'} --output /dev/stdin < {data}")
    one_line_error(r, 2, "same file")
    assert data.read_bytes() == mag_csv.read_bytes() and not (tmp_path / "new.log").exists()


@pytest.mark.parametrize("kind", ["symlink", "hardlink", "fd"])
def test_output_onto_the_input_by_another_name_is_refused(mag_csv, tmp_path, kind):
    before = mag_csv.read_bytes()
    other = tmp_path / "other.csv"
    if kind == "symlink":
        other.symlink_to(mag_csv)
        r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", other)
    elif kind == "hardlink":
        os.link(mag_csv, other)
        r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", other)
    else:
        r = _shell(f"trical calibrate {mag_csv} --sensor mag --output /proc/self/fd/3 3<{mag_csv}")
    one_line_error(r, 2, "same file")
    assert mag_csv.read_bytes() == before


def test_appending_standard_output_to_the_input_is_refused(mag_csv, tmp_path):
    p = _params(mag_csv, tmp_path)
    before = mag_csv.read_bytes()
    one_line_error(_shell(f"trical apply {p} {mag_csv} >> {mag_csv}"), 2, "same file")
    assert mag_csv.read_bytes() == before


@pytest.mark.parametrize("outputs", [("--output", "{F}", "--header", "/dev/full"),
                                     ("--header", "{F}", "--output", "/dev/full"),
                                     ("--header", "{F}", "--output", "-")])
def test_outputs_are_written_whole_or_not_at_all(mag_csv, tmp_path, outputs):
    """--output F --header /dev/full exited 2 with F written; nothing is renamed into place until
    every output is written (here standard output is /dev/full too)."""
    f = tmp_path / "F"
    args = [a.format(F=f) for a in outputs]
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "trical", "calibrate", str(mag_csv), "--sensor", "mag", *args],
                           stdout=full, stderr=subprocess.PIPE, text=True, env=_env())
    one_line_error(r, 2, "No space left")
    assert not f.exists() and not [x for x in os.listdir(tmp_path) if x.endswith(".tmp")]


def test_poses_and_capture_outputs_whole_or_none(mag_csv, tmp_path):
    f = tmp_path / "F.json"
    r = _shell(f"trical capture --port - --sensor mag --log {tmp_path / 'c.log'} --output {f} --header /dev/full "
               f"< {mag_csv}")
    assert r.returncode == 2 and "No space left" in r.stderr and "Traceback" not in r.stderr
    assert not f.exists() and (tmp_path / "c.log").read_bytes() == mag_csv.read_bytes()


@pytest.mark.parametrize("command", ["calibrate {csv} --sensor mag --output /dev/stdout",
                                     "calibrate {csv} --sensor mag --output -",
                                     "export {params} --format json --output /dev/stdout",
                                     "apply {params} {csv} --output /dev/stdout",
                                     "poses {csv} --sensor mag --rate 100 --output /dev/stdout"])
def test_standard_output_as_output_into_a_pipe(mag_csv, tmp_path, command):
    """/dev/stdout into a pipe: '/proc/PID/fd/pipe:[N]: cannot write', exit 2. Now the output is
    written into the pipe, the summary on stderr."""
    command = command.format(csv=mag_csv, params=_params(mag_csv, tmp_path))
    r = _shell(f"trical {command} | cat")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    if command.startswith(("calibrate", "export")):
        assert json.loads(r.stdout)["format"] == "trical-calibration"
    else:
        assert r.stdout.startswith("# trical")
    assert not [x for x in os.listdir(tmp_path) if x.endswith(".tmp")]


def test_standard_output_as_output_into_a_file(mag_csv, tmp_path):
    out = tmp_path / "out.json"
    r = _shell(f"trical calibrate {mag_csv} --sensor mag --output /dev/stdout > {out}")
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text())["format"] == "trical-calibration"


def test_closed_standard_streams_exit_2(mag_csv, tmp_path):
    """capture with standard input closed, export with standard output closed: exit 1 before."""
    p = _params(mag_csv, tmp_path)
    one_line_error(_shell(f"trical capture --port - --sensor mag --log {tmp_path / 'x.log'} <&-"), 2,
                   "standard input is closed")
    one_line_error(_shell(f"trical export {p} --format json >&-"), 2, "standard output is closed")
    one_line_error(_shell(f"trical apply {p} {mag_csv} >&-"), 2, "standard output is closed")
    one_line_error(_shell(f"trical calibrate {mag_csv} --sensor mag --output - >&-"), 2, "standard output is closed")


@pytest.mark.parametrize("capacity", ["65536", "100000", str(2 ** 64)])
def test_capture_capacity_beyond_the_stream_is_a_usage_error(mag_csv, tmp_path, capacity):
    r = _shell(f"trical capture --port - --sensor mag --log {tmp_path / 'x.log'} --capacity {capacity} < {mag_csv}")
    one_line_error(r, 2, "--capacity", "65535")


def test_device_outputs_and_links_still_work(mag_csv, tmp_path):
    """A symbolic link's target is replaced (the link kept); /dev/null takes what it is given."""
    target = tmp_path / "target.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", link, "--header", "/dev/null")
    assert r.returncode == 0, r.stderr
    assert link.is_symlink() and json.loads(target.read_text())["format"] == "trical-calibration"
