"""Show a robot, a configuration or a run log in Meshcat from Python, in one call each.

    import wbc, wbc.viz
    robot = wbc.load_robot("fetch")
    wbc.viz.show(robot, robot.pose("ready"), targets={"goal": T_world_goal})
    wbc.viz.show_log(result.log, robot, world)

Both write a self-contained page (:mod:`wbc.viz.playback`: no server, opens in any browser,
offline) and open it in the default browser when there is one. ``WBC_HEADLESS=1`` in the
environment (or ``open_browser=False``) only writes the page: scripts and tests run unattended.
For a view that follows a running loop, use :class:`wbc.viz.live.LiveViewer` instead.
"""

from __future__ import annotations

import os
import tempfile
import webbrowser
from pathlib import Path

import numpy as np

from wbc.robot import Robot
from wbc.viz import playback as pb
from wbc.world import World

HEADLESS_ENV = "WBC_HEADLESS"
FLOOR_MARGIN = 3.0  # [m] floor drawn around the base when no world is given


def headless() -> bool:
    """True when ``WBC_HEADLESS`` is set to anything but "", "0" or "false", or when
    :func:`wbc.viz.playback.has_display` finds no display."""
    flag = os.environ.get(HEADLESS_ENV, "").strip().lower()
    return flag not in ("", "0", "false") or not pb.has_display()


class _OneSample:
    """The RunLog read side for a single configuration at t = 0."""

    def __init__(self, robot: Robot, q: np.ndarray):
        self.t = np.zeros(1)
        self.q = np.asarray(q, dtype=float).reshape(1, robot.nq)
        self.channels: dict = {}
        self.meta = {"robot": robot.name}


def _out(path, name: str) -> Path:
    if path is None:
        return Path(tempfile.mkdtemp(prefix="wbc-view-")) / name
    p = Path(path)
    return p / name if p.is_dir() else p


def _floor_around(robot: Robot, qs: np.ndarray) -> World:
    """An empty world: a floor covering every base position in ``qs`` (K, nq) with FLOOR_MARGIN
    around it, on whole metres."""
    xy = np.array([robot.base_pose(q)[:2] for q in np.atleast_2d(qs)])
    lo = np.floor(xy.min(axis=0) - FLOOR_MARGIN)
    hi = np.ceil(xy.max(axis=0) + FLOOR_MARGIN)
    return World(size_xy=(float(hi[0] - lo[0]), float(hi[1] - lo[1])),
                 origin_xy=(float(lo[0]), float(lo[1])))


def _open(page: Path, open_browser: bool | None) -> Path:
    if open_browser if open_browser is not None else not headless():
        webbrowser.open(page.resolve().as_uri(), new=2)
    return page


def show(robot: Robot, q: np.ndarray | None = None, world: World | None = None, path=None,
         targets=None, base_path=None, camera: str = "fixed", grid=None, inflated_grid=None,
         open_browser: bool | None = None) -> Path:
    """Draw the robot at configuration q (default: its neutral configuration) in a world.

    Args:
        robot: The robot.
        q: (nq,) configuration (planar base pose included).
        world: Shelves, objects, zones and obstacles to draw (default: a floor reaching
            FLOOR_MARGIN around the base).
        path: The page to write (a folder gets ``view.html``; default: a temporary folder).
        targets: End-effector targets to draw as triads, T_world_target (pin.SE3 or 4x4), a
            mapping name -> pose or a sequence.
        base_path: A base path (N, 2|3) to draw on the floor.
        camera: The page's first camera (see :data:`wbc.viz.camera.CAMERA_MODES`).
        grid: An occupancy grid to draw on the floor (occupied cells dark).
        inflated_grid: Its inflated copy (the planner's margin, tinted).
        open_browser: True/False to force; None: unless :func:`headless`.

    Returns:
        The page written.
    """
    q = robot.neutral() if q is None else np.asarray(q, dtype=float)
    out = _out(path, "view.html")
    pb.write_playback(_OneSample(robot, q), robot, world or _floor_around(robot, q[None]), out,
                      targets=targets,
                      base_path=base_path, show_executed_path=False, camera=camera, grid=grid,
                      inflated_grid=inflated_grid)
    return _open(out, open_browser)


def show_log(log, robot: Robot, world: World | None = None, path=None, targets=None,
             base_paths=None, camera: str = "chase", open_browser: bool | None = None) -> Path:
    """Play a recorded run (a :class:`wbc.log.RunLog`, or any object with ``t``, ``q``,
    ``channels`` and ``meta``) as an animation; see :func:`show` for the arguments.

    Returns:
        The page written (``playback.html`` in ``path`` if it is a folder).
    """
    out = _out(path, pb.PLAYBACK_FILE)
    world = world or _floor_around(robot, np.asarray(log.q))
    pb.write_playback(log, robot, world, out, targets=targets,
                      base_paths=base_paths, camera=camera)
    return _open(out, open_browser)
