"""wbc export --rosbag2: a run's log read back from the bag has the topics, types, message
counts, stamps and values of the log."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wbc.cli import main as wbc_main
from wbc.log import RunLog
from wbc.robot import load_robot

rosbags = pytest.importorskip("rosbags")
from rosbags.rosbag2 import Reader  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from wbc.rosbag2 import TOPICS, joint_names, write_rosbag2  # noqa: E402

N = 25  # samples, 100 Hz


@pytest.fixture(scope="module")
def robot():
    return load_robot("fetch")


def make_log(robot, seed: int = 3) -> RunLog:
    """A base driving forward while turning, the arm moving, a box carried from k = 10 on."""
    rng = np.random.default_rng(seed)
    log = RunLog.for_robot(robot, dt=0.01)
    q0 = robot.pose("tuck")
    for k in range(N):
        t = 0.01 * k
        q = robot.with_base_pose(q0, 1.0 + 0.5 * t, 2.0, 0.3 * t)
        q[7:] += 0.01 * rng.standard_normal(robot.nq - 7)
        v = rng.standard_normal(robot.nv)
        tau = rng.standard_normal(robot.nv)
        quat = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, 0.2 * k)).coeffs()
        log.record(t, q, v, tau, base_ref=[0, 0, 0, 0.5 - 0.01 * k, 0.3 + 0.01 * k],
                   base_cmd=[0.52 - 0.01 * k, 0.31 + 0.01 * k],
                   gripper_force=[0.0 if k < 10 else 40.0 + k], held=[float(k >= 10)],
                   **{"object/box_1": np.r_[3.0, 2.0 + 0.01 * k, 0.8, quat]})
    return log


def read_back(path):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    out = {}
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, ts.deserialize_cdr(raw, conn.msgtype)))
    return types, out


def test_bag_topics_types_counts_and_values_match_the_log(robot, tmp_path):
    log = make_log(robot)
    bag = write_rosbag2(log, robot, tmp_path / "bag")
    types, msgs = read_back(bag)
    assert types == TOPICS
    assert {topic: len(m) for topic, m in msgs.items()} == {topic: N for topic in TOPICS}
    stamps = [s for s, _ in msgs["/joint_states"]]
    np.testing.assert_array_equal(stamps, np.round(log.t * 1e9).astype(int))
    names = joint_names(robot)
    for k in (0, 7, N - 1):
        _, js = msgs["/joint_states"][k]
        assert js.name == names
        assert js.header.stamp.sec * 10**9 + js.header.stamp.nanosec == stamps[k]
        np.testing.assert_allclose(js.position, [robot.get_joint(log.q[k], j) for j in names])
        vi = [robot.joint_v(j).start for j in names]
        np.testing.assert_allclose(js.velocity, log.v[k, vi])
        np.testing.assert_allclose(js.effort, log.tau[k, vi])
        x, y, yaw = robot.base_pose(log.q[k])
        _, tf = msgs["/tf"][k]
        base, box = tf.transforms
        assert (base.header.frame_id, base.child_frame_id) == ("odom", "base_link")
        assert (base.transform.translation.x, base.transform.translation.y) == pytest.approx(
            (x, y), abs=1e-12)
        r = base.transform.rotation
        assert 2 * np.arctan2(r.z, r.w) == pytest.approx(yaw, abs=1e-12)
        assert box.child_frame_id == "box_1"
        assert box.transform.translation.y == pytest.approx(2.0 + 0.01 * k, abs=1e-12)
        _, odom = msgs["/odom"][k]
        assert odom.pose.pose.position.x == pytest.approx(x, abs=1e-12)
        assert odom.twist.twist.linear.x == pytest.approx(log.v[k, 0], abs=1e-12)
        assert odom.twist.twist.angular.z == pytest.approx(log.v[k, 2], abs=1e-12)
        _, cmd = msgs["/cmd_vel"][k]
        # the controller's command, not the reference it tracks
        assert (cmd.linear.x, cmd.angular.z) == pytest.approx((0.52 - 0.01 * k, 0.31 + 0.01 * k))
        _, grip = msgs["/gripper"][k]
        gap = sum(log.q[k, robot.joint_q(f).start] for f in robot.gripper.fingers)
        assert grip.position[0] == pytest.approx(gap, abs=1e-12)
        assert grip.effort[0] == pytest.approx(0.0 if k < 10 else 40.0 + k)
        assert msgs["/gripper/held"][k][1].data is (k >= 10)


def test_export_command_writes_a_bag_and_refuses_an_existing_one(robot, tmp_path, capsys):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    make_log(robot).save(run_dir / "log.npz")
    assert wbc_main(["export", str(run_dir), "--rosbag2", str(tmp_path / "bag")]) == 0
    assert "ros2 bag play" in capsys.readouterr().out
    types, msgs = read_back(tmp_path / "bag")
    assert len(msgs["/odom"]) == N
    assert wbc_main(["export", str(run_dir), "--rosbag2", str(tmp_path / "bag")]) == 2
    assert "already exists" in capsys.readouterr().err
    assert wbc_main(["export", str(tmp_path), "--rosbag2", str(tmp_path / "b2")]) == 2
    assert "no log.npz" in capsys.readouterr().err
