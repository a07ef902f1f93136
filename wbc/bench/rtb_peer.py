"""The Robotics Toolbox for Python's holistic mobile-manipulation QP on the drive-and-reach path.

Haviland, Suenderhauf and Corke, "A Holistic Approach to Reactive Mobile Manipulation", RA-L 2022,
on a model that ``roboticstoolbox-python`` builds from OUR URDF (``rtb.models.Fetch()`` fetches
another Fetch URDF at import: not used). :func:`rtb_urdf` writes the model's URDF: ours with

* the differential-drive base as two virtual joints in front of base_link, ``base_yaw_virtual``
  (revolute about z) then ``base_x_virtual`` (prismatic along x), at the axle point (midway
  between the wheel joints, on the floor), so that at q = 0 their rates are the base's yaw rate
  omega and forward speed v at the axle: the only motions a rolling differential drive has;
* every joint that is not the torso's or the arm's (wheels, head, fingers) fixed at zero.

The model's joints are then (yaw, x, torso, 7 arm joints). Each tick k, with the virtual joints
re-zeroed (the base's pose kept apart as ``T_world_axle``), the QP in x = (qd (10), delta (6))

    min  1/2 x^T Q x + c^T x
    s.t. J_e(q) qd + delta = nu_e              (gripper twist in its own frame, delta: slack)
         A_damp qd <= b_damp                   (rtb's joint velocity dampers, ps 0.05, pi 0.3,
                                                folded into the bounds: one joint per row)
         -qd_max <= qd <= qd_max, |delta| <= 10

with Q = diag(lambda_q I (base entries / e), I / e), lambda_q = 0.01, e the gripper's distance to
the path's end (floored at 1 cm, as the paper weighs base motion and slack by the distance to the
goal), c = (-k_eps theta_eps, 0, 0, -J_m (the arm's manipulability Jacobian), 0): the paper's
costs (theta_eps: bearing of the gripper from the base, k_eps 0.5). The task twist nu_e is the
body twist that takes the gripper to the path's pose at t_{k+1} in one tick,
log6(T_world_gripper^-1 T_ref(t_{k+1})) / dt (the same discrete tracking law PlaCo's peer uses).
The QP is solved by ProxQP through qpsolvers. The tick (timed) is: the Jacobians, the dampers,
the QP's matrices and its solution; then (untimed) the arm rates are integrated and the base
moves by exp6((v, 0, 0, 0, 0, omega) dt).
"""

from __future__ import annotations

import math
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.bench.drive_and_reach import GRIPPER_FRAME, RATE_HZ, axle_point
from wbc.bench.tracking import TrackedRun
from wbc.configuration import Configuration
from wbc.errors import WbcError
from wbc.planning.cartesian import GripperPath
from wbc.robot import Robot

__all__ = ["VIRTUAL_JOINTS", "HolisticQP", "load_rtb_model", "rtb_urdf", "run_rtb_holistic"]

#: The base's virtual joints, first in the model's q: yaw [rad], forward [m].
VIRTUAL_JOINTS = ("base_yaw_virtual", "base_x_virtual")
_ROOT, _YAW_LINK, _AXLE_LINK = "rtb_world", "rtb_base_yaw", "rtb_axle"
LAMBDA_Q = 0.01     # joint-velocity weight of Q
K_EPS = 0.5         # gain of the base-heading cost
DAMPER_PS = 0.05    # [rad | m] closest approach to a joint limit
DAMPER_PI = 0.3     # [rad | m] distance at which the damper engages
SLACK_MAX = 10.0    # bound on the slack


def _chain_joints(robot: Robot) -> tuple[str, ...]:
    return tuple(robot.groups["torso"].joints) + tuple(robot.groups["arm"].joints)


