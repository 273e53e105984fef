"""The paper's first application, run physically: the operator pulls the arm's end point."""

from __future__ import annotations

import functools
import json
import math

import pytest
from conftest import cached_robot

from locoman.cli import main
from locoman.control.settings import EstimatorSettings
from locoman.errors import ParameterError
from locoman.model.reference import reference_point
from locoman.outputs.report import metrics
from locoman.sim.faults import PlatformFaults
from locoman.sim.plants.mujoco_model import ContactSettings
from locoman.sim.scenario import FaultSettings, PlantSettings, Scenario, run


@functools.cache
def _metrics(plant: PlantSettings, trajectory: str = "line", speed: float = 0.1,
             duration: float = 5.0, torque_limit: float | None = None) -> dict:  # fmt: skip
    """Return the metrics of a short planar2 run (encoder odometry, as on hardware)."""
    robot = cached_robot("planar2")
    scenario = Scenario(
        trajectory=trajectory, speed=speed, duration=duration, plant=plant,
        estimator=EstimatorSettings(odometry="encoders"),
        faults=FaultSettings(platform=PlatformFaults(wheel_torque_limit=torque_limit)),
    )  # fmt: skip
    return metrics(run(scenario, robot=robot, reference=reference_point(robot)))


PULL = PlantSettings(kind="mujoco", operator="pull")


def test_the_platform_law_makes_dragging_easy():
    """Measured over 5 s of the line: 0.57 N rms (the platform follows) against 6.9 N rms
    and w/w_max down to 0.002 with the platform held (the arm stretches out)."""
    law = _metrics(PULL)
    held = _metrics(PlantSettings(kind="mujoco", operator="pull", platform_held=True))
    assert law["operator_force_rms_n"] < 0.2 * held["operator_force_rms_n"]
    assert law["operator_force_max_n"] < 0.1 * held["operator_force_max_n"]
    assert law["min_manipulability_ratio"] > 0.99 > 0.1 > held["min_manipulability_ratio"]
    assert held["max_tracking_error_m"] > 0.4  # the platform stays: P_r is left behind


def test_full_and_mujoco_plants_agree_when_the_wheels_roll():
    """Same pull, same controller: at mu = 1 the two plants differ only by the contact.
    Measured: max |P_r - hand| 10.25 mm (full) and 10.65 mm (MuJoCo); the MuJoCo operator
    also holds the end point up against the platform's static pitch (1.1 mm x 500 N/m)."""
    full = _metrics(PlantSettings(kind="full", operator="pull"))
    mujoco = _metrics(PULL)
    assert abs(full["max_tracking_error_m"] - mujoco["max_tracking_error_m"]) < 1e-3
    assert abs(full["min_manipulability_ratio"] - mujoco["min_manipulability_ratio"]) < 1e-3
    assert mujoco["operator_force_rms_n"] < full["operator_force_rms_n"] + 500.0 * 1.5e-3
    assert full["wheel_slip_longitudinal_max_mps"] == 0.0  # the full plant rolls exactly
    assert full["odometry_error_final_m"] < 1e-6  # dead reckoning of its sampled encoders


def test_low_friction_makes_the_wheels_slip_and_the_odometry_drift():
    """The curve at 0.3 m/s with 10 N m motors: at mu = 1 slip stays at the soft contact's
    creep (measured 0.17 mm/s: the gripping wheels' motors in torque mode,
    sim/plants/mujoco_motors.py) and odometry within 0.072 mm, bounds 50 % above; at
    mu = 0.05 the traction the law asks exceeds mu m g, the wheels spin (measured 1.9 m/s:
    the rim is capped at the no-load 1.52 m/s) and dead reckoning is lost (measured 0.39 m)."""
    grip, ice = (
        _metrics(PlantSettings(kind="mujoco", operator="pull", contact=ContactSettings(friction)),
                 "curve", 0.3, 3.0, 10.0)
        for friction in (1.0, 0.05)
    )  # fmt: skip
    slip = max(grip["wheel_slip_longitudinal_max_mps"], grip["wheel_slip_lateral_max_mps"])
    assert slip <= 1.5 * 0.17e-3
    assert grip["odometry_error_final_m"] <= 1.5 * 0.072e-3
    assert ice["wheel_slip_longitudinal_max_mps"] > 0.5 * 1.9
    assert ice["odometry_error_final_m"] > 0.5 * 0.39
    assert ice["max_tracking_error_m"] > 10.0 * grip["max_tracking_error_m"]


