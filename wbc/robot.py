"""The robot: a URDF plus a ``robot.yaml`` become one Pinocchio model with a planar base.

The full model is the URDF's tree with a planar root joint ``base`` (x, y, yaw) between the world
and the URDF's root link. Pinocchio stores that joint as q = (x, y, cos(yaw), sin(yaw)) (nq=4)
and v = (v_x, v_y, omega) expressed in the base frame (nv=3). Continuous joints likewise have
nq=2 (cos, sin) and nv=1, so the q and v indices of a joint differ: use :class:`JointGroup`'s
``idx_q`` / ``idx_v`` or :meth:`Robot.joint_q` rather than counting.

``robot.yaml`` holds what URDF cannot: joint groups, end-effector frame, wheel geometry, base
limits, named poses keyed by joint name, default gains. Its fields are documented in
``robots/fetch/robot.yaml``.

Example:
    >>> import wbc
    >>> robot = wbc.load_robot("fetch")
    >>> q = robot.pose("tuck")
    >>> T_world_gripper = wbc.Configuration(robot, q).frame_placement("gripper_link")
"""

from __future__ import annotations

import importlib.metadata
import importlib.resources
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from wbc import checks
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.yaml_io import FieldReader, load_mapping, show

BASE_JOINT = "base"  # name of the planar root joint in the full model


class RobotDescriptionError(InvalidInputError):
    """A robot.yaml (or the URDF it names) is missing, malformed or inconsistent."""


@dataclass(frozen=True)
class JointGroup:
    """Named joints of the full model with their configuration and velocity indices.

    Attributes:
        name: Group name, e.g. ``"arm"``.
        joints: Joint names in group order.
        idx_q: For each joint, the index of its first entry in q (a continuous joint has two).
        idx_v: For each joint, its index in v.
        nq: Total configuration size of the group's joints.
    """

    name: str
    joints: tuple[str, ...]
    idx_q: np.ndarray
    idx_v: np.ndarray
    nq: int

    @property
    def nv(self) -> int:
        """Velocity size of the group: one rate per joint."""
        return len(self.joints)


def wheel_speeds(v, omega, wheel_radius: float, wheel_separation: float) -> np.ndarray:
    """Rolling speeds of the wheels of a differential drive, ``[w_right, w_left]`` [rad/s].

        w_r = (v + omega b/2) / r,   w_l = (v - omega b/2) / r

    with v the forward speed at the axle's midpoint [m/s], omega the yaw rate [rad/s] (positive
    counter-clockwise, REP-103), r the wheel radius and b the wheel separation [m]. A positive
    rolling speed drives the base forward. Arrays broadcast; the last axis is (right, left).
    """
    if not (np.isscalar(v) and np.isscalar(omega)):  # the scalar path stays cheap (1 kHz loops)
        v, omega = np.asarray(v, dtype=float), np.asarray(omega, dtype=float)
    half = 0.5 * wheel_separation * omega
    w_r, w_l = (v + half) / wheel_radius, (v - half) / wheel_radius
    return np.stack([w_r, w_l], axis=-1) if np.ndim(w_r) else np.array([w_r, w_l])


def axle_pose(pose, axle_offset: float) -> np.ndarray:
    """The pose (x, y, yaw) of the axle's midpoint on the floor from base_link's [m, rad]:
    ``p_axle = p_base + d (cos yaw, sin yaw)``, d = axle_offset [m] (the axle ahead of base_link).
    Arrays of poses broadcast (last axis)."""
    pose = np.asarray(pose, dtype=float)
    yaw = pose[..., 2]
    return np.stack([pose[..., 0] + axle_offset * np.cos(yaw),
                     pose[..., 1] + axle_offset * np.sin(yaw), yaw], axis=-1)


def base_link_pose(pose_axle, axle_offset: float) -> np.ndarray:
    """Inverse of :func:`axle_pose`: base_link's (x, y, yaw) from the axle midpoint's."""
    return axle_pose(pose_axle, -axle_offset)


