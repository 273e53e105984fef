"""The meshcat view of a run: server clean-up, recorded animation, live steps, HTML export.

The scene is checked in the commands meshcat stores in its static HTML page
(base64 msgpack blobs), against the simulation result they were made from.
"""

from __future__ import annotations

import base64
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from conftest import assert_close, cached_robot

from locoman.errors import OutputError, ParameterError
from locoman.model.joints import joint_axis
from locoman.model.reference import reference_point
from locoman.outputs.output_checks import HTML_MARKER
from locoman.outputs.scene import MESHES, TRAIL_SEGMENTS_PER_SECOND, drawn_geometry, joint_node
from locoman.outputs.visualize import RunViewer, write_html
from locoman.sim.paths import line_path
from locoman.sim.scenario import Scenario, run, start_of_path

SERVER_MODULE = b"meshcat.servers.zmqserver"


def meshcat_servers() -> set[int]:
    """Return the pids of meshcat server processes that are children of this process."""
    pids = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        parent = int(stat.rsplit(")", 1)[1].split()[1])
        if SERVER_MODULE in cmdline and parent == os.getpid():
            pids.add(int(entry.name))
    return pids


def commands(html: str) -> list[dict]:
    """Return the meshcat commands a static HTML page replays, in order."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def clips(html: str) -> dict[str, dict]:
    """Return the recorded animation's clips keyed by node path (without the leading /meshcat)."""
    (animation,) = [c for c in commands(html) if c["type"] == "set_animation"]
    return {a["path"].removeprefix("/meshcat/"): a["clip"] for a in animation["animations"]}


def track(clip: dict, name: str) -> tuple[np.ndarray, list]:
    """Return (key times [frames], values) of the clip's track ``name``."""
    (t,) = [t for t in clip["tracks"] if t["name"] == f".{name}"]
    return np.array([k["time"] for k in t["keys"]]), [k["value"] for k in t["keys"]]


@pytest.fixture(scope="module")
def robot():
    return cached_robot("planar2")


@pytest.fixture(scope="module")
def result(robot):
    reference = reference_point(robot)
    path = line_path(start_of_path(robot, reference, "guided"), duration=20.0)
    return run(Scenario(duration=2.0), robot=robot, reference=reference, path=path)


@pytest.fixture(scope="module")
def recorded(robot, result):
    """Return (animation, static HTML) of ``result`` recorded at 10 frames per second."""
    with RunViewer(robot) as viewer:
        animation = viewer.record(result, robot, fps=10)
        return animation, viewer.static_html()


def test_close_stops_the_server_and_leaves_no_process():
    before = meshcat_servers()
    viewer = RunViewer(cached_robot("planar2"))
    pid = viewer.server.pid
    assert pid in meshcat_servers() - before
    viewer.close()
    viewer.close()  # idempotent
    assert meshcat_servers() == before


def test_with_block_stops_the_server_on_an_error():
    before = meshcat_servers()
    with pytest.raises(RuntimeError, match="inside"), RunViewer(cached_robot("planar2")):
        assert meshcat_servers() != before
        raise RuntimeError("inside the with block")
    assert meshcat_servers() == before


def test_recording_is_subsampled_to_fps(recorded, result):
    animation, html = recorded
    root = clips(html)[f"locoman/robot/{joint_node(cached_robot('planar2').model, 1)}"]
    assert root["fps"] == 10
    times, _ = track(root, "position")
    # 2 s at 10 frames per second: frames 0..20, one per 0.1 s of the 0.01 s samples.
    assert_close(times, np.arange(21), 0, "key frames")
    assert len(result.time) == 201


