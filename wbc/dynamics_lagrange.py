"""M, g and C from the Lagrangian, built independently of Pinocchio's dynamics algorithms.

For verification and teaching. Pinocchio is used for geometry only (body placements and joint
Jacobians); no CRBA, RNEA or energy routine is called.

Body i (the rigid body moved by joint i, fixed links merged in) has mass m_i, centre of mass c_i
(``inertia.lever`` in the joint frame) and rotational inertia I_i about c_i (in the joint frame).
With R_i the body's orientation in the world, p_ci = p_i + R_i c_i the COM in the world, and the
world-frame Jacobians of the COM point, J_v,i (3 x nv, from the joint origin's velocity:
J_v,i = J_lin,i - [R_i c_i]_x J_w,i) and the angular one J_w,i:

    T(q, v) = 1/2 v^T M(q) v,  M(q) = sum_i ( m_i J_v,i^T J_v,i + J_w,i^T R_i I_i R_i^T J_w,i ),
    P(q)    = -sum_i m_i g^T p_ci(q)        (= sum_i m_i g0 z_ci for g = (0, 0, -g0)),
    g_k(q)  = dP/dq_k,
    C_kj(q, v) = sum_i 1/2 ( dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k ) v_i   (Christoffel symbols).

Derivatives are central finite differences along tangent directions, q +- eps e_k computed with
``pin.integrate`` (configurations of continuous and planar joints live on a manifold: a continuous
joint stores (cos, sin)). For M and g that is exact to first order on any model. The Christoffel
formula additionally needs the tangent coordinates to be holonomic (coordinates whose partial
derivatives commute). That holds for a fixed-base chain of 1-DOF joints (the tangent coordinates
are the joint angles and displacements themselves), **not** for the planar base, whose
(v_x, v_y, omega) are body-frame rates. So check C on a fixed-base model, e.g.
``wbc.dynamics.fixed_base_arm_model(robot)`` (torso + arm, everything else locked).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.dynamics import model_of

DEFAULT_EPS = 1e-5  # finite-difference step along a tangent direction [rad | m]


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def body_com_jacobians(robot_or_model, q) -> list[tuple[float, np.ndarray, np.ndarray,
                                                       np.ndarray]]:
    """For each body with a joint: (m_i, J_v,i (3, nv), J_w,i (3, nv), R_i I_i R_i^T (3, 3)).

    J_v,i maps v to the world velocity of the body's COM [m/s], J_w,i to its angular velocity in
    world coordinates [rad/s]; the inertia is about the COM in world axes [kg m^2].
    """
    model = model_of(robot_or_model)
    data = model.createData()
    pin.computeJointJacobians(model, data, np.asarray(q, dtype=float))
    out = []
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        R = data.oMi[j].rotation
        J = np.reshape(pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED),
                       (6, model.nv))  # pin returns a (6,) vector when nv = 1
        J_w = J[3:]
        J_v = J[:3] - _skew(R @ inertia.lever) @ J_w  # v_c = v_o + w x (R c)
        out.append((float(inertia.mass), J_v, J_w, R @ inertia.inertia @ R.T))
    return out


def mass_matrix_lagrange(robot_or_model, q) -> np.ndarray:
    """M(q) = sum_i (m_i J_v,i^T J_v,i + J_w,i^T R_i I_i R_i^T J_w,i), (nv, nv)."""
    model = model_of(robot_or_model)
    M = np.zeros((model.nv, model.nv))
    for m, J_v, J_w, I_world in body_com_jacobians(model, q):
        M += m * J_v.T @ J_v + J_w.T @ I_world @ J_w
    return M


def potential_energy_lagrange(robot_or_model, q) -> float:
    """P(q) = -sum_i m_i g^T (p_i + R_i c_i) [J] from the bodies' placements."""
    model = model_of(robot_or_model)
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
    g = np.asarray(model.gravity.linear)
    P = 0.0
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        p_com = data.oMi[j].act(inertia.lever)
        P -= inertia.mass * float(g @ p_com)
    return P


def _tangent_steps(model: pin.Model, q: np.ndarray, eps: float):
    """(q + eps e_k, q - eps e_k) for each tangent direction k, via pin.integrate."""
    q = np.asarray(q, dtype=float)
    for k in range(model.nv):
        dv = np.zeros(model.nv)
        dv[k] = eps
        yield pin.integrate(model, q, dv), pin.integrate(model, q, -dv)


def gravity_lagrange(robot_or_model, q, eps: float = DEFAULT_EPS) -> np.ndarray:
    """g_k(q) = (P(q + eps e_k) - P(q - eps e_k)) / (2 eps) (nv,) [N | N m]."""
    model = model_of(robot_or_model)
    return np.array([(potential_energy_lagrange(model, qp) - potential_energy_lagrange(model, qm))
                     / (2.0 * eps) for qp, qm in _tangent_steps(model, q, eps)])


def mass_matrix_derivatives(robot_or_model, q, eps: float = DEFAULT_EPS) -> np.ndarray:
    """dM/dq_i by central differences of :func:`mass_matrix_lagrange`: D[i] = dM/dq_i,
    shape (nv, nv, nv)."""
    model = model_of(robot_or_model)
    return np.stack([(mass_matrix_lagrange(model, qp) - mass_matrix_lagrange(model, qm))
                     / (2.0 * eps) for qp, qm in _tangent_steps(model, q, eps)])


def coriolis_lagrange(robot_or_model, q, v, eps: float = DEFAULT_EPS) -> np.ndarray:
    """C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) v_i, (nv, nv).

    Valid for holonomic tangent coordinates only (a fixed-base chain; see the module docstring).
    """
    D = mass_matrix_derivatives(robot_or_model, q, eps)  # D[i, k, j] = dM_kj / dq_i
    v = np.asarray(v, dtype=float)
    term_i = np.einsum("i,ikj->kj", v, D)  # sum_i v_i dM_kj/dq_i
    term_j = np.einsum("i,jki->kj", v, D)  # sum_i v_i dM_ki/dq_j
    term_k = np.einsum("i,kij->kj", v, D)  # sum_i v_i dM_ij/dq_k
    return 0.5 * (term_i + term_j - term_k)
