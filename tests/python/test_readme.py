"""The README's examples run as written: its Python blocks and its command blocks (and those of
the docs/ pages it links), in order, in a folder that holds the bundled recordings where the
README says they are; and every --help example names files that are bundled with the repository
(or that an earlier example writes)."""

import os
import re
import shlex
import subprocess
import sys
import textwrap

import pytest

from conftest import REPO

#: the README and the docs/ pages it links: their examples run, each page in a folder of its own
PAGES = ["README.md"] + sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md"))


def python_blocks():
    """(page, code) of every ```python block of the README and its docs/ pages."""
    return [(page, code) for page in PAGES
            for code in re.findall(r"```python\n(.*?)```", (REPO / page).read_text(), flags=re.S)]


def test_the_readme_has_python_examples():
    assert len(python_blocks()) >= 2


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    (tmp_path / "examples").symlink_to(REPO / "examples")
    monkeypatch.chdir(tmp_path)
    page, code = python_blocks()[index]
    if index > 0:
        code = "import trical\n" + code  # later blocks continue the first one's session
    exec(compile(code, f"{page} python block {index + 1}", "exec"), {})


#: options whose value is a file the command writes (not an input)
OUTPUTS = {"--output", "-o", "--header", "--output-dir", "-d"}


def test_every_help_example_uses_bundled_files():
    from trical.cli import cli

    written = set()
    helps = [("trical", cli.help)] + [(name, c.help) for name, c in cli.commands.items()]
    for name, help_text in helps:
        block = help_text.split("Examples", 1)[1]
        text = block.replace("\\\n", " ")
        for line in text.splitlines():
            line = line.strip()
            if not line.startswith(("trical ", "cat ")):
                continue
            words = shlex.split(line.replace("|", " | ").replace(">", " > "))
            for k, w in enumerate(words):
                prev = words[k - 1] if k else ""
                if prev in OUTPUTS or prev == ">":
                    written.add(w)
                    continue
                if re.search(r"\.(csv|json|txt)$", w):
                    assert w in written or (REPO / w).is_file(), (name, w)
    assert "params.json" in written



#: blocks not run here, by their first command, and why
NOT_RUN = {
    "python3 -m venv .venv": "installs the package and runs the suite (what this test runs in)",
    "cmake -S . -B build": "builds the C library and its tests: tests/run.sh does",
    "apt-get install gcc-arm-none-eabi": "installs a cross toolchain; .ci/run runs examples/firmware/run-qemu.sh",
    "trical capture --port /dev/ttyUSB0": "needs a serial device; tests/python/test_capture.py plays one on a pty",
    "trical send mag.json --port /dev/ttyACM0": "needs a board; tests/python/test_send.py emulates one on a pty",
    "trical calibrate FLIGHT.bin": "needs a flight log; tests/python/test_flightlog.py writes small ones",
    "pip install .[test]": "the solver benchmark: about 21 minutes",
    "bash web/build.sh": "builds trical.wasm and serves the page; tests/web/run.sh builds and tests it in Chromium",
}


def command_blocks(page):
    """The commands of each ```sh block of a page, as argument lists (lines joined at a trailing
    backslash, comments left out), in order."""
    text = (REPO / page).read_text()
    blocks = []
    for _, body in re.findall(r"(?m)^( *)```sh\n(.*?)^\1```", text, flags=re.S):
        lines = textwrap.dedent(body).replace("\\\n", " ").splitlines()
        blocks.append([words for words in (shlex.split(line, comments=True) for line in lines) if words])
    return blocks


def not_run(block):
    return any(" ".join(block[0]).startswith(k) for k in NOT_RUN)


def test_every_command_block_runs_or_says_why_not():
    for page in PAGES:
        for block in command_blocks(page):
            assert all(words[0] == "trical" for words in block) or not_run(block), (page, block[0])


@pytest.mark.parametrize("page", PAGES)
def test_command_blocks_run_in_order(page, tmp_path):
    (tmp_path / "examples").symlink_to(REPO / "examples")
    env = dict(os.environ, MPLBACKEND="Agg", PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    env.pop("TRICAL_DEBUG", None)
    for block in command_blocks(page):
        if not_run(block):
            continue
        for words in block:
            r = subprocess.run(words, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
            assert r.returncode == 0, (page, " ".join(words), r.stderr[-2000:])
