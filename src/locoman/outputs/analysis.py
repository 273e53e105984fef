"""Consistency analysis of a differential-drive mobile manipulator (``locoman check-urdf``).

Checks the derived constraints at random configurations, computes the Lie
brackets of the platform's admissible vector fields (section 2.1: the
dimension of the involutive closure tells how many constraints are
holonomic) and recovers the holonomic relation as the annihilator of that
closure, the generic form of eq. (25).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from locoman.model.joints import joint_value_text
from locoman.model.reference import (
    AXLE_CLEARANCE,
    ReferencePoint,
    arm_configuration,
    preferred_configuration,
)
from locoman.model.robot import MobileManipulator
from locoman.model.wheels import AXIS_TOLERANCE, CENTRE_TOLERANCE
from locoman.paper.paper_model import lie_bracket

W_MIN = 1e-6
"""A maximal manipulability below this means the guided point cannot move: no report."""


@dataclass(frozen=True)
class ConsistencyReport:
    """What ``check-urdf`` prints: numbers found in, and derived from, the model."""

    source: str
    wheel_radius: float
    track: float
    constraint_rank: int
    max_constraint_residual: float
    accessibility_dimension: int
    holonomic_coefficient: float
    """c_r in phi = c_r theta_r + c_l theta_l + const, recovered from the Lie brackets
    (c_r = -c_l = c = r / 2b for wheels that roll forward at positive rates, eq. (25))."""
    holonomic_left: float
    arm_joints: tuple[str, ...]
    reference: ReferencePoint
    prismatic: tuple[bool, ...] = ()
    """Per arm joint: True if it translates (its values print in metres)."""
    axle_gap: float = float("inf")
    """Distance of P_r from the wheel axle along the platform's x axis [m]."""
    misalignment: float = 0.0
    centre_offset: float = 0.0
    wheel_sources: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    def problems(self) -> list[str]:
        """Return why the report is meaningless (empty when it is not)."""
        out = []
        if not self.reference.manipulability >= W_MIN:
            out.append(
                f"the maximal manipulability w_max = {self.reference.manipulability:.3g} is below "
                f"{W_MIN:g}: the arm's joints cannot move the end effector in every direction "
                "of the task (its Jacobian is singular at the most manipulable configuration "
                "found); choose another end-effector frame (one off the last joint's axis) or "
                "unlock the arm's joints"
            )
        if self.axle_gap < AXLE_CLEARANCE:
            out.append(
                f"the reference point P_r lies {self.axle_gap:.3g} m from the wheel axle (less "
                f"than {AXLE_CLEARANCE:g} m): the decoupling matrix (34) is singular there; "
                "choose an end effector that reaches ahead of the axle"
            )
        return out

    def _configuration(self) -> str:
        parts = []
        for name, value, linear in zip(
            self.arm_joints, self.reference.arm_configuration, self.prismatic, strict=True
        ):
            parts.append(f"{name} {joint_value_text(value, linear)}")
        return ", ".join(parts)

    def _holonomic(self) -> str:
        c_r, c_l = self.holonomic_coefficient, self.holonomic_left
        if abs(c_r + c_l) <= 1e-6 * abs(c_r):
            relation = f"{c_r:.6g} (theta_r - theta_l)"
        else:
            relation = f"{c_r:.6g} theta_r {c_l:+.6g} theta_l"
        return f"holonomic relation: phi = {relation} + const  (eq. (25): c = r / 2b)"

    def lines(self) -> list[str]:
        """Return the report as text lines (notes first)."""
        ref = self.reference
        return [
            *self.notes,
            f"robot: {self.source}",
            f"wheel radius r: {self.wheel_radius:.6g} m   track 2b: {self.track:.6g} m   "
            f"(from {' and '.join(dict.fromkeys(self.wheel_sources))})",
            f"axle: misalignment {self.misalignment:.3g} rad (tolerance {AXIS_TOLERANCE:g}), "
            f"centre offset {self.centre_offset:.3g} m (tolerance {CENTRE_TOLERANCE:g})",
            f"constraints: rank A = {self.constraint_rank} (two wheels, coaxial: 4 rows, rank 3)",
            f"max |A S| over random configurations: {self.max_constraint_residual:.3e}",
            f"dim of the involutive closure of span(S): {self.accessibility_dimension} "
            f"(platform coordinates: 5) -> {5 - self.accessibility_dimension} holonomic",
            self._holonomic(),
            f"arm joints ({len(self.arm_joints)}): {', '.join(self.arm_joints)}",
            "preferred arm configuration: " + self._configuration(),
            f"maximal manipulability w_max: {ref.manipulability:.6g}",
            f"reference point P_r in the platform frame: ({ref.position_platform[0]:.4f}, "
            f"{ref.position_platform[1]:.4f}) m",
        ]


