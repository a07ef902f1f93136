"""Denavit-Hartenberg parameters of a serial chain, derived from the model (never typed in).

Convention: **modified (Craig) DH**. Frame i is attached to link i, its z axis is the axis of
joint i (same sign as the joint's axis, so a positive joint value turns or moves link i the way
the model does) and its origin lies on that axis. Row i of the table holds
``(alpha_{i-1}, a_{i-1}, theta_i, d_i)`` and

    T_{i-1,i}(q_i) = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i),

with ``theta_i = theta_offset_i + q_i`` for a revolute or continuous joint (q_i the angle, also
for continuous joints whose Pinocchio configuration is (cos, sin)), and ``d_i = d + q_i`` for a
prismatic one. ``x_{i-1}`` is the common normal from axis i-1 to axis i, ``a_{i-1}`` its length
[m] and ``alpha_{i-1}`` the angle [rad] from z_{i-1} to z_i about it. The URDF's frames are not
DH frames, so two fixed "dummy" transforms close the chain:

    T_base_tip(q) = T_base_first @ T_{0,1}(q_1) @ ... @ T_{n-1,n}(q_n) @ T_last_tip,

``T_base_first`` = pose of DH frame 0 in the base frame, ``T_last_tip`` = pose of the tip frame
in DH frame n. The table is computed from the joint axes and origins at q = 0.

Free choices (where DH does not fix the frames), all deterministic:

- Frame 0 is the base frame itself when that is representable (z_1 perpendicular to the base's
  x axis and the origin of frame 1 in the plane spanned by x_base and z_1, as for an arm whose
  first axis is the base's z), so ``T_base_first`` is the identity; otherwise frame 0 is frame 1
  at q = 0 (first row all zeros).
- Intersecting consecutive axes (a = 0): ``x_i = +-z_i x z_{i+1} / |z_i x z_{i+1}|``, the sign
  with ``x_i . x_{i-1} >= 0`` (so |theta_offset_i| <= pi/2; ``+`` on a tie). Skew axes have
  ``a_{i-1} > 0``.
- Parallel consecutive axes (the Fetch's roll axes are not, but planar and many industrial arms
  are): the common normal is not unique; we take it through the point where the previous common
  normal meets axis i, so ``d_i = 0``. For a first joint, that point is the foot of the base
  origin on axis 1. Coincident axes take ``x_i = x_{i-1}``.
- The last frame: origin where x_{n-1} meets axis n (d_n = 0), ``x_n = x_{n-1}`` (theta_offset_n
  = 0). The rest goes to ``T_last_tip``.
- A prismatic joint fixes only a direction; its axis line is taken through the joint's origin.

Near-parallel axes (angle < 1e-9 rad but not 0) have a common normal far away and are rejected
when the frames cannot be reproduced to 1e-9.

Example:
    >>> import wbc
    >>> from wbc.dh import dh_table
    >>> table = dh_table(wbc.load_robot("fetch"), "torso_lift_link", "gripper_link")
    >>> T_torso_gripper = table.forward([0.0] * 7)
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError, UnknownNameError, WbcError

CONVENTION = "modified"
_PARALLEL_TOL = 1e-9  # |z_i x z_j| below this: parallel axes
_DISTANCE_TOL = 1e-10  # [m] below this: intersecting / coincident axes
_CHECK_TOL = 1e-9  # the DH frames must reproduce the geometric frames to this
_SNAP = 1e-12  # parameters this close to 0 (or to +-pi for angles) are snapped


@dataclass(frozen=True)
class DHRow:
    """One row of a modified-DH table: the transform from frame i-1 to frame i.

    Attributes:
        joint: Name of joint i.
        theta_offset: theta_i at q_i = 0 [rad] (the constant theta of a prismatic joint).
        d: d_i at q_i = 0 [m] along z_i (the constant d of a revolute joint).
        a: a_{i-1} [m], length of the common normal x_{i-1} from axis i-1 to axis i.
        alpha: alpha_{i-1} [rad], angle from z_{i-1} to z_i about x_{i-1}.
        kind: ``"revolute"`` (also continuous joints) or ``"prismatic"``.
    """

    joint: str
    theta_offset: float
    d: float
    a: float
    alpha: float
    kind: str = "revolute"

    def __post_init__(self) -> None:
        if self.kind not in ("revolute", "prismatic"):
            raise InvalidInputError(f"DHRow.kind: expected 'revolute' or 'prismatic', "
                                    f"got {self.kind!r}")

    def transform(self, q: float) -> np.ndarray:
        """T_{i-1,i}(q) = RotX(alpha) TransX(a) RotZ(theta) TransZ(d) as a 4x4 matrix.

        Args:
            q: Joint value: angle [rad] (revolute, continuous) or displacement [m] (prismatic).
        """
        theta, d = self.theta_offset, self.d
        if self.kind == "prismatic":
            d = d + q
        else:
            theta = theta + q
        return _dh_matrix(self.alpha, self.a, theta, d)


@dataclass(frozen=True)
class DHTable:
    """A modified-DH table of the chain base -> tip plus its two fixed end transforms.

    Attributes:
        convention: Always ``"modified"`` (Craig).
        base: Name of the base frame.
        tip: Name of the tip frame.
        T_base_first: 4x4 pose of DH frame 0 in the base frame (read-only array).
        rows: One :class:`DHRow` per joint, in chain order (base to tip).
        T_last_tip: 4x4 pose of the tip frame in DH frame n (read-only array).
    """

    convention: str
    base: str
    tip: str
    T_base_first: np.ndarray
    rows: tuple[DHRow, ...]
    T_last_tip: np.ndarray

    def __post_init__(self) -> None:
        if self.convention != CONVENTION:
            raise InvalidInputError(f"DHTable.convention: only {CONVENTION!r} is supported, "
                                    f"got {self.convention!r}")
        for name in ("T_base_first", "T_last_tip"):
            T = np.array(getattr(self, name), dtype=float)
            if T.shape != (4, 4):
                raise InvalidInputError(f"DHTable.{name}: expected a 4x4 matrix, got shape "
                                        f"{T.shape}")
            T.setflags(write=False)
            object.__setattr__(self, name, T)
        object.__setattr__(self, "rows", tuple(self.rows))

    @property
    def joints(self) -> tuple[str, ...]:
        """Joint names in chain order."""
        return tuple(r.joint for r in self.rows)

    def forward(self, q_chain: Sequence[float] | np.ndarray) -> np.ndarray:
        """T_base_tip(q) = T_base_first @ prod_i T_{i-1,i}(q_i) @ T_last_tip.

        Args:
            q_chain: One value per row, chain order: angles [rad] for revolute and continuous
                joints, displacements [m] for prismatic ones.

        Returns:
            4x4 pose of the tip frame in the base frame.
        """
        q = np.asarray(q_chain, dtype=float).reshape(-1)
        if q.size != len(self.rows):
            raise InvalidInputError(f"DHTable.forward: expected {len(self.rows)} joint values "
                                    f"({', '.join(self.joints)}), got {q.size}")
        T = np.array(self.T_base_first)
        for row, qi in zip(self.rows, q, strict=True):
            T = T @ row.transform(float(qi))
        return T @ self.T_last_tip

    def to_json(self) -> dict:
        """JSON-able dict ``{convention, base, tip, T_base_first, rows, T_last_tip}``.

        Each row is ``{joint, theta_offset, d, a, alpha}``; a prismatic row also carries
        ``"kind": "prismatic"`` (rows without ``kind`` are revolute).
        """
        rows = []
        for r in self.rows:
            row = {"joint": r.joint, "theta_offset": r.theta_offset, "d": r.d, "a": r.a,
                   "alpha": r.alpha}
            if r.kind != "revolute":
                row["kind"] = r.kind
            rows.append(row)
        return {"convention": self.convention, "base": self.base, "tip": self.tip,
                "T_base_first": self.T_base_first.tolist(), "rows": rows,
                "T_last_tip": self.T_last_tip.tolist()}

    @classmethod
    def from_json(cls, d: Mapping) -> DHTable:
        """Inverse of :meth:`to_json`."""
        try:
            rows = tuple(
                DHRow(joint=str(r["joint"]), theta_offset=float(r["theta_offset"]),
                      d=float(r["d"]), a=float(r["a"]), alpha=float(r["alpha"]),
                      kind=str(r.get("kind", "revolute")))
                for r in d["rows"])
            return cls(convention=str(d["convention"]), base=str(d["base"]), tip=str(d["tip"]),
                       T_base_first=np.array(d["T_base_first"], dtype=float), rows=rows,
                       T_last_tip=np.array(d["T_last_tip"], dtype=float))
        except KeyError as exc:
            raise InvalidInputError(f"DH table JSON: missing field {exc.args[0]!r}") from exc

    def format_table(self) -> str:
        """A readable text table (angles in rad, lengths in m)."""
        lines = [
            f"Modified (Craig) DH parameters, {self.base} -> {self.tip}",
            "T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_offset_i + q_i) "
            "TransZ(d_i)   (prismatic: TransZ(d_i + q_i))",
            f"T_base_first: {_pose_text(self.T_base_first)}",
        ]
        width = max([len("joint")] + [len(r.joint) for r in self.rows])
        lines.append(f"{'i':>2}  {'joint':<{width}}  {'type':<9}  {'alpha[rad]':>11}  "
                     f"{'a[m]':>10}  {'theta_off[rad]':>14}  {'d[m]':>10}")
        for i, r in enumerate(self.rows, start=1):
            alpha, a, theta, d = (_shown(x) for x in (r.alpha, r.a, r.theta_offset, r.d))
            lines.append(f"{i:>2}  {r.joint:<{width}}  {r.kind:<9}  {alpha:>11.6f}  "
                         f"{a:>10.6f}  {theta:>14.6f}  {d:>10.6f}")
        lines.append(f"T_last_tip: {_pose_text(self.T_last_tip)}")
        return "\n".join(lines)


# --------------------------------------------------------------------------- derivation
def chain_joints(model: pin.Model, base: str, tip: str) -> list[int]:
    """Pinocchio joint ids between frame ``base`` and frame ``tip``, base to tip.

    Walks the tree from the tip's joint up to the base frame's joint (excluded).

    Raises:
        UnknownNameError: ``base`` or ``tip`` is not a frame of the model.
        InvalidInputError: ``tip`` is not below ``base``, no joint lies between them, or a
            joint of the chain does not have exactly one DOF.
    """
    fb, ft = _frame_id(model, base), _frame_id(model, tip)
    jb, jt = model.frames[fb].parentJoint, model.frames[ft].parentJoint
    chain = []
    j = jt
    while j != jb and j != 0:
        chain.append(j)
        j = model.parents[j]
    if j != jb:
        raise InvalidInputError(f"frame {tip!r} is not below frame {base!r} in the kinematic "
                                f"tree (no path from {base!r} down to {tip!r})")
    if not chain:
        raise InvalidInputError(f"no joint with a DOF between frames {base!r} and {tip!r}")
    chain.reverse()
    for j in chain:
        if model.joints[j].nv != 1:
            raise InvalidInputError(
                f"joint {model.names[j]!r} ({model.joints[j].shortname()}) has "
                f"{model.joints[j].nv} DOF; a DH chain needs 1-DOF revolute, continuous or "
                f"prismatic joints")
    return chain


def dh_table(robot_or_model, base: str | None = None, tip: str | None = None) -> DHTable:
    """Derive the modified-DH table of the chain ``base`` -> ``tip`` from the model at q = 0.

    Args:
        robot_or_model: A :class:`wbc.robot.Robot` or a ``pin.Model``.
        base: Base frame name (default for a Robot: ``robot.arm_base``).
        tip: Tip frame name (default for a Robot: ``robot.end_effector``).

    Returns:
        The :class:`DHTable`; ``table.forward(q_chain)`` equals Pinocchio's
        ``oMf[base]^-1 oMf[tip]`` with the chain joints at q_chain.

    Raises:
        UnknownNameError: Unknown frame.
        InvalidInputError: Tip not below base, or a chain joint that is not 1-DOF
            revolute/continuous/prismatic (e.g. helical, spherical, planar).
        WbcError: The frames cannot be reproduced to 1e-9 (near-parallel axes).
    """
    model = getattr(robot_or_model, "model", robot_or_model)
    if not isinstance(model, pin.Model):
        raise InvalidInputError(f"dh_table: expected a Robot or pin.Model, got "
                                f"{type(robot_or_model).__name__}")
    if base is None or tip is None:
        if model is robot_or_model:
            raise InvalidInputError("dh_table: base and tip frames are required for a pin.Model")
        base = robot_or_model.arm_base if base is None else base
        tip = robot_or_model.end_effector if tip is None else tip
    chain = chain_joints(model, base, tip)
    kinds, points, axes, T_base_tip0 = _axes_at_zero(model, base, tip, chain)
    frames = _dh_frames(points, axes)
    T_base_first = _first_frame(frames[0])
    rows = []
    T_prev = T_base_first
    for j, kind, F in zip(chain, kinds, frames, strict=True):
        rows.append(_row_between(model.names[j], kind, T_prev, F))
        T_prev = F
    T_last_tip = np.linalg.solve(frames[-1], T_base_tip0)
    T_last_tip[3] = (0.0, 0.0, 0.0, 1.0)
    return DHTable(convention=CONVENTION, base=base, tip=tip, T_base_first=T_base_first,
                   rows=tuple(rows), T_last_tip=T_last_tip)


def _frame_id(model: pin.Model, name: str) -> int:
    if not model.existFrame(name):
        raise UnknownNameError("frame", name, [f.name for f in model.frames])
    return model.getFrameId(name)


def _axes_at_zero(model: pin.Model, base: str, tip: str, chain: list[int]):
    """Each chain joint's kind, a point on its axis and its unit direction, in the base frame at
    q = 0 (the neutral configuration), and T_base_tip at q = 0."""
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)  # also runs forward kinematics
    pin.updateFramePlacements(model, data)
    T_world_base = data.oMf[model.getFrameId(base)]
    T_base_world = T_world_base.inverse()
    kinds, points, axes = [], [], []
    for j in chain:
        # The joint's own column of its LOCAL Jacobian is its motion subspace S = (v; w) in
        # the joint frame: a revolute joint has v = 0 (its axis passes through the frame's
        # origin), a prismatic joint w = 0.
        J = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)
        S = np.reshape(J, (6, model.nv))[:, model.joints[j].idx_v]  # (6,) when nv = 1
        lin, ang = S[:3], S[3:]
        T_base_joint = T_base_world * data.oMi[j]
        if np.linalg.norm(ang) > 1e-12 and np.linalg.norm(lin) < 1e-12:
            kinds.append("revolute")
            direction = ang
        elif np.linalg.norm(lin) > 1e-12 and np.linalg.norm(ang) < 1e-12:
            kinds.append("prismatic")
            direction = lin
        else:
            raise InvalidInputError(
                f"joint {model.names[j]!r} ({model.joints[j].shortname()}) is neither a pure "
                f"rotation nor a pure translation; DH needs revolute or prismatic joints")
        axis = T_base_joint.rotation @ direction
        axes.append(axis / np.linalg.norm(axis))
        points.append(np.array(T_base_joint.translation))
    T_base_tip = (T_base_world * data.oMf[model.getFrameId(tip)]).homogeneous
    return kinds, points, axes, np.array(T_base_tip)


def _perpendicular(z: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """Unit vector perpendicular to z, closest to ``hint`` (base y if hint is along z)."""
    x = hint - (hint @ z) * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 1.0, 0.0]) - z[1] * z
    return x / np.linalg.norm(x)


def _frame(origin: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    x = x - (x @ z) * z
    x = x / np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, origin
    return T


def _dh_frames(points: list[np.ndarray], axes: list[np.ndarray]) -> list[np.ndarray]:
    """Frames 1..n (4x4 in the base frame at q = 0): z_i along axis i, x_i along the common
    normal to axis i+1, origin at its foot on axis i (free choices: see the module docstring)."""
    n = len(axes)
    frames = []
    # h: the point where the previous common normal x_{i-1} meets axis i. For the first joint,
    # the foot of the base origin on axis 1.
    z0 = axes[0]
    h = points[0] - (points[0] @ z0) * z0
    x_prev = _perpendicular(z0, np.array([1.0, 0.0, 0.0]))
    for i in range(n):
        z = axes[i]
        if i == n - 1:
            frames.append(_frame(h, x_prev, z))
            break
        p, p_next, z_next = points[i], points[i + 1], axes[i + 1]
        cross = np.cross(z, z_next)
        s = np.linalg.norm(cross)
        if s < _PARALLEL_TOL:  # parallel: normal through h (d_i = 0)
            w = p_next - h
            perp = w - (w @ z) * z
            dist = np.linalg.norm(perp)
            if dist < _DISTANCE_TOL:  # coincident lines
                origin, x, h_next = h, x_prev, h
            else:
                origin, x, h_next = h, perp / dist, h + perp
        else:  # skew or intersecting: the unique common normal
            n_hat = cross / s
            w = p_next - p
            t_here = np.cross(w, z_next) @ cross / s**2
            t_next = np.cross(w, z) @ cross / s**2
            origin = p + t_here * z
            h_next = p_next + t_next * z_next
            a = w @ n_hat
            if abs(a) >= _DISTANCE_TOL:  # skew: x_i points from axis i to axis i+1 (a > 0)
                x = np.sign(a) * n_hat
            else:  # intersecting: the sign that keeps |theta_i| <= pi/2 (x_i . x_{i-1} >= 0)
                x = -n_hat if n_hat @ x_prev < -1e-12 else n_hat
        frames.append(_frame(origin, x, z))
        x_prev, h = frames[-1][:3, 0], h_next
    return frames


def _first_frame(F1: np.ndarray) -> np.ndarray:
    """Frame 0: the base frame when frame 1 is one DH step from it, else frame 1 at q = 0."""
    x_base = np.array([1.0, 0.0, 0.0])
    z1, o1 = F1[:3, 2], F1[:3, 3]
    if abs(x_base @ z1) < _SNAP and abs(o1 @ np.cross(x_base, z1)) < _SNAP:
        return np.eye(4)
    return np.array(F1)


def _row_between(joint: str, kind: str, T_prev: np.ndarray, T_this: np.ndarray) -> DHRow:
    """Read (alpha, a, theta, d) off T_{i-1,i} = T_prev^-1 T_this and check they reproduce it.

    R = RotX(alpha) RotZ(theta), p = (a, -sin(alpha) d, cos(alpha) d).
    """
    T = np.linalg.solve(T_prev, T_this)
    R, p = T[:3, :3], T[:3, 3]
    alpha = _snap_angle(np.arctan2(-R[1, 2], R[2, 2]))
    theta = _snap_angle(np.arctan2(-R[0, 1], R[0, 0]))
    a, d = _snap(float(p[0])), _snap(float(p @ R[:, 2]))
    err = np.abs(_dh_matrix(alpha, a, theta, d) - T).max()
    if err > _CHECK_TOL:
        raise WbcError(f"joint {joint!r}: the DH frames could not be built to {_CHECK_TOL} "
                       f"(residual {err:.2e}); its axis is nearly but not exactly parallel to "
                       f"the previous one")
    return DHRow(joint=joint, theta_offset=theta, d=d, a=a, alpha=alpha, kind=kind)


def _snap(x: float) -> float:
    return 0.0 if abs(x) < _SNAP else float(x)


def _snap_angle(x: float) -> float:
    if abs(abs(x) - np.pi) < _SNAP:
        return float(np.pi)
    return _snap(x)


def _dh_matrix(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st, 0.0, a],
                     [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d],
                     [0.0, 0.0, 0.0, 1.0]])


def _shown(x: float) -> float:
    """The value x rounded for a 6-decimal display: no "-0.000000"."""
    return 0.0 if abs(x) < 5e-7 else float(x)


def _pose_text(T: np.ndarray) -> str:
    xyz = np.asarray(T)[:3, 3] + 0.0
    rpy = pin.rpy.matrixToRpy(np.asarray(T)[:3, :3])
    xyz[np.abs(xyz) < 5e-7] = 0.0  # no "-0.000000" in the text
    rpy[np.abs(rpy) < 5e-7] = 0.0
    return (f"xyz = ({xyz[0]:.6f}, {xyz[1]:.6f}, {xyz[2]:.6f}) m, "
            f"rpy = ({rpy[0]:.6f}, {rpy[1]:.6f}, {rpy[2]:.6f}) rad")


# --------------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> int:
    """``wbc dh ROBOT [--base B] [--tip T] [--json]``: print a robot's DH table."""
    parser = argparse.ArgumentParser(
        prog="wbc dh", description="Modified (Craig) DH table of a robot's arm, derived from its "
                                   "model.")
    parser.add_argument("robot", help="robot name (fetch, tiago), robot.yaml or URDF path")
    parser.add_argument("--base", help="base frame (default: the robot's arm_base)")
    parser.add_argument("--tip", help="tip frame (default: the robot's end_effector)")
    parser.add_argument("--json", action="store_true", help="print the table as JSON")
    args = parser.parse_args(argv)
    from wbc.robot import load_robot

    try:
        robot = load_robot(args.robot)
        table = dh_table(robot, args.base, args.tip)
    except WbcError as exc:
        print(f"wbc dh: {exc}", file=sys.stderr)
        return 2
    print(_json_text(table.to_json()) if args.json else table.format_table())
    return 0


def _json_text(d: dict) -> str:
    """JSON with two-space indents and each innermost list (a matrix row) on one line."""
    text = json.dumps(d, indent=2)
    return re.sub(r"\[\s*([^\[\]{}\"]*?)\s*\]",
                  lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