@dataclass(frozen=True)
class DiffDriveLimits:
    """Kinematic limits of a differential-drive base and the wheel geometry they depend on.

    Wheel speeds are the rolling speeds of :func:`wheel_speeds`, ``[w_right, w_left]``.

    Attributes:
        v_max: Forward speed limit [m/s].
        a_max: Forward acceleration limit [m/s^2].
        omega_max: Yaw rate limit [rad/s].
        alpha_max: Yaw acceleration limit [rad/s^2].
        wheel_radius: r [m].
        wheel_separation: b, distance between the wheel contact points [m].
        wheel_speed_max: Limit on each wheel's speed |v +- omega b/2| / r [rad/s].
        lateral_accel_max: Optional centripetal acceleration limit ``|kappa| v^2`` [m/s^2].
    """

    v_max: float
    a_max: float
    omega_max: float
    alpha_max: float
    wheel_radius: float
    wheel_separation: float
    wheel_speed_max: float
    lateral_accel_max: float | None = None

    def __post_init__(self) -> None:
        names = ["v_max", "a_max", "omega_max", "alpha_max", "wheel_radius",
                 "wheel_separation", "wheel_speed_max"]
        if self.lateral_accel_max is not None:
            names.append("lateral_accel_max")
        for name in names:
            value = getattr(self, name)
            ok = (isinstance(value, (int, float, np.floating)) and not isinstance(value, bool)
                  and np.isfinite(value) and value > 0)
            if not ok:
                raise InvalidInputError(f"DiffDriveLimits.{name}: expected a positive number, "
                                        f"got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def omega_turn_max(self) -> float:
        """Largest yaw rate of a turn in place [rad/s]: ``min(omega_max, 2 r w_max / b)``."""
        return min(self.omega_max,
                   2.0 * self.wheel_radius * self.wheel_speed_max / self.wheel_separation)

    def wheel_speeds(self, v, omega) -> np.ndarray:
        """``[w_right, w_left]`` rolling speeds [rad/s] (:func:`wheel_speeds`)."""
        return wheel_speeds(v, omega, self.wheel_radius, self.wheel_separation)


@dataclass(frozen=True)
class DiffDriveBase:
    """A differential-drive base: its wheel joints, footprint and limits.

    The wheel geometry (radius, separation) is stored once, in :attr:`limits`.

    Attributes:
        right_wheel: Name of the right wheel's joint (at -y in the base frame).
        left_wheel: Name of the left wheel's joint (at +y).
        footprint_radius: Radius of a disc covering the base [m], for grid inflation.
        support_polygon: Floor contact points (x, y) [m] in the base frame (drive wheels and
            casters), whose convex hull the zero-moment point must stay in; empty if unknown.
        limits: The base's :class:`DiffDriveLimits` (with r and b).
        right_sign: +1 when a positive right-wheel joint rate drives the base forward, else -1.
        left_sign: The same for the left wheel.
        axle_offset: d, how far the wheels' contact line (below the axle's midpoint) lies ahead
            of base_link's origin along base_link's x [m] (Fetch: 1.2914 mm, the wheel joints'
            x). The no-slip constraint holds on that line: base_link itself moves sideways at
            v_y = -d omega (:mod:`wbc.kinematics`).
    """

    right_wheel: str
    left_wheel: str
    footprint_radius: float
    limits: DiffDriveLimits
    support_polygon: tuple[tuple[float, float], ...] = ()
    right_sign: float = 1.0
    left_sign: float = 1.0
    axle_offset: float = 0.0

    @property
    def wheel_radius(self) -> float:
        """Wheel radius r [m]."""
        return self.limits.wheel_radius

    @property
    def wheel_separation(self) -> float:
        """Wheel separation b [m] (distance between the wheel contact points)."""
        return self.limits.wheel_separation

    def wheel_speeds(self, v: float | np.ndarray, omega: float | np.ndarray) -> np.ndarray:
        """The wheel JOINT rates ``[right, left]`` [rad/s] of the base twist: the rolling speeds
        of :func:`wheel_speeds` times each joint's sign (its axis along +y or -y)."""
        signs = np.array([self.right_sign, self.left_sign])
        return signs * wheel_speeds(v, omega, self.wheel_radius, self.wheel_separation)

    def twist_from_wheel_speeds(self, w_right, w_left) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`wheel_speeds`: ``(v [m/s], omega [rad/s])`` from joint rates."""
        u_r = self.right_sign * np.asarray(w_right) * self.wheel_radius
        u_l = self.left_sign * np.asarray(w_left) * self.wheel_radius
        return 0.5 * (u_r + u_l), (u_r - u_l) / self.wheel_separation

    def axle_pose(self, pose) -> np.ndarray:
        """The axle midpoint's pose from base_link's (:func:`axle_pose`)."""
        return axle_pose(pose, self.axle_offset)

    def base_link_pose(self, pose_axle) -> np.ndarray:
        """base_link's pose from the axle midpoint's (:func:`base_link_pose`)."""
        return base_link_pose(pose_axle, self.axle_offset)


@dataclass(frozen=True)
class GripperSpec:
    """Parallel gripper: finger joints, force limit, pad geometry.

    Attributes:
        fingers: The finger joints (right at +y of the gripper frame, left at -y).
        max_effort: Force limit per finger [N].
        finger_pad_offset: |y| of a pad's inner face at the finger's zero position [m].
        pad_size: The inner face's (length along the gripper's x, height along z) [m], centred
            on the gripper frame's x-z origin.
    """

    fingers: tuple[str, ...]
    max_effort: float  # [N] per finger
    finger_pad_offset: float = 0.0  # [m] |y| of a finger's zero position in the gripper frame
    pad_size: tuple[float, float] = (0.06, 0.03)  # [m]


@dataclass(frozen=True)
class ManipulationSpec:
    """How this robot picks and places (robot.yaml ``manipulation``); distances in [m].

    Attributes:
        reach_distance: Horizontal distance base_link -> object that a pick's standoff aims for.
        shoulder_above_object: Height of the shoulder (the arm's second joint) above the object
            that the torso lift aims for: a comfortable elbow-up horizontal reach.
        p_base_stow: Carry position of the gripper in base_link with the torso at 0 (x, y, z);
            the torso lift adds to z.
        pre_grasp_distance: Back from the grasp along the approach axis.
        lift_height: Lift of a grasped object off its support.
        retreat_distance: Back out of a shelf after a pick.
        place_retreat_distance: Back away from a zone after a release.
    """

    reach_distance: float
    shoulder_above_object: float
    p_base_stow: tuple[float, float, float]
    pre_grasp_distance: float
    lift_height: float
    retreat_distance: float
    place_retreat_distance: float


@dataclass
class Robot:
    """A mobile manipulator: the full Pinocchio model and its description.

    Build it with :func:`load_robot`. Attributes not documented here are read-only views of the
    robot.yaml fields.

    Attributes:
        name: Robot name.
        model: Pinocchio model of the whole robot, planar root joint ``base`` first.
        urdf_path: The URDF the model came from.
        description_path: The robot.yaml (None when built from a bare URDF).
        groups: Joint groups by name (``base`` holds the wheel joints).
        base: The differential-drive base, or None for a fixed-base model.
        end_effector: End-effector frame name.
        arm_base: Frame the arm chain starts from (IK base).
        poses: Named poses, each {joint name: position}.
        gains: Default controller gains as read from robot.yaml.
        gripper: The gripper's fingers and effort limit, if any.
        manipulation: How it picks and places (:class:`ManipulationSpec`), if it can.
        allowed_collisions: Link pairs the self-collision check skips (robot.yaml
            ``collision.allowed_pairs``: adjacent links and pairs that can never meet), each a
            sorted (link_a, link_b); None when robot.yaml has no reviewed ``collision:`` block
            (the robot is then not checked against itself).
    """

    name: str
    model: pin.Model = field(repr=False)
    urdf_path: Path
    description_path: Path | None
    groups: dict[str, JointGroup]
    base: DiffDriveBase | None
    end_effector: str
    arm_base: str
    poses: dict[str, dict[str, float]]
    gains: dict[str, Any]
    gripper: GripperSpec | None
    manipulation: ManipulationSpec | None = None
    allowed_collisions: frozenset[tuple[str, str]] | None = None

    # ----------------------------------------------------------------- sizes and names
    @cached_property
    def tracked_joints(self) -> tuple[str, ...]:
        """The joints a joint-space controller tracks: every joint of the robot.yaml groups
        except the base's wheels and the gripper's fingers, in group order."""
        skip = set(self.groups["base"].joints) if "base" in self.groups else set()
        if self.gripper is not None:
            skip |= set(self.gripper.fingers)
        out: list[str] = []
        for group in self.groups.values():
            out += [j for j in group.joints if j not in skip and j not in out]
        return tuple(out)

    @property
    def nq(self) -> int:
        """Size of the model's configuration q (a planar base and a continuous joint take 4 and
        2 entries)."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of the model's velocity v (the tangent space of q)."""
        return self.model.nv

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the model's joints with at least one DOF, base first, in model order."""
        return tuple(self.model.names[j] for j in range(1, self.model.njoints))

    def joint_id(self, joint: str) -> int:
        """Pinocchio joint id; raises :class:`UnknownNameError` listing the valid joints."""
        checks.name("joint", joint)
        if not self.model.existJointName(joint) or joint == "universe":
            raise UnknownNameError("joint", joint, self.joint_names)
        return self.model.getJointId(joint)

    def joint_q(self, joint: str) -> slice:
        """Slice of q holding ``joint`` (two entries for a continuous joint)."""
        j = self.model.joints[self.joint_id(joint)]
        return slice(j.idx_q, j.idx_q + j.nq)

    def joint_v(self, joint: str) -> slice:
        """Slice of v holding ``joint``."""
        j = self.model.joints[self.joint_id(joint)]
        return slice(j.idx_v, j.idx_v + j.nv)

    def is_continuous(self, joint: str) -> bool:
        """True for a revolute joint without limits (nq=2, nv=1)."""
        j = self.model.joints[self.joint_id(joint)]
        return j.nq == 2 and j.nv == 1

    def frame_id(self, frame: str) -> int:
        """Pinocchio frame id; raises :class:`UnknownNameError` listing the valid frames."""
        checks.name("frame", frame)
        if not self.model.existFrame(frame):
            raise UnknownNameError("frame", frame, [f.name for f in self.model.frames])
        return self.model.getFrameId(frame)

    def group(self, name: str) -> JointGroup:
        """A joint group by name."""
        if name not in self.groups:
            raise UnknownNameError("joint group", name, self.groups)
        return self.groups[name]

    # ----------------------------------------------------------------- configurations
    def neutral(self) -> np.ndarray:
        """Neutral configuration: base at the origin facing +x, every joint at 0 or its
        nearest limit."""
        q = pin.neutral(self.model)
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for name in self.joint_names:
            j = self.model.joints[self.model.getJointId(name)]
            if j.nq == 1:
                q[j.idx_q] = np.clip(q[j.idx_q], lo[j.idx_q], hi[j.idx_q])
        return q

    def random_configuration(self, rng: np.random.Generator, group: str | None = None
                             ) -> np.ndarray:
        """A configuration drawn uniformly within the joint limits (continuous joints in
        [-pi, pi]); the base stays at the neutral pose. With ``group``, only that group's joints
        are drawn and the others stay neutral.

        Args:
            rng: The random generator (seeded by the caller: wbc draws nothing unseeded).
            group: Optional joint group name.
        """
        checks.instance_of("rng", rng, np.random.Generator, " (np.random.default_rng(seed))")
        q = self.neutral()
        joints = self.group(group).joints if group else self.joint_names[1:]
        lo, hi = self.position_limits
        for name in joints:
            sl = self.joint_q(name)
            if sl.stop - sl.start == 2:
                self.set_joint(q, name, rng.uniform(-np.pi, np.pi))
            elif np.isfinite(lo[sl.start]) and np.isfinite(hi[sl.start]):
                q[sl.start] = rng.uniform(lo[sl.start], hi[sl.start])
        return q

    def set_joint(self, q: np.ndarray, joint: str, value: float) -> None:
        """Write one joint's position [rad or m] into q in place (angle for continuous)."""
        if joint == BASE_JOINT:
            raise InvalidInputError("the base is a planar joint: use with_base_pose(q, x, y, yaw)")
        if not isinstance(q, np.ndarray) or q.shape != (self.model.nq,):
            raise InvalidInputError(f"set_joint: q must be a numpy array of shape "
                                    f"({self.model.nq},) (it is written in place), got "
                                    f"{type(q).__name__} {np.shape(q)}")
        value = checks.finite_scalar(f"set_joint: the value of {joint!r}", value)
        sl = self.joint_q(joint)
        if sl.stop - sl.start == 2:
            q[sl] = (np.cos(value), np.sin(value))
        else:
            q[sl.start] = value

    def get_joint(self, q: np.ndarray, joint: str) -> float:
        """One joint's position (angle in (-pi, pi] for a continuous joint)."""
        if joint == BASE_JOINT:
            raise InvalidInputError("the base is a planar joint: use base_pose(q)")
        q = self._q_of(q, "get_joint")
        sl = self.joint_q(joint)
        if sl.stop - sl.start == 2:
            return float(np.arctan2(q[sl.start + 1], q[sl.start]))
        return float(q[sl.start])

    def configuration(self, positions: Mapping[str, float], q: np.ndarray | None = None
                      ) -> np.ndarray:
        """A full q with the named joints set (keyed by joint name); others from ``q`` or
        neutral."""
        if not isinstance(positions, Mapping):
            raise InvalidInputError(f"configuration: positions must be a mapping {{joint: "
                                    f"position}}, got {type(positions).__name__}")
        out = self.neutral() if q is None else checks.finite_vector("configuration: q", q,
                                                                    self.model.nq)
        for joint, value in positions.items():
            self.set_joint(out, joint, value)
        return out

    def pose(self, name: str, q: np.ndarray | None = None) -> np.ndarray:
        """Full q in the named pose (``tuck``, ``ready``, ``home``...)."""
        if name not in self.poses:
            raise UnknownNameError("pose", name, self.poses)
        return self.configuration(self.poses[name], q)

    def group_positions(self, q: np.ndarray, group: str) -> np.ndarray:
        """The group's joint positions as a vector in group order (angles for continuous)."""
        q = self._q_of(q, "group_positions")
        return np.array([self.get_joint(q, j) for j in self.group(group).joints])

    def set_group_positions(self, q: np.ndarray, group: str, values) -> np.ndarray:
        """A copy of q with the group's joints set from ``values`` (group order)."""
        joints = self.group(group).joints
        values = checks.finite_vector(f"set_group_positions: values of {group!r}", values,
                                      len(joints))
        out = checks.finite_vector("set_group_positions: q", q, self.model.nq)
        for joint, value in zip(joints, values, strict=True):
            self.set_joint(out, joint, value)
        return out

    # ----------------------------------------------------------------- base pose
    def mobile_base(self) -> DiffDriveBase:
        """The differential-drive base, for code that needs one (planning, base control).

        Raises:
            InvalidInputError: The robot has no mobile base (``base:`` absent in robot.yaml).
        """
        if self.base is None:
            raise InvalidInputError(f"robot {self.name!r} has no mobile base (no 'base:' "
                                    "section in its robot.yaml)")
        return self.base

    @cached_property
    def base_indices(self) -> tuple[int, int]:
        """``(iq, iv)``: where the planar base's (x, y, cos yaw, sin yaw) start in q and its
        body twist (v_x, v_y, omega) in v."""
        return self.joint_q(BASE_JOINT).start, self.joint_v(BASE_JOINT).start

    def base_pose(self, q: np.ndarray) -> np.ndarray:
        """``(x [m], y [m], yaw [rad])`` of base_link in the world."""
        sl = self.joint_q(BASE_JOINT)
        x, y, c, s = checks.finite_vector("base_pose: q's base entries",
                                          self._q_of(q, "base_pose")[sl], 4)
        return np.array([x, y, np.arctan2(s, c)])

    def with_base_pose(self, q: np.ndarray, x: float, y: float, yaw: float) -> np.ndarray:
        """A copy of q with the base at (x, y, yaw) in the world."""
        out = np.array(self._q_of(q, "with_base_pose"), dtype=float)
        x, y, yaw = (checks.finite_scalar(f"with_base_pose: {k}", v)
                     for k, v in (("x", x), ("y", y), ("yaw", yaw)))
        out[self.joint_q(BASE_JOINT)] = (x, y, np.cos(yaw), np.sin(yaw))
        return out

    def _q_of(self, q: Any, where: str) -> np.ndarray:
        """The array q, checked to have the model's shape (values unchecked: a cheap guard)."""
        arr = q if isinstance(q, np.ndarray) else np.asarray(q)
        if arr.shape != (self.model.nq,) or arr.dtype.kind not in "fiu":
            raise InvalidInputError(f"{where}: q must be {self.model.nq} numbers (shape "
                                    f"({self.model.nq},)), got {arr.dtype} {arr.shape}")
        return arr

    # ----------------------------------------------------------------- limits
    @cached_property
    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) over q; +-inf for the base and continuous joints."""
        lo = np.array(self.model.lowerPositionLimit, dtype=float)
        hi = np.array(self.model.upperPositionLimit, dtype=float)
        for name in self.joint_names:
            j = self.model.joints[self.model.getJointId(name)]
            if name == BASE_JOINT or j.nq == 2:
                lo[j.idx_q:j.idx_q + j.nq] = -np.inf
                hi[j.idx_q:j.idx_q + j.nq] = np.inf
        return lo, hi

    @property
    def velocity_limit(self) -> np.ndarray:
        """Per-v velocity limits [rad/s or m/s] from the URDF."""
        return np.array(self.model.velocityLimit, dtype=float)

    @property
    def effort_limit(self) -> np.ndarray:
        """Per-v effort limits [N m or N] from the URDF (the base entries are unused)."""
        return np.array(self.model.effortLimit, dtype=float)

    @property
    def damping(self) -> np.ndarray:
        """Per-v viscous damping [N m s/rad or N s/m] from the URDF."""
        return np.array(self.model.damping, dtype=float)

    # ----------------------------------------------------------------- geometry
    @cached_property
    def geometry(self) -> tuple[pin.GeometryModel, pin.GeometryModel]:
        """(visual, collision) geometry models built from the URDF's primitives."""
        # package:// URIs resolve against the URDF's folder and any installed "share" folder above
        # it (example-robot-data's meshes live under cmeel.prefix/share/<package>/...).
        search = [str(self.urdf_path.parent)] + [str(p) for p in self.urdf_path.parents
                                                 if p.name == "share"]
        visual = pin.buildGeomFromUrdf(self.model, str(self.urdf_path), pin.VISUAL, None, search)
        collision = pin.buildGeomFromUrdf(self.model, str(self.urdf_path), pin.COLLISION, None,
                                          search)
        return visual, collision


