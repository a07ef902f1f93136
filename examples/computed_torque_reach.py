"""A computed-torque reach, simulated, with plots of how well it tracked.

Fetch's torso, arm and head follow a time-optimal quintic from "tuck" to "ready" (within the
joints' velocity and acceleration limits), then hold for 1 s, under computed torque
(inverse dynamics + PD on the tracking error) in wbc's 1 kHz simulator of the full robot. The
script prints the RMS and peak tracking errors, writes a figure (the reference and the joints
over time, and the errors) and the motion as a Meshcat playback.

    python examples/computed_torque_reach.py             # opens the figure and the playback
    WBC_HEADLESS=1 python examples/computed_torque_reach.py   # only writes them
"""

from __future__ import annotations

import os
import webbrowser
from pathlib import Path

import numpy as np

import wbc
import wbc.viz
from wbc.angles import wrap_angle
from wbc.control.computed_torque import ComputedTorque
from wbc.log import RunLog
from wbc.planning.quintic import JointTrajectory
from wbc.sim.simulator import Simulator

OUT = Path(os.environ.get("WBC_EXAMPLES_OUT", "runs/examples")) / "computed_torque_reach"
HOLD = 1.0  # [s] after the trajectory ends
DT = 0.001  # [s] the simulator's step


def main() -> dict:
    robot = wbc.load_robot("fetch")
    q0 = robot.with_base_pose(robot.pose("tuck"), 0.0, 0.0, 0.0)
    q1 = robot.pose("ready", q0.copy())
    joints = [j for g in ("torso", "arm", "head") for j in robot.groups[g].joints]
    start = np.array([robot.get_joint(q0, j) for j in joints])
    goal = np.array([robot.get_joint(q1, j) for j in joints])
    traj = JointTrajectory.quintic(joints, start, goal, v_max=0.8, a_max=1.5)

    sim = Simulator(robot, q0)
    controller = ComputedTorque(robot, joints, traj)
    log = RunLog.for_robot(robot, dt=DT, decimation=10)  # 100 Hz
    steps = int(round((traj.duration + HOLD) / DT))
    for _ in range(steps):
        state = sim.state
        tau = controller.command(state.t, state)
        if log.due():
            log.record(state.t, state.q, state.v, tau)
        sim.step(tau)

    t = log.t
    q_ref = traj.sample(t)[0]
    q_log = np.array([[robot.get_joint(q, j) for j in joints] for q in log.q])
    error = q_log - q_ref
    for k, name in enumerate(joints):  # a continuous joint's error is an angle: wrap it
        if robot.is_continuous(name):
            error[:, k] = wrap_angle(error[:, k])
    rms, peak = float(np.sqrt(np.mean(error**2))), float(np.max(np.abs(error)))
    print(f"{len(joints)} joints, {traj.duration:.2f} s quintic + {HOLD:g} s hold: "
          f"RMS tracking error {rms:.2e} rad, peak {peak:.2e} rad")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_q, ax_e) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, layout="constrained")
    for k, name in enumerate(joints):
        line, = ax_q.plot(t, q_log[:, k], lw=1.4, label=name)
        ax_q.plot(t, q_ref[:, k], "--", color=line.get_color(), lw=0.8)
        ax_e.plot(t, 1e3 * error[:, k], lw=1.0, color=line.get_color())
    for ax in (ax_q, ax_e):
        ax.axvline(traj.duration, color="0.5", lw=0.8, ls=":")
    ax_q.set_ylabel("position [rad | m] (dashed: reference)")
    ax_q.legend(fontsize=7, ncol=3, loc="best")
    ax_e.set_ylabel("tracking error [mrad | mm]")
    ax_e.set_xlabel("t [s]")
    ax_q.set_title(f"Computed torque, tuck -> ready: RMS error {rms:.1e} rad")
    OUT.mkdir(parents=True, exist_ok=True)
    png = OUT / "tracking.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    page = wbc.viz.show_log(log, robot, path=OUT / "playback.html", camera="fixed")
    if not wbc.viz.display.headless():
        webbrowser.open(png.resolve().as_uri())
    print(f"figure: {png}\nplayback: {page}")
    return {"rms_rad": rms, "peak_rad": peak, "figure": png, "playback": page}


if __name__ == "__main__":
    main()