def platform_vector_fields(robot: MobileManipulator):
    """Return the fields s_r, s_l(x) on x = (x_c, y_c, phi, theta_r, theta_l) from S."""
    cons, coords = robot.constraints, robot.coordinates
    order = np.array([0, 1, 2, *cons.wheel_v])
    s = cons.null_space_basis(None)

    def field(column: int):
        def s_i(x: np.ndarray) -> np.ndarray:
            theta = np.zeros(robot.model.nv, dtype=float)
            theta[order] = x
            return (coords.velocity_map(theta) @ s[:, column])[order]

        return s_i

    return field(0), field(1)


def lie_closure(robot: MobileManipulator, x: np.ndarray) -> np.ndarray:
    """Return [s1, s2, [s1, s2], [s1, [s1, s2]]] at x as a 5 x 4 matrix (eq. (23))."""
    s1, s2 = platform_vector_fields(robot)

    def s3(y: np.ndarray) -> np.ndarray:
        return lie_bracket(s1, s2, y)

    return np.column_stack([s1(x), s2(x), s3(x), lie_bracket(s1, s3, x, eps=1e-4)])


def check_robot(robot: MobileManipulator, samples: int = 50, seed: int = 0) -> ConsistencyReport:
    """Return the consistency report of ``robot`` over ``samples`` random configurations."""
    rng = np.random.default_rng(seed)
    cons = robot.constraints
    residual = 0.0
    for _ in range(samples):
        theta = rng.uniform(-np.pi, np.pi, robot.model.nv)
        q = robot.coordinates.to_configuration(theta)
        full = cons.full_constraint_matrix(q)
        residual = max(residual, float(np.max(np.abs(full @ cons.null_space_basis(q)))))
    x = rng.uniform(-1.0, 1.0, 5)
    closure = lie_closure(robot, x)
    sigma = np.linalg.svd(closure, compute_uv=False)
    dimension = int(np.sum(sigma > 1e-6 * sigma[0]))
    _, _, vt = np.linalg.svd(closure.T)
    normal = vt[-1] / vt[-1][2]
    arm, w = preferred_configuration(robot)
    position = robot.frame_placement(arm_configuration(robot, arm), robot.guided_frame_id)
    reference = ReferencePoint(arm, position.translation[:2].copy(), position.translation[2], w)
    axle = robot.axle
    return ConsistencyReport(
        source=robot.source,
        wheel_radius=robot.wheel_radius,
        track=2.0 * cons.half_track,
        constraint_rank=cons.rank,
        max_constraint_residual=residual,
        accessibility_dimension=dimension,
        holonomic_coefficient=float(-normal[3]),
        holonomic_left=float(-normal[4]),
        arm_joints=robot.arm_joints,
        reference=reference,
        prismatic=tuple(bool(p) for p in robot.prismatic),
        axle_gap=abs(float(reference.position_platform[0] - cons.axle_midpoint[0])),
        misalignment=axle.misalignment,
        centre_offset=axle.offset,
        wheel_sources=axle.sources,
        notes=robot.notes,
    )