# --------------------------------------------------------------------------- loading
def robots_dir() -> Path:
    """Folder of the robot descriptions shipped with wbc (``robots/`` in a clone)."""
    return Path(str(importlib.resources.files("wbc.robots")))


def available_robots() -> list[str]:
    """Names accepted by :func:`load_robot`."""
    return sorted(p.parent.name for p in robots_dir().glob("*/robot.yaml"))


_ROBOT_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")  # a folder of robots_dir(), no path


def robot_description_path(name_or_path: str | Path) -> Path:
    """The file :func:`load_robot` would read: a robot.yaml or URDF path, or the robot.yaml of a
    shipped robot's name (a plain name: it cannot lead out of :func:`robots_dir`).

    Raises:
        UnknownNameError: Not a path and not a shipped robot (lists the valid names).
        RobotDescriptionError: A path that is not a file.
    """
    if not isinstance(name_or_path, (str, Path)):
        raise InvalidInputError(f"load_robot: name_or_path: expected a robot name or a path, "
                                f"got {type(name_or_path).__name__}")
    text = str(name_or_path)
    path = Path(text)
    if path.suffix.lower() in {".urdf", ".yaml", ".yml"}:
        if not path.is_file():
            kind = "URDF file" if path.suffix.lower() == ".urdf" else "robot description"
            raise RobotDescriptionError(f"{path}: {kind} not found")
        return path
    candidate = robots_dir() / text / "robot.yaml"
    if _ROBOT_NAME.fullmatch(text) and candidate.is_file():
        return candidate
    raise UnknownNameError("robot", text, available_robots())


