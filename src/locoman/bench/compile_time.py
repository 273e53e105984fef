"""The compiled kernels' first-call time: compiled from nothing, and loaded from the cache.

Each is measured in a fresh process that builds the QP controller (PUMA, with a pillar
close enough for its collision rows), the paper's controller and both plants and takes
one step of each: with an empty numba cache (the
first run after an install compiles every kernel) and with the cache that run left
(every later run).  The CLI never pays either at start-up: kernels compile on first use.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time


def warm_kernels() -> float:
    """Return the time [s] to build and step once every part with a compiled kernel."""
    start = time.perf_counter()
    from locoman.control.qp.settings import QpSettings
    from locoman.control.settings import ControllerSettings
    from locoman.model.obstacles import parse_obstacle
    from locoman.sim.scenario import PlantSettings, Scenario, run

    run(Scenario(duration=0.5))
    pillar = parse_obstacle("cylinder:0.2,0.6,0.6,0.1,1.2")  # within reach: the collision rows
    run(Scenario(arm="puma", duration=0.5, plant=PlantSettings(kind="full"),
                 controller=ControllerSettings(kind="qp", qp=QpSettings()),
                 obstacles=(pillar,)))  # fmt: skip
    return time.perf_counter() - start


def _in_fresh_process(cache: str, compiled: bool = True) -> float:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "LOCOMAN_COMPILED": "1" if compiled else "0"}
    code = "from locoman.bench.compile_time import warm_kernels; print(warm_kernels())"
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return float(done.stdout.strip().splitlines()[-1])


def bench_compile_time() -> dict:
    """Return the first steps' time [s] in a fresh process: ``compile_first_call_s`` with an
    empty cache, ``compile_cached_call_s`` with the cache it filled, ``python_first_call_s``
    without the kernels (``LOCOMAN_COMPILED=0``), and the compiling's own share
    ``compile_time_s`` (the first minus the last)."""
    with tempfile.TemporaryDirectory() as cache:
        cold = _in_fresh_process(cache)
        warm = _in_fresh_process(cache)
        python = _in_fresh_process(cache, compiled=False)
    return {
        "compile_first_call_s": cold,
        "compile_cached_call_s": warm,
        "python_first_call_s": python,
        "compile_time_s": cold - python,
        "compile_cache_load_s": warm - python,
    }


if __name__ == "__main__":
    print(json.dumps(bench_compile_time()))
