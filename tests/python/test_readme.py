"""The README's examples run as written: its Python blocks (in a folder that holds the bundled
recordings where the README says they are), and every --help example names files that are
bundled with the repository (or that an earlier example writes)."""

import re
import shlex

import pytest

from conftest import REPO


def python_blocks():
    text = (REPO / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_readme_has_python_examples():
    assert len(python_blocks()) >= 2


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    (tmp_path / "examples").symlink_to(REPO / "examples")
    monkeypatch.chdir(tmp_path)
    code = python_blocks()[index]
    if index > 0:
        code = "import trical\n" + code  # later blocks continue the first one's session
    exec(compile(code, f"README.md python block {index + 1}", "exec"), {})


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