def load_robot(name_or_path: str | Path) -> Robot:
    """Load a robot by name (``"fetch"``, ``"tiago"``), robot.yaml path, or bare URDF path.

    Args:
        name_or_path: A name from :func:`available_robots`, a path to a robot.yaml, or a path to
            a URDF. A bare URDF gives a fixed-base model with no groups, poses or base.

    Raises:
        UnknownNameError: Unknown robot name (lists the valid names).
        RobotDescriptionError: The description is missing or malformed.
    """
    path = robot_description_path(name_or_path)
    if path.suffix.lower() == ".urdf":
        return _robot_from_urdf(path)
    return _robot_from_yaml(path)


def _robot_from_urdf(urdf: Path) -> Robot:
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except Exception as exc:  # pinocchio raises RuntimeError / ValueError for bad URDFs
        raise RobotDescriptionError(f"{urdf}: could not be parsed: {exc}") from exc
    return Robot(name=model.name, model=model, urdf_path=urdf.resolve(), description_path=None,
                 groups={}, base=None, end_effector=model.frames[-1].name,
                 arm_base=model.frames[1].name if len(model.frames) > 1 else "universe",
                 poses={}, gains={}, gripper=None)


def _resolve_urdf(r: FieldReader, spec: Any, yaml_path: Path) -> Path:
    """``urdf: file.urdf`` (relative to the yaml) or
    ``urdf: {distribution: NAME, path: PATH_IN_DISTRIBUTION}`` for a URDF an installed package
    ships (located through importlib.metadata, never a hard-coded site-packages path)."""
    if isinstance(spec, Mapping):
        d = r.mapping(spec, "urdf", {"distribution", "path"}, {"distribution", "path"})
        dist_name = r.string(d["distribution"], "urdf.distribution")
        try:
            dist = importlib.metadata.distribution(dist_name)
        except importlib.metadata.PackageNotFoundError as exc:
            raise r.fail("urdf.distribution", f"package {dist_name!r} is not installed") from exc
        wanted = r.string(d["path"], "urdf.path", max_len=1024).strip("/")
        matches = [f for f in (dist.files or []) if str(f).replace("\\", "/").endswith(wanted)]
        if not matches:
            raise r.fail("urdf.path", f"{wanted!r} is not among the files of {dist_name}")
        urdf = Path(str(dist.locate_file(matches[0]))).resolve()
    elif isinstance(spec, str):
        urdf = (yaml_path.parent / r.string(spec, "urdf", max_len=1024)).resolve()
    else:
        raise r.fail("urdf", f"expected a file name or {{distribution, path}}, got {show(spec)}")
    if not urdf.is_file():
        raise r.fail("urdf", f"file not found: {urdf}")
    return urdf


