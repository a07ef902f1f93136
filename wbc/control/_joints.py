"""Index bookkeeping shared by the joint controllers (private)."""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from wbc.errors import InvalidInputError, UnknownNameError
from wbc.robot import BASE_JOINT, Robot


def resolve_joints(robot: Robot, joints: Sequence[str] | str) -> tuple[str, ...]:
    """Joint names from a list of names, a group name, or several groups joined by ``+``
    (``"torso+arm"``)."""
    if isinstance(joints, str):
        names: list[str] = []
        for g in joints.split("+"):
            names += list(robot.group(g.strip()).joints)
        joints = names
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


@numba.njit(cache=True)
def _positions(q, idx_q, continuous, out):
    for i in range(idx_q.shape[0]):
        k = idx_q[i]
        out[i] = np.arctan2(q[k + 1], q[k]) if continuous[i] else q[k]


@numba.njit(cache=True)
def _error(q_ref, q, idx_q, continuous, out):
    two_pi = 2.0 * np.pi
    for i in range(idx_q.shape[0]):
        k = idx_q[i]
        if continuous[i]:
            e = q_ref[i] - np.arctan2(q[k + 1], q[k])
            e = e - two_pi * np.floor((e + np.pi) / two_pi)
            out[i] = e
        else:
            out[i] = q_ref[i] - q[k]
