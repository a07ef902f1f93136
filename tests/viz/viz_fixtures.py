"""Helpers for the viz tests: Fetch in a small warehouse and a short synthetic run.

The run (4 s logged at 100 Hz): the base drives forward and turns while the arm unfolds from
"tuck" towards "ready"; at t = 2 s the gripper takes hold of a box placed at its fingers (World
.attach) and carries it (World.carry) while the arm keeps moving and the base turns.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wbc.configuration import Configuration
from wbc.sim.objects import ObjectMotion
from wbc.world import DropZone, Obstacle, Shelf, World, WorldObject

# The browser tests' Chromium: $WBC_CHROMIUM, else chromium on PATH, else Debian's
# /usr/bin/chromium (apt-get install chromium); playwright drives it, its own browsers are
# never downloaded.
CHROMIUM = os.environ.get("WBC_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]


def need_browser(condition: bool, reason: str) -> None:
    """Skip (or, under CI, fail) a browser test whose requirement is missing."""
    if not condition:
        if os.environ.get("CI"):
            pytest.fail(f"{reason} (required under CI)")
        pytest.skip(reason)


def playwright_or_skip():
    """``playwright.sync_api.sync_playwright`` for a browser test, once Chromium and playwright
    are known to be there (else skip, or fail under CI: :func:`need_browser`)."""
    need_browser(Path(CHROMIUM).is_file(), f"Chromium not found at {CHROMIUM}")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        need_browser(False, "the playwright package is not installed")
    return sync_playwright


T_GRASP = 2.0  # [s] the box is held from here on
DURATION = 4.0  # [s]
RATE = 100.0  # [Hz]


class FakeLog:
    """The RunLog contract's read side: t, q, channels, meta."""

    def __init__(self, t, q, channels, meta):
        self.t, self.q, self.channels, self.meta = t, q, channels, meta

    def __len__(self):
        return len(self.t)


def make_world() -> World:
    shelf = Shelf(name="shelf_a", center_xy=(3.6, 2.6), yaw=np.pi, size=(0.5, 1.2, 1.6),
                  boards=(0.35, 0.75, 1.15))
    box = WorldObject(name="box_1", shape="box", size=(0.06, 0.06, 0.16), mass=0.5,
                      friction=0.6, T_world_object=pin.SE3(np.eye(3), np.array([3.6, 2.6, 0.83])))
    can = WorldObject(name="can_1", shape="cylinder", size=(0.04, 0.12), mass=0.3, friction=0.6,
                      T_world_object=pin.SE3(np.eye(3), np.array([3.6, 2.9, 0.81])))
    zone = DropZone(name="bin_1", center=(1.0, 2.6, 0.0), size=(0.4, 0.4), wall_height=0.15)
    return World(size_xy=(5.0, 4.0), shelves={"shelf_a": shelf},
                 objects={"box_1": box, "can_1": can}, zones={"bin_1": zone},
                 obstacles=[Obstacle("rectangle", (3.0, 0.6), size_xy=(1.0, 0.4), height=0.5),
                            Obstacle("circle", (0.6, 3.4), radius=0.2, height=0.5)])


def make_run(robot):
    """(log, world at the start, carried object name)."""
    world = make_world()
    motion = ObjectMotion(world)
    start = make_world()
    t = np.arange(0.0, DURATION + 1e-9, 1.0 / RATE)
    q_tuck, q_ready = robot.pose("tuck"), robot.pose("ready")
    arm_tuck = robot.group_positions(q_tuck, "arm")
    arm_ready = robot.group_positions(q_ready, "arm")
    torso = robot.group("torso").joints[0]
    qs, boxes, cans, held = [], [], [], []
    for tk in t:
        s = min(tk / T_GRASP, 1.0)
        x = 1.5 + 0.3 * tk
        yaw = 0.25 * np.sin(0.8 * tk)
        q = robot.with_base_pose(q_tuck, x, 2.0, yaw)
        arm = (1 - s) * arm_tuck + s * arm_ready
        arm[0] += 0.4 * np.sin(1.2 * max(tk - T_GRASP, 0.0))  # shoulder pan swings once held
        q = robot.set_group_positions(q, "arm", arm)
        robot.set_joint(q, torso, 0.05 + 0.1 * s)
        for wheel in robot.groups["base"].joints:  # wheels spin (continuous joints)
            robot.set_joint(q, wheel, 5.0 * tk)
        T_world_gripper = Configuration(robot, q).frame_placement(robot.end_effector)
        if abs(tk - T_GRASP) < 0.5 / RATE:
            offset = pin.SE3(np.eye(3), np.array([0.12, 0.0, 0.0]))
            obj = world.objects["box_1"]
            world.objects["box_1"] = type(obj)(**{**obj.__dict__,
                                                  "T_world_object": T_world_gripper * offset})
            motion.attach("box_1", T_world_gripper)
        if motion.held:
            motion.carry(T_world_gripper)
        qs.append(q)
        for name, out in (("box_1", boxes), ("can_1", cans)):
            T = world.objects[name].T_world_object
            out.append(np.r_[T.translation, pin.Quaternion(T.rotation).coeffs()])
        held.append([1.0 if motion.held else 0.0])
    channels = {"object/box_1": np.array(boxes), "object/can_1": np.array(cans),
                "held": np.array(held)}
    meta = {"robot": robot.name, "nq": robot.nq, "nv": robot.nv, "dt": 1.0 / RATE}
    return FakeLog(t, np.array(qs), channels, meta), start, "box_1"
