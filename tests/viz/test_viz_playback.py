"""wbc.viz.playback: frames and duration match the log, the carried object rides with the gripper
(in the animation and in the written file), the page is self-contained and small, and
`wbc view` finds / opens it."""

from __future__ import annotations

import re
import webbrowser

import numpy as np
import pinocchio as pin
import pytest
from viz_fixtures import DURATION, RATE, T_GRASP, FakeLog, make_world

from wbc.cli import main as wbc_main
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.viz import playback as pb
from wbc.viz import scene as sc
from wbc.viz.keyframes import slerp

OFFSET = pin.SE3(np.eye(3), np.array([0.12, 0.0, 0.0]))  # T_gripper_object in the fixture


# ----------------------------------------------------------------------- file evaluation
def _f32(ext) -> np.ndarray:
    return np.frombuffer(ext.data, dtype="<f4").astype(float)


class PageScene:
    """Evaluates a written page's scene tree at a frame the way THREE.js does: static node
    transforms from set_transform, animated ones by lerp / slerp between the stored keys."""

    def __init__(self, page: str):
        self.static: dict[str, np.ndarray] = {}
        self.tracks: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
        self.fps = None
        for cmd in pb.read_commands(page):
            if cmd["type"] == "set_transform":
                self.static[cmd["path"]] = np.array(cmd["matrix"], float).reshape(4, 4).T
            elif cmd["type"] == "set_animation":
                for anim in cmd["animations"]:
                    self.fps = anim["clip"]["fps"]
                    self.tracks[anim["path"]] = {
                        tr["name"][1:]: (_f32(tr["times"]),
                                         _f32(tr["values"]).reshape(len(_f32(tr["times"])), -1))
                        for tr in anim["clip"]["tracks"]}

    def node(self, path: str, frame: float) -> np.ndarray:
        T = self.static.get(path, np.eye(4)).copy()
        for prop, (times, values) in self.tracks.get(path, {}).items():
            i = int(np.clip(np.searchsorted(times, frame, side="right") - 1, 0, len(times) - 2))
            s = float(np.clip((frame - times[i]) / (times[i + 1] - times[i]), 0.0, 1.0))
            if prop == "position":
                T[:3, 3] = (1 - s) * values[i] + s * values[i + 1]
            else:
                x, y, z, w = slerp(values[i], values[i + 1], np.array([s]))[0]
                T[:3, :3] = pin.Quaternion(w, x, y, z).toRotationMatrix()
        return T

    def world(self, path: str, frame: float, root: str = "/meshcat/wbc") -> np.ndarray:
        """Transform of `path` in the `root` node's frame (the world, before the view shift)."""
        parts = path[len(root) + 1:].split("/")
        T = np.eye(4)
        for k in range(1, len(parts) + 1):
            T = T @ self.node(root + "/" + "/".join(parts[:k]), frame)
        return T


def gripper_path(robot) -> tuple[str, np.ndarray]:
    """Scene path of the gripper's joint node and T_joint_gripper."""
    fid = robot.frame_id(robot.end_effector)
    frame = robot.model.frames[fid]
    return sc.RobotScene(robot).joint_paths[frame.parentJoint], frame.placement.homogeneous


@pytest.fixture(scope="module")
def playback(robot, run):
    log, world, _ = run
    return pb.build_playback(log, robot, world, fps=30, base_path=[[1.5, 2.0], [2.7, 2.0]],
                             targets={"grasp": Configuration(robot, log.q[200])
                                      .frame_placement("gripper_link")})


# ----------------------------------------------------------------------- frames
@pytest.mark.parametrize(("duration", "fps"), [(4.0, 30), (4.0, 24), (1.234, 30), (0.0, 30),
                                               (60.0, 30)])
