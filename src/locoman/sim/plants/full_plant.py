r"""The full constrained dynamics of platform + arm (the whole-body QP's plant).

.. math::
    \dot\theta = G(\theta)\,S\nu, \qquad
    \dot\nu = (S^T M S)^{-1}(\tau - S^T h) \qquad \text{(eqs. (5), (6), } \dot S = 0)

integrated by fixed-step RK4 with the torques held, so the nonholonomic constraints hold
by construction.  The torques pass through the motors' torque–speed line
(:mod:`locoman.sim.plants.motors`) at every RK4 stage, at that stage's rates: two
``minimum``/``maximum`` of arrays, arithmetic a compiled integrator can inline.  Where a
motor runs on the sloping part of its line, the line is a viscous drag
:math:`(\tau_s/\omega_0)\,\omega` whose time constant on a light joint (Stretch's wrist:
0.0046 kg m^2 against 100 N m s/rad, 46 µs) is far below the RK4 step, where explicit
stages diverge; that drag is taken implicitly, at the step's end, as MuJoCo's
``implicitfast`` takes the same line: :math:`(S^T M S + h B)\,\dot\nu = \tau_{line}(\nu)
- S^T h_{bias}`, B the slopes of the motors on their line, h the RK4 step.  The
plant works on a copy of the robot's model (``mass_scale`` scales the platform body in
that copy only).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from locoman.errors import ParameterError
from locoman.model.jit import compiled_enabled
from locoman.model.robot import MobileManipulator
from locoman.sim.operator_spring import OperatorSpring
from locoman.sim.plants.motors import MotorRatings, motor_ratings
from locoman.sim.plants.pinocchio_pull import PinocchioPull
from locoman.sim.plants.plant import OperatorAction, PlantState, SensorReading


class WholeBodyDynamics:
    """Constrained dynamics of platform + arm in the coordinates (theta, nu).

    :param robot: the mobile manipulator (its full model, arm included).
    :param mass_scale: factor on the platform body's mass and inertia in this model.
    """

    def __init__(self, robot: MobileManipulator, mass_scale: float = 1.0) -> None:
        if not (np.isfinite(mass_scale) and mass_scale > 0.0):
            raise ParameterError(f"mass_scale must be a finite number > 0, got {mass_scale!r}")
        self.model = robot.model.copy()
        if mass_scale != 1.0:
            body = self.model.inertias[1]
            self.model.inertias[1] = pin.Inertia(
                body.mass * mass_scale, body.lever.copy(), body.inertia * mass_scale
            )
        self.data = self.model.createData()
        self.coordinates = robot.coordinates
        self.S = robot.constraints.null_space_basis(None)
        self.St = np.ascontiguousarray(self.S.T)
        self._compiled = _CompiledRk4(self) if compiled_enabled() else None

    def acceleration(self, theta: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
        r"""Return :math:`\dot\nu = (S^T M S)^{-1}(\tau - S^T h)` (eq. (6)), compiled unless
        ``LOCOMAN_COMPILED=0``."""
        if self._compiled is not None:
            return self._compiled.acceleration(theta, nu, tau)
        q = self.coordinates.to_configuration(theta)
        return self._acceleration(q, self.S @ nu, tau)

    def _acceleration(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, drag: np.ndarray | None = None
    ) -> np.ndarray:
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        bias = pin.nonLinearEffects(self.model, self.data, q, v)
        reduced = self.St @ mass @ self.S
        if drag is not None:
            reduced = reduced + np.diag(drag)
        return np.linalg.solve(reduced, tau - self.St @ bias)

    def derivative(
        self, theta: np.ndarray, nu: np.ndarray, tau: np.ndarray, drag: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return (d theta/dt, d nu/dt) with the torques ``tau`` [N m]; ``drag`` [kg m^2]
        (the step times the slopes of the motors on their line) adds to the reduced mass."""
        q = self.coordinates.to_configuration(theta)
        v = self.S @ nu
        rates = self.coordinates.rates_from_velocity(theta, v)
        return rates, self._acceleration(q, v, tau, drag)

    def integrate(
        self,
        theta: np.ndarray,
        nu: np.ndarray,
        tau: np.ndarray,
        dt: float,
        steps: int,
        external=None,
        motors: MotorRatings | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return (theta, nu) after ``steps`` classical RK4 steps of ``dt`` with ``tau`` held.

        ``external(s, theta, nu)``, if given, adds a state-dependent generalized force at
        ``s`` [s] from the start (the operator's pull, joint damping); ``motors`` clip
        ``tau`` to their torque–speed line at each stage's rates ``nu``.  The arithmetic is
        compiled (:mod:`locoman.sim.plants.plant_kernels`); :meth:`integrate_python` is its
        oracle.
        """
        if self._compiled is not None:
            return self._compiled.integrate(theta, nu, tau, dt, steps, external, motors)
        return self.integrate_python(theta, nu, tau, dt, steps, external, motors)

    def integrate_python(
        self,
        theta: np.ndarray,
        nu: np.ndarray,
        tau: np.ndarray,
        dt: float,
        steps: int,
        external=None,
        motors: MotorRatings | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return what :meth:`integrate` returns, computed by numpy and Python floats."""

        def f(s, theta, nu):
            total, drag = tau, None
            if motors is not None:
                low, high = motors.limits(nu)
                total = np.minimum(np.maximum(tau, low), high)
                drag = dt * motors.line_slope(tau, nu)  # the line taken at the step's end
            if external is not None:
                total = total + external(s, theta, nu)
            return self.derivative(theta, nu, total, drag)

        half, sixth = 0.5 * dt, dt / 6.0
        for k in range(steps):
            s = k * dt
            k1t, k1n = f(s, theta, nu)
            k2t, k2n = f(s + half, theta + half * k1t, nu + half * k1n)
            k3t, k3n = f(s + half, theta + half * k2t, nu + half * k2n)
            k4t, k4n = f(s + dt, theta + dt * k3t, nu + dt * k3n)
            theta = theta + sixth * (k1t + 2.0 * (k2t + k3t) + k4t)
            nu = nu + sixth * (k1n + 2.0 * (k2n + k3n) + k4n)
        return theta, nu


class _CompiledRk4:
    """RK4 on a work buffer: two kernel calls around Pinocchio's CRBA and RNEA per stage."""

    def __init__(self, dynamics: WholeBodyDynamics) -> None:
        from . import plant_kernels

        coordinates, model = dynamics.coordinates, dynamics.model
        nv, nx, nq = model.nv, dynamics.S.shape[1], model.nq
        copy = list(coordinates._copy_pairs)
        trig = list(coordinates._trig_pairs)
        ints = [nv, nx, nq, len(copy), len(trig), len(coordinates._planar_list)]
        ints += [i for pair in copy + trig for i in pair] + list(coordinates._planar_list)
        self.ip = np.array(ints, dtype=np.int64)
        self.fp = np.ascontiguousarray(dynamics.S, dtype=float).reshape(-1).copy()
        self.w = np.zeros(plant_kernels.work_size(nv, nx, nq))
        views = plant_kernels.work_views(self.w, nv, nx, nq)
        self.theta0, self.nu0, self.theta, self.nu, self.q, self.v = views[:6]
        self.tau, self.external, self.stall, self.no_load, self.flags = views[6:]
        self.model, self.data = model, dynamics.data
        self.kernels = plant_kernels
        start = 5 * nv + nx
        self.nu_dot = self.w[start : start + nx]
        """The first stage's d nu/dt (k_nu of stage 1)."""

    def acceleration(self, theta, nu, tau) -> np.ndarray:
        """Return d nu/dt at (theta, nu) under ``tau``, without motors or external forces."""
        model, data, w, fp, ip = self.model, self.data, self.w, self.fp, self.ip
        self.theta0[:], self.nu0[:], self.tau[:] = theta, nu, tau
        self.flags[:] = 0.0
        self.external[:] = 0.0
        self.kernels.stage_in(w, fp, ip, 0)
        q, v = self.q, self.v
        self.kernels.stage_out(
            w, fp, ip, pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, v), 0
        )
        return self.nu_dot.copy()

    def integrate(self, theta, nu, tau, dt: float, steps: int, external, motors):
        """Return (theta, nu) after ``steps`` RK4 steps (as WholeBodyDynamics.integrate)."""
        model, data, w, fp, ip = self.model, self.data, self.w, self.fp, self.ip
        stage_in, stage_out = self.kernels.stage_in, self.kernels.stage_out
        crba, bias = pin.crba, pin.nonLinearEffects
        q, v = self.q, self.v
        self.theta0[:], self.nu0[:], self.tau[:] = theta, nu, tau
        self.flags[0], self.flags[1] = dt, motors is not None
        if motors is not None:
            self.stall[:], self.no_load[:] = motors.stall_torque, motors.no_load_speed
        self.external[:] = 0.0
        for k in range(steps):
            for stage, offset in enumerate((0.0, 0.5 * dt, 0.5 * dt, dt)):
                stage_in(w, fp, ip, stage)
                if external is not None:
                    s = k * dt + offset
                    self.external[:] = external(s, self.theta.copy(), self.nu.copy())
                stage_out(w, fp, ip, crba(model, data, q), bias(model, data, q, v), stage)
        return self.theta0.copy(), self.nu0.copy()


class FullPlant:
    """Platform + arm under their full constrained dynamics; every joint is torque-driven.

    :param robot: the mobile manipulator.
    :param substeps: RK4 steps per :meth:`step`.
    :param mass_scale: factor on the platform body's mass and inertia in the plant's model.
    :param spring: the pulling operator's hold on the guided point (None: the operator
        does not touch the robot).
    :param arm_damping: viscous damping of each arm joint [N m s/rad].
    :param ratings: the wheel and arm motors (default: :func:`motor_ratings` of ``robot``).
    """

    def __init__(
        self,
        robot: MobileManipulator,
        substeps: int = 2,
        mass_scale: float = 1.0,
        spring: OperatorSpring | None = None,
        arm_damping: float = 0.0,
        ratings: MotorRatings | None = None,
    ):
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ParameterError(f"substeps must be an integer >= 1, got {substeps!r}")
        self.robot = robot
        self.dynamics = WholeBodyDynamics(robot, mass_scale)
        self.substeps = substeps
        pulled = spring is not None or arm_damping != 0.0
        self.pull = (
            PinocchioPull(robot, self.dynamics.model, spring, arm_damping) if pulled else None
        )
        self._wheels = robot.constraints.wheel_v
        self.ratings = ratings or motor_ratings(robot)
        self.reset(robot.neutral_coordinates())

    def reset(self, theta: np.ndarray) -> None:
        """Put the robot at rest at the coordinates ``theta``."""
        self.time = 0.0
        self.theta = np.array(theta, dtype=float)
        self.nu = np.zeros(self.dynamics.S.shape[1])
        self._period_targets = None
        self.saturated = np.zeros(len(self.nu), dtype=bool)

    def apply_operator(self, action: OperatorAction) -> None:
        """A pulling operator drags the guided point; a kinematic one does not touch it."""
        if self.pull is not None:
            self._period_targets = action.targets()

    def step(self, torques: np.ndarray, dt: float) -> None:
        """Integrate over ``dt`` [s] with ``torques`` held (RK4)."""
        if self.pull is not None and self._period_targets is not None:
            self.pull.start(self._period_targets, dt)
        self.saturated = self.ratings.saturate(torques, self.nu)[1]
        self.theta, self.nu = self.dynamics.integrate(
            self.theta, self.nu, torques, dt / self.substeps, self.substeps, self.pull,
            self.ratings,
        )  # fmt: skip
        self.time += dt

    def acceleration(self, theta: np.ndarray, nu: np.ndarray, torques: np.ndarray) -> np.ndarray:
        """Return d nu/dt at the state (theta, nu) under ``torques``."""
        return self.dynamics.acceleration(theta, nu, torques)

    def accelerations(self, theta: np.ndarray, nu: np.ndarray, torques: np.ndarray) -> np.ndarray:
        """Return d nu/dt for rows of states and torques (as :meth:`acceleration`)."""
        rows = zip(theta, nu, torques, strict=True)
        return np.array([self.acceleration(*row) for row in rows]).reshape(len(theta), -1)

    def read_sensors(self) -> SensorReading:
        """Return the encoders, the arm's joints and the ideal pose sensor."""
        arm_v = self.robot.arm_v
        return SensorReading(
            time=self.time,
            wheel_angles=self.theta[self._wheels].copy(),
            wheel_rates=self.nu[:2].copy(),
            arm_positions=self.theta[arm_v].copy(),
            arm_rates=self.nu[2:].copy(),
            pose=self.theta[:3].copy(),
        )

    def true_state(self) -> PlantState:
        """Return the robot's coordinates and rates now."""
        saturated = np.array([self.saturated[:2].any(), self.saturated[2:].any()])
        extras = {"motor_saturation": saturated}
        if self.pull is not None:
            extras["operator_force"] = self.pull.force.copy()
        return PlantState(self.theta.copy(), self.nu.copy(), extras=extras)
