"""Figures are written as PNG files from a short simulated run."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc import plots
from wbc.control.compose import compose
from wbc.control.computed_torque import ComputedTorque
from wbc.control.pid import JointPID
from wbc.log import RunLog
from wbc.planning.grid import OccupancyGrid
from wbc.planning.quintic import JointTrajectory
from wbc.sim.simulator import Simulator

PNG = b"\x89PNG"


def test_joint_base_and_error_figures(tmp_path):
    robot = wbc.load_robot("fetch")
    joints = ["shoulder_pan_joint", "elbow_flex_joint", "upperarm_roll_joint"]
    q0 = robot.pose("ready")
    p0 = np.array([robot.get_joint(q0, j) for j in joints])
    traj = JointTrajectory.quintic(joints, p0, p0 + 0.2, v_max=1.0, a_max=2.0)
    ct = ComputedTorque(robot, joints, traj)
    sim = Simulator(robot, q0)
    log = RunLog.for_robot(robot, dt=sim.dt, decimation=10)

    def channels(state):
        q, v, a = traj.sample(state.t)
        return {"q_ref": q, "v_ref": v, "a_ref": a, "base_ref": robot.base_pose(q0)}

    others = [j for j in robot.joint_names if j not in (*joints, "base", "r_wheel_joint",
                                                        "l_wheel_joint")]
    sim.run(compose(ct, JointPID(robot, others)), 0.5, log=log, channels=channels)
    written = plots.plot_joints(robot, log, joints, tmp_path, prefix="arm")
    assert [p.name for p in written] == ["arm_positions.png", "arm_velocities.png",
                                         "arm_accelerations.png", "arm_efforts.png"]
    grid = OccupancyGrid.empty((2.0, 2.0), 0.1, origin_xy=(-1.0, -1.0)).with_rectangle(
        (0.5, 0.5), (0.3, 0.3))
    written.append(plots.plot_base_path(robot, log, tmp_path / "base.png", grid=grid))
    written.append(plots.plot_tracking_error(robot, log, tmp_path / "err.png", joints=joints))
    for path in written:
        assert path.read_bytes()[:4] == PNG and path.stat().st_size > 5000


def _share_of_colour(path, hex_colour: str, tol: int = 3) -> float:
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    rgb = np.array([int(hex_colour[k:k + 2], 16) for k in (1, 3, 5)])
    return float(np.mean(np.all(np.abs(img - rgb) <= tol, axis=2)))


def test_gripper_figure_and_state_shading(tmp_path):
    robot = wbc.load_robot("fetch")
    log = RunLog.for_robot(robot, dt=0.01)
    fingers = [robot.joint_q(f).start for f in robot.gripper.fingers]
    for k in range(300):  # open 5 cm, close on a 3 cm object at t = 1 s, squeeze, hold
        t = 0.01 * k
        q = robot.pose("ready")
        q[fingers] = 0.025 if t < 1.0 else max(0.015, 0.025 - 0.02 * (t - 1.0))
        log.record(t, q, np.zeros(robot.nv), np.zeros(robot.nv),
                   gripper_force=[0.0 if t < 1.5 else 60.0], held=[float(t >= 1.5)])
    states = [[0.0, "pick/approach"], [1.0, "pick/grasp"], [1.5, "pick/lift"]]
    path = plots.plot_gripper(robot, log, tmp_path / "gripper.png", states=states)
    assert path.read_bytes()[:4] == PNG
    plain = plots.plot_gripper(robot, log, tmp_path / "plain.png")
    assert _share_of_colour(path, plots.STATE_SHADES[0]) > 0.05  # shaded states
    assert _share_of_colour(path, plots.STATE_SHADES[1]) > 0.01
    assert _share_of_colour(plain, plots.STATE_SHADES[0]) < 0.001
    tiago = wbc.load_robot("tiago")  # drives and reaches, has no gripper
    assert tiago.gripper is None
    with pytest.raises(wbc.InvalidInputError, match="no gripper"):
        plots.plot_gripper(tiago, log, tmp_path / "x.png")