def test_frame_count_is_floor_duration_times_fps_plus_one(robot, duration, fps):
    n = int(duration * 50) + 1 if duration else 1  # one sample: a zero-length log
    t = np.linspace(0.0, duration, n) + 7.0  # logs need not start at 0
    q = np.repeat(robot.pose("tuck")[None], n, axis=0)
    frames = pb.resample(FakeLog(t, q, {}, {}), robot, fps)
    assert frames.n_frames == int(np.floor(duration * fps)) + 1
    np.testing.assert_allclose(np.diff(frames.t), 1.0 / fps)
    assert frames.t[0] == 7.0 and frames.t[-1] <= t[-1] + 1e-12


def test_animation_and_page_match_the_log(robot, run, playback):
    log, _, _ = run
    n = int(np.floor((log.t[-1] - log.t[0]) * 30)) + 1
    anim = playback.animation
    assert anim.n_frames == n == 121 and anim.duration == pytest.approx(DURATION)
    info = re.search(r"window.wbcPlayback = (\{.*?\});", playback.html).group(1)
    assert '"frames": 121' in info and '"fps": 30' in info
    page = PageScene(playback.html)
    assert page.fps == 30
    assert page.tracks, "the page holds an animation"
    for path, props in page.tracks.items():
        for prop, (times, _) in props.items():
            assert times[0] == 0 and times[-1] == n - 1, (path, prop)
            assert np.all(np.diff(times) > 0)
    # Every moving joint and the carried box are animated; the box that never moves is not.
    paths = set(page.tracks)
    robot_scene = sc.RobotScene(robot)
    for joint in ("base", "torso_lift_joint", "shoulder_pan_joint", "r_wheel_joint"):
        jid = robot.model.getJointId(joint)
        assert "/meshcat/" + robot_scene.joint_paths[jid] in paths, joint
    assert "/meshcat/wbc/objects/box_1" in paths
    assert "/meshcat/wbc/objects/can_1" not in paths
    # A revolute joint animates only its rotation, the torso (prismatic) only its position.
    arm = page.tracks["/meshcat/" + robot_scene.joint_paths[robot.model.getJointId(
        "shoulder_pan_joint")]]
    torso = page.tracks["/meshcat/" + robot_scene.joint_paths[robot.model.getJointId(
        "torso_lift_joint")]]
    assert set(arm) == {"quaternion"} and set(torso) == {"position"}


def test_resampling_interpolates_on_the_configuration_manifold(robot):
    q0 = robot.with_base_pose(robot.pose("tuck"), 0.0, 0.0, np.deg2rad(170))
    q1 = robot.with_base_pose(robot.pose("tuck"), 0.0, 0.0, np.deg2rad(-170))
    robot.set_joint(q0, "r_wheel_joint", 3.0)
    robot.set_joint(q1, "r_wheel_joint", -3.0)
    frames = pb.resample(FakeLog(np.array([0.0, 1.0]), np.array([q0, q1]), {}, {}), robot, fps=2)
    mid = frames.q[1]
    assert np.rad2deg(robot.base_pose(mid)[2]) == pytest.approx(180.0, abs=1e-9) or \
        np.rad2deg(robot.base_pose(mid)[2]) == pytest.approx(-180.0, abs=1e-9)
    assert abs(robot.get_joint(mid, "r_wheel_joint")) == pytest.approx(np.pi, abs=1e-9)
    np.testing.assert_allclose(np.linalg.norm(mid[robot.joint_q("base")][2:]), 1.0)


def test_object_pose_interpolation_and_missing_rows(robot):
    t = np.array([0.0, 1.0, 2.0])
    q = np.repeat(robot.pose("tuck")[None], 3, axis=0)
    qz90 = pin.Quaternion(pin.utils.rpyToMatrix(0, 0, np.pi / 2)).coeffs()
    pose = np.array([[np.nan] * 7, [0, 0, 1, 0, 0, 0, 1], np.r_[2.0, 0, 1, qz90]])
    frames = pb.resample(FakeLog(t, q, {"object/box_1": pose, "held": np.zeros((3, 1))}, {}),
                         robot, fps=4)
    box = frames.objects["box_1"]
    np.testing.assert_allclose(box[0], pose[1])  # before it was logged: its first logged pose
    np.testing.assert_allclose(box[6, :3], [1.0, 0, 1])  # t = 1.5: halfway
    yaw = pin.utils.matrixToRpy(_quat_matrix(box[6, 3:]))[2]
    assert yaw == pytest.approx(np.pi / 4)
    assert "held" not in frames.objects


