"""The public API refuses bad arguments at its edges with wbc.errors, naming the argument."""

import math

import numpy as np
import pytest

from wbc import dynamics
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.kinematics import base_velocity_map
from wbc.planning.astar import astar, plan_world
from wbc.planning.grid import OccupancyGrid
from wbc.planning.quintic import JointTrajectory
from wbc.robot import load_robot
from wbc.sim.simulator import Simulator

ROBOT = load_robot("fetch")
Q = ROBOT.pose("tuck")
Q_NAN = Q.copy()
Q_NAN[7] = np.nan
GRID = OccupancyGrid.empty((2.0, 2.0), 0.1)
TRAJ = JointTrajectory.quintic(["a"], [0.0], [1.0], 1.0, 1.0)


def _q(**changes):
    q = Q.copy()
    for k, v in changes.items():
        q[int(k[1:])] = v
    return q


CASES = [
    (lambda: Configuration(ROBOT, Q[:3]), r"Configuration: q must have shape \(23,\), got \(3,\)"),
    (lambda: Configuration(ROBOT, Q_NAN), r"Configuration: q has NaN or infinite entries"),
    (lambda: Configuration(ROBOT, Q).frame_placement(3), r"frame must be a name \(str\)"),
    (lambda: ROBOT.with_base_pose(Q, math.nan, 1.0, 0.0), r"with_base_pose: x must be finite"),
    (lambda: ROBOT.with_base_pose(Q, 0.0, 1.0, "a"), r"with_base_pose: yaw must be a number"),
    (lambda: ROBOT.base_pose(_q(i0=np.nan)), r"base_pose: q's base entries has NaN"),
    (lambda: ROBOT.base_pose(Q[:2]), r"base_pose: q must be 23 numbers"),
    (lambda: ROBOT.set_joint(Q.copy(), "elbow_flex_joint", math.inf),
     r"set_joint: the value of 'elbow_flex_joint' must be finite"),
    (lambda: ROBOT.get_joint(Q[:3], "elbow_flex_joint"), r"get_joint: q must be 23 numbers"),
    (lambda: ROBOT.configuration([1, 2]), r"configuration: positions must be a mapping"),
    (lambda: ROBOT.pose("tuck", Q[:3]), r"configuration: q must have shape \(23,\)"),
    (lambda: ROBOT.set_group_positions(Q, "arm", [1.0, 2.0]),
     r"set_group_positions: values of 'arm' must have shape \(7,\)"),
    (lambda: ROBOT.random_configuration(3), r"rng must be a Generator"),
    (lambda: ROBOT.joint_id(["a"]), r"joint must be a name \(str\)"),
    (lambda: GRID.with_circle((math.nan, 1.0), 0.5),
     r"with_circle: center_xy \(x, y\) \[m\] has NaN or infinite entries \(at index 0\)"),
    (lambda: GRID.with_circle((1.0, 1.0), -0.5), r"with_circle: radius must be >= 0"),
    (lambda: GRID.with_rectangle((1, 1), (0.5, 0.5), yaw=math.inf),
     r"with_rectangle: yaw \[rad\] must be finite, got inf"),
    (lambda: GRID.with_rectangle((1, 1), (0.5, 0.5, 1.0)), r"size_xy \[m\] must have shape"),
    (lambda: GRID.inflate("a"), r"inflate: radius_m must be a number"),
    (lambda: OccupancyGrid.empty((1e6, 1e6), 0.001), r"cells; at most"),
    (lambda: GRID.is_free_cell("a", 1), r"a cell \(ix, iy\) must be two integers"),
    (lambda: astar(np.zeros((5, 5), bool), (0, 0), (1, 1)), r"grid must be an OccupancyGrid"),
    (lambda: astar(GRID, (0, 0), (1, 1), corner_cutting="yes"), r"corner_cutting must be"),
    (lambda: plan_world(GRID, "ab", (1.0, 1.0)), r"plan_world: p_world_start: a world point"),
    (lambda: plan_world(GRID, (0.5, 0.5), (math.nan, 1.0)), r"plan_world: p_world_goal: "),
    (lambda: JointTrajectory.quintic(["a"], [0.0], [1.0], 1e-200, 1.0),
     r"v_max must be in \[1e-06, 1e\+09\] for every joint, got \[1e-200\]"),
    (lambda: JointTrajectory.quintic(["a"], [0.0], [1e300], 1.0, 1.0),
     r"q1 must be at most 1e\+09"),
    (lambda: TRAJ.sample("a"), r"t must be a time \[s\] or times, got 'a'"),
    (lambda: Simulator("fetch"), r"Simulator: robot must be a Robot"),
    (lambda: Simulator(ROBOT, q="abc"), r"Simulator.reset: q must be numbers, got 'abc'"),
    (lambda: Simulator(ROBOT, q=Q_NAN), r"Simulator.reset: q has NaN or infinite entries"),
    (lambda: Simulator(ROBOT, Q).step("a"), r"Simulator.step: tau must be 17 numbers"),
    (lambda: Simulator(ROBOT, Q).run(None, math.inf), r"Simulator.run: duration \[s\] must be "
                                                      r"finite"),
    (lambda: Simulator(ROBOT, Q).run(None, 0.1), r"controller must have a command"),
    (lambda: dynamics.mass_matrix(ROBOT, Q_NAN), r"q has NaN or infinite entries"),
    (lambda: dynamics.inverse_dynamics(ROBOT, Q, "a", np.zeros(ROBOT.nv)), r"v must be numbers"),
    (lambda: base_velocity_map(math.nan), r"base_velocity_map: yaw \[rad\] must be finite"),
]


@pytest.mark.parametrize("call,message", CASES, ids=[f"case{i}" for i in range(len(CASES))])
def test_bad_arguments_name_the_argument(call, message):
    with pytest.raises(InvalidInputError, match=message):
        call()


def test_tiny_motions_stay_finite_and_within_limits():
    traj = JointTrajectory.quintic(["a"], [0.0], [1e-300], 1.0, 1.0)
    q, v, a = traj.sample(np.linspace(traj.t0, traj.t_end, 11))
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    assert np.max(np.abs(v)) <= 1.0 and np.max(np.abs(a)) <= 1.0
    assert q[-1, 0] == pytest.approx(1e-300, abs=1e-310)
