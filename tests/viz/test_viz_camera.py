"""wbc.viz.camera: the chase view keeps the point ahead of the base at the viewer's origin, turns
with the smoothed heading (ahead of a turn, never overshooting it), and the other modes do what
they say; the chase view orbits to a side no solid blocks; the page holds every camera's
motion."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pinocchio as pin
import pytest

from wbc.errors import InvalidInputError
from wbc.viz import camera as cam
from wbc.viz import playback as pb
from wbc.viz import scene as sc
from wbc.world import Obstacle, World

FPS = 30.0


def _drive_and_turn(robot, n: int = 241, k_turn: int = 120, turn: float = np.pi / 2):
    """Drive +x for n frames; between k_turn and k_turn + 15 frames turn on the spot by turn."""
    q0 = robot.pose("tuck")
    yaw = np.clip((np.arange(n) - k_turn) / 15.0, 0.0, 1.0) * turn
    x = 1.0 + 0.02 * np.minimum(np.arange(n), k_turn)
    return np.array([robot.with_base_pose(q0, xk, 2.0, yk) for xk, yk in zip(x, yaw,
                                                                           strict=True)]), yaw


def test_smoothing_keeps_constants_and_steps_centred():
    np.testing.assert_allclose(cam.smooth(np.full(50, 1.7), 4.0), 1.7, atol=1e-12)
    step = np.r_[np.zeros(100), np.ones(100)]
    out = cam.smooth(step, 10.0)
    assert out.shape == step.shape and np.all(np.diff(out) >= -1e-12)
    assert out[0] == pytest.approx(0.0, abs=1e-9) and out[-1] == pytest.approx(1.0, abs=1e-9)
    assert out[99] + out[100] == pytest.approx(1.0, abs=1e-9)  # zero phase: symmetric
    np.testing.assert_array_equal(cam.smooth(step, 0.0), step)


def test_chase_view_centres_the_point_ahead_and_turns_with_the_heading(robot):
    qs, yaw = _drive_and_turn(robot)
    opts = cam.ChaseOptions(heading_smoothing=0.5, look_ahead=0.3)
    views = cam.view_transforms(robot, qs, FPS, "chase", opts)
    assert views.shape == (len(qs), 4, 4)
    psi_c = cam.smooth(yaw, 0.5 * FPS)
    for k in range(0, len(qs), 10):
        x, y, _ = robot.base_pose(qs[k])
        p_look = [x + 0.3 * np.cos(psi_c[k]), y + 0.3 * np.sin(psi_c[k]), sc.LOOK_HEIGHT, 1.0]
        np.testing.assert_allclose(views[k] @ p_look, [0, 0, 0, 1], atol=1e-12)
        # the view turned by the camera heading since the start (psi_0 = 0)
        R = views[k][:3, :3]
        assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(-psi_c[k], abs=1e-12)
    # the heading starts turning before the robot does, ends where it ends, never overshoots
    assert 0 < psi_c[100] < 0.2 and psi_c[-1] == pytest.approx(np.pi / 2, abs=1e-6)
    assert np.all(np.diff(psi_c) >= -1e-12) and psi_c.max() <= np.pi / 2 + 1e-12
    # and the base stays close to the middle of the view all along
    base = np.array([views[k] @ [*robot.base_pose(q)[:2], sc.LOOK_HEIGHT, 1.0]
                     for k, q in enumerate(qs)])
    assert np.abs(base[:, :3]).max() <= 0.3 + 1e-9


def test_a_yaw_crossing_pi_does_not_spin_the_view(robot):
    q0 = robot.pose("tuck")
    yaws = np.linspace(np.pi - 0.3, np.pi + 0.3, 61)  # wraps to -pi in the configuration
    qs = np.array([robot.with_base_pose(q0, 0.0, 0.0, yk) for yk in yaws])
    views = cam.view_transforms(robot, qs, FPS, "chase", cam.ChaseOptions(0.0, 0.0))
    turned = [np.arctan2(T[1, 0], T[0, 0]) for T in views]
    np.testing.assert_allclose(turned, -(yaws - yaws[0]), atol=1e-9)


def test_follow_and_fixed_modes(robot):
    qs, _ = _drive_and_turn(robot)
    follow = cam.view_transforms(robot, qs, FPS, "follow")
    fixed = cam.view_transforms(robot, qs, FPS, "fixed")
    for k in (0, 77, 240):
        np.testing.assert_allclose(follow[k], sc.view_offset(robot, qs[k]), atol=1e-12)
        np.testing.assert_allclose(fixed[k], sc.view_offset(robot, qs[0]), atol=1e-12)
    with pytest.raises(InvalidInputError, match="chase, follow, fixed"):
        cam.view_transforms(robot, qs, FPS, "orbit")
    with pytest.raises(InvalidInputError, match="fps"):
        cam.view_transforms(robot, qs, 0.0)
    with pytest.raises(InvalidInputError, match=r"expected \(K, 23\)"):
        cam.view_transforms(robot, qs[:, :3], FPS)


def _decode_views(b64: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype="<f4").reshape(-1, 7)


def test_the_page_holds_every_camera_motion(robot, run):
    log, world, _ = run
    playback = pb.build_playback(log, robot, world, camera="top")
    info = json.loads(re.search(r"window.wbcPlayback = (\{.*?\});\n", playback.html).group(1))
    assert info["camera"] == "top" and set(info["cameras"]) == set(cam.CAMERA_MODES)
    assert info["cameras"]["top"]["views"] == "follow"
    assert info["cameras"]["top"]["position"][2] == pytest.approx(cam.TOP_OFFSET_BASE[2])
    assert sc.ROOT not in playback.animation.tracks  # the page moves the root, not meshcat
    expected = cam.view_transforms(robot, playback.frames.q, playback.frames.fps, "chase",
                                   world=world)
    chase = _decode_views(info["views"]["chase"])
    assert len(chase) == playback.frames.n_frames
    for k in (0, 40, 120):
        np.testing.assert_allclose(chase[k, :3], expected[k][:3, 3], atol=1e-5)
        x, y, z, w = chase[k, 3:]
        R = pin.Quaternion(float(w), float(x), float(y), float(z)).toRotationMatrix()
        np.testing.assert_allclose(R, expected[k][:3, :3], atol=1e-5)
    assert len(_decode_views(info["views"]["fixed"])) == 1
    with pytest.raises(InvalidInputError, match="camera 'orbit'"):
        pb.build_playback(log, robot, world, camera="orbit")


def test_segments_through_a_box_are_blocked_and_others_not():
    box = [(np.array([0.0, 0.0, 1.0]), np.array([0.5, 0.5, 1.0]), np.eye(3))]
    p_from = np.array([[-2.0, 0.0, 1.0], [-2.0, 0.0, 2.5], [-2.0, 2.0, 1.0], [-2.0, 0.0, 1.0],
                       [-0.2, 0.0, 0.5]])
    p_to = np.array([[2.0, 0.0, 1.0], [2.0, 0.0, 2.5], [2.0, 2.0, 1.0], [-1.0, 0.0, 1.0],
                     [0.2, 0.0, 0.5]])
    assert cam.blocked(p_from, p_to, box).tolist() == [True, False, False, False, True]
    yaw = np.pi / 4  # a turned box: a segment past its corner misses it, through it hits
    R = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    turned = [(np.zeros(3), np.array([0.5, 0.1, 1.0]), R)]
    assert cam.blocked([[-1.0, 0.45, 0.5]], [[1.0, 0.45, 0.5]], turned).tolist() == [False]
    assert cam.blocked([[-1.0, -1.0, 0.5]], [[1.0, 1.0, 0.5]], turned).tolist() == [True]


def test_viterbi_sides_prefer_the_default_and_switch_only_to_avoid_occlusion():
    K = 300
    cost = np.zeros((K, 4))
    cost[100:200, 0] = 1.0  # the default side is blocked for 100 frames
    cost[150:160, 1] = 1.0  # so is the second, briefly
    path = cam.choose_sides(cost)
    assert np.all(path[:100] == 0) and np.all(path[200:] == 0)
    assert np.all(path[100:200] != 0) and len(set(path[100:200].tolist())) == 1
    assert np.all(cost[np.arange(K), path] == 0)  # never blocked when a free side exists
    blink = np.zeros((K, 4))
    blink[50, 0] = 1.0  # one blocked frame is not worth two switches
    assert np.all(cam.choose_sides(blink) == 0)


def test_the_chase_camera_orbits_away_from_a_wall_beside_the_robot(robot):
    """A 2.5 m wall runs along the robot's left at 2.5 m: the default camera (behind-left,
    3 m to the side) would look through it; the chase view moves to a free side."""
    qs, _ = _drive_and_turn(robot, turn=0.0)
    x_mid = 1.0 + 0.02 * 60
    wall = Obstacle("rectangle", (x_mid, 2.0 + 2.5), size_xy=(6.0, 0.3), height=2.5)
    world = World(size_xy=(10.0, 8.0), obstacles=[wall])
    boxes = cam.occluder_boxes(world)
    views = cam.view_transforms(robot, qs, FPS, "chase", world=world)
    plain = cam.view_transforms(robot, qs, FPS, "chase")
    points = cam.sight_points(robot, qs)

    def blocked_share(Ts):
        cam_world = np.array([np.linalg.inv(T) @ [*sc.CAMERA_OFFSET_BASE, 1.0] for T in Ts])
        P = points.shape[1]
        hit = cam.blocked(np.repeat(cam_world[:, :3], P, axis=0), points.reshape(-1, 3), boxes)
        return hit.reshape(len(Ts), P).mean(axis=1)

    assert blocked_share(plain).mean() > 0.5  # the fixed side looks through the wall
    assert blocked_share(views).mean() < 0.05
    for k in (0, 100, 240):  # the look point is still at the viewer's origin
        x, y, _ = robot.base_pose(qs[k])
        np.testing.assert_allclose((views[k] @ [x + 0.3, y, sc.LOOK_HEIGHT, 1.0])[:3], 0,
                                   atol=1e-9)
