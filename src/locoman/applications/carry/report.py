"""The carrying run's outputs: ``metrics.json``, ``timeseries.csv`` (both robots' channels
and the object's), the figures and ``carry.html``, written at once.

Everything goes into a staging directory first and is renamed into place when complete
(:func:`~locoman.outputs.run_dir.write_directory`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from locoman.applications.carry.animation import carry_html
from locoman.applications.carry.avoiding import AvoidingPlatform
from locoman.applications.carry.clearance import (
    clearance_metrics,
    clearance_series,
    closest_approach,
)
from locoman.applications.carry.figures import PathScene, write_carry_figures
from locoman.applications.carry.metrics import carry_flags, carry_metrics, joint_limit_violation
from locoman.applications.carry.scenario import CarryParts
from locoman.outputs.run_dir import write_directory
from locoman.sim.world_result import WorldResult


def carry_summary(parts: CarryParts, result: WorldResult, distances=None) -> dict:
    """Return the run's metrics and flags with the scenario that produced them
    (``distances``: the run's :func:`clearance_series`, computed here if not given)."""
    s = parts.scenario
    values = carry_metrics(result, s.obj.weight, s.grip.limit)
    values.update(joint_limit_violation(result, parts.robots))
    base = s.scenario
    if distances is None:
        distances = clearance_series(parts.robots, result, base.obstacles)
    values.update(clearance_metrics(distances, base.controller.qp.collision.margin,
                                    base.loop.period))  # fmt: skip
    values.update(parts.world.contacts.metrics())
    filters = [c for c in parts.controllers if isinstance(c, AvoidingPlatform)]
    values["collision_limit_steps"] = sum(c.filtered for c in filters)
    values["collision_limit_relaxed_steps"] = sum(c.relaxed for c in filters)
    values["flags"] = carry_flags(values)
    values.update(
        path=s.scenario.trajectory, arms=list(s.arms), slave_platform=s.slave,
        controller=base.controller.kind, obstacles=[o.spec() for o in base.obstacles],
        object=s.obj.shape, object_mass_kg=s.obj.mass, object_length_m=s.obj.length,
        speed_mps=s.scenario.speed, delay_samples=s.scenario.estimator.delay,
        grip="soft MuJoCo weld, released past its limit",
        grip_time_constant_s=s.grip.time_constant,
    )  # fmt: skip
    return values


def write_carry_outputs(
    parts: CarryParts, result: WorldResult, out_dir: Path, *, force: bool = False, html: bool = True
) -> dict:
    """Return the run's metrics after writing them, the figures and the animation to ``out_dir``
    (all or nothing, see :func:`~locoman.outputs.run_dir.write_directory`).

    :raises OutputError: the directory cannot be written (see
        :func:`~locoman.outputs.output_checks.check_output_dir`).
    """
    s = parts.scenario
    distances = clearance_series(parts.robots, result, s.scenario.obstacles)
    values = carry_summary(parts, result, distances)
    scene = PathScene(s.scenario.obstacles, closest_approach(parts.robots, result, distances))
    limit = " + collision limit" if s.scenario.controller.kind == "qp" else ""
    title = (
        f"{s.scenario.trajectory}, {' + '.join(s.arms)}, {s.obj.mass:g} kg {s.obj.shape}, "
        f"slave {s.slave}{limit}"
    )

    def fill(folder: Path) -> None:
        (folder / "metrics.json").write_text(json.dumps(values, indent=2, sort_keys=True) + "\n")
        np.savetxt(
            folder / "timeseries.csv", result.table(), delimiter=",", fmt="%.10g",
            header=",".join(result.header()), comments="",
        )  # fmt: skip
        write_carry_figures(result, s.obj.weight, title, folder, scene=scene)
        if html:
            page = carry_html(result, parts.robots, 2.0 * s.obj.half_sizes())
            (folder / "carry.html").write_text(page, encoding="utf-8")

    write_directory(out_dir, fill, force=force, contents="carry")
    return values
