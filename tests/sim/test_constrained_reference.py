"""The simulator against an independent reference of the wheeled robot's constrained dynamics.

Reference: the full model's (q, v), nv = 17, with the floor's no-slip constraint written from
Pinocchio's frame Jacobians of the wheels, not from :class:`wbc.kinematics.ReducedCoordinates`:
the material point of each wheel that touches the floor, one radius below its axle, has zero
velocity along the base's x (rolling without slipping) and, at the contact line's midpoint,
along the base's y (no sideways slip)::

    A(q) v = 0,   A_c = R_b^T (J_lin - [r_c]x J_ang),   r_c = (0, 0, -r) in the world,

three independent rows (the two wheels' lateral rows are equal, so their mean is taken). Its
forward dynamics are the KKT system of Gauss's principle,

    [M  A^T] [ v_dot ]   [ tau - h - D v     ]
    [A   0 ] [-lambda] = [ -(A_dot v)        ],

with A_dot v from the wheels' classical accelerations at v_dot = 0 (``pin.forwardKinematics(q,
v, 0)``), integrated by RK4 at dt = 1e-4 s (its own error ~1e-12). The simulator (reduced
coordinates, semi-implicit Euler, constraint at the axle) must agree to 1e-3 m, 1e-3 rad for the
base and 1e-3 rad for the arm at its default dt = 1e-3 s, and its error must shrink about tenfold
per tenfold step (first order).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from rk4 import rk4

import wbc
from wbc.robot import BASE_JOINT
from wbc.sim.simulator import SimOptions, Simulator

DURATION = 1.0  # [s]
H_REF = 1e-4  # [s] RK4 step of the reference


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def _kkt_acceleration(robot, model, data, q, v, tau, D):
    """v_dot of the constrained dynamics (module docstring) at (q, v) under tau [N m | N]."""
    base = robot.base
    r = base.wheel_radius
    r_c = np.array([0.0, 0.0, -r])
    pin.computeAllTerms(model, data, q, v)  # M, h, Jacobians, and the kinematics at v_dot = 0
    pin.updateFramePlacements(model, data)
    R_b = data.oMi[model.getJointId(BASE_JOINT)].rotation
    rows, rhs = [], []
    skew = pin.skew(r_c)
    for wheel in (base.right_wheel, base.left_wheel):
        fid = model.getFrameId(wheel)  # the wheel joint's frame, on the axle
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        A_c = R_b.T @ (J[:3] - skew @ J[3:])  # v_c = v_lin + omega x r_c = v_lin - [r_c]x omega
        drift = R_b.T @ (acc.linear + np.cross(acc.angular, r_c))
        rows.append(A_c)
        rhs.append(drift)
    A = np.vstack([rows[0][0], rows[1][0], 0.5 * (rows[0][1] + rows[1][1])])
    b = -np.array([rhs[0][0], rhs[1][0], 0.5 * (rhs[0][1] + rhs[1][1])])
    M = np.triu(data.M) + np.triu(data.M, 1).T
    h = data.nle
    n, m = model.nv, A.shape[0]
    K = np.zeros((n + m, n + m))
    K[:n, :n], K[:n, n:], K[n:, :n] = M, A.T, A
    sol = np.linalg.solve(K, np.concatenate([tau - h - D * v, b]))
    return sol[:n]


def _tau(robot, q0, gravity: bool) -> np.ndarray:
    """The constant effort of the runs: with gravity, every joint's motor holds the weight it
    carries at q0, tau = g(q0) (a torso in free fall would make the arm weightless, an arm in
    free fall without damping is chaotic through its light roll joints), so gravity acts through
    g(q) - g(q0) as the base's motion swings the arm; the wheels are free."""
    if not gravity:
        return np.zeros(robot.nv)
    tau = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q0).copy()
    tau[robot.joint_v(BASE_JOINT)] = 0.0
    tau[[robot.joint_v(w).start for w in (robot.base.right_wheel, robot.base.left_wheel)]] = 0.0
    return tau


