"""Rigid-body dynamics of the robot: thin, documented wrappers over Pinocchio.

The equation of motion in the model's tangent coordinates (v, nv entries; see wbc.robot for the
planar base's v = (v_x, v_y, omega) in the base frame and a continuous joint's single rate) is

    M(q) a + C(q, v) v + g(q) = tau,

with M the joint-space inertia matrix [kg, kg m, kg m^2], C the Coriolis/centrifugal matrix (the
Christoffel-consistent one: dM/dt - 2C is skew-symmetric), g(q) = dP/dq the generalised gravity
and tau the generalised forces [N | N m]. The kinetic energy is T = 1/2 v^T M v and the potential
energy P(q) = -sum_i m_i g^T c_i(q) [J] over the bodies' centres of mass c_i in the world, with
``model.gravity`` (Pinocchio's default, and every model wbc builds: g = (0, 0, -9.81) m/s^2, so
P = sum_i m_i 9.81 z_i). No joint friction, damping or rotor inertia is included (``robot.damping``
holds the URDF's viscous damping for the simulator to add).

Every function accepts a :class:`wbc.robot.Robot` (its ``robot.model`` is used) or a
``pin.Model``, and an optional ``data`` (a ``pin.Data`` of that model, Pinocchio's explicit
(model, data) pair) to compute in; without one, a fresh Data is made for the call. No Data is
cached behind the caller's back. Results are fresh arrays, never views into a Data.

An independent construction of M, g and C from the bodies' Jacobians and energies, for
verification, lives in :mod:`wbc.dynamics_lagrange`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pinocchio as pin

from wbc.checks import finite_vector
from wbc.errors import InvalidInputError, UnknownNameError


def model_of(robot_or_model) -> pin.Model:
    """The ``pin.Model`` of a Robot (``robot.model``) or the model itself."""
    model = getattr(robot_or_model, "model", robot_or_model)
    if not isinstance(model, pin.Model):
        raise InvalidInputError(f"expected a wbc Robot or a pin.Model, got "
                                f"{type(robot_or_model).__name__}")
    return model


def _model_data(robot_or_model, data: pin.Data | None) -> tuple[pin.Model, pin.Data]:
    """The model, and the caller's Data or a fresh one."""
    model = model_of(robot_or_model)
    return model, (model.createData() if data is None else data)


def _vec(x, n: int, name: str) -> np.ndarray:
    return finite_vector(name, x, n)


def mass_matrix(robot_or_model, q, data: pin.Data | None = None) -> np.ndarray:
    """Joint-space inertia matrix M(q), (nv, nv), symmetric positive definite.

    Computed by the Composite Rigid Body Algorithm: M_ij = S_i^T I^c_{max(i,j)} S_j (I^c the
    composite inertia of the subtree). ``pin.crba`` fills the upper triangle only; the lower one
    is mirrored here.

    Args:
        robot_or_model: A :class:`wbc.robot.Robot` or a ``pin.Model``.
        q: Configuration (nq,).
        data: A ``pin.Data`` of that model to compute in (default: a fresh one for the call).
    """
    model, data = _model_data(robot_or_model, data)
    M = pin.crba(model, data, _vec(q, model.nq, "q"))
    return np.triu(M) + np.triu(M, 1).T


def coriolis_matrix(robot_or_model, q, v, data: pin.Data | None = None) -> np.ndarray:
    """Coriolis/centrifugal matrix C(q, v), (nv, nv), with C v = h(q, v) - g(q) and
    dM/dt - 2C skew-symmetric (``pin.computeCoriolisMatrix``).

    Args:
        robot_or_model: A :class:`wbc.robot.Robot` or a ``pin.Model``.
        q: Configuration (nq,).
        v: Velocity (nv,).
        data: A ``pin.Data`` of that model to compute in (default: a fresh one for the call).
    """
    model, data = _model_data(robot_or_model, data)
    return np.array(pin.computeCoriolisMatrix(model, data, _vec(q, model.nq, "q"),
                                              _vec(v, model.nv, "v")))


def gravity(robot_or_model, q, data: pin.Data | None = None) -> np.ndarray:
    """Generalised gravity g(q) = dP/dq (nv,) [N | N m] (``pin.computeGeneralizedGravity``):
    the effort that holds the robot still at q."""
    model, data = _model_data(robot_or_model, data)
    return np.array(pin.computeGeneralizedGravity(model, data, _vec(q, model.nq, "q")))


def nonlinear_effects(robot_or_model, q, v, data: pin.Data | None = None) -> np.ndarray:
    """h(q, v) = C(q, v) v + g(q) (nv,) (``pin.nonLinearEffects``, RNEA with a = 0)."""
    model, data = _model_data(robot_or_model, data)
    return np.array(pin.nonLinearEffects(model, data, _vec(q, model.nq, "q"),
                                         _vec(v, model.nv, "v")))


