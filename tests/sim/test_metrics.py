"""Tracking metrics on synthetic logs with known errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import wbc
from wbc import metrics
from wbc.log import RunLog


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def test_joint_tracking_rms_max_final_and_wrapping(robot):
    log = RunLog()
    joints = ["elbow_flex_joint", "upperarm_roll_joint"]
    errs = np.array([[0.1, 0.0], [-0.2, 0.1], [0.1, -0.1], [0.0, 0.05]])
    for k, (e1, e2) in enumerate(errs):
        q = robot.pose("ready")
        robot.set_joint(q, "elbow_flex_joint", 1.0)
        robot.set_joint(q, "upperarm_roll_joint", 3.1)
        # references: the elbow error e1, the roll reference across the +-pi cut
        ref = [1.0 + e1, (3.1 + e2 + math.pi) % (2 * math.pi) - math.pi]
        log.record(0.1 * k, q, np.zeros(robot.nv), np.zeros(robot.nv), q_ref=ref)
    m = metrics.joint_tracking(robot, log, joints)
    json.dumps(m)
    el = m["per_joint"]["elbow_flex_joint"]
    assert el["rms"] == pytest.approx(math.sqrt(np.mean(errs[:, 0] ** 2)))
    assert el["max"] == pytest.approx(0.2) and el["final"] == pytest.approx(0.0, abs=1e-12)
    roll = m["per_joint"]["upperarm_roll_joint"]
    assert roll["max"] == pytest.approx(0.1)  # wrapped, not ~2 pi
    assert m["rms"] == pytest.approx(math.sqrt(np.mean(errs ** 2)))


def test_joint_tracking_with_a_full_q_reference(robot):
    log = RunLog()
    q = robot.pose("ready")
    q_ref = robot.pose("ready")
    robot.set_joint(q_ref, "wrist_flex_joint", robot.get_joint(q, "wrist_flex_joint") + 0.03)
    log.record(0.0, q, np.zeros(robot.nv), np.zeros(robot.nv), q_ref=q_ref)
    m = metrics.joint_tracking(robot, log, ["wrist_flex_joint", "shoulder_pan_joint"])
    assert m["per_joint"]["wrist_flex_joint"]["max"] == pytest.approx(0.03)
    assert m["per_joint"]["shoulder_pan_joint"]["max"] == 0.0


def test_base_tracking_frames(robot):
    """Reference heading +y: a robot 2 cm ahead and 1 cm to the right of it."""
    log = RunLog()
    for k in range(3):
        ref = (1.0, 2.0 + 0.1 * k, math.pi / 2)
        q = robot.with_base_pose(robot.pose("tuck"), ref[0] + 0.01, ref[1] + 0.02,
                                 math.pi / 2 + 0.01)
        v = np.zeros(robot.nv)
        log.record(0.1 * k, q, v, v, base_ref=ref)
    m = metrics.base_tracking(robot, log)
    json.dumps(m)
    assert m["rms_along_track_m"] == pytest.approx(0.02)
    assert m["rms_cross_track_m"] == pytest.approx(0.01)
    assert m["final_pos_err_m"] == pytest.approx(math.hypot(0.01, 0.02))
    assert m["final_yaw_err_rad"] == pytest.approx(0.01)
    assert m["max_lateral_velocity_mps"] == 0.0


def test_saturation_time(robot):
    log = RunLog()
    i = robot.joint_v("r_wheel_joint").start
    for k in range(5):
        tau = np.zeros(robot.nv)
        tau[i] = 8.85 if k in (1, 2) else 1.0
        log.record(0.5 * k, robot.pose("tuck"), np.zeros(robot.nv), tau)
    s = metrics.saturation(robot, log)
    assert s["time_s"] == pytest.approx(1.0)
    assert s["per_joint"]["r_wheel_joint"] == pytest.approx(1.0)
    assert s["per_joint"]["l_wheel_joint"] == 0.0
