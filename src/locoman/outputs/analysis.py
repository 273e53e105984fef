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

from locoman.model.reference import ReferencePoint, reference_point
from locoman.model.robot import MobileManipulator
from locoman.paper.paper_model import lie_bracket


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
    """c in phi = c (theta_r - theta_l) + const, recovered from the Lie brackets."""
    arm_joints: tuple[str, ...]
    reference: ReferencePoint

    def lines(self) -> list[str]:
        """Return the report as text lines."""
        ref = self.reference
        return [
            f"robot: {self.source}",
            f"wheel radius r: {self.wheel_radius:.6g} m   track 2b: {self.track:.6g} m",
            f"constraints: rank A = {self.constraint_rank} (two wheels, coaxial: 4 rows, rank 3)",
            f"max |A S| over random configurations: {self.max_constraint_residual:.3e}",
            f"dim of the involutive closure of span(S): {self.accessibility_dimension} "
            f"(platform coordinates: 5) -> {5 - self.accessibility_dimension} holonomic",
            f"holonomic relation: phi = {self.holonomic_coefficient:.6g} (theta_r - theta_l)"
            " + const  (eq. (25): c = r / 2b)",
            f"arm joints ({len(self.arm_joints)}): {', '.join(self.arm_joints)}",
            "preferred arm configuration [deg]: "
            + ", ".join(f"{a:.1f}" for a in np.degrees(ref.arm_configuration)),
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
    return ConsistencyReport(
        source=robot.source,
        wheel_radius=robot.wheel_radius,
        track=2.0 * cons.half_track,
        constraint_rank=cons.rank,
        max_constraint_residual=residual,
        accessibility_dimension=dimension,
        holonomic_coefficient=float(-normal[3]),
        arm_joints=robot.arm_joints,
        reference=reference_point(robot),
    )