def test_platform_and_wheels_follow_the_run(recorded, robot, result):
    _, html = recorded
    model = robot.model
    by_path = clips(html)
    _, positions = track(by_path[f"locoman/robot/{joint_node(model, 1)}"], "position")
    _, root_quat = track(by_path[f"locoman/robot/{joint_node(model, 1)}"], "quaternion")
    samples = result.platform[::10]
    assert_close(np.array(positions)[:, :2], samples[:, :2], 1e-9, "P_c (x, y)")
    yaw = [pin.Quaternion(w, x, y, z).toRotationMatrix() for x, y, z, w in root_quat]
    assert_close([np.arctan2(r[1, 0], r[0, 0]) for r in yaw], samples[:, 2], 1e-9, "phi")
    wheel = model.getJointId(robot.right_wheel)
    mount = model.jointPlacements[wheel].rotation
    _, wheel_quat = track(by_path[f"locoman/robot/{joint_node(model, wheel)}"], "quaternion")
    turned = []
    for r_root, (x, y, z, w) in zip(yaw, wheel_quat, strict=True):
        spin = mount.T @ r_root.T @ pin.Quaternion(w, x, y, z).toRotationMatrix()
        turned.append(float(pin.log3(spin) @ joint_axis(model, wheel)))
    theta = np.unwrap(turned)
    assert_close(theta - theta[0], samples[:, 3] - samples[0, 3], 1e-9, "theta_r")
    assert abs(samples[-1, 3] - samples[0, 3]) > 1.0, "the wheel should visibly turn"


def test_reference_points_and_trails_are_recorded(recorded, result):
    _, html = recorded
    by_path = clips(html)
    _, desired = track(by_path["locoman/markers/desired"], "position")
    _, actual = track(by_path["locoman/markers/actual"], "position")
    assert_close(np.array(desired)[:, :2], result.reference_desired[::10], 1e-9, "y_d")
    assert_close(np.array(actual)[:, :2], result.reference_actual[::10], 1e-9, "y")
    per_segment = 10 // TRAIL_SEGMENTS_PER_SECOND  # frames, at 10 frames per second
    for name in ("desired", "actual"):
        segments = sorted(p for p in by_path if p.startswith(f"locoman/trails/{name}/"))
        assert len(segments) == -(-20 // per_segment)  # 20 frames after the first
        for n, path in enumerate(segments):
            times, shown = track(by_path[path], "visible")
            assert shown[-1] is True and shown[0] is (n == 0), path
            assert times[-1] == min(per_segment * (n + 1), 20), path


def test_scene_has_robot_heading_spokes_and_path(recorded, robot):
    _, html = recorded
    drawn = {c["path"] for c in commands(html) if c["type"] == "set_object"}
    model = robot.model
    for obj in robot.visual_model.geometryObjects:
        node = f"/meshcat/locoman/robot/{joint_node(model, obj.parentJoint)}/{obj.name}"
        assert node in drawn, node
    for wheel in (robot.right_wheel, robot.left_wheel):
        assert f"/meshcat/locoman/robot/{wheel}/spoke" in drawn
    assert f"/meshcat/locoman/robot/{joint_node(model, 1)}/heading" in drawn
    assert {"/meshcat/locoman/path", "/meshcat/locoman/ground"} <= drawn


def test_html_is_self_contained(recorded):
    _, html = recorded
    assert "MeshCat.Viewer" in html
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", html), "external resource"


def test_step_shows_the_run_live(robot, result):
    with RunViewer(robot) as viewer:
        q = result.configurations(robot)
        for k in range(0, 101):  # one second of 0.01 s control periods
            viewer.step(
                result.time[k],
                q[k],
                result.reference_desired[k],
                result.reference_actual[k],
                result.hand[k],
                result.reference.height,
            )
        scene = commands(viewer.static_html())
    segments = [c["path"] for c in scene if c["path"].startswith("/meshcat/locoman/trails/")]
    assert len(segments) == 2 * TRAIL_SEGMENTS_PER_SECOND
    placed = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in scene
        if c["type"] == "set_transform"
    }
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q[100])
    for j in range(1, robot.model.njoints):
        matrix = placed[f"/meshcat/locoman/robot/{joint_node(robot.model, j)}"]
        assert_close(matrix, data.oMi[j].homogeneous, 1e-6, robot.model.names[j])
    assert_close(
        placed["/meshcat/locoman/markers/actual"][:2, 3], result.reference_actual[100], 1e-6, "y"
    )


