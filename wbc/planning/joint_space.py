"""Collision-free joint-space paths for free motions: OMPL's RRT-Connect, then shortcutting.

The field's planner library, OMPL (``ompl`` 2.x Python bindings), does the search:
RRT-Connect (Kuffner & LaValle 2000) grows two trees, from the start and from the goal, in the
box of joint positions; every state and every edge (at ``resolution`` [rad] steps) passes the
caller's validity test, here a :class:`wbc.collision.CollisionChecker` with a margin. The path
is then shortened by OMPL's path simplifier (shortcutting: random pairs of path states joined
when the straight segment between them is valid, vertex reduction, smoothing) and returned as
waypoints; :func:`wbc.planning.quintic.JointTrajectory.through` time-parameterises it within
the joint limits (the task checks the resulting trajectory again before it runs it).

Determinism: OMPL draws from its own generator, seeded here (``ompl.util.RNG.setSeed``) before
the planner is built, and the search and the shortcutting end on budgets of validity tests
(``max_checks``, a quarter of it for the shortcutting), counted in the planning thread, not on
wall time: a plan is a function of its inputs and ``seed``, whatever the machine's load. The
``timeout`` [s] is only a safety bound on a pathologically slow validity test; a search it cuts
short is the one case that depends on the machine.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from wbc.errors import InvalidInputError

__all__ = ["JointPath", "plan_joint_path"]

ou.setLogLevel(ou.LOG_NONE)


@dataclass(frozen=True)
class JointPath:
    """A planned joint-space path.

    Attributes:
        waypoints: (k, n) joint positions, start first, goal last [rad | m].
        planning_time_s: Wall time of the search and the shortcutting [s].
        states_checked: Validity tests the planner ran.
    """

    waypoints: np.ndarray
    planning_time_s: float
    states_checked: int


def plan_joint_path(valid: Callable[[np.ndarray], bool], q_start, q_goal, lower, upper, *,
                    seed: int = 0, max_checks: int = 20_000, timeout: float = 60.0,
                    resolution: float = np.deg2rad(1.0)) -> JointPath | None:
    """A path from q_start to q_goal through valid states only, or None when none was found.

    Args:
        valid: The state validity test of a joint vector (n,) (True: collision-free).
        q_start: (n,) joint positions at the start (valid).
        q_goal: (n,) joint positions at the goal (valid).
        lower: (n,) lower bounds of the search box (finite).
        upper: (n,) upper bounds of the search box (finite).
        seed: Seed of OMPL's sampler.
        max_checks: Budget of the search in validity tests (the shortcutting gets a quarter
            of it on top): the termination that keeps a plan deterministic.
        timeout: Safety bound of the search [s] (the shortcutting: a quarter of it).
        resolution: Largest joint step [rad | m] between two checked states along an edge.

    Raises:
        InvalidInputError: Shapes differ, bounds not finite or not ordered, a bad budget or
            timeout.
    """
    q0, q1 = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    n = q0.shape[0]
    if not (q1.shape == lo.shape == hi.shape == (n,)):
        raise InvalidInputError("plan_joint_path: q_start, q_goal, lower, upper must all have "
                                f"shape ({n},)")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
        raise InvalidInputError("plan_joint_path: lower/upper must be finite with lower <= upper")
    if not (np.isfinite(timeout) and timeout > 0):
        raise InvalidInputError(f"plan_joint_path: timeout must be > 0 s, got {timeout}")
    if isinstance(max_checks, bool) or not isinstance(max_checks, int) or max_checks < 1:
        raise InvalidInputError(f"plan_joint_path: max_checks must be an int >= 1, got "
                                f"{max_checks!r}")
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)  # OMPL treats 0 as "no seed"
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    span = np.maximum(hi - lo, 1e-9)
    for i in range(n):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(lo[i] + span[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    counter = [0]

    def is_valid(state) -> bool:
        counter[0] += 1
        return bool(valid(np.array([state[i] for i in range(n)])))

    setup.setStateValidityChecker(is_valid)
    si = setup.getSpaceInformation()
    si.setStateValidityCheckingResolution(float(resolution / space.getMaximumExtent()))
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i] = float(np.clip(q0[i], lo[i], lo[i] + span[i]))
        goal[i] = float(np.clip(q1[i], lo[i], lo[i] + span[i]))
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(si))
    solved = setup.solve(_budget(counter, max_checks, timeout))
    if not (solved and setup.haveExactSolutionPath()):
        return None
    setup.simplifySolution(_budget(counter, max(1, max_checks // 4), 0.25 * timeout))
    path = setup.getSolutionPath()
    waypoints = np.array([[path.getState(k)[i] for i in range(n)]
                          for k in range(path.getStateCount())])
    waypoints[0], waypoints[-1] = q0, q1
    elapsed = setup.getLastPlanComputationTime() + setup.getLastSimplificationTime()
    return JointPath(waypoints, float(elapsed), counter[0])


def _budget(counter: list[int], checks: int, timeout: float) -> ob.PlannerTerminationCondition:
    """Stop after ``checks`` more validity tests (``counter[0]`` counts them) or, as a safety
    bound only, ``timeout`` [s] of wall time."""
    import time

    stop_at, deadline = counter[0] + checks, time.perf_counter() + float(timeout)
    return ob.PlannerTerminationCondition(
        lambda: counter[0] >= stop_at or time.perf_counter() > deadline)