_TOP_KEYS = {"name", "urdf", "root_link", "base", "groups", "arm_base", "end_effector",
             "gripper", "manipulation", "poses", "gains", "collision"}
_BASE_KEYS = {"type", "wheels", "wheel_radius", "wheel_separation", "footprint_radius", "limits",
              "support_polygon"}
_LIMIT_KEYS = {"v_max", "a_max", "omega_max", "alpha_max", "wheel_speed_max",
               "lateral_accel_max"}
_GAIN_KEYS = {"pid", "computed_torque", "base", "wheel_velocity"}
_MAX_JOINT_VALUE = 1.0e3  # [rad | m] bound on a named pose's entries


def _robot_from_yaml(yaml_path: Path) -> Robot:
    yaml_path = yaml_path.resolve()
    desc = load_mapping(yaml_path, lambda message: RobotDescriptionError(f"{yaml_path}: {message}"))
    r = FieldReader(lambda where, message: RobotDescriptionError(
        f"{yaml_path}: {where}: {message}" if where else f"{yaml_path}: {message}"))
    r.mapping(desc, "", _TOP_KEYS, {"name", "urdf", "arm_base", "end_effector"})

    urdf = _resolve_urdf(r, desc["urdf"], yaml_path)
    root_link = desc.get("root_link")
    model = _build_model(urdf, yaml_path,
                         None if root_link is None else r.string(root_link, "root_link"))
    valid_joints = [model.names[j] for j in range(1, model.njoints)]

    def check_joint(name: Any, field_path: str) -> str:
        if not isinstance(name, str) or not model.existJointName(name) or name == "universe":
            raise r.fail(field_path, f"unknown joint {show(name)}; valid joints: "
                                     f"{', '.join(valid_joints)}")
        return name

    groups: dict[str, JointGroup] = {}
    base = None
    if desc.get("base") is not None:
        b = r.mapping(desc["base"], "base", _BASE_KEYS,
                      {"wheels", "wheel_radius", "wheel_separation", "limits"})
        if b.get("type", "diff_drive") != "diff_drive":
            raise r.fail("base.type", f"expected diff_drive, got {show(b['type'])}")
        wheels = r.mapping(b["wheels"], "base.wheels", {"right", "left"}, {"right", "left"})
        right = check_joint(wheels["right"], "base.wheels.right")
        left = check_joint(wheels["left"], "base.wheels.left")
        lim = r.mapping(b["limits"], "base.limits", _LIMIT_KEYS, _LIMIT_KEYS - {
            "lateral_accel_max"})
        wheel_radius = r.positive(b["wheel_radius"], "base.wheel_radius", 10.0)
        separation = r.positive(b["wheel_separation"], "base.wheel_separation", 10.0)
        limits = DiffDriveLimits(
            **{k: r.positive(v, f"base.limits.{k}", 1.0e3) for k, v in lim.items()},
            wheel_radius=wheel_radius, wheel_separation=separation)
        base = DiffDriveBase(
            right_wheel=right, left_wheel=left,
            footprint_radius=r.positive(b.get("footprint_radius", separation),
                                        "base.footprint_radius", 10.0),
            limits=limits,
            support_polygon=_support_polygon(b.get("support_polygon"), yaml_path),
            right_sign=_wheel_sign(model, right),
            left_sign=_wheel_sign(model, left),
            axle_offset=_axle_offset(model, right, left, wheel_radius, yaml_path))
        groups["base"] = _make_group(model, "base", (right, left))

    group_desc = desc.get("groups") or {}
    for gname, joints in r.mapping(group_desc, "groups", None).items():
        where = f"groups.{gname}"
        if gname == "base":
            raise r.fail(where, "expected a group name other than 'base' (the wheels' group)")
        if not isinstance(joints, list) or not joints:
            raise r.fail(where, f"expected a list of joints, got {show(joints)}")
        names = tuple(check_joint(j, f"{where}[{k}]") for k, j in enumerate(joints))
        groups[gname] = _make_group(model, gname, names)

    def check_frame(key: str) -> str:
        name = r.string(desc[key], key)
        if not model.existFrame(name):
            raise r.fail(key, f"unknown frame {name!r}; valid frames: "
                              f"{', '.join(f.name for f in model.frames)}")
        return name

    poses: dict[str, dict[str, float]] = {}
    pose_desc = desc.get("poses") or {}
    for pname, pose in r.mapping(pose_desc, "poses", None).items():
        if not isinstance(pose, Mapping):
            raise r.fail(f"poses.{pname}", f"expected joint: value pairs, got {show(pose)}")
        poses[str(pname)] = {
            check_joint(joint, f"poses.{pname}.{joint}"): r.number(
                value, f"poses.{pname}.{joint}", -_MAX_JOINT_VALUE, _MAX_JOINT_VALUE)
            for joint, value in pose.items()}

    gripper = None
    if "gripper" in desc:
        g = r.mapping(desc["gripper"], "gripper",
                      {"fingers", "max_effort", "finger_pad_offset", "pad_size"},
                      {"fingers", "max_effort"})
        fingers = tuple(check_joint(f, f"gripper.fingers[{k}]")
                        for k, f in enumerate(r.items(g["fingers"], "gripper.fingers", 8)))
        if not fingers:
            raise r.fail("gripper.fingers", "expected at least one finger joint")
        gripper = GripperSpec(
            fingers=fingers, max_effort=r.positive(g["max_effort"], "gripper.max_effort", 1.0e4),
            finger_pad_offset=r.number(g.get("finger_pad_offset", 0.0),
                                       "gripper.finger_pad_offset", 0.0, 1.0),
            pad_size=r.vector(g.get("pad_size", GripperSpec.pad_size), "gripper.pad_size", 2,
                              positive=True, bound=1.0))

    manipulation = None
    if "manipulation" in desc:
        manipulation = _manipulation(r, desc["manipulation"])
    gains = desc.get("gains") or {}
    r.mapping(gains, "gains", _GAIN_KEYS)
    return Robot(name=r.string(desc["name"], "name"), model=model, urdf_path=urdf,
                 description_path=yaml_path, groups=groups, base=base,
                 end_effector=check_frame("end_effector"), arm_base=check_frame("arm_base"),
                 poses=poses, gains=dict(gains), gripper=gripper,
                 manipulation=manipulation,
                 allowed_collisions=_allowed_collisions(desc.get("collision"), model, yaml_path))


