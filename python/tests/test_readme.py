"""The README's Python section runs as written: each ```python block under "## Python" is run,
and what it prints is what its comments say."""

import contextlib
import io
import os
import re

import pytest

README = os.path.join(os.path.dirname(__file__), "..", "..", "README.md")


def blocks():
    text = open(README, encoding="utf-8").read()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_readme_has_python_blocks():
    assert len(blocks()) == 2


@pytest.mark.parametrize("index", range(2))
def test_readme_block_runs_as_written(index):
    code = blocks()[index]
    if "trimesh" in code:
        pytest.importorskip("trimesh")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, f"README.md python block {index}", "exec"), {})
    printed = out.getvalue().splitlines()
    promised = [line.split("# ", 1)[1].strip() for line in code.splitlines() if line.startswith("print(")]
    assert [p.split() for p in printed] == [p.split() for p in promised]