def _quat_matrix(xyzw) -> np.ndarray:
    x, y, z, w = xyzw
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


# ----------------------------------------------------------------------- the carried box
def test_carried_object_rides_with_the_gripper_in_the_animation(robot, playback):
    anim = playback.animation
    robot_scene = sc.RobotScene(robot)
    box = anim.tracks[sc.object_path("box_1")]
    k_grasp = int(round(T_GRASP * anim.fps))
    for k in range(k_grasp, anim.n_frames, 7):
        conf = Configuration(robot, playback.frames.q[k])
        T_world_gripper = conf.frame_placement(robot.end_effector)
        T_gripper_object = T_world_gripper.inverse().homogeneous @ box.transform(k)
        # 1e-5: between log samples q and the box pose are interpolated separately
        np.testing.assert_allclose(T_gripper_object, OFFSET.homogeneous, atol=1e-5)
    # and it does move: across the held frames the box travels with the arm and base
    travel = np.linalg.norm(box.position[-1] - box.position[k_grasp])
    assert travel > 0.3
    # the joint tracks reproduce the forward kinematics they came from
    q = playback.frames.q[90]
    for j, T in zip(robot_scene.moving_joints, robot_scene.joint_transforms(q), strict=True):
        track = anim.tracks.get(robot_scene.joint_paths[j])
        if track is not None:
            np.testing.assert_allclose(track.transform(90), T, atol=1e-9)


def test_carried_object_rides_with_the_gripper_in_the_page(robot, playback):
    """What the browser shows: the stored (float32, thinned) keys, composed along the tree."""
    page = PageScene(playback.html)
    joint_path, T_joint_gripper = gripper_path(robot)
    k_grasp = int(round(T_GRASP * 30))
    for k in (k_grasp, k_grasp + 11.5, 100, 120):
        T_gripper = page.world("/meshcat/" + joint_path, k) @ T_joint_gripper
        T_obj = page.world("/meshcat/wbc/objects/box_1", k)
        rel = np.linalg.inv(T_gripper) @ T_obj
        assert np.linalg.norm(rel[:3, 3] - OFFSET.translation) < 4e-3, k
        assert np.linalg.norm(pin.log3(rel[:3, :3])) < 8e-3, k
    # before the grasp the box stands where the log has it
    T_obj0 = page.world("/meshcat/wbc/objects/box_1", 0)
    np.testing.assert_allclose(T_obj0[:3, 3], playback.frames.objects["box_1"][0, :3], atol=1e-5)


def test_robot_in_the_page_follows_the_log(robot, playback):
    page = PageScene(playback.html)
    robot_scene = sc.RobotScene(robot)
    for k in (0, 33, 77, 120):
        expected = robot_scene.geometry_placements(playback.frames.q[k])
        for path in ("wbc/robot/base/base_link_0", next(p for p in expected
                                                         if p.endswith("gripper_link_0"))):
            got = page.world("/meshcat/" + path, k)
            err = np.linalg.norm(got[:3, 3] - expected[path][:3, 3])
            assert err < 4e-3, (path, k, err)


