"""Whole-body limits: G by finite differences of the quantity each bounds, h's semantics."""

import numpy as np
import pinocchio as pin
import pytest
from wholebody_fd import EPS, FD_ATOL, moved, random_conf

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.wholebody.limits import (
    BaseAccelerationLimit,
    JointPositionLimit,
    VelocityLimit,
    WheelSpeedLimit,
)


def _forward_yaw_rates(conf, nu):
    """(forward speed [m/s], yaw rate [rad/s]) of base_link by finite differences."""
    c1 = moved(conf, nu)
    (x0, y0, th0), (x1, y1, th1) = conf.base_pose(), c1.base_pose()
    fwd = ((x1 - x0) * np.cos(th0) + (y1 - y0) * np.sin(th0)) / EPS
    return fwd, np.angle(np.exp(1j * (th1 - th0))) / EPS


def test_joint_position_limit_rows_are_joint_rates(robot):
    rng = np.random.default_rng(1)
    lim = JointPositionLimit(robot)
    assert "upperarm_roll_joint" not in lim.joints and "torso_lift_joint" in lim.joints
    n = len(lim.joints)
    for _ in range(5):
        conf = random_conf(robot, rng)
        nu = rng.normal(size=conf.reduced.n)
        G, h = lim.inequalities(conf, 0.005)
        assert G.shape == (2 * n, conf.reduced.n) and len(lim.rows) == 2 * n
        dq = (moved(conf, nu).joint_positions(lim.joints) - conf.joint_positions(lim.joints)) / EPS
        np.testing.assert_allclose(G @ nu, np.r_[dq, -dq], atol=FD_ATOL)


def test_joint_position_damper_lets_a_joint_approach_but_not_cross(robot):
    lim = JointPositionLimit(robot, ["elbow_flex_joint"], gain=5.0, margin=0.0)
    lo, hi = robot.position_limits
    i = robot.joint_q("elbow_flex_joint").start
    q = robot.neutral()
    q[i] = hi[i] - 0.1
    dt = 0.005
    # Integrate the largest allowed rate toward the limit: distance decays as exp(-gain t).
    for _ in range(2000):
        G, h = lim.inequalities(Configuration(robot, q), dt)
        q[i] += h[0] * dt
    assert hi[i] - 1e-3 < q[i] <= hi[i]
    q[i] = hi[i] + 0.05  # outside: must come back, at no more than the recovery speed
    G, h = lim.inequalities(Configuration(robot, q), dt)
    v_half = 0.5 * robot.velocity_limit[robot.joint_v("elbow_flex_joint").start]
    assert h[0] == pytest.approx(-min(lim.recovery_speed, v_half))


def test_velocity_limit_rows_are_the_base_twist_and_joint_rates(robot):
    rng = np.random.default_rng(2)
    lim = VelocityLimit(robot, ["elbow_flex_joint", "torso_lift_joint"])
    assert lim.entries == ("base_v", "base_omega", "elbow_flex_joint", "torso_lift_joint")
    conf = random_conf(robot, rng)
    nu = rng.normal(size=conf.reduced.n)
    G, h = lim.inequalities(conf, 0.005)
    fwd, yaw_rate = _forward_yaw_rates(conf, nu)
    c1 = moved(conf, nu)
    rates = (c1.joint_positions(lim.entries[2:]) - conf.joint_positions(lim.entries[2:])) / EPS
    np.testing.assert_allclose(G[:4] @ nu, np.r_[fwd, yaw_rate, rates], atol=FD_ATOL)
    np.testing.assert_allclose(h[:2], [robot.base.limits.v_max, robot.base.limits.omega_max])