def rtb_urdf(robot: Robot, out: str | Path) -> Path:
    """Write the toolbox's model of ``robot`` (module docstring) to ``out``."""
    if robot.base is None:
        raise WbcError(f"robot {robot.name!r} has no differential-drive base")
    tree = ET.parse(str(robot.urdf_path))
    root = tree.getroot()
    keep = set(_chain_joints(robot))
    for elem in root.iter("joint"):
        if elem.get("type") != "fixed" and elem.get("name") not in keep:
            elem.set("type", "fixed")
            for tag in ("axis", "limit"):
                for e in elem.findall(tag):
                    elem.remove(e)
    lim = robot.base.limits
    x_axle, y_axle, _ = axle_point(robot)

    def link(name: str) -> None:
        ET.SubElement(root, "link", name=name)

    def joint(name: str, kind: str, parent: str, child: str, xyz: str = "0 0 0",
              axis: str | None = None, limit: dict[str, float] | None = None) -> None:
        j = ET.SubElement(root, "joint", name=name, type=kind)
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=child)
        ET.SubElement(j, "origin", xyz=xyz, rpy="0 0 0")
        if axis is not None:
            ET.SubElement(j, "axis", xyz=axis)
        if limit is not None:
            ET.SubElement(j, "limit", attrib={k: f"{v:g}" for k, v in limit.items()})

    for name in (_ROOT, _YAW_LINK, _AXLE_LINK):
        link(name)
    joint(VIRTUAL_JOINTS[0], "revolute", _ROOT, _YAW_LINK, axis="0 0 1",
          limit={"lower": -math.pi, "upper": math.pi, "effort": 0, "velocity": lim.omega_max})
    joint(VIRTUAL_JOINTS[1], "prismatic", _YAW_LINK, _AXLE_LINK, axis="1 0 0",
          limit={"lower": -10, "upper": 10, "effort": 0, "velocity": lim.v_max})
    joint("rtb_axle_to_base", "fixed", _AXLE_LINK, "base_link", xyz=f"{-x_axle:g} {-y_axle:g} 0")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(str(out), xml_declaration=True, encoding="utf-8")
    return out


def load_rtb_model(robot: Robot):
    """The toolbox's ``Robot`` built from :func:`rtb_urdf` (joints: yaw, x, torso, arm)."""
    import roboticstoolbox as rtb
    from roboticstoolbox.models.URDF.URDFRobot import URDF_file

    with tempfile.TemporaryDirectory(prefix="wbc-rtb-") as tmp:
        urdf = rtb_urdf(robot, Path(tmp) / f"{robot.name}_rtb.urdf")
        elinks, name, _ = URDF_file(str(urdf))
    model = rtb.Robot(elinks, name=name)
    expected = VIRTUAL_JOINTS + _chain_joints(robot)
    names = tuple(lk._joint_name for lk in model.links if lk.isjoint)
    if model.n != len(expected) or set(names) != set(expected):
        raise WbcError(f"the toolbox's model has joints {names}, expected {expected}")
    return model


class HolisticQP:
    """One tick of the holistic QP on the toolbox's model (module docstring).

    Args:
        model: From :func:`load_rtb_model`.
        qd_max: Velocity bound of each of the model's joints, in its joint order.
        dt: Tick [s].
    """

    def __init__(self, model, qd_max: np.ndarray, dt: float):
        self.model = model
        self.n = model.n
        self.qd_max = np.asarray(qd_max, dtype=float)
        self.dt = dt
        self.last_solve_s = float("nan")  # time of the last solve_qp call alone [s]
        self.gripper = model.link_dict[GRIPPER_FRAME]
        # The arm's manipulability: from the first arm joint's link (after yaw, x, torso).
        self.arm_start = [lk for lk in model.links if lk.isjoint][3]

    def solve(self, q: np.ndarray, T_base_gripper: np.ndarray, nu_e: np.ndarray, e: float
              ) -> np.ndarray:
        """Joint rates qd (n,) for the gripper twist ``nu_e`` (its own frame), q with the
        virtual joints at zero; ``e`` the distance to the goal [m]."""
        import qpsolvers

        n = self.n
        J_e = self.model.jacobe(q, end=self.gripper)
        Jm = self.model.jacobm(q, end=self.gripper, start=self.arm_start).reshape(-1)
        e = max(e, 0.01)
        Q = np.eye(n + 6)
        Q[:n, :n] *= LAMBDA_Q
        Q[:2, :2] /= e
        Q[n:, n:] /= e
        A_eq = np.hstack([J_e, np.eye(6)])
        # rtb's dampers are rows +-qd_i <= b_i of one joint each: folded into the bounds (ProxQP
        # reports a damper row that repeats a bound as primal infeasible).
        A_damp, b_damp = self.model.joint_velocity_damper(q, DAMPER_PS, DAMPER_PI, n)
        lb, ub = -self.qd_max.copy(), self.qd_max.copy()
        sign = np.diag(A_damp)
        ub = np.where(sign > 0, np.minimum(ub, b_damp), ub)
        lb = np.where(sign < 0, np.maximum(lb, -b_damp), lb)
        lb = np.minimum(lb, ub)
        c = np.zeros(n + 6)
        c[n - Jm.size:n] = -Jm
        c[0] = -K_EPS * math.atan2(T_base_gripper[1, 3], T_base_gripper[0, 3])
        slack = np.full(6, SLACK_MAX)
        t0 = time.perf_counter()
        x = qpsolvers.solve_qp(Q, c, None, None, A_eq, nu_e, lb=np.concatenate([lb, -slack]),
                               ub=np.concatenate([ub, slack]), solver="proxqp")
        self.last_solve_s = time.perf_counter() - t0
        if x is None or not np.all(np.isfinite(x)):
            raise WbcError("the holistic QP has no solution")
        return x[:n]


