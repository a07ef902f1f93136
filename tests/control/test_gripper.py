"""The gripper command (position + max effort) and the friction grasp check."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.control.gripper import GripperController
from wbc.errors import InvalidInputError
from wbc.grasp import grasp_check
from wbc.state import State
from wbc.world import WorldObject


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def test_closing_saturates_at_the_commanded_effort(robot):
    g = GripperController(robot)
    q = robot.configuration({"r_gripper_finger_joint": 0.03, "l_gripper_finger_joint": 0.03})
    g.close(max_effort=25.0)
    tau = g.command(0.0, State(0.0, q, np.zeros(robot.nv)))
    forces = tau[g.idx_v]
    assert np.allclose(forces, -25.0)  # both fingers press inward with the limit
    assert g.squeeze_force() == pytest.approx(25.0)
    assert g.gap(q) == pytest.approx(0.06)
    g.close(max_effort=500.0)  # capped by the hardware's 60 N
    g.command(0.0, State(0.0, q, np.zeros(robot.nv)))
    assert g.squeeze_force() == pytest.approx(60.0)
    g.open()
    g.command(0.0, State(0.0, q, np.zeros(robot.nv)))
    assert g.squeeze_force() == 0.0
    with pytest.raises(InvalidInputError):
        g.set_command(0.05, -1.0)


def test_grasp_check_compares_friction_with_the_weight():
    box = WorldObject("b", "box", (0.06, 0.06, 0.16), 0.5, 0.6, pin.SE3.Identity())
    ok = grasp_check(box, 60.0)
    assert ok.holds and ok.friction_force == pytest.approx(72.0)
    assert ok.required_force == pytest.approx(1.5 * 0.5 * 9.81)
    weak = grasp_check(box, 3.0)
    assert not weak.holds and "slipped" in weak.reason and "3.6 N" in weak.reason
