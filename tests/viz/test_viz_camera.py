"""wbc.viz.camera: the chase view keeps the point ahead of the base at the viewer's origin, turns
with the smoothed heading (ahead of a turn, never overshooting it), and the other modes do what
they say; the page's root track reproduces it."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.errors import InvalidInputError
from wbc.viz import camera as cam
from wbc.viz import playback as pb
from wbc.viz import scene as sc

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


def test_the_page_root_track_is_the_chase_view(robot, run):
    log, world, _ = run
    playback = pb.build_playback(log, robot, world)
    root = playback.animation.tracks[sc.ROOT]
    assert root.position is not None and root.quaternion is not None  # the fixture turns
    expected = cam.view_transforms(robot, playback.frames.q, playback.frames.fps)
    for k in (0, 40, 120):
        np.testing.assert_allclose(root.transform(k), expected[k], atol=1e-9)
    fixed = pb.build_playback(log, robot, world, camera="fixed")
    assert sc.ROOT not in fixed.animation.tracks
