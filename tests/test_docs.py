"""The Python examples of the README and docs/architecture.md run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from locoman.sim import registry

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("doc", ["README.md", "docs/architecture.md"])
def test_the_python_examples_run(doc, capsys):
    text = (ROOT / doc).read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, f"{doc} has no Python example"
    plants = dict(registry.PLANTS)
    try:
        for block in blocks:
            exec(compile(block, doc, "exec"), {})
    finally:
        for name in set(registry.PLANTS) - set(plants):
            registry.PLANTS.pop(name)
            registry.COMPATIBLE.pop(name)
    assert capsys.readouterr().out