# ----------------------------------------------------------------------- the file
def test_page_is_self_contained_and_small(robot, run, tmp_path):
    log, world, _ = run
    out = pb.write_playback(log, robot, world, tmp_path, base_paths=[None, [[1, 1], [2, 2]]],
                            targets=[Configuration(robot, log.q[-1])
                                     .frame_placement("gripper_link")])
    assert out == tmp_path / "playback.html"
    text = out.read_text(encoding="utf-8")
    for pattern in (r'src="http', r"src='http", r'href="http', r"url\(\s*['\"]?http",
                    r"import[^;\n]*from\s*['\"]http", r"fetch\(\s*['\"]http", r"<link[^>]+http"):
        assert not re.search(pattern, text, re.IGNORECASE), pattern
    assert "var viewer = new MeshCat.Viewer" in text
    assert out.stat().st_size < 1_200_000


def test_sixty_second_run_at_30_fps_stays_small(robot, tmp_path):
    """Worst case: every joint moves all the time (nothing to thin) for 60 s."""
    t = np.arange(0.0, 60.0 + 1e-9, 1.0 / RATE)
    rng = np.random.default_rng(0)
    freqs = rng.uniform(0.05, 0.5, len(robot.joint_names))
    q0 = robot.pose("ready")
    qs = []
    for tk in t:
        q = robot.with_base_pose(q0, 1.5 + 0.05 * tk, 2.0 + 0.5 * np.sin(0.1 * tk),
                                 0.3 * np.sin(0.2 * tk))
        for k, name in enumerate(robot.joint_names[1:]):
            value = (3.0 * tk if robot.is_continuous(name)
                     else robot.get_joint(q0, name) + 0.2 * np.sin(2 * np.pi * freqs[k] * tk))
            robot.set_joint(q, name, value)
        qs.append(q)
    box = [np.r_[T.translation, pin.Quaternion(T.rotation).coeffs()]
           for T in (Configuration(robot, q).frame_placement("gripper_link") * OFFSET for q in qs)]
    log = FakeLog(t, np.array(qs), {"object/box_1": np.array(box)}, {})
    out = pb.write_playback(log, robot, make_world(), tmp_path / "long.html")
    page = PageScene(out.read_text())
    assert max(times[-1] for props in page.tracks.values() for times, _ in props.values()) \
        == 1800
    assert out.stat().st_size < 1_500_000  # ~0.85 MB of it is meshcat's viewer


def test_real_runlog_round_trip(robot, run, tmp_path):
    log_mod = pytest.importorskip("wbc.log")
    fake, world, _ = run
    log = log_mod.RunLog.for_robot(robot, dt=1.0 / RATE)
    for k, tk in enumerate(fake.t):
        channels = {name: values[k] for name, values in fake.channels.items()}
        log.record(tk, fake.q[k], np.zeros(robot.nv), np.zeros(robot.nv), **channels)
    log.save(tmp_path / "log.npz")
    loaded = log_mod.RunLog.load(tmp_path / "log.npz")
    playback = pb.build_playback(loaded, robot, world)
    assert playback.animation.n_frames == 121
    assert sc.object_path("box_1") in playback.animation.tracks


def test_a_repeated_time_stamp_keeps_the_last_sample(robot):
    q = np.repeat(robot.pose("tuck")[None], 3, axis=0)
    q[:, 0] = [0.0, 1.0, 2.0]  # base x
    box = np.zeros((3, 7))
    box[:, 6] = 1.0
    box[:, 0] = [0.0, 5.0, 6.0]
    frames = pb.resample(FakeLog(np.array([0.0, 1.0, 1.0]), q, {"object/b": box}, {}), robot,
                         fps=2)
    np.testing.assert_allclose(frames.q[:, 0], [0.0, 1.0, 2.0])
    np.testing.assert_allclose(frames.objects["b"][:, 0], [0.0, 3.0, 6.0])


def test_a_diverged_log_plays_up_to_its_last_finite_configuration(robot):
    q = np.repeat(robot.pose("tuck")[None], 4, axis=0)
    q[2:, 0] = np.nan
    frames = pb.resample(FakeLog(np.arange(4.0), q, {"held": np.zeros((4, 1))}, {}), robot, 1)
    assert frames.n_frames == 2 and np.all(np.isfinite(frames.q))


