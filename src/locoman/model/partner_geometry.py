r"""Another robot's collision geometry as a moving obstacle: placed where that robot is now.

Two robots that share a world (the carrying application's master and slave) each see the
other as an obstacle that moves.  A :class:`PartnerGeometry` holds the other robot's
Pinocchio model, a data of its own and its collision geometries; :meth:`PartnerGeometry.update`
places them for that robot's configuration :math:`q` and velocity :math:`v` (its current
pose and joints, as it reports them), and :meth:`PartnerGeometry.point_velocity` gives the
velocity of the body point at a world point :math:`p` of one of them,

.. math:: \dot p = v_j + \omega_j \times (p - o_j)

with :math:`v_j, \omega_j` the linear and angular velocity of the geometry's joint at its
origin :math:`o_j` (world-aligned).  Its acceleration is not known to the watcher: the
collision limit treats the partner's points as moving at constant velocity over a step,
as it does a sliding obstacle.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

_LWA = pin.LOCAL_WORLD_ALIGNED


class PartnerGeometry:
    """The collision geometry of another robot, placed at its configuration.

    :param robot: the other robot (its ``model`` and ``collision_model``); its model is only
        read, the placements are computed in a data of this object's own.
    :param name: prefix of the geometries' names in a watcher's collision model.
    """

    def __init__(self, robot, name: str = "partner") -> None:
        self.name = name
        self.model = robot.model
        self.coordinates = robot.coordinates
        self.geometry = robot.collision_model
        self.data = robot.model.createData()
        self.geometry_data = pin.GeometryData(self.geometry)
        self.objects = list(self.geometry.geometryObjects)
        self.q = pin.neutral(self.model)
        self.v = np.zeros(self.model.nv)
        self.update(self.q, self.v)

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Place the geometries for the other robot's configuration ``q`` and velocity ``v``
        (Pinocchio's conventions for its model)."""
        self.q, self.v = q, v
        pin.forwardKinematics(self.model, self.data, q, v)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data)

    def update_coordinates(self, theta: np.ndarray, velocity: np.ndarray) -> None:
        """Place the geometries for the other robot's coordinates ``theta`` (x, y, phi, wheel
        angles, arm joints) and Pinocchio velocity ``velocity``."""
        self.update(self.coordinates.to_configuration(theta), velocity)

    def placement(self, index: int) -> pin.SE3:
        """Return the world placement of the other robot's geometry ``index``."""
        return self.geometry_data.oMg[index]

    def point_velocity(self, index: int, point: np.ndarray) -> np.ndarray:
        """Return the velocity [m/s] of the body point of geometry ``index`` at the world
        ``point`` [m]."""
        joint = self.objects[index].parentJoint
        twist = pin.getVelocity(self.model, self.data, joint, _LWA)
        r = np.asarray(point) - self.data.oMi[joint].translation
        return twist.linear + np.cross(twist.angular, r)
