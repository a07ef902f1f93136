"""Clearances along a recorded motion: every frame's closest pairs, and the run's minima.

Given the robot's q at each frame, the objects' poses and which object the gripper held, each
frame is checked like a live configuration: the world's objects at their recorded poses, the
held one attached to the end effector where it was when the hold began. The result is, per kind
(``world``: robot links vs the world; ``grip``: the gripper's links vs the objects, where a
grasp touches; ``held``: the held object vs the world; ``self``: robot vs itself and vs the held
object), the signed distance of every frame and the minimum with its pair and time.

Not every frame needs the narrow phase: between two frames no point of the robot moves more
than ``|d base_xy| + R |d yaw| + sum_j L_j |dq_j|``, L_j the reach of joint j (the lengths of
the joint placements down its subtree plus the farthest point of a shape there, the held
object's half diagonal included; 1 for a prismatic joint; R the same from the base's axis; the
wheels, solids of revolution about their axles, do not count) and no object more than its
centre's displacement plus its rotation times its half diagonal. A distance therefore falls by
at most the sum of those bounds (for ``self`` only the joint terms: a joint moves one link of a
pair relative to the other, or neither). A
frame whose bound from the last exactly checked frame (its distance minus the accumulated
bound) stays above a first guess of the minimum (every ``COARSE``-th frame checked exactly)
cannot hold the minimum and is not checked exactly: its recorded distance is that certified
lower bound. So every frame is covered: its true distance is at least the recorded one, and the
minimum is exact (both to coal's GJK tolerance, ~1e-6 m).

A frame whose closest pair of a kind is beyond ``RANGE`` records RANGE for it (a lower bound
too): how far the nearest of 10,000 stored boxes is from the gripper is no clearance worth the
whole world in the collision scene. A kind that never came within RANGE has no minimum.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.collision.checker import KINDS, Clearance, CollisionChecker
from wbc.configuration import Configuration
from wbc.robot import BASE_JOINT, Robot
from wbc.world import World

__all__ = ["ClearanceTrace", "clearance_trace", "joint_reach", "robot_steps"]

HELD_REACH = 0.3  # [m] bound on a held object's farthest point from the end effector
COARSE = 25  # frames between the exact checks of the first pass
RANGE = 1.0  # [m] distances beyond it are recorded as RANGE, a lower bound (module docstring)


@dataclass(frozen=True)
class ClearanceTrace:
    """Per-kind signed distances of every frame and the minima.

    Attributes:
        t: (N,) frame times [s].
        distance: kind -> (N,) signed distance [m], exact or a certified lower bound (module
            docstring); +inf where the kind has no pair (``held`` while nothing is held).
        exact: kind -> (N,) True where the distance was computed exactly.
        minimum: kind -> the closest :class:`Clearance` over the frames.
        t_min: kind -> its time [s].
    """

    t: np.ndarray
    distance: dict[str, np.ndarray]
    exact: dict[str, np.ndarray]
    minimum: dict[str, Clearance]
    t_min: dict[str, float]

    def to_json(self) -> dict:
        """``{kind: {"distance_m", "pair", "t", "p_a", "p_b"}}`` for report.json (kinds that
        had a pair; p_a, p_b the pair's closest points in the world [m])."""
        return {kind: {"distance_m": round(float(c.distance), 6), "pair": list(c.pair),
                       "t": round(self.t_min[kind], 4),
                       "p_a": [round(float(v), 5) for v in c.p_a],
                       "p_b": [round(float(v), 5) for v in c.p_b]}
                for kind, c in self.minimum.items() if np.isfinite(c.distance)}


def _se3(pose7: np.ndarray) -> pin.SE3:
    x, y, z, qx, qy, qz, qw = (float(v) for v in pose7)
    return pin.SE3(pin.Quaternion(qw, qx, qy, qz).toRotationMatrix(), np.array([x, y, z]))


def clearance_trace(robot: Robot, world: World, t: np.ndarray, q: np.ndarray,
                    object_poses: Mapping[str, np.ndarray], held: Sequence[str | None],
                    kinds: tuple[str, ...] = KINDS) -> ClearanceTrace:
    """Check every frame of a recorded motion (module docstring).

    Args:
        robot: The robot.
        world: The world (its objects are moved to the recorded poses; pass a copy to keep
            the original).
        t: (N,) frame times [s].
        q: (N, nq) configurations.
        object_poses: object name -> (N, 7) poses (x, y, z, qx, qy, qz, qw) in the world.
        held: (N,) the held object's name at each frame, or None.
        kinds: Which kinds to measure.
    """
    checker = CollisionChecker(robot, world)
    step_world, step_self = _motion_bounds(robot, q, object_poses, world)
    n = len(t)
    dist = {kind: np.full(n, np.inf) for kind in kinds}
    exact = {kind: np.zeros(n, dtype=bool) for kind in kinds}
    best: dict[str, Clearance | None] = {kind: None for kind in kinds}
    t_min = {kind: float("nan") for kind in kinds}
    placed: dict[str, np.ndarray] = {}  # the pose each object was last put at

    def place(name: str, k: int) -> bool:
        pose = object_poses[name][k]
        last = placed.get(name)
        if last is not None and np.array_equal(last, pose):
            return False
        world.set_object_pose(name, _se3(pose))
        placed[name] = pose
        return True

    def check(k: int, todo: tuple[str, ...]) -> None:
        held_k = held[k]
        moved = False
        for name in object_poses:
            if name != held_k:
                moved |= place(name, k)
        if held_k != checker.held:
            if checker.held is not None:
                place(checker.held, k)
                checker.detach()
            if held_k is not None:
                place(held_k, k)
                checker.sync()
                checker.attach_at(held_k, Configuration(robot, q[k]))
        if moved:
            checker.sync()
        found = checker.clearances(q[k], todo, max_distance=RANGE)
        for kind in todo:
            c = found.get(kind)
            beyond = np.inf if kind == "held" and checker.held is None else RANGE
            dist[kind][k], exact[kind][k] = (beyond if c is None else c.distance), True
            b = best[kind]
            if c is not None and (b is None or c.distance < b.distance):
                best[kind], t_min[kind] = c, float(t[k])

    for k in range(0, n, COARSE):  # first guess of each minimum
        check(k, kinds)
    floor = {kind: RANGE if (b := best[kind]) is None else b.distance for kind in kinds}
    bound = {kind: -np.inf for kind in kinds}  # lower bound of the distance at this frame
    for k in range(n):
        if k == 0 or held[k] != held[k - 1]:
            bound = {kind: -np.inf for kind in kinds}
        todo = []
        for kind in kinds:
            if exact[kind][k]:
                bound[kind] = dist[kind][k]
                continue
            if k > 0:
                bound[kind] -= step_self[k] if kind == "self" else step_world[k]
            if bound[kind] <= floor[kind]:
                todo.append(kind)
            else:
                dist[kind][k] = bound[kind]
        if todo:
            check(k, tuple(todo))
            for kind in todo:
                bound[kind] = dist[kind][k]
    minimum = {kind: c for kind, c in best.items() if c is not None}
    return ClearanceTrace(np.asarray(t, dtype=float), dist, exact, minimum,
                          {k: v for k, v in t_min.items() if k in minimum})


def joint_reach(robot: Robot) -> dict[int, float]:
    """Joint id -> bound on the distance of any point of its subtree's shapes (and of a held
    object) from the joint's origin [m] (triangle inequality down the tree)."""
    model = robot.model
    geom = robot.geometry[1]
    own = {j: 0.0 for j in range(model.njoints)}
    for g in geom.geometryObjects:
        g.geometry.computeLocalAABB()
        r = float(np.linalg.norm(g.placement.translation)) + float(g.geometry.aabb_radius)
        own[g.parentJoint] = max(own[g.parentJoint], r)
    ee = model.frames[model.getFrameId(robot.end_effector)]
    own[ee.parentJoint] = max(own[ee.parentJoint],
                              float(np.linalg.norm(ee.placement.translation)) + HELD_REACH)
    reach = dict(own)
    for j in range(model.njoints - 1, 0, -1):  # children have larger ids than their parents
        parent = model.parents[j]
        offset = float(np.linalg.norm(model.jointPlacements[j].translation))
        reach[parent] = max(reach[parent], offset + reach[j])
    return reach


def robot_steps(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step between consecutive rows of q (N, nq), (N - 1,) each: the bound on how far any
    point of the robot (or of a held object) moves, ``|d base_xy| + R |d yaw| + sum_j L_j
    |dq_j|`` [m] (module docstring; the wheels left out), its joint terms alone [m], and the
    largest rotation of the base's yaw or of a revolute joint [rad]."""
    n = q.shape[0]
    if n < 2:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    reach = joint_reach(robot)
    x, y, c, s = q[:, robot.joint_q(BASE_JOINT)].T
    d_base = np.hypot(np.diff(x), np.diff(y))
    d_yaw = np.abs(np.angle(np.exp(1j * np.diff(np.arctan2(s, c)))))
    joints = np.zeros(n - 1)
    angle = d_yaw
    wheels = set(robot.groups["base"].joints) if "base" in robot.groups else set()
    for j in robot.joint_names[1:]:
        if j in wheels:  # a wheel turning about its axle occupies the same space
            continue
        sl = robot.joint_q(j)
        if sl.stop - sl.start == 2:
            col = np.arctan2(q[:, sl.start + 1], q[:, sl.start])
            dq = np.abs(np.angle(np.exp(1j * np.diff(col))))
        else:
            dq = np.abs(np.diff(q[:, sl.start]))
        prismatic = robot.model.joints[robot.joint_id(j)].shortname() \
            .removeprefix("JointModel").startswith("P")
        joints = joints + (dq if prismatic else reach[robot.joint_id(j)] * dq)
        if not prismatic:
            angle = np.maximum(angle, dq)
    return d_base + reach[1] * d_yaw + joints, joints, angle


def _motion_bounds(robot: Robot, q: np.ndarray, object_poses: Mapping[str, np.ndarray],
                   world: World) -> tuple[np.ndarray, np.ndarray]:
    """Per frame (from the previous one): the largest fall of a robot-world distance and of a
    robot-robot distance [m] (module docstring); 0 for the first frame."""
    n = q.shape[0]
    if n < 2:
        return np.zeros(n), np.zeros(n)
    robot_step, joints, _ = robot_steps(robot, q)
    objects = np.zeros(n - 1)
    for name, poses in object_poses.items():
        obj = world.objects.get(name)
        radius = 0.5 * float(np.linalg.norm(obj.size)) if obj is not None else 1.0
        d_p = np.linalg.norm(np.diff(poses[:, :3], axis=0), axis=1)
        d_rot = 2.0 * np.linalg.norm(np.diff(poses[:, 3:], axis=0), axis=1)
        objects += d_p + radius * np.minimum(d_rot, np.pi)
    pad = np.zeros(1)
    world_step = np.concatenate([pad, robot_step + objects])
    self_step = np.concatenate([pad, joints])
    return world_step * (1.0 + 1e-9), self_step * (1.0 + 1e-9)
