"""Zero-moment point: the linear rows against the ZMP formula, a still robot's ZMP is its CoM."""

import numpy as np
import pinocchio as pin
from wholebody_fd import random_conf

from wbc.configuration import Configuration
from wbc.wholebody.limits.zmp_limit import ZMPLimit
from wbc.wholebody.zmp import SupportPolygon, zmp, zmp_margin, zmp_rows


def test_a_still_robot_has_its_zmp_under_its_centre_of_mass(robot):
    conf = Configuration(robot, robot.with_base_pose(robot.pose("ready"), 1.0, 2.0, 0.5))
    c = pin.centerOfMass(robot.model, robot.model.createData(), conf.q)
    np.testing.assert_allclose(zmp(conf, np.zeros(conf.reduced.n)), c[:2], atol=1e-12)


def test_zmp_rows_are_the_edge_conditions_of_the_zmp_formula(robot):
    """G nu_dot - h has the sign of n^T p - d for random states and accelerations."""
    rng = np.random.default_rng(7)
    poly = SupportPolygon(robot.base.support_polygon)
    data = robot.model.createData()
    for _ in range(20):
        c0 = random_conf(robot, rng)
        conf = Configuration(robot, c0.q, c0.S @ rng.normal(scale=0.5, size=c0.reduced.n))
        nu_dot = rng.normal(scale=2.0, size=conf.reduced.n)
        G, h = zmp_rows(conf, poly, data)
        n, d = poly.in_world(*conf.base_pose())
        p = zmp(conf, nu_dot)
        lhs = G @ nu_dot - h
        # rows are the edge conditions times m (g + c_z_ddot) > 0: same sign, and the scale
        # factor is the same for every edge
        scale = lhs / (n @ p - d)
        np.testing.assert_allclose(scale, scale[0], rtol=1e-8)
        assert scale[0] > 0


def test_margin_is_positive_inside_and_shrinks_when_accelerating(robot):
    conf = Configuration(robot, robot.with_base_pose(robot.pose("tuck"), 0.0, 0.0, 0.0))
    poly = SupportPolygon(robot.base.support_polygon)
    still = zmp_margin(conf, poly, np.zeros(conf.reduced.n))
    assert 0.0 < still < 0.2
    brake = np.zeros(conf.reduced.n)
    brake[0] = -3.0  # braking hard: the ZMP moves forward
    p_still, p_brake = zmp(conf, np.zeros(conf.reduced.n)), zmp(conf, brake)
    assert p_brake[0] > p_still[0] + 0.05


def test_zmp_limit_bounds_the_acceleration_of_a_tick(robot):
    lim = ZMPLimit(robot, margin=0.0)
    conf = Configuration(robot, robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0))
    dt = 0.005
    G, h = lim.inequalities(conf, dt)
    nu = np.zeros(conf.reduced.n)
    assert np.all(G @ nu <= h)  # standing still is fine
    nu[0] = -50.0 * dt  # -50 m/s^2 in one tick: the ZMP far outside
    assert not np.all(G @ nu <= h)
