"""The carrying run's outputs: ``metrics.json``, the figures and ``carry.html``, written at once.

As :func:`~locoman.outputs.report.write_outputs` does, everything goes into a
temporary sibling directory first and is renamed into place when complete.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from locoman.errors import OutputError
from locoman.sim.applications.carry import CarryParts
from locoman.sim.applications.carry_metrics import carry_metrics
from locoman.sim.applications.carry_run import CarryRecord

from .carry_animation import carry_html
from .carry_figures import write_carry_figures
from .report import _TEMP_PREFIX, _os_reason, _swap_into_place, _umask, check_output_dir


def carry_summary(parts: CarryParts, record: CarryRecord) -> dict:
    """Return the run's metrics with the scenario that produced them."""
    s = parts.scenario
    values = carry_metrics(record, s.obj.weight, s.grip.limit)
    values.update(
        path=s.path, arms=list(s.arms), slave_platform=s.slave, object=s.obj.shape,
        object_mass_kg=s.obj.mass, object_length_m=s.obj.length, speed_mps=s.speed,
        delay_samples=s.estimator.delay, grip="soft MuJoCo weld",
        grip_time_constant_s=s.grip.time_constant,
    )  # fmt: skip
    return values


def write_carry_outputs(
    parts: CarryParts, record: CarryRecord, out_dir: Path, *, force: bool = False, html: bool = True
) -> dict:
    """Return the run's metrics after writing them, the figures and the animation to ``out_dir``.

    :raises OutputError: the directory cannot be written (see
        :func:`~locoman.outputs.report.check_output_dir`).
    """
    out_dir = Path(out_dir)
    check_output_dir(out_dir, force)
    values = carry_summary(parts, record)
    s = parts.scenario
    title = f"{s.path}, {' + '.join(s.arms)}, {s.obj.mass:g} kg {s.obj.shape}, slave {s.slave}"
    parent = out_dir.absolute().parent
    try:
        staging = Path(tempfile.mkdtemp(dir=parent, prefix=_TEMP_PREFIX))
    except OSError as error:
        raise OutputError(f"cannot write in '{parent}': {_os_reason(error)}") from error
    try:
        staging.chmod(0o777 & ~_umask())
        (staging / "metrics.json").write_text(json.dumps(values, indent=2, sort_keys=True) + "\n")
        write_carry_figures(record, s.obj.weight, title, staging)
        if html:
            page = carry_html(record, parts.robots, 2.0 * s.obj.half_sizes())
            (staging / "carry.html").write_text(page, encoding="utf-8")
        _swap_into_place(staging, out_dir)
    except OSError as error:
        shutil.rmtree(staging, ignore_errors=True)
        raise OutputError(f"cannot write '{out_dir}': {_os_reason(error)}") from error
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return values
