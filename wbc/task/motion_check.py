"""Every arm motion checked for collisions before it runs; free motions planned around them.

A motion is a :class:`~wbc.planning.quintic.JointTrajectory` of the tracked joints with the base
held at its final pose. :func:`first_collision` samples it so that between two checked samples
no joint moves more than ``STEP_RAD`` (1 deg) and no point of the robot moves more than
``STEP_M`` (1 cm): a point of the robot (or of a held object) moves at most
``sum_j L_j |dq_j|`` with L_j the reach of joint j (:func:`wbc.collision.replay.joint_reach`,
a bound by the triangle inequality; 1 for a prismatic joint). Each sample is checked by the
collision checker (robot and held object vs the world, robot vs itself) with a margin.

A motion of the whole-body controller is given by the configurations its QP leads to, tick by
tick (:mod:`wbc.wholebody.rollout`): :func:`first_collision_along` resamples them at the same
1 deg / 1 cm, the base's motion counted too.

:func:`plan_around` is the avoidance of a free motion whose direct path collides: RRT-Connect in
the joints that move (:func:`wbc.planning.joint_space.plan_joint_path`), then a trajectory
through the waypoints within the limits, checked again.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from wbc.collision import KINDS, Clearance, CollisionChecker
from wbc.collision.replay import joint_reach, robot_steps
from wbc.configuration import Configuration
from wbc.planning.joint_space import plan_joint_path
from wbc.planning.quintic import JointTrajectory
from wbc.robot import Robot

__all__ = ["PENETRATION_TOLERANCE", "STEP_M", "STEP_RAD", "first_collision",
           "first_collision_along", "plan_around"]

STEP_RAD = np.deg2rad(1.0)  # largest joint step between two checked samples
STEP_M = 0.01  # [m] largest displacement of any point of the robot between two samples
PENETRATION_TOLERANCE = 0.001  # [m] contact deeper than this is a collision
PLAN_MARGIN = 0.01  # [m] clearance the planner keeps when start and goal allow it
PLAN_CHECKS = 20_000  # validity tests the planner may spend (a budget, not a clock: deterministic)
DENSE = 400  # samples per trajectory second before the 1 deg / 1 cm resampling
BASE_STEP_S = 0.005  # [s] between the checks of a motion while the base drives
VIA_STEP = 0.05  # [rad | m] planned waypoints are subdivided to this so the spline hugs them


def _step_metric(robot: Robot, joints: tuple[str, ...], dq: np.ndarray) -> np.ndarray:
    """Per step: how many 1 deg / 1 cm steps it spans (>= the finer of the two bounds)."""
    prismatic = np.array([robot.model.joints[robot.joint_id(j)].shortname()
                          .removeprefix("JointModel").startswith("P") for j in joints])
    reach = joint_reach(robot)
    lever = np.array([1.0 if p else reach[robot.joint_id(j)]
                      for j, p in zip(joints, prismatic, strict=True)])
    a = np.abs(dq)
    per_joint = np.max(np.where(prismatic, a / STEP_M, a / STEP_RAD), axis=1)
    sweep = (a @ lever) / STEP_M
    return np.maximum(per_joint, sweep)


def sample_times(robot: Robot, traj: JointTrajectory) -> np.ndarray:
    """Times along ``traj`` at which to check it: consecutive samples <= 1 deg / 1 cm apart."""
    t0, t1 = traj.t_end - traj.duration, traj.t_end
    if traj.duration <= 0.0:
        return np.array([t1])
    n = max(2, int(np.ceil(traj.duration * DENSE)) + 1)
    t = np.linspace(t0, t1, n)
    q = np.asarray(traj.sample(t)[0])
    steps = _step_metric(robot, tuple(traj.joint_names), np.diff(q, axis=0))
    s = np.concatenate([[0.0], np.cumsum(steps)])
    k = int(np.ceil(s[-1])) + 1
    return np.interp(np.linspace(0.0, s[-1], max(k, 2)), s, t)


def first_collision(checker: CollisionChecker, q_of: Callable[[np.ndarray], np.ndarray],
                    robot: Robot, traj: JointTrajectory,
                    margin: float = -PENETRATION_TOLERANCE,
                    base_at: Callable[[float], tuple] | None = None,
                    kinds: tuple[str, ...] = KINDS) -> tuple[float, Clearance] | None:
    """The first (time, closest pair) along ``traj`` closer than ``margin``, or None.

    Args:
        checker: The collision checker (synced with the world and the grasp).
        q_of: Full q of the tracked-joint positions (the base and the other joints fixed).
        robot: The robot.
        traj: The motion.
        margin: Required clearance [m] (default: penetration up to 1 mm accepted).
        base_at: For an arm motion while the base drives: the base pose (x [m], y [m],
            yaw [rad]) at a time [s] (e.g. the first three of a BaseReference's sample); the
            motion is then also checked every ``BASE_STEP_S`` [s] (at 1 m/s, 5 mm).
        kinds: Which pairs to check (:data:`wbc.collision.KINDS`, all by default).
    """
    times = sample_times(robot, traj)
    if base_at is not None:  # the base moves too: at least every BASE_STEP_S
        times = np.union1d(times, np.arange(traj.t_end - traj.duration, traj.t_end,
                                            BASE_STEP_S))
    q_tracked = np.asarray(traj.sample(times)[0])
    conf = Configuration(robot, q_of(q_tracked[0]))
    for t, qt in zip(times, q_tracked, strict=True):
        q = q_of(qt)
        if base_at is not None:
            q = robot.with_base_pose(q, *base_at(float(t)))
        conf.update(q)
        hit = checker.colliding(conf, margin, kinds)
        if hit is not None:
            return float(t), hit
    return None


def first_collision_along(checker: CollisionChecker, robot: Robot, t: np.ndarray,
                          q: np.ndarray, margin: float = -PENETRATION_TOLERANCE,
                          kinds: tuple[str, ...] = KINDS) -> tuple[float, Clearance] | None:
    """The first (time, closest pair) closer than ``margin`` along a motion given as
    configurations (N, nq) at times t (N,) [s] (e.g. a rollout of the whole-body QP,
    :mod:`wbc.wholebody.rollout`), or None.

    The motion is resampled so that between two checked samples no point of the robot moves
    more than ``STEP_M`` and neither the base's yaw nor a joint more than ``STEP_RAD``
    (:func:`wbc.collision.replay.robot_steps`: the bounds are additive along the motion, so
    samples at equal steps of their running sum are that close): the given configurations
    closer than that are skipped, a longer step between two of them is interpolated
    (``pinocchio.interpolate``; the base along its SE(2) geodesic). ``kinds``: which pairs
    are checked (:data:`wbc.collision.KINDS`, all by default).
    """
    q = np.asarray(q, dtype=float)
    t = np.asarray(t, dtype=float)
    if len(t) == 0:
        return None
    point, _, angle = robot_steps(robot, q)
    s = np.concatenate([[0.0], np.cumsum(np.maximum(point / STEP_M, angle / STEP_RAD))])
    levels = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1])) + 1))
    conf = Configuration(robot, q[0])
    for level in levels:
        i = min(int(np.searchsorted(s, level, side="right")) - 1, len(t) - 1)
        if i == len(t) - 1 or s[i + 1] <= s[i]:
            q_k, t_k = q[i], t[i]
        else:
            u = (level - s[i]) / (s[i + 1] - s[i])
            q_k = pin.interpolate(robot.model, q[i], q[i + 1], u)
            t_k = t[i] + u * (t[i + 1] - t[i])
        conf.update(q_k)
        hit = checker.colliding(conf, margin, kinds)
        if hit is not None:
            return float(t_k), hit
    return None


def plan_around(checker: CollisionChecker, q_of: Callable[[np.ndarray], np.ndarray],
                robot: Robot, joints: tuple[str, ...], q0: np.ndarray, q1: np.ndarray,
                lower: np.ndarray, upper: np.ndarray, v_max: np.ndarray, a_max: np.ndarray,
                t0: float, seed: int) -> tuple[JointTrajectory | None, str]:
    """A collision-free trajectory of ``joints`` from q0 to q1, or (None, why not).

    RRT-Connect searches the joints that move (the others stay); the validity test keeps
    ``PLAN_MARGIN`` when start and goal have it (less when they do not).
    """
    moving = np.flatnonzero(np.abs(q1 - q0) > 1e-9)
    if moving.size == 0:
        return None, "nothing to plan"
    c0 = checker.clearance(q_of(q0)).distance
    c1 = checker.clearance(q_of(q1)).distance
    margin = float(np.clip(min(c0, c1) - 1e-3, -PENETRATION_TOLERANCE, PLAN_MARGIN))
    conf = Configuration(robot, q_of(q0))

    def full(x: np.ndarray) -> np.ndarray:
        q = q0.copy()
        q[moving] = x
        return q

    def valid(x: np.ndarray) -> bool:
        conf.update(q_of(full(x)))
        return checker.is_clear(conf, margin)

    path = plan_joint_path(valid, q0[moving], q1[moving], lower[moving], upper[moving],
                           seed=seed, max_checks=PLAN_CHECKS)
    if path is None:
        return None, f"RRT-Connect found no path within {PLAN_CHECKS} validity tests"
    pts = [path.waypoints[0]]
    for a, b in zip(path.waypoints[:-1], path.waypoints[1:], strict=True):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / VIA_STEP)))
        pts += [a + (b - a) * (i / k) for i in range(1, k + 1)]
    waypoints = np.array([full(p) for p in pts])
    traj = JointTrajectory.through(joints, waypoints, v_max, a_max, t0=t0)
    hit = first_collision(checker, q_of, robot, traj)
    if hit is not None:
        return None, (f"the planned path's trajectory collides at t = {hit[0]:.2f} s: "
                      f"{hit[1].describe()}")
    return traj, f"planned around ({len(path.waypoints)} waypoints, {path.states_checked} " \
                 f"states checked, {path.planning_time_s:.2f} s)"
