"""Load a mobile manipulator: the platform with a planar root joint plus an arm at the flange.

:func:`load_robot` mounts a named arm (or an arm URDF) on the platform generated
from :class:`~locoman.model.parameters.PlatformParameters`;
:func:`locoman.model.robot_urdf.load_robot_urdf` reads a whole mobile manipulator
with its own base.  Both return a :class:`MobileManipulator` that owns the
Pinocchio model and the derived pieces: coordinates, wheel constraints, the arm's
joints.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from locoman.errors import FrameError, ModelError

from .arms import ArmModels, ArmSpec, arm_spec, is_description_path, load_arm, load_urdf_models
from .constraints import WheelConstraints
from .coordinates import Coordinates
from .inertia import check_model_inertias
from .manipulability import Manipulability, Task
from .parameters import LABMATE, PlatformParameters
from .wheels import Axle, find_axle

_FRAME_PREFERENCE = (pin.BODY, pin.OP_FRAME, pin.FIXED_JOINT, pin.JOINT, pin.SENSOR)


def resolve_frame(model: pin.Model, name: str, source: str = "the model") -> int:
    """Return the id of frame ``name``, preferring a link over a joint of the same name."""
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    if not matches:
        body = [f.name for f in model.frames if f.type in (pin.BODY, pin.OP_FRAME)]
        raise FrameError(
            f"no frame '{name}' in {source}; link frames are: {', '.join(body)}; pass one of "
            "them as ee=FRAME",
            parameter="ee",
        )
    return min(matches, key=lambda i: _FRAME_PREFERENCE.index(model.frames[i].type))


@dataclass
class MobileManipulator:
    """A differential-drive platform with an arm, as one Pinocchio model with a planar root."""

    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    source: str
    arm_name: str
    right_wheel: str
    left_wheel: str
    wheel_radius: float
    ee_frame: str
    guided_frame: str
    task: Task
    arm_joints: tuple[str, ...]
    manipulability_joints: int
    platform: PlatformParameters | None = None
    preferred: tuple[float, ...] | None = None
    axle: Axle | None = None
    """The checked driving axle (default: read from the model with ``wheel_radius``)."""
    notes: tuple[str, ...] = ()
    """What loading noticed, inferred or corrected, one line each."""
    data: pin.Data = field(init=False)
    coordinates: Coordinates = field(init=False)
    constraints: WheelConstraints = field(init=False)

    def __post_init__(self) -> None:
        model = self.model
        self.data = model.createData()
        self.coordinates = Coordinates(model)
        if self.axle is None:
            geometries = (self.collision_model, self.visual_model)
            wheels = (self.right_wheel, self.left_wheel)
            self.axle = find_axle(model, geometries, wheels, self.wheel_radius, self.source)
        axle = self.axle
        self.right_wheel, self.left_wheel, self.wheel_radius = axle.right, axle.left, axle.radius
        self.constraints = WheelConstraints(
            model, axle.right, axle.left, axle.radius, axle.centres, axle.axes
        )
        if len(self.arm_joints) < 2:
            raise ModelError(
                f"the arm in {self.source} has {len(self.arm_joints)} joint(s) "
                f"({', '.join(self.arm_joints) or 'none'}); locoman needs an arm with at least 2"
            )
        self.ee_frame_id = resolve_frame(model, self.ee_frame, self.source)
        self.guided_frame_id = resolve_frame(model, self.guided_frame, self.source)
        ids = [model.getJointId(n) for n in self.arm_joints]
        self.arm_v = np.array([model.joints[j].idx_v for j in ids], dtype=int)
        self.arm_q = [
            slice(model.joints[j].idx_q, model.joints[j].idx_q + model.joints[j].nq) for j in ids
        ]
        k = self.manipulability_joints
        self.reference_manipulability = Manipulability(
            model, self.guided_frame_id, self.arm_v[:k], self.task
        )

    @property
    def prismatic(self) -> np.ndarray:
        """Return a boolean per arm joint: True where it translates (values in metres)."""
        from .joints import joint_motion

        ids = [self.model.getJointId(n) for n in self.arm_joints]
        return np.array([joint_motion(self.model, j)[0] == "prismatic" for j in ids], dtype=bool)

    @property
    def wheel_effort_limit(self) -> float | None:
        """Return the driving wheels' torque limit from the description [N m], None if none."""
        effort = np.array(self.model.effortLimit, dtype=float)[self.constraints.wheel_v]
        bounded = effort[(effort > 0.0) & (effort < 1e300)]
        return float(bounded.min()) if len(bounded) == 2 else None

    @property
    def n_arm(self) -> int:
        """Return the number of arm joints."""
        return len(self.arm_joints)

    def neutral_coordinates(self) -> np.ndarray:
        """Return the generalized coordinates of the neutral configuration (all zeros)."""
        return self.coordinates.from_configuration(pin.neutral(self.model))

    def arm_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (lower, upper) joint limits of the arm joints [rad; m if prismatic]."""
        lo, hi = [], []
        for name in self.arm_joints:
            j = self.model.joints[self.model.getJointId(name)]
            if j.nq == 1:
                lo.append(self.model.lowerPositionLimit[j.idx_q])
                hi.append(self.model.upperPositionLimit[j.idx_q])
            else:
                lo.append(-np.inf)
                hi.append(np.inf)
        return np.array(lo), np.array(hi)

    def frame_placement(self, q: np.ndarray, frame_id: int) -> pin.SE3:
        """Return the placement of frame ``frame_id`` in the world at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[frame_id])


def _names(model: pin.Model) -> set[str]:
    return {f.name for f in model.frames} | set(model.names)