def run_rtb_holistic(robot: Robot, path: GripperPath, q0: np.ndarray) -> TrackedRun:
    """Track ``path`` from ``q0`` with the holistic QP (module docstring)."""
    import roboticstoolbox

    model = load_rtb_model(robot)
    names = [lk._joint_name for lk in model.links if lk.isjoint]
    conf = Configuration(robot, q0)
    q = np.array([0.0, 0.0] + [conf.joint(j) for j in names[2:]])
    lim = robot.mobile_base().limits
    vel = robot.velocity_limit
    qd_max = np.array([lim.omega_max, lim.v_max]
                      + [float(vel[robot.joint_v(j)][0]) for j in names[2:]])
    qp = HolisticQP(model, qd_max, 1.0 / RATE_HZ)
    x_axle, y_axle, _ = axle_point(robot)
    T_axle_base = pin.SE3(np.eye(3), np.array([-x_axle, -y_axle, 0.0]))
    T_world_axle = conf.frame_placement("base_link") * T_axle_base.inverse()
    t = path.times(RATE_HZ)
    n, dt = t.size - 1, 1.0 / RATE_HZ
    p_goal = path.position(path.duration)
    tick, solve = np.empty(n), np.empty(n)
    out = {k: np.empty((n + 1, 3)) for k in ("pg", "pb")}
    rot = {k: np.empty((n + 1, 3, 3)) for k in ("Rg", "Rb")}

    def record(i: int, T_world_gripper: pin.SE3) -> None:
        T_world_base = T_world_axle * T_axle_base
        out["pg"][i], rot["Rg"][i] = T_world_gripper.translation, T_world_gripper.rotation
        out["pb"][i], rot["Rb"][i] = T_world_base.translation, T_world_base.rotation

    T_root_gripper = pin.SE3(model.fkine(q, end=qp.gripper).A)
    record(0, T_world_axle * T_root_gripper)
    for k in range(n):
        T_ref = path.pose(t[k + 1])
        t0 = time.perf_counter()
        T_root_gripper = pin.SE3(model.fkine(q, end=qp.gripper).A)
        T_world_gripper = T_world_axle * T_root_gripper
        nu_e = pin.log6(T_world_gripper.actInv(T_ref)).vector / dt
        e = float(np.linalg.norm(p_goal - T_world_gripper.translation))
        qd = qp.solve(q, T_root_gripper.homogeneous, nu_e, e)
        tick[k] = time.perf_counter() - t0
        solve[k] = qp.last_solve_s
        q[2:] += qd[2:] * dt
        T_world_axle = T_world_axle * pin.exp6(pin.Motion(np.array([qd[1], 0, 0]),
                                                          np.array([0, 0, qd[0]])) * dt)
        q[:2] = 0.0  # re-zero the virtual joints
        record(k + 1, T_world_axle * pin.SE3(model.fkine(q, end=qp.gripper).A))
    notes = {"roboticstoolbox": roboticstoolbox.__version__, "qp_solver": "proxqp (qpsolvers)",
             "model_joints": names,
             "qp_solve_median_ms": float(np.median(solve) * 1e3),
             "qp_solve_p95_ms": float(np.percentile(solve, 95) * 1e3)}
    return TrackedRun.from_arrays(tick, out["pg"], rot["Rg"], out["pb"], rot["Rb"], notes)