def _support_polygon(spec: Any, yaml_path: Path) -> tuple[tuple[float, float], ...]:
    """``base.support_polygon: [[x, y], ...]`` (>= 3 points [m] in the base frame) or none."""
    if spec is None:
        return ()
    def number(c: Any) -> bool:
        return (isinstance(c, (int, float)) and not isinstance(c, bool)
                and bool(np.isfinite(c)))

    ok = (isinstance(spec, list) and len(spec) >= 3
          and all(isinstance(p, list) and len(p) == 2 and all(number(c) for c in p)
                  for p in spec))
    if not ok:
        raise RobotDescriptionError(f"{yaml_path}: base.support_polygon: expected a list of at "
                                    f"least 3 [x, y] points [m], got {spec!r}")
    return tuple((float(x), float(y)) for x, y in spec)


def _allowed_collisions(spec: Any, model: pin.Model, yaml_path: Path
                        ) -> frozenset[tuple[str, str]] | None:
    """``collision: {allowed_pairs: [[link_a, link_b, reason], ...]}`` of a robot.yaml (reason:
    ``adjacent`` or ``never``, as written by ``wbc collision-pairs``)."""
    if spec is None:
        return None
    where = f"{yaml_path}: collision.allowed_pairs"
    if not isinstance(spec, Mapping) or not isinstance(spec.get("allowed_pairs"), list):
        raise RobotDescriptionError(f"{where}: expected a list of [link_a, link_b, reason]")
    links = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    pairs = set()
    for k, item in enumerate(spec["allowed_pairs"]):
        if not (isinstance(item, list) and len(item) == 3 and all(isinstance(x, str) for x in item)
                and item[2] in ("adjacent", "never")):
            raise RobotDescriptionError(f"{where}[{k}]: expected [link_a, link_b, adjacent|never],"
                                        f" got {item!r}")
        for name in item[:2]:
            if name not in links:
                raise RobotDescriptionError(f"{where}[{k}]: unknown link {name!r}; links: "
                                            f"{', '.join(sorted(links))}")
        pairs.add(tuple(sorted(item[:2])))
    return frozenset(pairs)