def _reference(robot, q0, v0, gravity: bool, damping: bool, h=H_REF, duration=DURATION):
    """(q, v) after ``duration`` of RK4 on the KKT dynamics under :func:`_tau`."""
    model = pin.Model(robot.model)
    if not gravity:
        model.gravity = pin.Motion.Zero()
    data = model.createData()
    D = np.array(robot.damping, dtype=float) if damping else np.zeros(model.nv)
    tau = _tau(robot, q0, gravity)

    def f(q, v):
        return _kkt_acceleration(robot, model, data, q, v, tau, D)

    q, v = rk4(model, q0, v0, f, h, int(round(duration / h)))
    return q, v


def _start(robot):
    """The arm in its ``ready`` pose, the base at 0.5 m/s forward and 0.3 rad/s yaw rate."""
    q0 = robot.pose("ready")
    nu0 = np.zeros(Simulator(robot, q0).n_nu)
    nu0[0], nu0[1] = 0.5, 0.3
    v0 = Simulator(robot, q0).reduced.v_from_nu(nu0)
    return q0, v0


def _errors(robot, q_ref, q):
    """(base position [m], base yaw [rad], arm [rad]) differences, largest entries."""
    xy_ref, xy = robot.base_pose(q_ref), robot.base_pose(q)
    d = pin.difference(robot.model, q_ref, q)
    arm = [robot.joint_v(j).start for j in robot.groups["arm"].joints]
    yaw = np.angle(np.exp(1j * (xy[2] - xy_ref[2])))
    return float(np.hypot(*(xy[:2] - xy_ref[:2]))), float(abs(yaw)), float(np.abs(d[arm]).max())


def _simulate(robot, q0, v0, dt, gravity, damping):
    sim = Simulator(robot, q0, v0, SimOptions(dt=dt, gravity=gravity, damping=damping,
                                              hard_stops=False, effort_limits=False))
    tau = _tau(robot, q0, gravity)
    for _ in range(int(round(DURATION / dt))):
        sim.step(tau)
    return sim.q


@pytest.mark.parametrize("gravity", [False, True], ids=["no_gravity", "gravity"])
@pytest.mark.parametrize("damping", [False, True], ids=["no_damping", "damping"])
def test_simulator_matches_kkt_reference_with_the_constraint_at_the_axle(robot, gravity,
                                                                          damping):
    q0, v0 = _start(robot)
    q_ref, v_ref = _reference(robot, q0, v0, gravity, damping)
    # the reference really drove, turned and kept its own constraint
    x, y, yaw = robot.base_pose(q_ref)
    assert np.hypot(x, y) > 0.3 and abs(yaw) > 0.2
    arm = [robot.joint_v(j).start for j in robot.groups["arm"].joints]
    assert np.abs(pin.difference(robot.model, q0, q_ref)[arm]).max() > 0.02  # the arm moved
    errs = {dt: _errors(robot, q_ref, _simulate(robot, q0, v0, dt, gravity, damping))
            for dt in (1e-3, 1e-4)}
    pos, yaw_err, arm = errs[1e-3]
    assert pos < 1e-3 and yaw_err < 1e-3 and arm < 1e-3, errs
    # first order: a tenfold smaller step, an error about tenfold smaller (at least 5x)
    for k in range(3):
        assert errs[1e-4][k] < errs[1e-3][k] / 5 + 1e-7, errs


def test_the_reference_sees_the_axle_offset(robot):
    """The same start with the constraint at base_link (d = 0) drives a different motion: the
    comparison above could not pass with the old constraint."""
    q0, v0 = _start(robot)
    q_ref, _ = _reference(robot, q0, v0, gravity=False, damping=False, h=1e-3)
    from dataclasses import replace

    at_base_link = replace(robot, base=replace(robot.base, axle_offset=0.0))
    q_old = _simulate(at_base_link, q0, Simulator(at_base_link, q0, v0).v, 1e-3, False, False)
    pos, yaw_err, _ = _errors(robot, q_ref, q_old)
    assert max(pos, yaw_err) > 2e-3