@pytest.mark.parametrize(
    "plant, needle",
    [
        (PlantSettings(kind="reduced", operator="pull"), "kinematic"),
        (PlantSettings(kind="mujoco"), "nothing would hold it"),
        (
            PlantSettings(kind="full", operator="pull", platform_held=True),
            "platform_held .* not supported by the full plant; the plants that take it: mujoco",
        ),
    ],
)
def test_operator_modes_a_plant_cannot_carry_out_are_refused(plant, needle):
    with pytest.raises(ParameterError, match=needle):
        run(Scenario(plant=plant, duration=0.1))


def _cli(capsys, tmp_path, *argv):
    out = tmp_path / "out"
    code = main(["simulate", "--plant", "mujoco", "--operator", "pull", *argv, "--out", str(out)])
    err = capsys.readouterr().err
    return code, err, out


@pytest.mark.parametrize(
    "argv, needle",
    [
        (("--friction", "0"), "friction must be a positive finite number, got 0.0"),
        (("--friction", "-0.5"), "friction must be a positive finite number, got -0.5"),
        (("--friction", "nan"), "--friction must be a finite number, got nan"),
        (("--operator-stiffness", "0"), "stiffness must be a positive finite number"),
        (("--physics-step", "0.0015"), "0.0015 s must divide the control period 0.01 s"),
    ],
)
def test_bad_physics_parameters_fail_in_one_line_before_any_work(capsys, tmp_path, argv, needle):
    code, err, out = _cli(capsys, tmp_path, *argv)
    assert code == 2 and err.count("\n") == 1 and err.startswith("locoman: error: ")
    assert needle in err and not out.exists()


@pytest.mark.parametrize("friction", ["0.05", "0.001"])
def test_low_friction_slips_and_is_flagged_with_finite_metrics(capsys, tmp_path, friction):
    """Without a torque limit the paper law's start drove MuJoCo to NaN at mu = 0.05
    (t = 0.13 s); with the motors' torque-speed line the wheels slip and the run is
    flagged, its metrics finite."""
    code, err, out = _cli(
        capsys, tmp_path, "--friction", friction, "--duration", "1", "--trajectory", "curve"
    )
    assert code == 3, err
    assert "the wheels slipped" in err and "unstable" not in err
    values = json.loads((out / "metrics.json").read_text())
    assert values["wheel_motor_saturation_time_s"] > 0.0
    finite = [v for v in values.values() if isinstance(v, float)]
    assert all(math.isfinite(v) for v in finite)


def test_an_instability_is_its_own_exit_status_naming_the_settings(capsys, tmp_path, monkeypatch):
    """A run MuJoCo cannot integrate (here: a state kicked to 1e20 m/s at 0.05 s, which MuJoCo
    detects and warns of) is reported as what it is, exit 4, one line naming the time and
    the settings, nothing written: never as a flagged outcome."""
    from locoman.sim.plants.mujoco_plant import MujocoPlant

    step = MujocoPlant.step

    def kicked(self, torques, dt):
        if self.time >= 0.05:
            self.data.qvel[:] = 1e20
        step(self, torques, dt)

    monkeypatch.setattr(MujocoPlant, "step", kicked)
    code, err, out = _cli(capsys, tmp_path, "--friction", "0.3", "--duration", "0.5")
    assert code == 4 and err.count("\n") == 1, err
    assert "the simulation went unstable at t = 0.0" in err and "under friction mu = 0.3" in err
    assert not out.exists()
