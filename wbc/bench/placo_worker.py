"""PlaCo's side of ``wbc bench wbc``: a script run by the PlaCo environment's Python.

placo 0.10.2 pins pin==3.8.0 (wbc needs pin 4), so this file imports neither wbc nor anything
but the standard library, NumPy and placo; :mod:`wbc.bench.placo_peer` runs it as
``.venv-placo/bin/python placo_worker.py`` with a request as JSON on stdin and reads the answer as
JSON on stdout.

Request: ``{"urdf": the URDF with the wheel joints turning about z, "base_frame",
"gripper_frame", "T_world_base" (4x4), "joints" {name: position}, "wheels" {"right", "left",
"radius" [m], "T_world_surface" (4x4)}, "wheel_mode": "hard_wheel_hard_omniwheel" |
"soft_wheels" | "hard_wheels", "dt" [s], "t" (N+1,), "p" (N+1, 3), "R_world_gripper" (3x3)}``.

Model: PlaCo's floating base carries base_link; the two wheel tasks keep the wheels on the
surface rolling without slipping (PlaCo's WheelTask: the contact point of a wheel turning about
its joint's z axis does not slide along the wheel; an omniwheel may slide along its axle). A soft
orientation task (weight 1, roll and pitch only, its target re-levelled at the base's heading
every tick) keeps base_link level, the casters' job on the real robot: without it the base
pitches about the axle (base_link rose 2.3 cm on this path). The gripper follows a frame task
(soft, weight 1) whose target is the path's pose at the next tick; a regularisation task (1e-4)
takes the rest. Joint and velocity limits are on.

Tick k: set the gripper target to the path at t_{k+1} (untimed); then, timed with
time.perf_counter, re-level the base task's target, ``solver.solve(True)`` (PlaCo's QP; True
integrates q) and ``robot.update_kinematics()`` at the new q. Kinematic: the next tick starts
from the integrated q.

Answer: ``{"placo", "pinocchio" (versions), "wheel_mode", "tick_s" (N,), "p_world_gripper",
"R_world_gripper", "p_world_base", "R_world_base" (N+1 samples, rotations as 9 numbers row
major), "solved": false and "error" when the QP failed or returned NaN}``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

WHEEL_MODES = ("hard_wheel_hard_omniwheel", "soft_wheels", "hard_wheels")


def run(req: dict) -> dict:
    """Track the path of ``req`` with PlaCo (module docstring); return the answer dict."""
    import pinocchio
    import placo

    robot = placo.RobotWrapper(req["urdf"], placo.Flags.ignore_collisions)
    for name, value in req["joints"].items():
        robot.set_joint(name, float(value))
    robot.set_T_world_frame(req["base_frame"], np.array(req["T_world_base"]))
    robot.update_kinematics()

    solver = placo.KinematicsSolver(robot)
    solver.dt = float(req["dt"])
    solver.enable_joint_limits(True)
    solver.enable_velocity_limits(True)

    mode = req["wheel_mode"]
    if mode not in WHEEL_MODES:
        raise ValueError(f"wheel_mode must be one of {WHEEL_MODES}, got {mode!r}")
    wheels = req["wheels"]
    T_world_surface = np.array(wheels["T_world_surface"])
    for side, omni in (("right", False), ("left", mode == "hard_wheel_hard_omniwheel")):
        task = solver.add_wheel_task(wheels[side], float(wheels["radius"]), omni)
        task.T_world_surface = T_world_surface
        task.configure(f"{side}_wheel", "soft" if mode == "soft_wheels" else "hard", 1.0)
    # Keep base_link level (roll and pitch): the casters' job. A soft task: the wheel heights
    # already fix the roll, so a hard one would make the equality constraints rank-deficient.
    level = solver.add_orientation_task(req["base_frame"], np.eye(3))
    level.mask.set_axises("xy", "local")
    level.configure("base_level", "soft", 1.0)

    t, p = np.array(req["t"]), np.array(req["p"])
    R_ref = np.array(req["R_world_gripper"])
    effector = solver.add_frame_task(req["gripper_frame"], _pose(R_ref, p[0]))
    effector.configure("gripper", "soft", 1.0, 1.0)
    solver.add_regularization_task(1e-4)

    n = len(t) - 1
    tick = np.empty(n)
    out = {k: np.empty((n + 1, d)) for k, d in (("p_world_gripper", 3), ("R_world_gripper", 9),
                                                 ("p_world_base", 3), ("R_world_base", 9))}

    def record(i: int) -> None:
        for name, frame in (("gripper", req["gripper_frame"]), ("base", req["base_frame"])):
            T = robot.get_T_world_frame(frame)
            out[f"p_world_{name}"][i] = T[:3, 3]
            out[f"R_world_{name}"][i] = T[:3, :3].ravel()

    record(0)
    answer = {"placo": _version("placo"), "pinocchio": pinocchio.__version__,
              "wheel_mode": mode, "solved": True}
    for k in range(n):
        effector.T_world_frame = _pose(R_ref, p[k + 1])
        t0 = time.perf_counter()
        level.R_world_frame = _level(robot.get_T_world_frame(req["base_frame"]))
        try:
            solver.solve(True)
        except RuntimeError as exc:
            answer.update(solved=False, error=f"tick {k}: {exc}")
            break
        robot.update_kinematics()
        tick[k] = time.perf_counter() - t0
        if not np.all(np.isfinite(robot.state.q)):
            answer.update(solved=False, error=f"tick {k}: NaN in PlaCo's solution")
            break
        record(k + 1)
    else:
        k = n
    m = k if not answer["solved"] else n
    answer["tick_s"] = tick[:m].tolist()
    for name, arr in out.items():
        answer[name] = arr[:m + 1].tolist()
    return answer


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _level(T_world_base: np.ndarray) -> np.ndarray:
    """Rz(yaw) of a pose: the same heading, level."""
    yaw = np.arctan2(T_world_base[1, 0], T_world_base[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _version(name: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return None


def main() -> int:
    """Read the request on stdin, write the answer on stdout; exit 0, or 2 on a bad request."""
    try:
        req = json.load(sys.stdin)
    except json.JSONDecodeError as exc:
        print(f"placo_worker: the request on stdin is not JSON: {exc}", file=sys.stderr)
        return 2
    try:
        answer = run(req)
    except (KeyError, ValueError) as exc:
        print(f"placo_worker: bad request: {exc!r}", file=sys.stderr)
        return 2
    json.dump(answer, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
