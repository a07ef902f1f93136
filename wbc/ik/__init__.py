"""Inverse kinematics of a serial chain between two frames of a Pinocchio model.

``wbc.ik.solve(robot, "torso_lift_link", "gripper_link", T_torso_goal)`` races a damped
pseudoinverse solver and an SQP solver (TRAC-IK's idea) and returns an :class:`IKResult`. The
solvers are also usable alone: :class:`PseudoinverseIK`, :class:`SQPIK`, :class:`RacingIK`.
Targets are poses of the tip in the chain's base frame; ``q`` is the chain's joint vector (base
to tip, one entry per joint, continuous joints as angles).

Example:
    >>> import wbc, wbc.ik
    >>> robot = wbc.load_robot("fetch")
    >>> result = wbc.ik.solve(robot, "torso_lift_link", "gripper_link", T_torso_goal)
    >>> result.success, result.q, result.solver
"""

from wbc.errors import InvalidInputError, UnknownNameError
from wbc.ik.base import MODES, IKSolver
from wbc.ik.chain import Chain, ChainError, UnknownFrameError, clear_cache, get_chain
from wbc.ik.pseudoinverse import PseudoinverseIK, PseudoinverseOptions
from wbc.ik.racing import RacingIK, solve
from wbc.ik.result import IKResult
from wbc.ik.sqp import SQPIK, SQPOptions

__all__ = [
    "MODES",
    "SQPIK",
    "Chain",
    "ChainError",
    "IKResult",
    "IKSolver",
    "InvalidInputError",
    "PseudoinverseIK",
    "PseudoinverseOptions",
    "RacingIK",
    "SQPOptions",
    "UnknownFrameError",
    "UnknownNameError",
    "clear_cache",
    "get_chain",
    "solve",
]