def inverse_dynamics(robot_or_model, q, v, a, data: pin.Data | None = None) -> np.ndarray:
    """Generalised forces tau = M(q) a + C(q, v) v + g(q) (nv,) [N | N m] by the Recursive
    Newton-Euler Algorithm.

    Args:
        robot_or_model: A :class:`wbc.robot.Robot` or a ``pin.Model``.
        q: Configuration (nq,).
        v: Velocity (nv,).
        a: Acceleration (nv,), the time derivative of v.
        data: A ``pin.Data`` of that model to compute in (default: a fresh one for the call).
    """
    model, data = _model_data(robot_or_model, data)
    return np.array(pin.rnea(model, data, _vec(q, model.nq, "q"), _vec(v, model.nv, "v"),
                             _vec(a, model.nv, "a")))


def forward_dynamics(robot_or_model, q, v, tau, data: pin.Data | None = None) -> np.ndarray:
    """Acceleration a = M(q)^-1 (tau - C(q, v) v - g(q)) (nv,) by the Articulated Body
    Algorithm (O(n), no M is formed).

    Args:
        robot_or_model: A :class:`wbc.robot.Robot` or a ``pin.Model``.
        q: Configuration (nq,).
        v: Velocity (nv,).
        tau: Generalised forces (nv,) [N | N m].
        data: A ``pin.Data`` of that model to compute in (default: a fresh one for the call).
    """
    model, data = _model_data(robot_or_model, data)
    return np.array(pin.aba(model, data, _vec(q, model.nq, "q"), _vec(v, model.nv, "v"),
                            _vec(tau, model.nv, "tau")))


def kinetic_energy(robot_or_model, q, v, data: pin.Data | None = None) -> float:
    """T = 1/2 v^T M(q) v [J] = sum_i 1/2 (m_i |v_ci|^2 + w_i^T I_i w_i)."""
    model, data = _model_data(robot_or_model, data)
    return float(pin.computeKineticEnergy(model, data, _vec(q, model.nq, "q"),
                                          _vec(v, model.nv, "v")))


def potential_energy(robot_or_model, q, data: pin.Data | None = None) -> float:
    """P(q) = -sum_i m_i g^T c_i(q) [J] (``pin.computePotentialEnergy``; with the default
    gravity (0, 0, -9.81) this is sum_i m_i 9.81 z_i, zero at z = 0 of the world)."""
    model, data = _model_data(robot_or_model, data)
    return float(pin.computePotentialEnergy(model, data, _vec(q, model.nq, "q")))


def reduced_model(robot_or_model, keep: Iterable[str], q_locked=None) -> pin.Model:
    """The model with every joint except ``keep`` locked (``pin.buildReducedModel``).

    Locked joints become rigid at their value in ``q_locked``; their bodies' inertias are merged
    into their parents. Locking the planar joint ``base`` gives a fixed-base model whose world
    frame is where q_locked puts the base.

    Args:
        robot_or_model: A :class:`wbc.robot.Robot` or a ``pin.Model``.
        keep: Names of the joints that stay free (in any order; the model order is kept).
        q_locked: Full configuration giving the locked joints' values (default: the robot's
            ``neutral()``, or ``pin.neutral`` for a bare model: base at the origin, joints at 0
            or their nearest limit).

    Raises:
        UnknownNameError: A name in ``keep`` is not a joint of the model.
    """
    model = model_of(robot_or_model)
    keep = list(keep)
    names = [model.names[j] for j in range(1, model.njoints)]
    for name in keep:
        if name not in names:
            raise UnknownNameError("joint", name, names)
    if q_locked is None:
        neutral = getattr(robot_or_model, "neutral", None)
        q_locked = neutral() if callable(neutral) else pin.neutral(model)
    q_locked = _vec(q_locked, model.nq, "q_locked")
    locked = [model.getJointId(n) for n in names if n not in keep]
    return pin.buildReducedModel(model, locked, q_locked)


def fixed_base_arm_model(robot, q_locked=None) -> pin.Model:
    """The fixed-base torso + arm model of a Robot (groups ``torso`` and ``arm`` free, base,
    wheels, head and gripper locked at ``q_locked``, default ``robot.neutral()``)."""
    joints = [j for g in ("torso", "arm") if g in robot.groups for j in robot.groups[g].joints]
    if not joints:
        raise InvalidInputError(f"robot {robot.name!r} has no 'torso' or 'arm' group")
    return reduced_model(robot, joints, q_locked)
