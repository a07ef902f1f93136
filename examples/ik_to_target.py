"""Inverse kinematics to a target, shown in Meshcat.

Fetch's 7-DOF arm reaches a gripper target 0.15 m ahead of and 0.1 m above the "ready" pose:
wbc's racing IK (a damped-pseudoinverse and a ProxQP SQP solver, first answer wins) solves
the torso_lift_link -> gripper_link chain, Pinocchio checks the answer, and the page shows the
robot at the solution with the target as a triad.

    python examples/ik_to_target.py             # opens the page in a browser
    WBC_HEADLESS=1 python examples/ik_to_target.py   # only writes it
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pinocchio as pin

import wbc
import wbc.viz
from wbc.ik import solve

OUT = Path(os.environ.get("WBC_EXAMPLES_OUT", "runs/examples")) / "ik_to_target"


def main() -> Path:
    robot = wbc.load_robot("fetch")
    q_ready = robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0)
    conf = wbc.Configuration(robot, q_ready)

    # The target, in the torso frame (TRAC-IK's convention: the chain's base frame).
    T_world_torso = conf.frame_placement("torso_lift_link")
    T_world_ready = conf.frame_placement("gripper_link")
    T_world_target = pin.SE3(T_world_ready.rotation,
                             T_world_ready.translation + np.array([0.15, 0.0, 0.10]))
    T_torso_target = T_world_torso.actInv(T_world_target)

    result = solve(robot, "torso_lift_link", "gripper_link", T_torso_target,
                   q_seed=robot.group_positions(q_ready, "arm"))
    print(f"IK: success={result.success}, position error {result.error_pos_m:.2e} m, "
          f"rotation error {result.error_rot_rad:.2e} rad, solver {result.solver}")

    q = robot.set_group_positions(q_ready.copy(), "arm", result.q)
    reached = wbc.Configuration(robot, q).frame_placement("gripper_link")
    err = np.linalg.norm(reached.translation - T_world_target.translation)
    print(f"FK check: the gripper is {1e3 * err:.3f} mm from the target")

    page = wbc.viz.show(robot, q, targets={"target": T_world_target}, path=OUT / "view.html")
    print(f"view: {page}")
    return page


if __name__ == "__main__":
    main()
