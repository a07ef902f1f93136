"""Finger-object contact: where the pads meet an object, pushing an off-centre object to the
centre, stops on the surface, the grasp through rotations; penetration measured by coal."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.configuration import Configuration
from wbc.control.gripper import GripperController
from wbc.grasp import GRASP_REGION
from wbc.sim.fingers import pad_grid, span_along_closing_axis
from wbc.sim.simulator import SimOptions, Simulator
from wbc.sim.world_sim import SimulatedWorld
from wbc.world import DropZone, World, WorldObject


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


LINES = pad_grid((0.06, 0.03))


def _obj(shape, size, T):
    return WorldObject("o", shape, size, 0.5, 0.6, T)


# --------------------------------------------------------------------------- geometry
def test_span_of_a_box_face_on_and_off_centre():
    T_g = pin.SE3(np.eye(3), np.array([1.0, 2.0, 0.8]))
    box = _obj("box", (0.06, 0.08, 0.16), pin.SE3(np.eye(3), np.array([1.0, 2.012, 0.8])))
    span = span_along_closing_axis(box, T_g, LINES)
    assert span.s_min == pytest.approx(0.012 - 0.04) and span.s_max == pytest.approx(0.052)
    assert span.hits >= 9
    far = _obj("box", (0.06, 0.08, 0.16), pin.SE3(np.eye(3), np.array([1.2, 2.0, 0.8])))
    assert span_along_closing_axis(far, T_g, LINES) is None


def test_span_of_a_turned_box_is_its_extreme_corner_within_the_pad():
    """A box turned by theta about the gripper's z: its face reaches farthest at a pad corner,
    s_max = w/2 / cos(theta) + l/2 tan(theta) (l/2 = 0.03 m, the pad's corner line)."""
    theta = 0.05
    T_g = pin.SE3(np.eye(3), np.zeros(3))
    box = _obj("box", (0.2, 0.06, 0.16), pin.SE3(pin.utils.rpyToMatrix(0, 0, theta), np.zeros(3)))
    span = span_along_closing_axis(box, T_g, LINES)
    expected = 0.03 / np.cos(theta) + 0.03 * np.tan(theta)
    assert span.s_max == pytest.approx(expected, abs=1e-12)
    assert span.s_min == pytest.approx(-expected, abs=1e-12)


def test_span_of_an_upright_cylinder_and_of_one_lying_across():
    T_g = pin.SE3(np.eye(3), np.zeros(3))
    can = _obj("cylinder", (0.03, 0.12), pin.SE3(np.eye(3), np.array([0.01, 0.0, 0.0])))
    span = span_along_closing_axis(can, T_g, LINES)
    assert span.s_max == pytest.approx(0.03, abs=1e-12)  # at its axis, 10 mm off the pad centre
    beside = _obj("cylinder", (0.03, 0.12), pin.SE3(np.eye(3), np.array([0.05, 0.0, 0.0])))
    span = span_along_closing_axis(beside, T_g, LINES)  # the pad's edge (x = 30 mm) meets it
    assert span.s_max == pytest.approx(np.sqrt(0.03 ** 2 - 0.02 ** 2), abs=1e-12)
    across = _obj("cylinder", (0.02, 0.1), pin.SE3(pin.utils.rpyToMatrix(np.pi / 2, 0, 0),
                                                     np.zeros(3)))  # axis along the gripper's y
    span = span_along_closing_axis(across, T_g, LINES)
    assert span.s_min == pytest.approx(-0.05) and span.s_max == pytest.approx(0.05)


# --------------------------------------------------------------------------- closing
def _pad_penetration(robot, q, obj, collision, gdata, data) -> float:
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, collision, gdata)
    shape = coal.Box(*obj.size) if obj.shape == "box" else coal.Cylinder(*obj.size)
    T_obj = coal.Transform3s(obj.T_world_object.rotation, obj.T_world_object.translation)
    worst = 0.0
    for k, g in enumerate(collision.geometryObjects):
        if "finger" in g.name:
            M = gdata.oMg[k]
            d = coal.distance(g.geometry, coal.Transform3s(M.rotation, M.translation), shape,
                              T_obj, coal.DistanceRequest(), coal.DistanceResult())
            worst = max(worst, -d)
    return worst


