"""Whole-body drive-and-reach: the gripper follows a path no arm reach covers; the base drives.

The gripper's reference (:mod:`wbc.bench.drive_and_reach`) runs 3 m straight ahead at a constant
height and orientation, then 1 m to the left, at up to 0.2 m/s. wbc's velocity-level
whole-body controller (:class:`wbc.wholebody.controller.WholeBodyController`) solves one QP per
control tick for nu = (v, omega, joint rates): the gripper pose task, the posture as a
regulariser, joint, speed, wheel-speed and base-acceleration limits; the base moves only along
its admissible directions (it cannot slide sideways, so for the left leg it turns). nu drives
the wheel-velocity and computed-torque loops in wbc's 1 kHz simulator. The script prints the
gripper's tracking error, writes a figure of the gripper and base paths seen from above and the
motion as a Meshcat playback.

    python examples/drive_and_reach.py             # opens the figure and the playback
    WBC_HEADLESS=1 python examples/drive_and_reach.py   # only writes them
"""

from __future__ import annotations

import os
import webbrowser
from pathlib import Path

import numpy as np

import wbc
import wbc.viz
from wbc.bench.drive_and_reach import (
    GRIPPER_FRAME,
    RATE_HZ,
    drive_and_reach_path,
    start_configuration,
)
from wbc.log import RunLog
from wbc.references import BaseReference, JointReference
from wbc.sim.simulator import SimOptions, Simulator
from wbc.viz.display import headless
from wbc.wholebody.controller import WholeBodyController

OUT = Path(os.environ.get("WBC_EXAMPLES_OUT", "runs/examples")) / "drive_and_reach"
SIM_DT = 1e-3  # [s]


def main() -> dict:
    robot = wbc.load_robot("fetch")
    q0 = start_configuration(robot)
    path = drive_and_reach_path(robot, q0)
    conf = wbc.Configuration(robot, q0)
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, conf.joint_positions(joints))  # hold the start posture
    base_ref = BaseReference(conf.base_pose())  # (weightless under a gripper reference)
    controller = WholeBodyController(robot, arm_ref, base_ref,
                                     {"level": "velocity", "rate_hz": RATE_HZ},
                                     ee_frame=GRIPPER_FRAME)
    controller.set_ee_reference(path)

    sim = Simulator(robot, q0, options=SimOptions(dt=SIM_DT))
    log = RunLog.for_robot(robot, dt=SIM_DT, decimation=10)  # 100 Hz
    steps = int(round(path.duration / SIM_DT))
    p_ref, p_gripper = [], []
    state = sim.state
    for _ in range(steps):
        tau = controller.command(state.t, state)
        if log.due():
            log.record(state.t, state.q, state.v, tau)
            conf.update(state.q)
            p_gripper.append(conf.frame_placement(GRIPPER_FRAME).translation.copy())
            p_ref.append(path.pose(state.t).translation.copy())
        state = sim.step(tau)
    p_ref, p_gripper = np.array(p_ref), np.array(p_gripper)
    err = np.linalg.norm(p_gripper - p_ref, axis=1)
    rms, peak = float(np.sqrt(np.mean(err**2))), float(err.max())
    base = np.array([robot.base_pose(q) for q in log.q])
    print(f"{path.duration:.1f} s path, {len(log)} samples: gripper position error RMS "
          f"{1e3 * rms:.1f} mm, max {1e3 * peak:.1f} mm; base drove "
          f"{np.sum(np.linalg.norm(np.diff(base[:, :2], axis=0), axis=1)):.2f} m and turned "
          f"{np.degrees(base[-1, 2] - base[0, 2]):.0f} deg")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax_e) = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained")
    ax.plot(p_ref[:, 0], p_ref[:, 1], "--", color="0.3", label="gripper reference")
    ax.plot(p_gripper[:, 0], p_gripper[:, 1], color="tab:red", label="gripper")
    ax.plot(base[:, 0], base[:, 1], color="tab:blue", label="base")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("seen from above")
    ax.legend(fontsize=8)
    ax_e.plot(log.t, 1e3 * err, color="tab:red")
    ax_e.set_xlabel("t [s]")
    ax_e.set_ylabel("gripper position error [mm]")
    ax_e.set_title(f"RMS {1e3 * rms:.1f} mm")
    ax_e.grid(alpha=0.3)
    OUT.mkdir(parents=True, exist_ok=True)
    png = OUT / "paths.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    page = wbc.viz.show_log(log, robot, path=OUT / "playback.html")
    if not headless():
        webbrowser.open(png.resolve().as_uri())
    print(f"figure: {png}\nplayback: {page}")
    return {"rms_m": rms, "max_m": peak, "figure": png, "playback": page}


if __name__ == "__main__":
    main()
