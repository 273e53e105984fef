r"""The carrying run's scores: internal force, grasp forces, tracking, manipulability, a drop.

The internal force along the object (the ``internal_force`` channel,
:func:`~locoman.applications.carry.run.internal_force`) is the part of the two grasp
forces that squeezes (> 0) or stretches (< 0) it rather than moving it; the sum of the
two carries the weight and accelerates the object.  Every score reads the record's
channels by name.
"""

from __future__ import annotations

import numpy as np

from locoman.sim.world_result import WorldResult

BOUND_FRACTION = 0.2
"""The stated bound on the internal force: 20 % of the object's weight."""


def held_samples(result: WorldResult) -> int:
    """Return how many samples come before the first grasp let go (all if none did)."""
    releases = result.info.get("releases", ())
    if not releases:
        return len(result.time)
    return int(np.searchsorted(result.time, releases[0].time, side="right"))


def carry_metrics(result: WorldResult, weight: float, grip_limit: float) -> dict:
    """Return the run's scores (SI units) and whether the object was dropped.

    ``weight`` is the object's m g [N]; a grasp asked for more than ``grip_limit`` [N] let
    go during the run (a drop).  The force maxima are those while both hands held the
    object (before the first release): what the controllers did, not what the fall did.
    Every score reads the record's channels by name.
    """
    master, slave = result.robots["master"], result.robots["slave"]
    releases = result.info.get("releases", ())
    f_int = result.internal_force
    grasp = np.linalg.norm(result.grasp_force.reshape(-1, 2, 3), axis=2)
    held = max(held_samples(result), 1)
    slave_error = np.linalg.norm(slave.reference_actual - slave.guided_point[:, :2], axis=1)
    # where the path carries the object's master end: the hand plus their offset at rest
    path_error = result.object_grasp[:held] - master.hand[:held]
    path_error -= path_error[0]
    axis = result.object_axis
    heading = np.unwrap(np.arctan2(axis[:, 1], axis[:, 0]))
    first = releases[0] if releases else None
    period = float(result.time[1] - result.time[0]) if len(result.time) > 1 else 0.0
    saturated = result.motor_saturation.sum(axis=0) * period
    bound = BOUND_FRACTION * weight
    metrics = {
        "internal_force_max_n": float(np.abs(f_int[:held]).max()),
        "internal_force_rms_n": float(np.sqrt(np.mean(f_int[:held] ** 2))),
        "internal_force_bound_n": bound,
        "object_pose_error_max_m": float(np.linalg.norm(path_error, axis=1).max()),
        "slave_min_manipulability_ratio": float((slave.manipulability / slave.w_max).min()),
        "master_min_manipulability_ratio": float((master.manipulability / master.w_max).min()),
        "slave_max_tracking_error_m": float(slave_error.max()),
        "object_heading_change_max_deg": float(np.degrees(np.abs(heading - heading[0]).max())),
        "grasp_force_max_n": float(grasp[:held].max()),
        "grip_limit_n": grip_limit,
        "dropped": first is not None,
        "drop_time_s": None if first is None else first.time,
        "drop_force_n": None if first is None else first.force,
        "drop_hand": None if first is None else ("master", "slave")[first.hand],
        "releases": [
            {"hand": ("master", "slave")[r.hand], "time_s": r.time, "force_n": r.force}
            for r in releases
        ],
        "master_motor_saturation_time_s": float(saturated[0]),
        "slave_motor_saturation_time_s": float(saturated[1]),
        "duration_s": float(result.time[-1]),
        "wall_time_s": result.wall_time_s,
    }
    metrics["within_bound"] = metrics["internal_force_max_n"] <= bound and not metrics["dropped"]
    return metrics


def joint_limit_violation(result: WorldResult, robots) -> dict:
    """Return how far any arm joint of either robot went past its limit (0: none), in its
    unit (rad, or m for a prismatic joint), and which: ``max_joint_limit_violation_rad``,
    ``max_joint_limit_violation_joint`` ("the slave's torso_lift_joint"; None: none),
    ``max_joint_limit_violation_unit``."""
    worst, name, unit = 0.0, None, "rad"
    for (role, record), robot in zip(result.robots.items(), robots, strict=True):
        lower, upper = robot.arm_limits()
        beyond = np.max(np.maximum(lower - record.arm, record.arm - upper), axis=0)
        k = int(np.argmax(beyond))
        if beyond[k] > worst:
            unit = "m" if robot.prismatic[k] else "rad"
            worst, name = float(beyond[k]), f"the {role}'s {robot.arm_joints[k]}"
    return {
        "max_joint_limit_violation_rad": worst,
        "max_joint_limit_violation_joint": name,
        "max_joint_limit_violation_unit": unit,
    }


SINGULAR_RATIO = 0.01
"""Smallest w / w_max of either arm in an unflagged run (as for ``simulate``)."""


def carry_flags(values: dict) -> list[str]:
    """Return one sentence per flag of the carrying run scored ``values`` (empty: none)."""
    flags = []
    if values["dropped"]:
        flags.append(
            f"the object was dropped at {values['drop_time_s']:.2f} s: the "
            f"{values['drop_hand']}'s grasp was asked for {values['drop_force_n']:.4g} N, more "
            f"than its grip limit {values['grip_limit_n']:g} N"
        )
    if values["internal_force_max_n"] > values["internal_force_bound_n"]:
        flags.append(
            f"the internal force reached {values['internal_force_max_n']:.4g} N, more than its "
            f"bound {values['internal_force_bound_n']:.4g} N (20 % of the weight)"
        )
    for role in ("master", "slave"):
        ratio = values[f"{role}_min_manipulability_ratio"]
        if ratio < SINGULAR_RATIO:
            flags.append(f"the {role}'s arm reached a singular configuration (w/w_max {ratio:.3g})")
    violation = values["max_joint_limit_violation_rad"]
    if violation > 1e-6:
        joint, unit = (values[f"max_joint_limit_violation_{k}"] for k in ("joint", "unit"))
        flags.append(f"{joint} went past its limit by up to {violation:.3g} {unit}")
    return flags + collision_flags(values)


def collision_flags(values: dict) -> list[str]:
    """Return the flags of a carrying run's collisions: locoman's distances, MuJoCo's
    contacts."""
    flags = []
    if values.get("collision_count", 0) > 0:
        words = [f"robot-robot {values['min_robot_distance_m']:.3g} m"]
        if values.get("min_obstacle_distance_m") is not None:
            words.append(f"obstacle {values['min_obstacle_distance_m']:.3g} m")
        flags.append(
            f"the robots touched each other or an obstacle at {values['collision_count']} "
            f"sample(s) (closest: {', '.join(words)})"
        )
    for what in ("robot", "obstacle"):
        steps = values.get(f"mujoco_{what}_contact_steps", 0)
        if steps > 0:
            deepest = values[f"mujoco_{what}_max_penetration_m"]
            whom = "each other" if what == "robot" else "an obstacle"
            flags.append(
                f"MuJoCo found the robots in contact with {whom} in {steps} physics step(s) "
                f"(up to {deepest:.3g} m deep)"
            )
    return flags
