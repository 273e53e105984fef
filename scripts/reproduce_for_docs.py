"""Regenerate the reproduction results shown in the README (docs/results/<scenario>/).

Runs ``locoman reproduce`` into a temporary directory and keeps the figures and
metrics.json of each scenario (the CSV time series are left out of the repo).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from locoman.cli import main

DOCS = Path(__file__).resolve().parents[1] / "docs" / "results"


def run() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        code = main(["reproduce", "--out", tmp])
        if code:
            return code
        staging = Path(tempfile.mkdtemp(dir=DOCS.parent, prefix=".results-"))
        for scenario in sorted(p for p in Path(tmp).iterdir() if p.is_dir()):
            target = staging / scenario.name
            target.mkdir()
            for item in scenario.iterdir():
                if item.suffix in (".png", ".json"):
                    shutil.copy2(item, target / item.name)
        if DOCS.exists():
            shutil.rmtree(DOCS)
        staging.rename(DOCS)
    print(f"updated {DOCS}")
    return 0


if __name__ == "__main__":
    sys.exit(run())
