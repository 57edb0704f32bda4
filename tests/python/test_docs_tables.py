"""The tables of figures that the docs copy from a script are what the script prints now (the
scripts that take seconds; BENCHMARKS.md is written by bench/bench_solvers.py itself)."""

import subprocess
import sys

import pytest

from conftest import REPO

#: (page, script): every table line the script prints must be in the page
COPIES = [("docs/c-and-firmware.md", "bench/bench_stream.py")]


@pytest.mark.parametrize("page,script", COPIES)
def test_the_copy_is_what_the_script_prints(page, script):
    r = subprocess.run([sys.executable, str(REPO / script)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = [line for line in r.stdout.splitlines() if line.startswith("|")]
    assert rows
    text = (REPO / page).read_text()
    missing = [line for line in rows if line not in text.splitlines()]
    assert not missing, f"{page} does not hold what {script} prints now: {missing}"
