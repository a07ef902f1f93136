"""Base placement: where the mobile base stands, and how high the torso is, to reach a pose.

:func:`place_base` chooses the base pose ``(x, y, yaw)`` of ``base_link`` in the world AND the
torso + arm configuration together for a target gripper pose ``T_world_gripper`` (a grasp, or a
place pose above a zone), plus the straight gripper path around it (pre-grasp -> grasp -> lift
-> retreat) that the same base and torso must also reach.

Method: seeded candidate base poses around the target, each solved by torso + arm IK, rather
than one IK with the planar base joint unlocked. Why: the base pose enters the problem through
things a gradient IK does not see -- the footprint on the inflated occupancy grid (a binary,
non-smooth map), whether that spot is connected to where the robot stands, and the world's
collision geometry -- and a 10-DOF IK from one seed lands in one local answer, often a twisted
arm beside a shelf. A fixed, ordered set of candidates (distances x bearings x headings around
the target) is cheap to filter on the grid first, each survivor is a small 8-DOF IK
(``base_link -> gripper``, torso free) that converges in a few iterations, and every candidate
is scored, so the answer is the best of many, deterministic for a seed (iteration-bounded IK,
seeds drawn from ``np.random.default_rng(seed)``).

Candidates (frames: world, z up; the target's approach direction ``a`` is the horizontal part
of its x axis): for a distance ``d``, a bearing ``phi`` and a heading offset ``psi``,

    p_base = p_target,xy - d R(phi) a,       yaw = atan2(p_target - p_base) + psi

With ``yaw_free`` (a place over a bin: any horizontal approach does) the target is first turned
about the world's vertical through its origin so that ``a`` points from the base to the target.

Score of a feasible candidate (each part in [0, 1], larger is better; weights in
:class:`PlacementOptions`)::

    total = w_m m / 0.5 + w_w min(w / w_ref, 1) + w_c min(c / c_ref, 1)

* ``m`` joint-range margin: min over the limited joints of the chain (torso and arm) and over
  every pose of the path of min(q - q_lo, q_hi - q) / (q_hi - q_lo), in [0, 0.5];
* ``w`` manipulability at the target (Yoshikawa): sqrt(det(J J^T)) of the arm's 6 x 7 Jacobian
  of the gripper frame (LOCAL_WORLD_ALIGNED, [m/rad] rows mixed as Pinocchio gives them);
* ``c`` clearance [m]: the distance from the base's position to the nearest blocked cell of the
  inflated grid (the footprint's margin beyond the inflation radius).

Rejected (checked in this order): beyond the straight arm's reach (the torso anywhere in its
range), a position blocked or outside the inflated grid, not connected to ``p_world_from``
(when given), without an IK solution, with ``m`` below
``min_joint_margin``, colliding (the checker, at ``collision_margin``) at any pose of the path,
or a path that needs a joint jump (an IK branch change) between samples. When nothing is left,
:class:`NoPlacementError` says how many candidates failed for which reason.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin
from scipy import ndimage

from wbc.collision.checker import KINDS, CollisionChecker
from wbc.collision.replay import joint_reach
from wbc.configuration import Configuration
from wbc.errors import WbcError
from wbc.ik import solve as ik_solve
from wbc.ik.chain import get_chain
from wbc.planning.grid import OccupancyGrid
from wbc.robot import Robot

__all__ = ["NoPlacementError", "Placement", "PlacementOptions", "PlacementScore", "place_base"]

IK_TIMEOUT = 10.0  # [s] a safety net only: the IK is bounded by iterations
TOUCH = 0.001  # [m] penetration a direct motion may have (the task's motion checks accept it)
NO_GRIP = tuple(k for k in KINDS if k != "grip")  # the pair kinds checked where the gripper grasps


class NoPlacementError(WbcError, ValueError):
    """No candidate base pose reaches the target (a ValueError like the standoffs' "no free
    side", so a task state's ``except ValueError`` reports it).

    Attributes:
        counts: Why the candidates failed: reason -> number of candidates.
    """

    def __init__(self, message: str, counts: dict[str, int]):
        super().__init__(message)
        self.counts = dict(counts)


@dataclass(frozen=True)
class PlacementOptions:
    """The candidates, the checks and the score's weights of :func:`place_base`.

    Attributes:
        distances: Horizontal distances base_link -> target tried [m].
        bearings: Bearings of the base around the approach axis tried [rad] (0: straight
            behind the target along the approach direction).
        headings: Offsets of the base's yaw from facing the target [rad].
        ik_seeds: IK seeds per candidate (the first the robot's ``ready`` posture or the
            neutral one, the others uniform within the limits).
        ik_iterations: Iteration budget of each IK solve (the answer never depends on time).
        min_joint_margin: Smallest accepted normalised joint-range margin (fraction of each
            joint's range, see the module docstring).
        collision_margin: Clearance every pose of the path keeps from the world and the robot
            itself [m].
        path_step: Largest gripper displacement between two checked samples of a straight
            path segment [m].
        max_joint_step: Largest joint change between two samples of the path [rad | m]; more is
            an IK branch change.
        max_transitions: Direct motions from ``q_rest`` checked (best first) before the best
            answer without one is taken.
        weight_margin, weight_manipulability, weight_clearance: The score's weights [1].
        manipulability_ref: Manipulability counted as full marks [1].
        clearance_ref: Footprint clearance counted as full marks [m].
    """

    distances: tuple[float, ...] = tuple(np.round(np.arange(0.45, 1.001, 0.05), 3))
    bearings: tuple[float, ...] = (0.0, -0.25, 0.25, -0.5, 0.5)
    headings: tuple[float, ...] = (0.0, -0.3, 0.3)
    ik_seeds: int = 3
    ik_iterations: int = 400
    min_joint_margin: float = 0.02
    collision_margin: float = 0.01
    path_step: float = 0.05
    max_joint_step: float = 0.5
    max_transitions: int = 12
    weight_margin: float = 1.0
    weight_manipulability: float = 1.0
    weight_clearance: float = 0.5
    manipulability_ref: float = 0.1
    clearance_ref: float = 0.3


@dataclass(frozen=True)
class PlacementScore:
    """The parts of a placement's score (see the module docstring).

    Attributes:
        joint_margin: Normalised joint-range margin m, in [0, 0.5].
        manipulability: Yoshikawa's sqrt(det(J J^T)) of the arm at the target.
        clearance_m: Footprint clearance c on the inflated grid [m].
        total: The weighted sum.
    """

    joint_margin: float
    manipulability: float
    clearance_m: float
    total: float


@dataclass(frozen=True)
class Placement:
    """Where the base stands and how the robot reaches the target from there.

    Attributes:
        pose: (x [m], y [m], yaw [rad]) of base_link in the world.
        torso: The torso lift [m] (0 for a robot without a torso).
        q: Full configuration at the target: the base at ``pose``, torso and arm solved, the
            other joints as in ``q_rest``.
        q_path: Full configurations at every pose of the path, in order (the target's among
            them).
        T_world_gripper: The target reached (turned about the vertical when ``yaw_free``).
        score: The score's parts.
        candidates: How many candidate base poses were tried; ``rejected`` why the others lost.
        direct: The arm gets from ``q_rest`` to the path's first pose by the direct joint
            motion (the torso first, then the arm), and from the last to ``q_leave``, without
            collision (always True without a checker); False: no candidate checked had both
            (then the best with a direct motion to ``q_leave``, else the best), the caller must
            plan around.
    """

    pose: np.ndarray
    torso: float
    q: np.ndarray
    q_path: tuple[np.ndarray, ...]
    T_world_gripper: pin.SE3
    score: PlacementScore
    candidates: int
    rejected: dict[str, int] = field(default_factory=dict)
    direct: bool = False


def place_base(robot: Robot, T_world_gripper: pin.SE3, grid_inflated: OccupancyGrid,
               checker=None, *, before: tuple[pin.SE3, ...] = (),
               after: tuple[pin.SE3, ...] = (), yaw_free: bool = False,
               q_rest: np.ndarray | None = None, q_leave: np.ndarray | None = None,
               p_world_from=None, seed: int = 0,
               options: PlacementOptions = PlacementOptions()) -> Placement:
    """Choose the base pose and the torso + arm configuration that reach ``T_world_gripper``.

    The search is exact over the candidates: every candidate's IK answers at the target are
    scored first (that score bounds the full one from above: the path can only lower the joint
    margin), then the paths are checked best bound first until no unchecked answer can beat
    the best complete one.

    Args:
        robot: A robot with a mobile base; the chain base_link -> ``robot.end_effector`` is
            the torso lift and the arm (``robot.arm_base`` -> end effector).
        T_world_gripper: The target pose of ``robot.end_effector`` in the world.
        grid_inflated: The occupancy grid inflated by the footprint radius (+ margins): a free
            cell is a free position of base_link.
        checker: Optional :class:`wbc.collision.CollisionChecker` (its world up to date, a held
            object attached): every pose of the path must be collision free. Before the target
            all pair kinds count; at the target and after it the gripper may touch movable
            objects (kind ``grip``: it grasps one).
        before: The gripper's straight path into the target, as poses in the target's frame
            (``T_target_waypoint``, e.g. the pre-grasp 0.15 m back along x), in order; the
            torso stays where the target puts it.
        after: The same out of the target (e.g. the lift, then the retreat).
        yaw_free: The target may turn about the vertical (a place above a bin): its approach
            axis then points from each candidate base to the target.
        q_rest: Full configuration the joints the placement does not choose (head, wheels,
            fingers) are taken from (default: neutral).
        q_leave: Optional full configuration the torso and arm go to from the path's last pose
            by one direct joint motion (the tuck after a place); a direct placement
            (``Placement.direct``) has that motion collision free too, checked with the held
            object let go (it stays where the path released it).
        p_world_from: Optional (x, y) [m] the base starts from: a candidate in another free
            region of the inflated grid is rejected.
        seed: Seed of the IK's random seeds and restarts.
        options: Candidates, checks and weights.

    Returns:
        The best-scoring :class:`Placement`.

    Raises:
        NoPlacementError: No candidate passes every check; the message counts the reasons and
            names the pair that blocked most often.
    """
    robot.mobile_base()  # raises for a robot without one
    search = _Search(robot, grid_inflated, checker, q_rest, p_world_from, options, q_leave)
    p_t = np.asarray(T_world_gripper.translation, dtype=float)
    a = np.asarray(T_world_gripper.rotation[:2, 0], dtype=float)
    if np.linalg.norm(a) < 1e-6:
        raise NoPlacementError("the target's approach axis (its x) is vertical: place_base "
                               "needs a horizontal approach", {})
    a = a / np.linalg.norm(a)
    rng = np.random.default_rng(seed)
    rejected: Counter = Counter()
    answers: list[_Answer] = []
    failed: dict[int, str] = {}
    n = 0
    for d in options.distances:
        for phi in options.bearings:
            for psi in options.headings:
                c, s = np.cos(phi), np.sin(phi)
                a_phi = np.array([c * a[0] - s * a[1], s * a[0] + c * a[1]])
                p_b = p_t[:2] - d * a_phi
                pose = np.array([p_b[0], p_b[1], np.arctan2(a_phi[1], a_phi[0]) + psi])
                T_target = _turned(T_world_gripper, a_phi) if yaw_free else T_world_gripper
                at = search.at_target(n, pose, T_target, int(rng.integers(2**31)))
                if isinstance(at, str):
                    failed[n] = at
                else:
                    answers.extend(at)
                n += 1
    answers.sort(key=lambda ans: (-ans.bound, ans.candidate, ans.k))
    best: Placement | None = None  # the best with a direct way there
    fallback: Placement | None = None  # the best of all
    leaving: Placement | None = None  # the best with a direct way to q_leave
    path_failed: dict[int, str] = {}
    succeeded: set[int] = set()
    transitions = 0
    for ans in answers:
        if best is not None and best.score.total >= ans.bound - 1e-12:
            break
        if (best is None and fallback is not None and transitions >= options.max_transitions):
            break
        found = search.along_path(ans, before, after)
        if isinstance(found, str):
            path_failed.setdefault(ans.candidate, found)
            continue
        succeeded.add(ans.candidate)
        if fallback is None or found.score.total > fallback.score.total + 1e-12:
            fallback = found
        transitions += 1
        arrive, leave = search.direct(found.q_path[0], found.q_path[-1])
        if leave and (leaving is None or found.score.total > leaving.score.total + 1e-12):
            leaving = found
        if arrive and leave:
            found = replace(found, direct=True)
            if best is None or found.score.total > best.score.total + 1e-12:
                best = found
    best = best or leaving or fallback
    rejected.update(failed.values())
    rejected.update(r for c, r in path_failed.items() if c not in succeeded)
    if best is None:
        raise NoPlacementError(_why(p_t, n, rejected, search.blockers), dict(rejected))
    return replace(best, candidates=n, rejected=dict(rejected))


def _turned(T_world_target: pin.SE3, a_xy: np.ndarray) -> pin.SE3:
    """The target turned about the world's vertical through its origin so that the horizontal
    part of its x axis points along ``a_xy``."""
    x = T_world_target.rotation[:2, 0]
    angle = np.arctan2(a_xy[1], a_xy[0]) - np.arctan2(x[1], x[0])
    return pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, angle) @ T_world_target.rotation,
                   T_world_target.translation.copy())


def _why(p_t: np.ndarray, n: int, rejected: Counter, blockers: Counter) -> str:
    parts = ", ".join(f"{k} {reason}" for reason, k in rejected.most_common())
    text = (f"no base placement reaches the gripper pose at ({p_t[0]:.2f}, {p_t[1]:.2f}, "
            f"{p_t[2]:.2f}) m: of {n} candidate base poses, {parts}")
    if blockers:
        (pair, k), = blockers.most_common(1)
        text += f" (most often {pair[1]} blocks the {pair[0]}: {k} times)"
    return text


@dataclass(frozen=True)
class _Answer:
    """One IK answer at the target of one candidate, scored without its path (internal)."""

    candidate: int
    k: int  # the IK seed's index
    bound: float  # the total with the target's joint margin: no path makes it larger
    pose: np.ndarray
    T_world_target: pin.SE3
    q_chain: np.ndarray
    q_target: np.ndarray
    margin: float
    manipulability: float
    clearance: float


# The most advanced failure first: a candidate's reason is the one that got furthest.
_ORDER = ("in collision along the path", "a joint jump (IK branch change) along the path",
          "no IK solution along the path", "in collision at the target",
          "joint-range margin too small", "no IK solution")


class _Search:
    """What every candidate of one :func:`place_base` call shares (internal)."""

    def __init__(self, robot: Robot, grid: OccupancyGrid, checker, q_rest, p_world_from,
                 options: PlacementOptions, q_leave=None):
        self.robot, self.grid, self.checker, self.options = robot, grid, checker, options
        self.q_leave = None if q_leave is None else np.array(q_leave, dtype=float)
        self._leave_checker: CollisionChecker | None = None
        self.q_rest = robot.neutral() if q_rest is None else np.array(q_rest, dtype=float)
        chain = get_chain(robot, "base_link", robot.end_effector)
        self.joints = tuple(chain.joint_names)
        self.arm_joints = tuple(get_chain(robot, robot.arm_base, robot.end_effector).joint_names)
        self.k_arm = len(self.joints) - len(self.arm_joints)  # the torso's joints come first
        self.slots = [(robot.joint_q(j).start, robot.is_continuous(j)) for j in self.joints]
        self.continuous = np.array([c for _, c in self.slots])
        lo, hi = robot.position_limits
        idx = [i for i, _ in self.slots]
        self.lo, self.hi = lo[idx], hi[idx]
        self.limited = np.isfinite(self.lo) & np.isfinite(self.hi)
        self.lo_s = np.where(self.limited, self.lo, -np.pi)
        self.hi_s = np.where(self.limited, self.hi, np.pi)
        ready = robot.poses.get("ready")
        q_ready = robot.configuration(ready, robot.neutral()) if ready else robot.neutral()
        self.q_seeds = [np.clip([robot.get_joint(q, j) for j in self.joints], self.lo_s,
                                self.hi_s) for q in (self.q_rest, q_ready)]
        self.conf = Configuration(robot, self.q_rest)
        self.arm_v = np.concatenate([np.arange(robot.joint_v(j).start, robot.joint_v(j).stop)
                                     for j in self.arm_joints])
        self.reach, self.p_base_shoulder = self._reach()
        self.torso_range = float(np.sum(self.hi[:self.k_arm] - self.lo[:self.k_arm]))
        reach = joint_reach(robot)
        self.lever = np.array([1.0 if robot.model.joints[robot.joint_id(j)].shortname()
                               .removeprefix("JointModel").startswith("P")
                               else reach[robot.joint_id(j)] for j in self.joints])
        self.fine_step = np.where(self.lever == 1.0, 0.01, np.deg2rad(1.0))
        self.distance = grid.distance_field()
        self.blockers: Counter = Counter()
        self.region = None
        if p_world_from is not None and grid.contains_world(p_world_from[:2]):
            labels, _ = ndimage.label(~grid.occupied)
            ix, iy = grid.world_to_cell(p_world_from[:2])
            if labels[iy, ix] > 0:
                self.region = labels == labels[iy, ix]

    def _reach(self) -> tuple[float, np.ndarray]:
        """Length of the straight arm (shoulder -> gripper at the neutral posture) [m] and the
        shoulder's position in base_link with the torso at its lowest."""
        robot = self.robot
        conf = Configuration(robot, robot.neutral())
        shoulder = conf.data.oMi[robot.joint_id(self.arm_joints[1])].translation
        tip = conf.frame_placement(robot.end_effector).translation
        return (float(np.linalg.norm(tip - shoulder)),
                conf.frame_placement("base_link").actInv(shoulder))

    # ------------------------------------------------------------------ the target
    def at_target(self, candidate: int, pose: np.ndarray, T_world_target: pin.SE3,
                  ik_seed: int) -> list[_Answer] | str:
        """The candidate's IK answers at the target that keep the joint margin and are
        collision free, scored without the path; or the reason there is none."""
        grid, robot, opt = self.grid, self.robot, self.options
        q_base = robot.with_base_pose(self.q_rest, *pose)
        self.conf.update(q_base)
        T_base_target = self.conf.frame_placement("base_link").actInv(T_world_target)
        if not self._within_reach(T_base_target.translation):
            return "beyond the arm's reach"
        if not grid.contains_world(pose[:2]) or not grid.is_free_world(pose[:2]):
            return "blocked or outside the map on the inflated grid"
        ix, iy = grid.world_to_cell(pose[:2])
        if self.region is not None and not self.region[iy, ix]:
            return "not connected to the start on the inflated grid"
        clearance = float(self.distance[iy, ix])
        rng = np.random.default_rng(ik_seed)
        out: list[_Answer] = []
        reasons: list[str] = []
        for k in range(opt.ik_seeds):
            q_seed = (self.q_seeds[k] if k < len(self.q_seeds)
                      else rng.uniform(self.lo_s, self.hi_s))
            result = ik_solve(robot, "base_link", robot.end_effector, T_base_target,
                              q_seed=q_seed, mode="speed", seed=int(rng.integers(2**31)),
                              max_iterations=opt.ik_iterations, timeout=IK_TIMEOUT)
            if not result.success:
                reasons.append("no IK solution")
                continue
            q_chain = np.array(result.q)
            margin = self._margin(q_chain)
            if margin < opt.min_joint_margin:
                reasons.append("joint-range margin too small")
                continue
            q_target = self._full(q_base, q_chain, 0)
            if not self._clear(q_target, touching=True):
                reasons.append("in collision at the target")
                continue
            w = self._manipulability(q_target)
            bound = self._total(margin, w, clearance)
            out.append(_Answer(candidate, k, bound, pose, T_world_target, q_chain, q_target,
                               margin, w, clearance))
        return out if out else _most_advanced(reasons)

    def _total(self, margin: float, w: float, clearance: float) -> float:
        opt = self.options
        return (opt.weight_margin * margin / 0.5
                + opt.weight_manipulability * min(w / opt.manipulability_ref, 1.0)
                + opt.weight_clearance * min(clearance / opt.clearance_ref, 1.0))

    def _within_reach(self, p_base_target: np.ndarray) -> bool:
        """Can the straight arm, with the torso anywhere in its range, touch the point?"""
        d = p_base_target - self.p_base_shoulder
        dz = d[2] if d[2] < 0.0 else max(0.0, d[2] - self.torso_range)
        return float(np.hypot(np.hypot(d[0], d[1]), dz)) <= self.reach

    def _full(self, q: np.ndarray, q_chain: np.ndarray, first: int) -> np.ndarray:
        """A copy of q with the chain's joints from index ``first`` on at ``q_chain``."""
        q = np.array(q)
        for (i, continuous), value in zip(self.slots[first:], q_chain, strict=True):
            if continuous:
                q[i], q[i + 1] = np.cos(value), np.sin(value)
            else:
                q[i] = value
        return q

    def _margin(self, q_chain: np.ndarray, first: int = 0) -> float:
        """Normalised joint-range margin of the limited joints of a chain vector (from index
        ``first`` of the torso + arm chain on), in [0, 0.5]."""
        m = self.limited[first:]
        x, lo, hi = q_chain[m], self.lo[first:][m], self.hi[first:][m]
        return float(np.min(np.minimum(x - lo, hi - x) / (hi - lo)))

    def _manipulability(self, q: np.ndarray) -> float:
        """Yoshikawa's sqrt(det(J J^T)) of the arm's joints at q."""
        self.conf.update(q)
        J = self.conf.frame_jacobian(self.robot.end_effector)[:, self.arm_v]
        return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))

    def _clear(self, q: np.ndarray, touching: bool) -> bool:
        """No pair closer than the collision margin at q; with ``touching`` the gripper may
        touch the world's movable objects (pair kind ``grip``)."""
        if self.checker is None:
            return True
        self.conf.update(q)
        hit = self.checker.colliding(self.conf, self.options.collision_margin,
                                     NO_GRIP if touching else KINDS)
        if hit is None:
            return True
        self.blockers[hit.pair] += 1
        return False

    # ------------------------------------------------------------------ getting there
    def direct(self, q_first: np.ndarray, q_last: np.ndarray) -> tuple[bool, bool]:
        """Are the direct joint motions collision free (there, back)? There: from ``q_rest``
        (the base moved to the placement) to the path's first pose ``q_first``, the torso
        first with the arm as it is, then the arm. Back (with ``q_leave``): from the path's
        last pose ``q_last`` to ``q_leave``, the held object let go. The straight lines in
        joint space are sampled so that no joint moves more than 1 deg (1 cm for a prismatic
        one) and no point of the robot more than 1 cm between samples (the sweep bound
        sum_j L_j |dq_j|, L_j the reach of joint j); penetration up to TOUCH [m] is accepted,
        as the task's motion checks do."""
        if self.checker is None:
            return True, True
        x_rest, x_first = self._chain_of(self.q_rest), self._chain_of(q_first)
        x_mid = np.concatenate([x_first[:self.k_arm], x_rest[self.k_arm:]])
        there = (self._line_clear(self.checker, q_first, x_rest, x_mid)
                 and self._line_clear(self.checker, q_first, x_mid, x_first))
        if self.q_leave is None:
            return there, True
        if self._leave_checker is None:
            self._leave_checker = (CollisionChecker(self.robot, self.checker.world)
                                   if self.checker.held is not None else self.checker)
        return there, self._line_clear(self._leave_checker, q_last, self._chain_of(q_last),
                                       self._chain_of(self.q_leave))

    def _line_clear(self, checker, q: np.ndarray, x0: np.ndarray, x1: np.ndarray) -> bool:
        """The straight joint-space line x0 -> x1 of the chain (the rest of q fixed) sampled
        as :meth:`direct` says, clear within TOUCH."""
        dx = x1 - x0
        if self.continuous.any():  # the short way round
            dx[self.continuous] = (dx[self.continuous] + np.pi) % (2 * np.pi) - np.pi
        rate = float(np.abs(dx) @ self.lever)  # [m] per unit s: no point moves faster
        per_joint = float(np.max(np.abs(dx) / self.fine_step))
        n = max(1, int(np.ceil(max(rate / 0.01, per_joint))))
        s, step = 0.0, 1.0 / n
        while s < 1.0:
            # Conservative advancement: at clearance d no distance falls below -TOUCH before
            # s + (d + TOUCH) / rate, so the samples in between need no test (a certified
            # bound, finer than the 1 cm / 1 deg sampling it replaces).
            s = min(1.0, s + step)
            self.conf.update(self._full(q, x0 + s * dx, 0))
            d = checker.clearance(self.conf).distance
            if d < -TOUCH:
                return False
            if rate > 0.0:
                s += max(0.0, (d + TOUCH) / rate - step)
        return True

    def _chain_of(self, q: np.ndarray) -> np.ndarray:
        """The torso + arm chain vector of a full q (angles for continuous joints)."""
        return np.array([np.arctan2(q[i + 1], q[i]) if c else q[i] for i, c in self.slots])

    # ------------------------------------------------------------------ the path
    def along_path(self, ans: _Answer, before, after) -> Placement | str:
        """The answer completed along the path (the torso fixed, the arm chained by IK from
        sample to sample), or the reason it fails."""
        robot, opt = self.robot, self.options
        self.conf.update(ans.q_target)
        T_world_armbase = self.conf.frame_placement(robot.arm_base)
        margin = ans.margin
        sides: list[list[np.ndarray]] = [[], []]
        for side, poses in enumerate((tuple(reversed(before)), tuple(after))):
            seed = ans.q_chain[self.k_arm:]
            T_prev = ans.T_world_target
            for T_target_way in poses:
                T_way = ans.T_world_target * T_target_way
                steps = max(1, int(np.ceil(np.linalg.norm(T_way.translation - T_prev.translation)
                                           / opt.path_step)))
                for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
                    T = pin.SE3(T_prev.rotation if s < 1.0 else T_way.rotation,
                                (1 - s) * T_prev.translation + s * T_way.translation)
                    result = ik_solve(robot, robot.arm_base, robot.end_effector,
                                      T_world_armbase.actInv(T), q_seed=seed, mode="speed",
                                      seed=0, max_iterations=opt.ik_iterations,
                                      timeout=IK_TIMEOUT)
                    if not result.success:
                        return "no IK solution along the path"
                    step = np.abs(np.asarray(result.q) - seed)
                    if np.max(np.minimum(step, 2 * np.pi - step)) > opt.max_joint_step:
                        return "a joint jump (IK branch change) along the path"
                    seed = np.asarray(result.q)
                    q = self._full(ans.q_target, seed, self.k_arm)
                    if not self._clear(q, touching=side == 1):
                        return "in collision along the path"
                    margin = min(margin, self._margin(seed, self.k_arm))
                sides[side].append(q)
                T_prev = T_way
        if margin < opt.min_joint_margin:
            return "joint-range margin too small"
        total = self._total(margin, ans.manipulability, ans.clearance)
        torso = float(ans.q_chain[0]) if self.k_arm else 0.0
        return Placement(pose=ans.pose, torso=torso, q=ans.q_target,
                         q_path=(*reversed(sides[0]), ans.q_target, *sides[1]),
                         T_world_gripper=ans.T_world_target,
                         score=PlacementScore(margin, ans.manipulability, ans.clearance, total),
                         candidates=0)


def _most_advanced(reasons: list[str]) -> str:
    """Of the reasons one candidate's IK answers failed, the one that got furthest."""
    return min(reasons, key=_ORDER.index) if reasons else "no IK solution"