def test_bad_logs_are_rejected_with_a_reason(robot):
    q = np.repeat(robot.pose("tuck")[None], 3, axis=0)
    with pytest.raises(InvalidInputError, match=r"expected shape \(3, 23\).*'tiago'"):
        pb.resample(FakeLog(np.arange(3.0), q[:, :20], {}, {"robot": "tiago"}), robot)
    with pytest.raises(InvalidInputError, match="no samples"):
        pb.resample(FakeLog(np.zeros(0), q[:0], {}, {}), robot)
    with pytest.raises(InvalidInputError, match="never decrease"):
        pb.resample(FakeLog(np.array([0.0, 1.0, 0.5]), q, {}, {}), robot)
    with pytest.raises(InvalidInputError, match="fps"):
        pb.resample(FakeLog(np.arange(3.0), q, {}, {}), robot, fps=0)
    with pytest.raises(InvalidInputError, match="object/box_1"):
        pb.resample(FakeLog(np.arange(3.0), q, {"object/box_1": np.zeros((3, 3))}, {}), robot)


# ----------------------------------------------------------------------- wbc view
def test_view_headless_returns_the_path_and_opens_nothing(tmp_path, monkeypatch, capsys):
    (tmp_path / "playback.html").write_text("<html></html>")
    opened = []
    monkeypatch.setattr(webbrowser, "open", lambda *a, **k: opened.append(a) or True)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("CI", "1")
    assert pb.view(tmp_path) == tmp_path / "playback.html"
    assert opened == [] and capsys.readouterr().out == ""
    assert wbc_main(["view", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "playback.html")
    assert opened == []


def test_view_opens_the_browser_when_there_is_a_display(tmp_path, monkeypatch):
    (tmp_path / "playback.html").write_text("<html></html>")
    opened = []
    monkeypatch.setattr(webbrowser, "open", lambda url, new=0: opened.append(url) or True)
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.setenv("DISPLAY", ":0")
    pb.view(tmp_path)
    assert opened == [(tmp_path / "playback.html").resolve().as_uri()]
    assert wbc_main(["view", str(tmp_path), "--no-browser"]) == 0 and len(opened) == 1
    assert wbc_main(["view", str(tmp_path), "--camera", "fixed"]) == 0
    assert opened[-1].endswith("playback.html#camera=fixed")


def test_view_of_a_missing_run_exits_2(tmp_path, capsys):
    assert wbc_main(["view", str(tmp_path / "nope")]) == 2
    assert "not a run directory" in capsys.readouterr().err
    assert wbc_main(["view", str(tmp_path)]) == 2
    assert "no playback.html" in capsys.readouterr().err


# ----------------------------------------------------------------------- the clock's states
def test_state_changes_name_each_state_from_its_start(robot):
    t = np.arange(6) * 0.5
    q = np.repeat(robot.pose("tuck")[None], 6, axis=0)
    index = np.array([[0], [0], [1], [1], [-1], [-1]], float)
    meta = {"states": ["pick/navigate", "pick/grasp"], "success": True}
    log = FakeLog(t, q, {"state_index": index}, meta)
    assert pb.state_changes(log) == [[0.0, "pick/navigate"], [1.0, "pick/grasp"], [2.0, "done"]]
    log.meta = {**meta, "success": False}
    assert pb.state_changes(log)[-1] == [2.0, "failed"]
    assert pb.state_changes(FakeLog(t, q, {}, meta)) == []
    page = pb.build_playback(log, robot, make_world()).html
    info = re.search(r"window.wbcPlayback = (\{.*?\});", page).group(1)
    assert '"states": [[0.0, "pick/navigate"], [1.0, "pick/grasp"], [2.0, "failed"]]' in info
    assert "viewer.gui.close()" in page  # meshcat's panel starts folded; the page's bar rules
    assert 'id="wbc-slider"' in page and 'id="wbc-marks"' in page
