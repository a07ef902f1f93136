"""Clearances along a recorded motion: the skipped frames' bounds never exceed the truth, and
the minimum is the exact one."""

from pathlib import Path

import numpy as np
import pinocchio as pin

import wbc
from wbc.collision import CollisionChecker
from wbc.collision.replay import clearance_trace
from wbc.configuration import Configuration
from wbc.scenario import load
from wbc.scenarios import __file__ as _scenarios

SCENARIO = Path(_scenarios).parent / "warehouse_pick.yaml"


def _motion(robot, n=300):
    """The base drives towards shelf_a while the arm swings from tuck to ready and back."""
    q0 = robot.with_base_pose(robot.pose("tuck"), 9.0, 6.0, np.pi / 2)
    q1 = robot.with_base_pose(robot.pose("ready"), 9.0, 6.9, np.pi / 2)
    s = 0.5 - 0.5 * np.cos(np.linspace(0.0, 2.0 * np.pi, n))
    q = np.array([pin.interpolate(robot.model, q0, q1, float(si)) for si in s])
    base = np.linspace(0.0, 1.0, n)
    for k in range(n):
        q[k] = robot.with_base_pose(q[k], 9.0, 6.0 + 0.9 * base[k], np.pi / 2)
    return np.linspace(0.0, 3.0, n), q


def test_every_frame_is_covered_and_the_minimum_is_exact():
    robot = wbc.load_robot("fetch")
    t, q = _motion(robot)
    world = load(SCENARIO).world()
    box = world.objects["box_1"].T_world_object
    poses = {"box_1": np.tile(np.concatenate([box.translation,
                                              pin.Quaternion(box.rotation).coeffs()]),
                              (len(t), 1))}
    trace = clearance_trace(robot, world, t, q, poses, [None] * len(t))
    checker = CollisionChecker(robot, load(SCENARIO).world())
    conf = Configuration(robot, q[0])
    assert set(trace.minimum) == {"world", "grip", "self"}  # nothing held: no "held" pairs
    assert np.all(np.isinf(trace.distance["held"]))
    truth = {kind: np.empty(len(t)) for kind in trace.minimum}
    for k in range(len(t)):
        conf.update(q[k])
        for kind, c in checker.clearances(conf, tuple(truth)).items():
            truth[kind][k] = c.distance
    tol = 1e-5  # coal's GJK answers agree to ~1e-7 m between calls (cached guesses)
    for kind in truth:
        assert np.all(trace.distance[kind] <= truth[kind] + tol), kind
        assert abs(trace.minimum[kind].distance - truth[kind].min()) < tol
        k = int(np.flatnonzero(t == trace.t_min[kind])[0])
        assert truth[kind][k] < truth[kind].min() + tol
        assert trace.exact[kind].sum() < len(t)  # frames were skipped (the bound did work)
