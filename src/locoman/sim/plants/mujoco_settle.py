"""Put a robot at rest on its supports before a MuJoCo run starts.

:meth:`~locoman.sim.plants.mujoco_plant.MujocoPlant.reset` places the platform with its
wheels just touching the floor: MuJoCo's soft contacts then carry the robot's weight on
whichever support its solver reaches first (Stretch: 147 N on one wheel, nothing on the
other wheel and the casters), and the first periods of a run are the robot sinking onto
the rest.  A wheel with no load spins freely under its first command and slips (0.3 m/s
on the curve, 1 m/s on the slant).  :func:`settle` lets the platform sink, level, into
the soft contacts until every support carries a share of the load, then raises the floor
by that sink instead, so the robot stays where the controller's model has it.
"""

from __future__ import annotations

import mujoco

SETTLE_TIME = 0.1
"""[s] Long enough for the contacts' sink to settle (their time constant: 0.02 s)."""

_HELD = [0, 1, 3, 4, 5, 6]
"""The free joint's x, y and orientation in qpos (its z, index 2, settles)."""


def settle(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    floor: int,
    height: float,
    duration: float = SETTLE_TIME,
) -> float:
    """Return the sink [m] of the robot into the floor at rest, with the floor geom ``floor``
    moved up by it from ``height`` [m] and ``data`` back at rest at time 0, as placed.

    The robot is stepped for ``duration`` [s] free to sink, level, every other motion held.
    """
    placed = data.qpos.copy()
    _floor_at(model, data, floor, height, placed)
    for _ in range(int(round(duration / model.opt.timestep))):
        mujoco.mj_step(model, data)
        data.qvel[[0, 1, 3, 4, 5]] = 0.0
        data.qvel[6:] = 0.0
        data.qpos[_HELD] = placed[_HELD]
        data.qpos[7:] = placed[7:]
    sink = float(placed[2] - data.qpos[2])
    _floor_at(model, data, floor, height + sink, placed)
    data.qvel[:] = 0.0
    data.time = 0.0
    return sink


def _floor_at(model: mujoco.MjModel, data: mujoco.MjData, floor: int, height: float, qpos) -> None:
    # a geom of the world body is static: MuJoCo places it with the model's constants
    # (mj_setConst, which uses data as its workspace: the configuration is put back)
    model.geom_pos[floor, 2] = height
    mujoco.mj_setConst(model, data)
    data.qpos[:] = qpos