def _manipulation(r: FieldReader, spec: Any) -> ManipulationSpec:
    """``manipulation:`` of a robot.yaml: every field required, lengths in [m]."""
    names = set(ManipulationSpec.__dataclass_fields__)
    d = r.mapping(spec, "manipulation", names, names)
    values: dict[str, Any] = {}
    for name, value in d.items():
        where = f"manipulation.{name}"
        if name == "p_base_stow":
            values[name] = r.vector(value, where, 3, bound=10.0)
        else:
            values[name] = r.number(value, where, 0.0, 10.0)
    return ManipulationSpec(**values)


def _build_model(urdf: Path, yaml_path: Path, root_link: str | None) -> pin.Model:
    """URDF -> model with the planar joint ``base`` between the world and the root link."""
    try:
        fixed = pin.buildModelFromUrdf(str(urdf))
    except Exception as exc:  # pinocchio raises RuntimeError / ValueError for bad URDFs
        raise RobotDescriptionError(f"{urdf}: could not be parsed: {exc}") from exc
    urdf_root = fixed.frames[1].name if len(fixed.frames) > 1 else "universe"
    if root_link is not None and root_link != urdf_root:
        raise RobotDescriptionError(
            f"{yaml_path}: root_link: the planar base joint attaches to the URDF's root link "
            f"{urdf_root!r}, got {root_link!r}")
    # Pinocchio attaches the root joint to the URDF's root link; the planar joint is named
    # "base" so groups, logs and the simulator can find it.
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelPlanar(), BASE_JOINT)
    if model.names[1] != BASE_JOINT:
        raise RobotDescriptionError(f"{urdf}: the planar root joint could not be named")
    return model


