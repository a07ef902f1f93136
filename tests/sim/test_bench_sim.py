"""The standard scenarios of `wbc bench sim` meet their tracking targets (no timing asserted)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import wbc
from wbc.bench import sim as bench
from wbc.configuration import Configuration


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def test_arm_reach_targets(robot):
    ct = bench.run_arm_reach(robot, "computed_torque")
    assert ct.metrics["rms"] <= 1e-3
    pid = bench.run_arm_reach(robot, "pid")
    assert pid.metrics["rms"] <= 2e-2
    json.dumps(ct.metrics)
    # the pre-grasp pose: gripper level, about 1 m high, stretched forward
    traj, joints, q0 = bench.arm_reach_trajectory(robot)
    q_goal = robot.configuration(dict(zip(joints, traj.q_end, strict=True)), q0)
    p = Configuration(robot, q_goal).frame_placement("gripper_link").translation
    assert 0.9 <= p[2] <= 1.0 and p[0] > 1.0


def test_base_route_targets(robot):
    route = bench.run_base_route(robot, "kanayama")
    m = route.metrics
    assert 7.0 <= m["path_length_m"] <= 9.0
    assert m["max_speed_mps"] > 0.9
    assert m["rms_cross_track_m"] <= 0.02
    assert m["final_pos_err_m"] <= 0.01
    assert abs(m["final_yaw_err_rad"]) <= 0.02
    assert m["max_lateral_velocity_mps"] == 0.0


def test_mujoco_loads_our_urdf(robot):
    mujoco = pytest.importorskip("mujoco")
    model = bench.mujoco_model(robot)
    assert model.nv == robot.nv  # planar base (3) + the 14 joints
    data = mujoco.MjData(model)
    for _ in range(100):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
