"""Index bookkeeping and the base class shared by the joint controllers (private)."""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np
import pinocchio as pin

from wbc.angles import kernel_wrap
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.payload import PayloadMixin
from wbc.robot import BASE_JOINT, Robot


def resolve_joints(robot: Robot, joints: Sequence[str] | str) -> tuple[str, ...]:
    """Joint names from a list of names, a group name, or several groups joined by ``+``
    (``"torso+arm"``)."""
    if isinstance(joints, str):
        grouped: list[str] = []
        for g in joints.split("+"):
            grouped += list(robot.group(g.strip()).joints)
        joints = grouped
    names = tuple(joints)
    if not names:
        raise InvalidInputError("a joint controller needs at least one joint")
    if len(set(names)) != len(names):
        raise InvalidInputError(f"joints must be unique, got {names!r}")
    for j in names:
        if j == BASE_JOINT or j not in robot.joint_names:
            raise UnknownNameError("joint", j, [n for n in robot.joint_names if n != BASE_JOINT])
        if robot.model.joints[robot.model.getJointId(j)].nv != 1:
            raise InvalidInputError(f"joint {j!r} has more than one DOF; joint controllers "
                                    "take 1-DOF joints")
    return names


class JointSelection:
    """Indices of 1-DOF joints in q and v, and their positions from a full q.

    Attributes:
        names: The joints.
        idx_q: First q index of each joint.
        idx_v: v index of each joint.
        continuous: True for continuous joints (q holds cos, sin; errors are wrapped).
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | str):
        self.names = resolve_joints(robot, joints)
        m = robot.model
        ids = [m.getJointId(j) for j in self.names]
        self.idx_q = np.array([m.joints[i].idx_q for i in ids], dtype=np.int64)
        self.idx_v = np.array([m.joints[i].idx_v for i in ids], dtype=np.int64)
        self.continuous = np.array([m.joints[i].nq == 2 for i in ids], dtype=np.bool_)
        self.n = len(self.names)

    def positions(self, q: np.ndarray) -> np.ndarray:
        """Joint positions [rad | m] (angles in (-pi, pi] for continuous joints)."""
        out = np.empty(self.n)
        _positions(q, self.idx_q, self.continuous, out)
        return out

    def error(self, q_ref: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``q_ref - q`` per joint, wrapped to (-pi, pi] for continuous joints."""
        out = np.empty(self.n)
        _error(np.asarray(q_ref, dtype=float), q, self.idx_q, self.continuous, out)
        return out


class JointController(PayloadMixin):
    """What the joint controllers share: the controlled joints (:class:`JointSelection`) and
    the controller's own copy of the model, which :meth:`set_payload` updates with the payload
    the controller believes is held.

    Attributes:
        joints: The controlled joints.
        idx_v: Their v indices.
        model: The controller's copy of ``robot.model``.
        data: Its ``pin.Data``.
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | str):
        self.joints = JointSelection(robot, joints)
        self.idx_v = self.joints.idx_v
        self.model = pin.Model(robot.model)
        self.data = self.model.createData()
        self._payload_original: dict[int, pin.Inertia] = {}

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The controlled joints, in the order of the reference and of the gains."""
        return self.joints.names

    def check_reference(self, reference) -> None:
        """A reference that names its joints (a JointTrajectory) must name exactly the
        controlled joints, in the same order: its columns are read by position."""
        names = getattr(reference, "joint_names", None)
        if names is not None and tuple(names) != self.joints.names:
            raise InvalidInputError(
                f"{type(self).__name__}: the reference's joints {tuple(names)} differ from the "
                f"controlled joints {self.joints.names}")


@numba.njit(cache=True)
def _positions(q, idx_q, continuous, out):
    for i in range(idx_q.shape[0]):
        k = idx_q[i]
        out[i] = np.arctan2(q[k + 1], q[k]) if continuous[i] else q[k]


@numba.njit(cache=True)
def joint_error(q_ref, q, k, continuous):
    """``q_ref - q_k`` for one joint whose position starts at q index k [rad | m]; for a
    continuous joint (q holds cos, sin) the angle error wrapped to [-pi, pi)."""
    if continuous:
        return kernel_wrap(q_ref - np.arctan2(q[k + 1], q[k]))
    return q_ref - q[k]


@numba.njit(cache=True)
def _error(q_ref, q, idx_q, continuous, out):
    for i in range(idx_q.shape[0]):
        out[i] = joint_error(q_ref[i], q, idx_q[i], continuous[i])
