"""The paper's decoupled law against the whole-body QP, with and without the manipulability task.

:func:`compare_controllers` runs, for one arm on the LABMATE and each of the
paper's three paths (section 5, Figure 2): (a) the paper's law with the passive
arm, (b) the QP without the manipulability
task, (c) the QP with it; and reports the metrics of ``docs/qp.md``.  A fourth
controller, (d), adds the yaw damping task to (c): the paper's future work, a
platform that also weighs its own maneuvers.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from locoman.control.qp.settings import QpSettings
from locoman.control.settings import ControllerSettings
from locoman.model.reference import reference_point
from locoman.model.robot import load_robot

from .paths import curve_path, line_path, slant_path
from .record import SimulationResult
from .scenario import PlantSettings, Scenario, run, start_of_path

PATHS = {"line": line_path, "slant": slant_path, "curve": curve_path}
CONTROLLERS = {
    "a": "paper law, passive arm",
    "b": "QP, no manipulability task",
    "c": "QP + manipulability task",
    "d": "(c) + yaw damping",
}


def run_metrics(result: SimulationResult, transient: float = 1.0) -> dict[str, float]:
    """Return the comparison's metrics of one run.

    ``ee_error_m``: the end effector's largest distance to the operator's path
    after ``transient`` seconds; ``peak_yaw_rate``: max |phi_dot| = c |theta_r_dot -
    theta_l_dot| (eq. (25)) [rad/s]; ``path_length_m``: length of P_o's path.
    """
    ratio = result.manipulability / result.w_max
    settled = result.time >= transient
    error = np.linalg.norm(result.arm_tip - result.hand, axis=1)
    heading_rate = np.diff(result.platform[:, 2]) / np.diff(result.time)
    return {
        "mean_ratio": float(ratio.mean()),
        "min_ratio": float(ratio.min()),
        "ee_error_m": float(error[settled].max()),
        "peak_yaw_rate": float(np.max(np.abs(heading_rate))),
        "path_length_m": float(
            np.sum(np.linalg.norm(np.diff(result.axle_midpoint, axis=0), axis=1))
        ),
        "qp_failures": int(result.info.get("qp_failures", 0)),
    }


def compare_controllers(
    arm: str = "panda",
    speed: float = 0.1,
    duration: float = 20.0,
    settings: QpSettings | None = None,
    transient: float = 1.0,
    paths: tuple[str, ...] = tuple(PATHS),
    yaw_damping_weight: float = 1.0,
) -> dict:
    """Return {"rows", "targets", "markdown", ...}: controllers (a)-(d) on each path.

    Each path starts at the end effector's initial position (platform at the
    origin heading +X, arm at its preferred configuration) and runs at ``speed``
    [m/s] for ``duration`` [s].  (b) is ``settings`` with the manipulability
    weight set to 0; (c) is ``settings`` (default :class:`QpSettings`); (d) is (c)
    with the yaw damping task at ``yaw_damping_weight`` (0: (d) is left out).
    In (a) the operator drags the guided point along the same path: the end
    effector itself for the arms whose guided frame it is (the Panda).
    """
    robot = load_robot(arm)
    reference = reference_point(robot)
    settings = settings or QpSettings()
    without = replace(settings, weights=replace(settings.weights, manipulability=0.0))
    damped = replace(settings, weights=replace(settings.weights, yaw_damping=yaw_damping_weight))
    paper = Scenario(arm=arm, speed=speed, duration=duration)
    qp = replace(paper, plant=PlantSettings(kind="full"))
    scenarios = {
        "a": paper,
        "b": replace(qp, controller=ControllerSettings(kind="qp", qp=without)),
        "c": replace(qp, controller=ControllerSettings(kind="qp", qp=settings)),
    }
    if yaw_damping_weight > 0.0:
        scenarios["d"] = replace(qp, controller=ControllerSettings(kind="qp", qp=damped))
    start = start_of_path(robot, reference, "ee")
    rows = []
    for name in paths:
        path = PATHS[name](start, speed=speed, duration=duration)
        for key, scenario in scenarios.items():
            result = run(scenario, robot=robot, reference=reference, path=path)
            rows.append({"path": name, "controller": key, **run_metrics(result, transient)})
    targets = evaluate_targets(rows, "curve" in paths)
    return {
        "arm": arm,
        "speed": speed,
        "duration": duration,
        "transient": transient,
        "yaw_damping_weight": yaw_damping_weight,
        "rows": rows,
        "targets": targets,
        "markdown": render_markdown(rows, targets),
    }


def evaluate_targets(rows: list[dict], with_curve: bool = True) -> dict[str, bool]:
    """Return each target of the comparison and whether the rows meet it."""
    by = {(r["path"], r["controller"]): r for r in rows}
    names = sorted({r["path"] for r in rows}, key=list(PATHS).index)
    targets = {
        "(c) mean w/w_max >= 0.95 on every path": all(
            by[p, "c"]["mean_ratio"] >= 0.95 for p in names
        ),
        "(c) min w/w_max above (b)'s on every path": all(
            by[p, "c"]["min_ratio"] > by[p, "b"]["min_ratio"] for p in names
        ),
        "QP runs: end effector within 5 mm after the transient": all(
            r["ee_error_m"] <= 5e-3 for r in rows if r["controller"] != "a"
        ),
    }
    if with_curve:
        a = by["curve", "a"]
        for key in "cd":
            if ("curve", key) not in by:
                continue
            run = by["curve", key]
            targets[f"curve: ({key}) min w/w_max >= (a)'s"] = run["min_ratio"] >= a["min_ratio"]
            targets[f"curve: ({key}) peak yaw rate below (a)'s"] = (
                run["peak_yaw_rate"] < a["peak_yaw_rate"]
            )
    return targets


def render_markdown(rows: list[dict], targets: dict[str, bool] | None = None) -> str:
    """Return the comparison as a markdown table (and the targets as a list)."""
    header = (
        "| path | controller | mean w/w_max | min w/w_max | EE error after transient [mm] "
        "| peak yaw rate [rad/s] | P_o path length [m] | QP failures |"
    )
    lines = [header, "|" + "---|" * 8]
    for r in rows:
        lines.append(
            f"| {r['path']} | ({r['controller']}) {CONTROLLERS[r['controller']]} "
            f"| {r['mean_ratio']:.5f} | {r['min_ratio']:.5f} | {1e3 * r['ee_error_m']:.3f} "
            f"| {r['peak_yaw_rate']:.4f} | {r['path_length_m']:.3f} | {r['qp_failures']} |"
        )
    if targets:
        lines.append("")
        lines += [f"- {'met' if ok else 'NOT met'}: {name}" for name, ok in targets.items()]
    return "\n".join(lines)
