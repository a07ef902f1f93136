"""WholeBodyRollout: the controller's own ticks, predicted on a twin, the controller untouched."""

import numpy as np

from wbc.kinematics import integrate
from wbc.references import BaseReference, JointReference
from wbc.state import State
from wbc.wholebody.controller import WholeBodyController
from wbc.wholebody.options import WholeBodyOptions
from wbc.wholebody.rollout import WholeBodyRollout

DT = 0.005  # [s] one tick at 200 Hz


class _Line:
    """The gripper along a straight line at a constant velocity from t = 0."""

    def __init__(self, T0, velocity):
        self.T0, self.vel = T0, np.asarray(velocity, dtype=float)

    def sample(self, t):
        T = self.T0.copy()
        T.translation = self.T0.translation + self.vel * t
        return T, np.r_[self.vel, np.zeros(3)]


def _tick(ctrl, robot, q, t):
    """One tick of the controller with the state where its QP's answer takes it."""
    nu = ctrl.update(t, State(t, q, np.zeros(robot.nv)))
    return integrate(robot, ctrl.conf.q, ctrl.conf.S @ nu, DT)


def test_the_rollout_is_the_controllers_next_ticks_and_leaves_it_alone(robot):
    q = robot.with_base_pose(robot.pose("ready"), 1.0, -0.5, 0.3)
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, np.array([robot.get_joint(q, j) for j in joints]))
    base_ref = BaseReference(robot.base_pose(q))
    ctrl = WholeBodyController(robot, arm_ref, base_ref, WholeBodyOptions(rate_hz=1 / DT))
    ctrl.conf.update(q)
    T0 = ctrl.conf.frame_placement(robot.end_effector)
    line = _Line(T0, [0.3, 0.1, 0.0])  # faster than the arm alone: the base joins in
    ctrl.set_ee_reference(line)
    for k in range(20):  # the controller under way
        q = _tick(ctrl, robot, q, k * DT)
    nu_before, iterations = ctrl.nu.copy(), ctrl.qp.solver.iterations
    pred = WholeBodyRollout(ctrl).predict(q, 20 * DT, 60 * DT, line)
    assert len(pred.t) == 41 and pred.infeasible is None
    assert np.array_equal(ctrl.nu, nu_before) and ctrl.qp.solver.iterations == iterations
    assert ctrl.ee_reference is line
    for k in range(41):  # the controller's own ticks go where the rollout said
        q = _tick(ctrl, robot, q, (20 + k) * DT)
        # equal to the solver's tolerance (its warm start differs: eps_abs 1e-7 per tick)
        assert np.allclose(ctrl.conf.q, pred.q[k], rtol=0.0, atol=1e-6), k
    assert np.hypot(*(pred.q[-1][:2] - pred.q[0][:2])) > 0.01  # the base moved
    assert pred.position_error.max() < 0.005
