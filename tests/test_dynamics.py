"""Dynamics wrappers: structural properties, and agreement with the independent Lagrangian."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from model_sampling import random_q

import wbc
from wbc import dynamics as dyn
from wbc import dynamics_lagrange as lag
from wbc.errors import InvalidInputError, UnknownNameError

N_CONFIGS = 40
N_LAGRANGE = 15


def _samples(model: pin.Model, seed: int, n: int):
    """n seeded (q, v, a) triples: v, a ~ N(0, 1) per entry [rad/s, rad/s^2 | m/s, m/s^2]."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield random_q(model, rng), rng.normal(size=model.nv), rng.normal(size=model.nv)


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


@pytest.fixture(scope="module")
def arm(robot):
    """Fixed-base torso + arm (8 DOF), everything else locked at the neutral pose."""
    return dyn.fixed_base_arm_model(robot)


@pytest.fixture(scope="module", params=["arm", "full"])
def model(request, robot, arm):
    return arm if request.param == "arm" else robot.model


def test_fixed_base_arm_model_has_torso_and_arm_joints(robot, arm):
    names = tuple(arm.names[j] for j in range(1, arm.njoints))
    assert names == robot.groups["torso"].joints + robot.groups["arm"].joints
    assert arm.nv == 8 and arm.nq == 11  # three continuous roll joints


def test_mass_matrix_is_symmetric_positive_definite(model):
    for q, _, _ in _samples(model, seed=1, n=N_CONFIGS):
        M = dyn.mass_matrix(model, q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_mdot_minus_2c_is_skew_symmetric(model):
    h = 1e-6
    for q, v, _ in _samples(model, seed=2, n=N_CONFIGS):
        M_dot = (dyn.mass_matrix(model, pin.integrate(model, q, h * v))
                 - dyn.mass_matrix(model, pin.integrate(model, q, -h * v))) / (2 * h)
        N = M_dot - 2.0 * dyn.coriolis_matrix(model, q, v)
        scale = np.linalg.norm(dyn.mass_matrix(model, q)) * np.linalg.norm(v)
        assert np.linalg.norm(N + N.T) < 1e-7 * scale


def test_rnea_equals_m_a_plus_c_v_plus_g(model):
    for q, v, a in _samples(model, seed=3, n=N_CONFIGS):
        tau = dyn.inverse_dynamics(model, q, v, a)
        M, C, g = dyn.mass_matrix(model, q), dyn.coriolis_matrix(model, q, v), dyn.gravity(model, q)
        scale = np.linalg.norm(tau) + 1.0
        np.testing.assert_allclose(M @ a + C @ v + g, tau, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(dyn.nonlinear_effects(model, q, v), C @ v + g,
                                   rtol=0, atol=1e-10 * scale)


def test_aba_inverts_rnea(model):
    for q, v, a in _samples(model, seed=4, n=N_CONFIGS):
        tau = dyn.inverse_dynamics(model, q, v, a)
        np.testing.assert_allclose(dyn.forward_dynamics(model, q, v, tau), a, rtol=0,
                                   atol=1e-8 * (np.linalg.norm(a) + 1.0))


def test_kinetic_energy_is_half_v_m_v(model):
    for q, v, _ in _samples(model, seed=5, n=N_CONFIGS):
        T = dyn.kinetic_energy(model, q, v)
        assert T == pytest.approx(0.5 * v @ dyn.mass_matrix(model, q) @ v, rel=1e-12)


# --------------------------------------------------------------------------- Lagrangian
def test_lagrangian_mass_matrix_agrees(model):
    for q, _, _ in _samples(model, seed=6, n=N_LAGRANGE):
        M = dyn.mass_matrix(model, q)
        assert np.linalg.norm(lag.mass_matrix_lagrange(model, q) - M) < 1e-8 * np.linalg.norm(M)


def test_lagrangian_gravity_agrees(model):
    for q, _, _ in _samples(model, seed=7, n=N_LAGRANGE):
        g = dyn.gravity(model, q)
        assert np.linalg.norm(lag.gravity_lagrange(model, q) - g) < 1e-6 * np.linalg.norm(g)


def test_lagrangian_potential_energy_agrees(model):
    for q, _, _ in _samples(model, seed=8, n=N_LAGRANGE):
        assert lag.potential_energy_lagrange(model, q) == pytest.approx(
            dyn.potential_energy(model, q), rel=1e-12, abs=1e-9)


def test_christoffel_coriolis_agrees_on_the_fixed_base_arm(arm):
    """Only on the fixed-base chain: there the tangent coordinates are the joint values, so the
    Christoffel symbols from finite differences of M are exact (see wbc.dynamics_lagrange)."""
    for q, v, _ in _samples(arm, seed=9, n=N_LAGRANGE):
        C = dyn.coriolis_matrix(arm, q, v)
        assert np.linalg.norm(lag.coriolis_lagrange(arm, q, v) - C) < 1e-6 * np.linalg.norm(C)


def test_torso_gravity_is_the_weight_it_lifts(robot):
    """The torso joint is vertical and prismatic: its g entry is 9.81 m/s^2 times the mass of
    everything above it, in every configuration (gravity along -z)."""
    model = robot.model
    jt = model.getJointId("torso_lift_joint")
    lifted = sum(model.inertias[j].mass for j in range(1, model.njoints)
                 if jt in model.supports[j])
    assert lifted > 20.0
    i = robot.joint_v("torso_lift_joint").start
    for q, _, _ in _samples(model, seed=10, n=10):
        assert dyn.gravity(robot, q)[i] == pytest.approx(9.81 * lifted, rel=1e-12)


# --------------------------------------------------------------------------- API behaviour
def test_accepts_robot_or_model_and_the_callers_data(robot):
    q = robot.pose("ready")
    M = dyn.mass_matrix(robot, q)
    np.testing.assert_array_equal(M, dyn.mass_matrix(robot.model, q))
    data = robot.model.createData()
    np.testing.assert_array_equal(M, dyn.mass_matrix(robot, q, data=data))
    assert np.allclose(np.triu(data.M), np.triu(M))  # computed in the Data it was given


def test_results_are_not_views_into_the_cached_data(robot):
    q1, q2 = robot.pose("ready"), robot.pose("tuck")
    v = np.ones(robot.nv)
    outs = [dyn.mass_matrix(robot, q1), dyn.gravity(robot, q1), dyn.coriolis_matrix(robot, q1, v),
            dyn.inverse_dynamics(robot, q1, v, v), dyn.forward_dynamics(robot, q1, v, v),
            dyn.nonlinear_effects(robot, q1, v)]
    copies = [o.copy() for o in outs]
    dyn.mass_matrix(robot, q2), dyn.gravity(robot, q2), dyn.coriolis_matrix(robot, q2, 2 * v)
    dyn.inverse_dynamics(robot, q2, 2 * v, v), dyn.forward_dynamics(robot, q2, v, 2 * v)
    dyn.nonlinear_effects(robot, q2, 2 * v)
    for out, copy in zip(outs, copies, strict=True):
        np.testing.assert_array_equal(out, copy)


def test_bad_shapes_and_names_raise(robot):
    with pytest.raises(InvalidInputError, match=r"q must have shape"):
        dyn.mass_matrix(robot, np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"v must have shape"):
        dyn.coriolis_matrix(robot, robot.neutral(), np.zeros(2))
    with pytest.raises(InvalidInputError):
        dyn.gravity("fetch", np.zeros(3))
    with pytest.raises(UnknownNameError):
        dyn.reduced_model(robot, ["no_such_joint"])