def test_wheel_speed_limit_rows_are_the_wheel_joint_rates(robot):
    rng = np.random.default_rng(3)
    lim = WheelSpeedLimit(robot)
    base = robot.base
    for _ in range(5):
        conf = random_conf(robot, rng)
        nu = rng.normal(size=conf.reduced.n)
        G, h = lim.inequalities(conf, 0.005)
        dq = pin.difference(robot.model, conf.q, moved(conf, nu).q) / EPS
        w = dq[[robot.joint_v(base.right_wheel).start, robot.joint_v(base.left_wheel).start]]
        np.testing.assert_allclose(G[:2] @ nu, w, atol=FD_ATOL)
        # the same as the rolling speeds (v +- omega b/2) / r with the joints' signs
        np.testing.assert_allclose(G[:2] @ nu, base.wheel_speeds(nu[0], nu[1]), atol=1e-12)
    np.testing.assert_allclose(h, base.limits.wheel_speed_max)


def test_wheel_speed_limit_couples_speed_and_turn(robot):
    lim = WheelSpeedLimit(robot)
    conf = random_conf(robot, np.random.default_rng(0))
    G, h = lim.inequalities(conf, 0.005)
    r, b = robot.base.wheel_radius, robot.base.wheel_separation
    v = 0.9 * lim.w_max * r  # each wheel at 90 % of its limit driving straight
    ok, turning = np.zeros(conf.reduced.n), np.zeros(conf.reduced.n)
    ok[0] = turning[0] = v
    turning[1] = 0.2 * lim.w_max * r / (b / 2)  # one wheel would reach 110 %
    assert np.all(G @ ok <= h) and not np.all(G @ turning <= h)


def test_base_acceleration_limit_bounds_the_change_per_period(robot):
    rng = np.random.default_rng(4)
    lim = BaseAccelerationLimit(robot)
    conf0 = random_conf(robot, rng)
    nu0 = np.zeros(conf0.reduced.n)
    nu0[:2] = [0.3, -0.2]
    conf = Configuration(robot, conf0.q, conf0.S @ nu0)
    dt = 0.005
    G, h = lim.inequalities(conf, dt)
    nu = nu0.copy()
    fwd, yaw_rate = _forward_yaw_rates(conf, nu)
    np.testing.assert_allclose(G[:2] @ nu, [fwd, yaw_rate], atol=FD_ATOL)  # rows: (v, omega)
    a = robot.base.limits
    nu[:2] += [0.99 * a.a_max * dt, -0.99 * a.alpha_max * dt]
    assert np.all(G @ nu <= h)
    nu[0] += 0.02 * a.a_max * dt
    assert not np.all(G @ nu <= h)


def test_bad_limit_options_are_refused(robot):
    with pytest.raises(InvalidInputError, match="gain"):
        JointPositionLimit(robot, gain=0.0)
    with pytest.raises(InvalidInputError, match="scale"):
        VelocityLimit(robot, scale=1.5)


def test_a_row_that_does_not_bind_at_the_first_tick_stays_in_the_qp(robot):
    """A limit row that is all zero at the first build (a distance pair beyond its influence
    distance) keeps its place and binds when it becomes active; a row on inactive entries only
    is left out."""
    from wbc.wholebody.limits.limit import Limit
    from wbc.wholebody.qp import VelocityQP
    from wbc.wholebody.tasks import PostureTask

    class _Switch(Limit):
        rows = ("switch", "inactive_only")

        def __init__(self, n):
            self.on, self.n = False, n

        def inequalities(self, conf, dt):
            G = np.zeros((2, self.n))
            G[1, self.n - 1] = 1.0  # only on the last entry of nu, which the QP leaves out
            if self.on:
                G[0, 2] = 1.0  # the first joint's rate <= 0.1
            return G, np.array([0.1 if self.on else 1e6, 0.0])

    conf = Configuration(robot, robot.pose("ready"))
    n = conf.reduced.n
    posture = PostureTask(robot, None, 1.0, 1.0)  # every joint asked to move at 0.5
    posture.set_target(conf.joint_positions(posture.joints), np.full(len(posture.joints), 0.5))
    limit = _Switch(n)
    qp = VelocityQP([posture], [limit], n, columns=np.arange(n - 1))
    p = qp.build(conf, 0.005)
    assert p.rows == ("switch",)
    assert qp.solve(p)[2] == pytest.approx(0.5, abs=1e-6)  # not binding
    limit.on = True
    p = qp.build(conf, 0.005)
    assert qp.solve(p)[2] == pytest.approx(0.1, abs=1e-6)