def test_write_html_replaces_the_file_atomically(tmp_path, robot, result, monkeypatch):
    target = tmp_path / "run.html"
    target.write_bytes(HTML_MARKER + b"old page")
    before = meshcat_servers()

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    with monkeypatch.context() as patch:
        patch.setattr(os, "replace", broken_replace)
        with pytest.raises(OutputError, match="run.html.*No space left"):
            write_html(result, robot, target, fps=10, force=True)
    assert target.read_bytes() == HTML_MARKER + b"old page"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.html"]
    assert write_html(result, robot, target, fps=10, force=True) == target
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.html"]
    page = target.read_text(encoding="utf-8")
    marker = HTML_MARKER.decode()
    assert page.startswith(marker) and page[len(marker) :].lstrip().startswith("<!DOCTYPE html>")
    assert any(c["type"] == "set_animation" for c in commands(page))
    assert meshcat_servers() == before
    size = target.stat().st_size
    print(f"{target}: {size / 1e6:.2f} MB for a 2 s run at 10 frames per second")
    assert size < 1.5e6


def test_write_html_refuses_a_bad_place_before_any_server_starts(tmp_path, robot, result):
    before = meshcat_servers()
    blocker = tmp_path / "file.txt"
    blocker.write_text("a file")
    with pytest.raises(OutputError, match="file.txt' is a file, not a folder"):
        write_html(result, robot, blocker / "sub" / "run.html", fps=5)
    assert meshcat_servers() == before and sorted(p.name for p in tmp_path.iterdir()) == [
        "file.txt"
    ]
    page = write_html(result, robot, tmp_path / "new" / "run.html", fps=5)
    assert page.read_bytes().startswith(HTML_MARKER)


ORPHAN = """
import sys
from locoman.outputs.visualize import RunViewer
from locoman.model.robot import load_robot
viewer = RunViewer(load_robot("planar2"))
print(viewer.server.pid, flush=True)
sys.stdin.read()
"""


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_the_server_ends_with_a_run_that_is_killed():
    """SIGKILL runs no clean-up code: the kernel's parent-death signal ends the server."""
    run = subprocess.Popen(
        [sys.executable, "-c", ORPHAN], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        server = int(run.stdout.readline())
        assert _running(server)
    finally:
        run.kill()
        run.wait(timeout=10)
        run.stdout.close()
        run.stdin.close()
    deadline = time.monotonic() + 10.0
    while _running(server) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _running(server)


def test_bad_arguments_are_refused_before_any_server_starts(robot, result):
    before = meshcat_servers()
    with pytest.raises(ParameterError, match="meshes must be one of visual, collision"):
        RunViewer(robot, meshes="fancy")
    with RunViewer(robot) as viewer:
        with pytest.raises(ParameterError, match="fps must be > 0"):
            viewer.record(result, fps=0)
        with pytest.raises(ParameterError, match="not the viewer's"):
            viewer.record(result, cached_robot("puma"))
    assert meshcat_servers() == before


@pytest.mark.parametrize("arm", ["ur5", "planar2"])
def test_collision_meshes_replace_every_mesh_file(arm):
    robot = cached_robot(arm)
    visual = drawn_geometry(robot, "visual")
    light = drawn_geometry(robot, "collision")
    assert MESHES == ("visual", "collision")
    assert not any(o.meshPath.endswith((".dae", ".stl", ".obj")) for o in light)
    with_files = {o.parentFrame for o in visual if o.meshPath.endswith((".dae", ".stl"))}
    assert with_files <= {o.parentFrame for o in light}
    if not with_files:
        assert [o.name for o in light] == [o.name for o in visual]