class Bench:
    """The robot standing still (no gravity), an object between its open pads, the gripper
    closing with 60 N per finger; the runner's schedule (contacts at 200 Hz, and each step)."""

    def __init__(self, robot, shape, size, p_gripper_object, rpy=(0.0, 0.0, 0.0), q0=None):
        self.robot = robot
        q0 = robot.pose("ready") if q0 is None else q0
        self.sim = Simulator(robot, q0, options=SimOptions(gravity=False))
        self.conf = Configuration(robot, q0)
        T_wg = self.conf.frame_placement(robot.end_effector)
        T_wo = T_wg * pin.SE3(pin.utils.rpyToMatrix(*rpy), np.asarray(p_gripper_object, float))
        obj = WorldObject("o", shape, size, 0.5, 0.6, T_wo)
        self.world = World((10.0, 10.0), objects={"o": obj})
        self.env = SimulatedWorld(self.world, self.sim, self.conf)
        self.gripper = GripperController(robot)
        self.gripper.set_command(self.gripper.gap(q0), 60.0)
        _, self.collision = robot.geometry
        self.gdata, self.data = self.collision.createData(), robot.model.createData()
        self.worst = 0.0

    def run(self, duration, wrist_torque=0.0):
        i_roll = self.robot.joint_v("wrist_roll_joint").start
        state = self.sim.state
        for k in range(int(round(duration / self.sim.dt))):
            if k % 5 == 0:
                self.conf.update(state.q, state.v)
                self.env.follow_gripper()
                self.env.update_contacts()
            tau = self.gripper.command(state.t, state)
            tau[i_roll] += wrist_torque
            state = self.sim.step(tau)
            self.env.step(self.sim.dt)
            self.worst = max(self.worst, _pad_penetration(
                self.robot, state.q, self.world.objects["o"], self.collision, self.gdata,
                self.data))
        self.conf.update(state.q, state.v)
        self.env.follow_gripper()
        self.env.update_contacts()

    def p_gripper_object(self):
        T_wg = self.conf.frame_placement(self.robot.end_effector)
        return T_wg.actInv(self.world.objects["o"].T_world_object.translation)


@pytest.mark.parametrize("shape,size,offset", [
    ("box", (0.06, 0.06, 0.16), (0.0, 0.0, 0.0)),
    ("box", (0.06, 0.06, 0.16), (0.0, 0.02, 0.0)),  # 20 mm off-centre along the closing axis
    ("box", (0.06, 0.06, 0.16), (GRASP_REGION[0], -0.02, -GRASP_REGION[1])),  # region's corner
    ("cylinder", (0.03, 0.12), (0.02, -0.015, 0.01)),
])
def test_closing_pushes_the_object_to_the_centre_and_stops_on_its_surface(robot, shape, size,
                                                                         offset):
    bench = Bench(robot, shape, size, offset)
    bench.gripper.close(60.0)
    bench.run(1.0)
    assert bench.env.in_contact("o"), bench.env.contact_problem("o")
    p = bench.p_gripper_object()
    assert abs(p[1]) < 1e-3  # pushed to the centre by the first pad, until the second touched
    # it slid on its support: the gripper frame only moved by the fingers' reactions
    assert p[0] == pytest.approx(offset[0], abs=5e-4) and p[2] == pytest.approx(offset[2], abs=5e-4)
    assert bench.worst <= 1e-3  # pad penetration at every step, by coal
    assert bench.env.pad_clearance("o") <= 1e-4  # both pads on the surface
    assert bench.gripper.squeeze_force() == pytest.approx(60.0)


def test_a_slightly_turned_gripper_still_grasps_a_centred_box(robot):
    """The issue's width-tolerance case: a few mrad of rotation must not read as "closed on
    nothing"."""
    bench = Bench(robot, "box", (0.06, 0.06, 0.16), (0.0, 0.0, 0.0), rpy=(0.004, 0.003, 0.006))
    bench.gripper.close(60.0)
    bench.run(0.8)
    assert bench.env.in_contact("o"), bench.env.contact_problem("o")
    assert bench.worst <= 1e-3