def _rename_for_mounting(arm: ArmModels, taken: set[str], prefix: str) -> dict[str, str]:
    """Rename arm joints/frames that clash with ``taken`` or with each other; return the map."""
    model = arm.model
    renamed: dict[str, str] = {}
    counts: dict[str, int] = {}
    for f in model.frames:
        counts[f.name] = counts.get(f.name, 0) + 1
    for i in range(1, len(model.frames)):
        frame = model.frames[i]
        old = frame.name
        new = old
        if counts[old] > 1 and frame.type in (pin.JOINT, pin.FIXED_JOINT):
            new = f"{old}_joint"
        if new in taken:
            new = f"{prefix}_{new}"
        if new != old:
            frame.name = new
            model.frames[i] = frame
            if frame.type in (pin.BODY, pin.OP_FRAME) or counts[old] == 1:
                renamed[old] = new
    for j in range(1, model.njoints):
        old = model.names[j]
        new = f"{old}_joint" if counts.get(old, 0) > 1 else old
        if new in taken:
            new = f"{prefix}_{new}"
        model.names[j] = new
    for geometry in (arm.collision, arm.visual):
        for k, obj in enumerate(geometry.geometryObjects):
            obj.name = f"{prefix}/{obj.name}"
            geometry.geometryObjects[k] = obj
    return renamed


def platform_models(platform: PlatformParameters = LABMATE) -> ArmModels:
    """Return the platform's model (planar root joint added) and geometry models."""
    from .urdf_generation import platform_urdf

    xml = platform_urdf(platform)
    root = pin.JointModelPlanar()
    model = pin.buildModelFromXML(xml, root)
    collision = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.COLLISION)
    visual = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL)
    return ArmModels(model, collision, visual, "labmate (generated from PlatformParameters)")


def _refuse_mobile_base(arm: ArmModels) -> None:
    """Raise if an arm URDF has continuous joints on its root link: wheels of its own base."""
    model = arm.model
    wheels = [
        model.names[j]
        for j in range(1, model.njoints)
        if model.parents[j] == 0 and model.joints[j].nq == 2 and model.joints[j].nv == 1
    ]
    if wheels:
        raise ModelError(
            f"'{arm.source}' looks like a whole mobile robot (continuous joints on its root link: "
            f"{', '.join(wheels)}), not an arm to mount on the LABMATE; load it with its own base: "
            "load_robot_urdf(PATH, wheels=(RIGHT, LEFT))",
            parameter="arm",
        )


def _arm_joint_names(model: pin.Model) -> tuple[str, ...]:
    return tuple(model.names[j] for j in range(1, model.njoints))


def load_robot(
    arm: str | Path = "puma",
    ee: str | None = None,
    platform: PlatformParameters = LABMATE,
    guided: str | None = None,
    mount: pin.SE3 | None = None,
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
) -> MobileManipulator:
    """Return the platform with ``arm`` (a known name or a URDF path) mounted at its flange.

    :param arm: one of :data:`locoman.model.arms.ARMS` or a path to an arm URDF.
    :param ee: end-effector frame; required for a URDF path, optional override otherwise.
    :param platform: platform parameters (default: the assumed LABMATE).
    :param guided: the frame the operator guides (default: the arm's, or ``ee``).
    :param mount: placement of the arm's root in the flange frame (default: identity).
    :param package_dirs: {package: folder} for the arm URDF's ``package://`` meshes.
    """
    if is_description_path(arm):
        if ee is None:
            raise FrameError(
                f"arm URDF '{arm}' needs an end-effector frame: pass ee=FRAME", parameter="ee"
            )
        spec = ArmSpec(Path(arm).stem, f"arm from {arm}", ee, guided or ee, urdf="-")
        arm_models = load_urdf_models(Path(arm), package_dirs=package_dirs)
        _refuse_mobile_base(arm_models)
    else:
        spec = arm_spec(str(arm))
        arm_models = load_arm(spec)
    check_model_inertias(arm_models.model, arm_models.source)
    ee_name = ee or spec.ee_frame
    guided_name = guided or (ee if ee else spec.guided_frame)
    for name in (ee_name, guided_name):
        frame = arm_models.model.frames[resolve_frame(arm_models.model, name, arm_models.source)]
        if frame.parentJoint == 0:
            raise FrameError(
                f"frame '{name}' of {arm_models.source} is not moved by any arm joint (it is "
                "fixed to the arm's base); choose a frame on the arm's last link"
            )
    base = platform_models(platform)
    renamed = _rename_for_mounting(arm_models, _names(base.model), spec.name)
    flange = base.model.getFrameId("arm_flange")
    joints_before = _arm_joint_names(arm_models.model)
    mount = pin.SE3.Identity() if mount is None else mount
    model, collision = pin.appendModel(
        base.model, arm_models.model, base.collision, arm_models.collision, flange, mount
    )
    _, visual = pin.appendModel(
        base.model, arm_models.model, base.visual, arm_models.visual, flange, mount
    )
    n_m = spec.manipulability_joints or len(joints_before)
    return MobileManipulator(
        model=model,
        collision_model=collision,
        visual_model=visual,
        source=arm_models.source,
        arm_name=spec.name,
        right_wheel=platform.right_wheel_joint,
        left_wheel=platform.left_wheel_joint,
        wheel_radius=platform.wheel_radius,
        ee_frame=renamed.get(ee_name, ee_name),
        guided_frame=renamed.get(guided_name, guided_name),
        task=spec.task,
        arm_joints=joints_before,
        manipulability_joints=n_m,
        platform=platform,
        preferred=spec.preferred,
        notes=arm_models.notes,
    )
