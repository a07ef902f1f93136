"""The whole-body QP's distance dampers (control.whole_body.collision_avoidance): a gripper path
aimed through a board stops short of it, the unconstrained one enters it; bad options named."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.references import BaseReference, JointReference
from wbc.state import State
from wbc.wholebody.controller import WholeBodyController
from wbc.wholebody.options import WholeBodyOptions
from wbc.world import Shelf, World

DT = 0.005  # [s] one QP tick at 200 Hz
SPEED, DURATION = 0.1, 3.0  # the gripper's target goes down 0.3 m


class _Down:
    """The gripper's target straight down at SPEED from T0 for DURATION, then still."""

    def __init__(self, T0):
        self.T0 = T0

    def sample(self, t):
        T = self.T0.copy()
        T.translation = self.T0.translation - np.array([0.0, 0.0, SPEED * min(t, DURATION)])
        return T, np.r_[0.0, 0.0, -SPEED if t < DURATION else 0.0, 0.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def table(robot):
    """The robot at the origin in its ready pose; a one-board shelf (a table) whose top is
    15 cm below the gripper, under it."""
    q0 = robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0)
    p = Configuration(robot, q0).frame_placement("gripper_link").translation
    top = float(p[2] - 0.15)
    shelf = Shelf("table", (float(p[0]) + 0.1, float(p[1])), np.pi, (0.5, 0.8, top + 0.01),
                  (top,))
    return q0, World(size_xy=(6.0, 6.0), origin_xy=(-3.0, -3.0), shelves={"table": shelf})


def _run(robot, q0, world, **options):
    """Kinematic run (q <- q (+) S nu dt) of the gripper's path down; the robot's clearance to
    the world at every tick."""
    checker = CollisionChecker(robot, world)
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, np.array([robot.get_joint(q0, j) for j in joints]))
    ctrl = WholeBodyController(robot, arm_ref, BaseReference(robot.base_pose(q0)),
                               WholeBodyOptions(**options), collision=checker)
    ctrl.set_ee_reference(_Down(Configuration(robot, q0).frame_placement("gripper_link")))
    q, v, found = q0.copy(), np.zeros(robot.nv), []
    for k in range(int(1.3 * DURATION / DT)):
        t = k * DT
        nu = ctrl.update(t, State(t, q, v))
        v = ctrl.conf.S @ nu
        q = pin.integrate(robot.model, q, v * DT)
        found.append(checker.clearance(q, ("world",)))
    return q, found


def test_a_path_through_the_board_stops_short_of_it(robot, table):
    q0, world = table
    _, free = _run(robot, q0, world)
    worst = min(free, key=lambda c: c.distance)
    assert worst.distance < -0.02, worst.describe()  # the unconstrained path enters the board
    assert worst.pair[1].startswith("table board")

    safety = 0.01
    q, damped = _run(robot, q0, world, collision_avoidance=True, collision_safety=safety)
    worst = min(damped, key=lambda c: c.distance)
    assert worst.distance >= safety - 1e-3, worst.describe()  # never closer than the damper's
    assert worst.pair[1].startswith("table board")
    # it went as far down as the board lets it: the closest link ends at the safety distance
    assert damped[-1].distance == pytest.approx(safety, abs=2e-3)
    z_end = Configuration(robot, q).frame_placement("gripper_link").translation[2]
    z_0 = Configuration(robot, q0).frame_placement("gripper_link").translation[2]
    assert z_0 - z_end > 0.05


def test_options_are_validated_and_need_a_checker(robot, table):
    with pytest.raises(InvalidInputError, match="collision_influence"):
        WholeBodyOptions(collision_avoidance=True, collision_safety=0.2, collision_influence=0.1)
    with pytest.raises(InvalidInputError, match="collision_avoidance"):
        WholeBodyOptions.from_mapping({"collision_avoidance": "yes"})
    with pytest.raises(InvalidInputError, match="collision_gain"):
        WholeBodyOptions(collision_gain=0.0)
    q0, _ = table
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, np.array([robot.get_joint(q0, j) for j in joints]))
    with pytest.raises(InvalidInputError, match="collision model"):
        WholeBodyController(robot, arm_ref, BaseReference(robot.base_pose(q0)),
                            WholeBodyOptions(collision_avoidance=True))
