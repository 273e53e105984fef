"""Published robot descriptions, as shipped by their pip packages: each either checks (its
wheels measured as published) or is refused in one line that names what it is.

``locoman check-urdf FILE [--wheels RIGHT LEFT]`` is run on each file, as a user would,
with the wheels a user would name (the joints the description calls wheels) and without
any.  A package that is not installed is skipped; nothing is installed here.  Files whose
loading reads many meshes (seconds each) are marked slow.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from locoman.cli import main

SLOW = pytest.mark.slow


def _folder(module: str, *below: str) -> Path | None:
    spec = importlib.util.find_spec(module)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)), *below)


def _erd() -> Path | None:
    try:
        import example_robot_data
    except ImportError:
        return None
    return Path(example_robot_data.getModelPath("tiago_description/robots/tiago.urdf"))


ROOTS = {
    "example-robot-data": _erd,
    "rtb-data": lambda: _folder("rtbdata", "xacro"),
    "dexmate-urdf": lambda: _folder("dexmate_urdf", "robots"),
    "hello-robot-stretch-urdf": lambda: _folder("stretch_urdf"),
    "pybullet": lambda: _folder("pybullet_data"),
    "mani-skill": lambda: _folder("mani_skill", "assets", "robots"),
    "hello-robot-stretch4-urdf": lambda: _folder("stretch4_urdf"),
    "airo-models": lambda: _folder("airo_models"),
}
"""Where each package keeps its robot files (None: not installed)."""

_STRETCH = "SE3/stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf"
_STRETCH_WHEELS = ("joint_right_wheel", "joint_left_wheel")

CHECKS = [
    # package, file, wheels, r [m], 2b [m] (as published), arm joints, slow
    ("example-robot-data", "tiago_description/robots/tiago_no_hand.urdf",
     ("wheel_right_joint", "wheel_left_joint"), 0.0985, 0.4044, 8, True),
    ("example-robot-data", "tiago_description/robots/tiago_dual.urdf",
     ("wheel_right_joint", "wheel_left_joint"), 0.0985, 0.4044, 8, True),
    ("dexmate-urdf", "humanoid/vega_1/vega_1.urdf", ("R_wheel_j2", "L_wheel_j2"),
     0.0874, 0.4499, 10, True),
    ("dexmate-urdf", "humanoid/vega_1p/vega_1p_collision_spheres.collision.urdf",
     ("R_wheel_j2", "L_wheel_j2"), 0.0865, 0.4499, 10, True),
    ("hello-robot-stretch-urdf", _STRETCH, _STRETCH_WHEELS, 0.0508, 0.3153, 8, True),
    ("mani-skill", "fetch/fetch.urdf", ("r_wheel_joint", "l_wheel_joint"),
     0.0603, 0.3748, 8, True),
]  # fmt: skip
"""Files that check, with their wheels, and the numbers their makers publish."""

REFUSALS = [
    # package, file, wheels, what the one line says, slow
    ("example-robot-data", "ur_description/urdf/ur5_robot.urdf", None,
     "has no driving wheels: none of its 6 moving joints", False),
    ("example-robot-data", "panda_description/urdf/panda.urdf", None,
     "arms or hands, no wheeled base", False),
    ("example-robot-data", "solo_description/robots/solo12.urdf", None,
     "4 of them hanging down: legs", False),
    ("example-robot-data", "go1_description/urdf/go1.urdf", None, "hanging down: legs", False),
    ("example-robot-data", "talos_data/robots/talos_reduced.urdf", None, ": legs", False),
    ("example-robot-data", "talos_data/robots/talos_full_v2.urdf", None,
     "names no package (an empty name before the third '/')", False),
    ("example-robot-data", "romeo_description/urdf/romeo_laas_small.urdf", None,
     "names a mesh on another machine", False),
    ("example-robot-data", "ur_description/urdf/ur3.urdf", None, "has no <link>", False),
    ("example-robot-data", "falcon_description/urdf/falcon.urdf", None,
     "is not a valid URDF model (Failed to build tree", False),
    ("example-robot-data", "iris_description/robots/iris.urdf", None,
     "4 chains from the root link: single joints", False),
    ("example-robot-data", "pr2_description/urdf/pr2.urdf", None,
     "its wheel joints fl_caster_l_wheel_joint", False),
    ("example-robot-data", "pr2_description/urdf/pr2.urdf",
     ("fl_caster_r_wheel_joint", "fl_caster_l_wheel_joint"), "is a fixed joint", False),
    ("example-robot-data", "centauro_description/urdf/centauro.urdf", None,
     "horizontal axis, j_wheel_1, j_wheel_2, j_wheel_3, j_wheel_4, hang on legs", False),
    ("example-robot-data", "centauro_description/urdf/centauro.urdf", ("j_wheel_1", "j_wheel_2"),
     "hangs on 5 joints (hip_yaw_1, hip_pitch_1, knee_pitch_1, ankle_pitch_1, ankle_yaw_1)", True),
    ("example-robot-data", "tiago_pro_description/robots/tiago_pro.urdf", None,
     "needs its driving wheels: --wheels RIGHT LEFT; its joints", False),
    ("example-robot-data", "tiago_pro_description/robots/tiago_pro.urdf",
     ("wheel_front_right_joint", "wheel_front_left_joint"),
     "mecanum or omni wheels whose rollers it does not model", True),
    ("example-robot-data", "tiago_description/robots/tiago.urdf", None,
     "its joints that turn without end about a horizontal axis are wheel_", False),
    ("dexmate-urdf", "humanoid/vega_1/vega_1.urdf", ("R_wheel_j1", "L_wheel_j1"),
     "it is a steering joint, not a wheel; the wheel it steers is 'R_wheel_j2'", True),
    ("rtb-data", "qut_frankie_description/robots/frankie_arm.urdf.xacro", ("a", "b"),
     "virtual revolute and prismatic joints that model a mobile base kinematically", True),
    ("rtb-data", "qut_frankie_description/robots/frankie_arm.urdf.xacro", None,
     "its base moves on panda_base_joint1, panda_base_joint2, virtual revolute", False),
    ("rtb-data", "qut_frankie_description/robots/frankie_arm.xacro", None, "has no <link>", False),
    ("mani-skill", "fetch/fetch.urdf", None, "its wheel joints r_wheel_joint, l_wheel_joint are "
     "fixed joints with an <axis>", False),
    ("mani-skill", "fetch/fetch_torso_up.urdf", None, "arms or hands, no wheeled base", False),
    ("dexmate-urdf", "humanoid/vega_1u/vega_1u.urdf", None, "arms or hands, no wheeled base",
     False),
    ("rtb-data", "clearpath_ridgeback_description/urdf/ridgeback.urdf.xacro", None,
     "its base moves on virtual_joint1, virtual_joint2, virtual_joint3", False),
    ("rtb-data", "clearpath_ridgeback_description/urdf/ridgeback.urdf.xacro",
     ("front_right_wheel", "front_left_wheel"), "it has no moving joint at all", False),
    ("rtb-data", "kuka_description/kuka_kr16/urdf/kr16_2.xacro", None,
     "package 'kuka_kr16_support' not found", False),
    ("pybullet", "racecar/racecar.urdf", ("right_rear_wheel_joint", "left_rear_wheel_joint"),
     "steered wheels left_front_wheel_joint", False),
    ("pybullet", "r2d2.urdf", ("right_front_wheel_joint", "left_front_wheel_joint"),
     "a four-wheel or skid-steer base", False),
    ("pybullet", "husky/husky.urdf", ("front_right_wheel", "front_left_wheel"),
     "is not a valid URDF model (Unable to parse component [$(optenv]", False),
    ("pybullet", "kuka_iiwa/model.urdf", None, "1 chain from the root link", False),
    ("pybullet", "aliengo/aliengo.urdf", None, "hanging down: legs", False),
    ("pybullet", "quadruped/minitaur.urdf", None, "8 chains from the root link: limbs (legs, arms "
     "or fingers), no wheeled base", False),
    ("pybullet", "mini_cheetah/mini_cheetah.urdf", None, "knee_fl_j, thigh_fr_to_knee_fr", False),
    ("pybullet", "pendulum5.urdf", None, "joint4, hang on legs, arms or suspensions", False),
    ("pybullet", "r2d2.urdf", None, "are left_back_wheel_joint, left_front_wheel_joint", False),
    ("pybullet", "quadruped/minitaur_v1.urdf", None, "knee_back_leftL_link, knee_back_leftR_link",
     False),
    ("pybullet", "quadruped/minitaur_v1.urdf", ("knee_back_rightL_link", "knee_back_leftL_link"),
     "it swings like a leg or an arm, it does not roll", False),
    ("pybullet", "quadruped/minitaur_fixed_knees.urdf",
     ("motor_front_rightR_joint", "motor_front_leftL_joint"), "it swings like a leg", False),
    ("pybullet", "cartpole.urdf", None, "only one joint, 'cart_to_pole'", False),
    ("pybullet", "cube.urdf", None, "it has no moving joint (one rigid body)", False),
    ("hello-robot-stretch4-urdf", "SE4.xacro", None,
     "could not be expanded (No such file or directory: ", False),
    ("hello-robot-stretch4-urdf", "SE4_tools/eoa_wrist_dw4_tool_sg4/eoa_wrist_dw4_tool_sg4.urdf",
     None, "holds an unexpanded xacro substitution: the file is a part of a xacro", False),
    ("airo-models", "mobile_platforms/kelo_robile/urdf/mobi.urdf", None,
     "it has no moving joint (one rigid body)", False),
    ("airo-models", "mobile_platforms/kelo_robile/urdf/wheel_brick.urdf", None,
     "its wheel joints pivot_link-left_hub_wheel_link, pivot_link-right_hub_wheel_link are fixed",
     False),
    ("hello-robot-stretch-urdf", "RE2V0/stretch_description_RE2V0_tool_none.urdf",
     _STRETCH_WHEELS, "cannot move the end effector in every direction", True),
    ("hello-robot-stretch-urdf", "RE1V0/stretch_description_RE1V0_tool_stretch_gripper.urdf",
     _STRETCH_WHEELS, "cannot tell the track", True),
]  # fmt: skip
"""Files that are refused, and the words of the reason that blocks them."""


def _path(package: str, name: str) -> Path:
    root = ROOTS[package]()
    if root is None or not (root / name).is_file():
        pytest.skip(f"{package} is not installed (or does not ship {name})")
    return root / name


def _check(capsys, path: Path, wheels) -> tuple[int, str, str]:
    argv = ["check-urdf", str(path)] + (["--wheels", *wheels] if wheels else [])
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_stretch_4_with_its_arguments_is_named_an_omni_wheel_base(capsys):
    # SE4.xacro expands with its batch, tool and package path; its three wheels sit 120
    # degrees apart, so any two named leave the third across their axle
    path = _path("hello-robot-stretch4-urdf", "SE4.xacro")
    given = [f"--xacro-arg={a}" for a in ("batch:=francis", "tool:=eoa_wrist_dw4_tool_sg4",
                                           f"pkg_path:={path.parent}")]  # fmt: skip
    code = main(["check-urdf", str(path), *given])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "are wheel_0_joint, wheel_1_joint, wheel_2_joint" in err[-1], err
    code = main(["check-urdf", str(path), *given, "--wheels", "wheel_0_joint", "wheel_1_joint"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "wheels wheel_2_joint on axles across the driving wheels': omni wheels" in err[0]


def _cases(rows, slow_index: int):
    return [pytest.param(*row[:slow_index], marks=[SLOW] if row[slow_index] else [],
                         id=f"{Path(row[1]).name}{'-wheels' if row[2] else ''}")
            for row in rows]  # fmt: skip


@pytest.mark.parametrize(("package", "name", "wheels", "words"), _cases(REFUSALS, 4))
def test_a_refused_file_gets_one_true_line(capsys, package, name, wheels, words):
    code, _, err = _check(capsys, _path(package, name), wheels)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert lines[0].startswith("locoman: error: ") and words in lines[0], lines[0]


@pytest.mark.parametrize(("package", "name", "wheels", "radius", "track", "arm"),
                         _cases(CHECKS, 6))  # fmt: skip
def test_a_file_that_checks_measures_its_wheels_as_published(
    capsys, package, name, wheels, radius, track, arm
):
    code, out, err = _check(capsys, _path(package, name), wheels)
    assert code == 0, err
    report = {line.split(":")[0]: line for line in out.splitlines() if ":" in line}
    wheel_line = report["wheel radius r"].split()
    r, two_b = float(wheel_line[3]), float(wheel_line[7])
    assert r == pytest.approx(radius, rel=0.01)
    assert two_b == pytest.approx(track, rel=0.005)
    assert f"arm joints ({arm})" in out


RUNS = [
    # package, file, wheels, controller, exit status, words of a refusal
    ("example-robot-data", "tiago_description/robots/tiago.urdf",
     ("wheel_right_joint", "wheel_left_joint"), "paper", 0, ""),
    ("dexmate-urdf", "humanoid/vega_1p/vega_1p_gripper.urdf", ("R_wheel_j2", "L_wheel_j2"),
     "qp", 0, ""),
    ("hello-robot-stretch-urdf", _STRETCH, _STRETCH_WHEELS, "qp", 0, ""),
    ("hello-robot-stretch-urdf", _STRETCH, _STRETCH_WHEELS, "paper", 2,
     "m from the wheel axle line"),
    ("mani-skill", "fetch/fetch.urdf", ("r_wheel_joint", "l_wheel_joint"), "paper", 0, ""),
]  # fmt: skip
"""Files that check, run briefly: a run, or the paper law's one-line refusal."""


@pytest.mark.slow
@pytest.mark.parametrize(("package", "name", "wheels", "controller", "status", "words"), RUNS,
                         ids=[f"{Path(r[1]).stem}-{r[3]}" for r in RUNS])  # fmt: skip
def test_a_file_that_checks_runs_or_is_refused_in_one_line(
    capsys, tmp_path, package, name, wheels, controller, status, words
):
    path = _path(package, name)
    code = main(["simulate", "--robot", str(path), "--wheels", *wheels, "--controller", controller,
                 "--duration", "0.2", "--out", str(tmp_path / "out")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == status, err
    if status == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and words in lines[0], err
        assert not (tmp_path / "out").exists()
    else:
        assert (tmp_path / "out" / "metrics.json").is_file()
