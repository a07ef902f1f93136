"""The playback's chase camera: the view follows the robot's base and turns with its heading.

meshcat's orbit camera always looks at the viewer's origin and sits where
:func:`wbc.viz.scene.setup_viewer` put it (``CAMERA_OFFSET_BASE`` in the start base frame). The
camera is therefore moved by moving the world under it: per frame k the scene root ``wbc`` gets

    T_view_world(k) = Rz(psi_0 - psi_c(k)) @ Trans(-p_look(k)),

so a point at p_look(k) appears at the viewer's origin and the camera sees the world as if it
had turned with the heading psi_c(k) (psi_0 = the start yaw, for which the camera was placed).
Both are computed from the base pose (x, y, psi) of every frame:

- psi_c: the base yaw, unwrapped, smoothed by a zero-phase Gaussian of standard deviation
  ``heading_smoothing`` [s] (edges padded with the first / last yaw). Playback is offline, so
  the view starts turning before the robot does and never jerks: a turn on the spot becomes a
  slow orbit around it.
- p_look = (x + a cos psi_c, y + a sin psi_c, LOOK_HEIGHT): the point ``look_ahead`` = a [m]
  in front of the base along psi_c, where the arm works (shelf, bin), at the robot's middle.

Rotating the world instead of the camera looks the same on screen (the lights stay with the
camera, so the robot stays lit the same way) and leaves the orbit controls working as usual.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.viz import scene as sc

CAMERA_MODES = ("chase", "follow", "fixed")


@dataclass(frozen=True)
class ChaseOptions:
    """How the chase camera follows the base.

    Attributes:
        heading_smoothing: [s] standard deviation of the Gaussian smoothing the yaw (0: none).
        look_ahead: [m] how far in front of the base the view is centred.
    """

    heading_smoothing: float = 1.0
    look_ahead: float = 0.3


def smooth(values: np.ndarray, sigma_frames: float) -> np.ndarray:
    """Zero-phase Gaussian smoothing of a (K,) signal; the ends are padded with the edge values
    (so a constant signal is returned unchanged and no offset leaks in at the ends)."""
    x = np.asarray(values, dtype=float)
    if sigma_frames <= 0 or len(x) < 2:
        return x.copy()
    half = int(np.ceil(4.0 * sigma_frames))
    k = np.arange(-half, half + 1, dtype=float)
    kernel = np.exp(-0.5 * (k / sigma_frames) ** 2)
    kernel /= kernel.sum()
    padded = np.concatenate([np.full(half, x[0]), x, np.full(half, x[-1])])
    return np.convolve(padded, kernel, mode="valid")


def base_poses(robot: Robot, qs: np.ndarray) -> np.ndarray:
    """(K, 3) world x [m], y [m], yaw [rad] of the base, yaw unwrapped (continuous)."""
    qs = np.asarray(qs, dtype=float)
    if qs.ndim != 2 or qs.shape[0] < 1 or qs.shape[1] != robot.nq:
        raise InvalidInputError(f"qs: expected (K, {robot.nq}) configurations of robot "
                                f"{robot.name!r}, K >= 1, got shape {qs.shape}")
    poses = np.array([robot.base_pose(q) for q in qs], dtype=float)
    poses[:, 2] = np.unwrap(poses[:, 2])
    return poses


def view_transform(psi_0: float, psi_c: float, p_look: np.ndarray) -> np.ndarray:
    """T_view_world = Rz(psi_0 - psi_c) @ Trans(-p_look) (4x4): p_look maps to the origin."""
    c, s = np.cos(psi_0 - psi_c), np.sin(psi_0 - psi_c)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return sc.homogeneous(R, -R @ np.asarray(p_look, dtype=float))


def view_transforms(robot: Robot, qs: np.ndarray, fps: float, mode: str = "chase",
                    options: ChaseOptions | None = None) -> np.ndarray:
    """(K, 4, 4) T_view_world of every frame for the camera ``mode``.

    Args:
        robot: The robot.
        qs: (K, nq) configurations of the frames (qs[0] is where the camera was placed).
        fps: Frames per second (converts ``heading_smoothing`` to frames).
        mode: "chase" (follow and turn with the smoothed heading, see the module docstring),
            "follow" (translation only: T = Trans(-(x, y, LOOK_HEIGHT)), the base at the
            origin, the view's direction fixed) or "fixed" (the start's T every frame).
        options: Chase parameters (default :class:`ChaseOptions`).

    Raises:
        InvalidInputError: Unknown mode, fps not positive, bad options.
    """
    if mode not in CAMERA_MODES:
        raise InvalidInputError(f"camera mode {mode!r}: expected one of "
                                f"{', '.join(CAMERA_MODES)}")
    if not (np.isfinite(fps) and fps > 0):
        raise InvalidInputError(f"fps: expected a positive number, got {fps!r}")
    opts = options or ChaseOptions()
    if not (opts.heading_smoothing >= 0 and np.isfinite(opts.look_ahead)):
        raise InvalidInputError(f"chase options: heading_smoothing must be >= 0 [s] and "
                                f"look_ahead finite [m], got {opts}")
    poses = base_poses(robot, qs)
    if mode == "fixed":
        poses[:] = poses[0]
    if mode in ("follow", "fixed"):
        return np.array([sc.homogeneous(p=(-x, -y, -sc.LOOK_HEIGHT)) for x, y, _ in poses])
    psi_c = smooth(poses[:, 2], opts.heading_smoothing * fps)
    a = opts.look_ahead
    p_look = np.column_stack([poses[:, 0] + a * np.cos(psi_c), poses[:, 1] + a * np.sin(psi_c),
                              np.full(len(poses), sc.LOOK_HEIGHT)])
    psi_0 = float(poses[0, 2])
    return np.array([view_transform(psi_0, pc, p) for pc, p in zip(psi_c, p_look, strict=True)])