def test_the_grasp_holds_through_rotations_and_opening_lets_go(robot):
    bench = Bench(robot, "box", (0.06, 0.06, 0.16), (0.0, 0.01, 0.0))
    bench.gripper.close(60.0)
    bench.run(0.8)
    assert bench.env.in_contact("o")
    bench.env.attach("o")
    roll0 = robot.get_joint(bench.sim.q, "wrist_roll_joint")
    bench.run(0.5, wrist_torque=2.0)  # roll the wrist with the object held
    assert abs(robot.get_joint(bench.sim.q, "wrist_roll_joint") - roll0) > 0.1
    assert bench.env.in_contact("o") and bench.worst <= 1e-3
    # a zone around it: a held object is never in a zone, a released one at rest is
    p = bench.world.objects["o"].T_world_object.translation
    bench.world.zones["z"] = DropZone("z", (p[0], p[1], p[2] - 0.3), (0.5, 0.5), 0.5)
    assert bench.world.zone_of("o") == "z"  # inside its walls, between its floor and rim
    assert bench.env.in_zone("o") is None  # but held
    bench.gripper.open()
    bench.run(0.5)
    assert bench.env.pad_clearance("o") > 0.005
    assert bench.env.in_zone("o") is None  # still held
    assert bench.env.detach() == "o"
    assert bench.env.in_zone("o") is None and bench.env.settling  # released, falling
    for _ in range(2000):
        bench.env.step(1e-3)
    assert not bench.env.settling and bench.env.in_zone("o") == "z"


def test_a_missed_grasp_says_where_the_object_was(robot):
    # its bottom 5 mm above the pads
    bench = Bench(robot, "box", (0.06, 0.06, 0.16), (0.0, 0.0, 0.1))
    bench.gripper.close(60.0)
    bench.run(0.6)
    assert not bench.env.in_contact("o")
    problem = bench.env.contact_problem("o")
    assert "miss 'o'" in problem and "(0, 0, 100) mm" in problem


def _box_ahead(robot, distance):
    """A Bench with a box straight ahead of the open gripper (along its x, the approach), placed
    so that the gripper's closest part is ``distance`` [m] from it (bisection on coal's exact
    distance)."""
    from wbc.bench.sim import PREGRASP  # the gripper level, pointing ahead
    q0 = robot.configuration(PREGRASP, robot.pose("ready"))
    size = (0.06, 0.2, 0.16)  # wider than the open gap: the fingers' tips meet its face
    lo, hi = 0.0, 0.4
    for _ in range(60):
        x = 0.5 * (lo + hi)
        bench = Bench(robot, "box", size, (x, 0.0, 0.0), q0=q0)
        d = bench.env._grip_contact("o")[0]
        lo, hi = (x, hi) if d < distance else (lo, x)
    return bench


def test_the_gripper_feels_what_it_touches_and_pushes_what_it_enters(robot):
    """Contact sensing: within TOUCH_SENSE of an object, not beyond. A gripper part inside an
    object (a tip or the palm, where the pads' model does not reach) pushes it out along the
    contact normal's horizontal part: no penetration left, its height unchanged."""
    from wbc.sim.world_sim import TOUCH, TOUCH_SENSE
    assert not _box_ahead(robot, 2 * TOUCH_SENSE).env.touching("o")
    assert _box_ahead(robot, 0.5 * TOUCH_SENSE).env.touching("o")
    bench = _box_ahead(robot, -0.004)  # 4 mm inside
    z0 = bench.world.objects["o"].T_world_object.translation[2]
    assert bench.env._grip_contact("o")[0] == pytest.approx(-0.004, abs=1e-6)
    bench.env.update_contacts()
    assert bench.env._grip_contact("o")[0] >= -TOUCH - 1e-6
    assert bench.world.objects["o"].T_world_object.translation[2] == pytest.approx(z0, abs=1e-12)