def _make_group(model: pin.Model, name: str, joints: tuple[str, ...]) -> JointGroup:
    ids = [model.getJointId(j) for j in joints]
    return JointGroup(
        name=name, joints=joints,
        idx_q=np.array([model.joints[i].idx_q for i in ids], dtype=int),
        idx_v=np.array([model.joints[i].idx_v for i in ids], dtype=int),
        nq=int(sum(model.joints[i].nq for i in ids)))


def _axle_offset(model: pin.Model, right: str, left: str, radius: float, yaml_path) -> float:
    """The x of the wheel axle's midpoint in base_link [m] (the contact line lies below it).

    Raises:
        RobotDescriptionError: The two wheel joints are not coaxial (different x or z), or the
            axle's height is not the wheel radius (the wheels would float above or sink into the
            floor base_link stands on) by more than 0.1 mm.
    """
    p_r = model.jointPlacements[model.getJointId(right)].translation
    p_l = model.jointPlacements[model.getJointId(left)].translation
    if abs(p_r[0] - p_l[0]) > 1e-9 or abs(p_r[2] - p_l[2]) > 1e-9:
        raise RobotDescriptionError(
            f"{yaml_path}: wheel joints {right!r} at {p_r.round(6).tolist()} and {left!r} at "
            f"{p_l.round(6).tolist()} are not on one axle (x and z must agree)")
    z_axle = 0.5 * (p_r[2] + p_l[2])
    if abs(z_axle - radius) > 1e-4:
        raise RobotDescriptionError(
            f"{yaml_path}: base.wheel_radius is {radius:g} m but the wheel axle stands "
            f"{z_axle:g} m above base_link: base_link must be on the floor, the axle one wheel "
            "radius above it")
    return float(0.5 * (p_r[0] + p_l[0]))


def _wheel_sign(model: pin.Model, wheel: str) -> float:
    """+1 if the wheel joint's axis is +y of the base (positive rate rolls forward), -1 if -y."""
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    jid = model.getJointId(wheel)
    J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)
    axis_world = J[3:, model.joints[jid].idx_v]
    if abs(abs(axis_world[1]) - 1.0) > 1e-6:
        raise RobotDescriptionError(
            f"wheel joint {wheel!r}: its axis {axis_world.round(6).tolist()} is not along the "
            f"base's y axis; a differential drive needs wheel axes along y")
    return float(np.sign(axis_world[1]))
