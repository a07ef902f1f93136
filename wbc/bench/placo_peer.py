"""PlaCo on the drive-and-reach path, run in its own environment (``.venv-placo``).

placo 0.10.2 pins pin==3.8.0 and cmeel-urdfdom 4.0.1, wbc needs pin 4: PlaCo cannot share the
project's environment. ``make bench-wbc`` creates ``.venv-placo`` with placo in it (only that
target does; ``make test`` does not); :func:`run_placo` writes PlaCo's copy of the URDF, sends
the path to :mod:`wbc.bench.placo_worker` running in that environment as JSON on stdin, and reads
its answer (tick times, gripper and base poses) as JSON on stdout.

PlaCo's WheelTask takes the axle as the wheel joint's z axis; Fetch's wheels turn about y, so
PlaCo gets a copy of our URDF with the wheel joint frames rotated (:func:`placo_urdf`, the robot
unchanged). Two coaxial hard wheel tasks make PlaCo's QP rank-deficient and soft wheel tasks let
the base slide sideways, so the default is one hard wheel (right) and one hard omniwheel (left):
``wheel_mode`` selects the others, for measuring.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from wbc.bench.drive_and_reach import GRIPPER_FRAME, RATE_HZ
from wbc.bench.tracking import TrackedRun
from wbc.bench.urdf_axes import joints_about_z
from wbc.configuration import Configuration
from wbc.errors import WbcError
from wbc.planning.cartesian import GripperPath
from wbc.robot import BASE_JOINT, Robot

__all__ = ["PLACO_PYTHON_ENV", "PlacoUnavailable", "placo_python", "placo_urdf", "run_placo"]

#: Environment variable naming the PlaCo environment's Python (default ``.venv-placo/bin/python``
#: of the checkout).
PLACO_PYTHON_ENV = "WBC_PLACO_PYTHON"
_WORKER = Path(__file__).with_name("placo_worker.py")
_TIMEOUT_S = 600.0


class PlacoUnavailable(WbcError):
    """The PlaCo environment is missing (``make bench-wbc`` creates it)."""


def placo_python() -> Path:
    """The PlaCo environment's Python: ``$WBC_PLACO_PYTHON``, else ``.venv-placo/bin/python`` at
    the root of the checkout this module is in.

    Raises:
        PlacoUnavailable: It does not exist.
    """
    env = os.environ.get(PLACO_PYTHON_ENV)
    python = Path(env) if env else Path(__file__).resolve().parents[2] / ".venv-placo/bin/python"
    if not python.is_file():
        raise PlacoUnavailable(f"no PlaCo environment at {python} (`make bench-wbc` creates "
                               f".venv-placo; or set {PLACO_PYTHON_ENV})")
    return python


def placo_urdf(robot: Robot, out: str | Path) -> Path:
    """Write PlaCo's copy of the robot's URDF (wheel joints turning about z) to ``out``."""
    if robot.base is None:
        raise WbcError(f"robot {robot.name!r} has no differential-drive base")
    return joints_about_z(robot.urdf_path, (robot.base.right_wheel, robot.base.left_wheel), out)


def _request(robot: Robot, path: GripperPath, q0: np.ndarray, urdf: Path, wheel_mode: str
             ) -> dict:
    conf = Configuration(robot, q0)
    joints = {j: conf.joint(j) for j in robot.joint_names if j != BASE_JOINT}
    T_world_base = conf.frame_placement("base_link")
    m = robot.model
    # The wheel centres sit at the joint origins; the floor is one radius below them.
    base = robot.mobile_base()
    r = base.wheel_radius
    z_hub = m.jointPlacements[m.getJointId(base.right_wheel)].translation[2]
    T_world_surface = np.eye(4)
    T_world_surface[2, 3] = T_world_base.translation[2] + z_hub - r
    t = path.times(RATE_HZ)
    return {
        "urdf": str(urdf),
        "base_frame": "base_link",
        "gripper_frame": GRIPPER_FRAME,
        "T_world_base": T_world_base.homogeneous.tolist(),
        "joints": joints,
        "wheels": {"right": base.right_wheel, "left": base.left_wheel, "radius": r,
                   "T_world_surface": T_world_surface.tolist()},
        "wheel_mode": wheel_mode,
        "dt": 1.0 / RATE_HZ,
        "t": t.tolist(),
        "p": path.position(t).tolist(),
        "R_world_gripper": path.R_world_frame.tolist(),
    }


def run_placo(robot: Robot, path: GripperPath, q0: np.ndarray, *,
              wheel_mode: str = "hard_wheel_hard_omniwheel", python: Path | None = None
              ) -> TrackedRun:
    """Track ``path`` from ``q0`` with PlaCo in its environment (module docstring).

    Returns:
        The run; ``notes`` holds placo's and its pinocchio's versions, the wheel mode and, if the
        QP failed part-way, ``error`` (the run then stops at that tick).

    Raises:
        PlacoUnavailable: No PlaCo environment.
        WbcError: The worker failed or answered something that is not a run.
    """
    python = placo_python() if python is None else python
    with tempfile.TemporaryDirectory(prefix="wbc-placo-") as tmp:
        urdf = placo_urdf(robot, Path(tmp) / f"{robot.name}_wheels_about_z.urdf")
        req = _request(robot, path, q0, urdf, wheel_mode)
        try:
            proc = subprocess.run([str(python), str(_WORKER)], input=json.dumps(req),
                                  capture_output=True, text=True, timeout=_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            raise WbcError(f"PlaCo worker: no answer within {_TIMEOUT_S:g} s") from None
    if proc.returncode != 0:
        raise WbcError(f"PlaCo worker exited {proc.returncode}: {proc.stderr.strip()[-2000:]}")
    try:
        ans = json.loads(proc.stdout)
    except json.JSONDecodeError as exc:
        raise WbcError(f"PlaCo worker: its answer is not JSON: {exc}") from None
    notes = {k: ans[k] for k in ("placo", "pinocchio", "wheel_mode") if k in ans}
    if not ans.get("solved", False):
        notes["error"] = ans.get("error", "unknown failure")
    return TrackedRun.from_arrays(ans["tick_s"], ans["p_world_gripper"], ans["R_world_gripper"],
                                  ans["p_world_base"], ans["R_world_base"], notes)
