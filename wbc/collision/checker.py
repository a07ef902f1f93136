"""The robot (and what it holds) against the world and against itself: distances and checks.

The moving shapes are the robot's collision shapes (the URDF's primitives, Pinocchio's
collision GeometryModel) and the held object (attached to the end effector at the pose it had
when grasped), placed by ``pin.updateGeometryPlacements``; the world's parts
(:func:`world_parts`) are coal shapes at fixed placements, in no GeometryModel (adding a part to
one costs far more than measuring it). The pairs, numbered arrays (moving shape, part or moving
shape), are of four kinds:

* ``"world"``: every robot shape against every world part, but
* ``"grip"``: the end effector's and the fingers' shapes against the objects (where a grasp
  touches by design: the finger-object contact of the physics);
* ``"held"``: the held object against the world (minus itself);
* ``"self"``: the robot's shapes pairwise, minus adjacent links and the
  ``allowed_collisions`` of robot.yaml (pairs that can never meet), and the held object against
  the robot's links but the end effector's and the fingers' (they hold it); a robot whose
  robot.yaml has no reviewed ``collision:`` block is not checked against itself.

A distance is signed: > 0 the separation, < 0 the penetration depth [m] (coal's GJK/EPA).

Broad phase. Every query first bounds every pair from below at once (NumPy, no per-pair
Python): each robot shape (and the held object) lies in its bounding sphere (centre c, radius
r, about the shape's origin), each world part in its oriented bounding box (the part's frame,
half extents e), so

    d(shape, part) >= sdf_box(R^T (c - t)) - r,     d(shape_i, shape_j) >= |c_i - c_j| - r_i - r_j,

with sdf_box(x) = |max(|x| - e, 0)| + min(max_k(|x_k| - e_k), 0) the signed distance of a point
to the box. The bounds hold for signed distances too (a translation that separates the sphere
from the box separates what they contain). Only a pair whose bound is below the best exact
distance found so far reaches coal's narrow phase (``coal.distance`` on the pair's two shapes
at their placements), in the order of the bounds; the answer is the brute-force all-pairs
answer (pairs within ``TIE_TOLERANCE`` of it are measured too, ties go to the lower pair index
as in ``pin.computeDistances``). GJK starts afresh on each pair, so an answer depends on the
placements only, not on the queries before it. A margin test
(:meth:`CollisionChecker.is_clear`) measures only the pairs whose bound is below the margin
and stops at the first one closer.

Local scene. Only the parts near the robot are in the scene: the static parts whose
bounding sphere reaches within R of a scene centre A on the floor (under the base when the
scene was built) and the objects whose centre is within R + r_obj (r_obj: the largest object's
bounding radius) of A horizontally (the world's object index: the cost depends on the objects
nearby, not on how many the world holds). Every part left out lies farther than R from A, and
every point of the robot within rho = max_s |c_s - A| + r_s of it, so a pair left out is at
least g = R - rho apart: an answer at or below g is the all-parts answer. A query whose answer
is above g grows R to rho + the answer + ``SCENE_SLACK`` (doubling it when it finds no pair, up
to every part) and asks again; a scene the robot comes within ``SCENE_SLACK`` of leaving is
rebuilt around it, R = rho + scene_margin.
With 10,000 stored boxes a query costs what it costs among the boxes nearby, and so does a
rebuild (arrays of the parts and pairs near the robot; the box holding every part, kept by
:meth:`CollisionChecker.sync`, is never recomputed from all the objects).

The world's objects move: :meth:`CollisionChecker.sync` reads their poses from the world (the
task calls it before it checks a motion; the parts are moved in place); :meth:`attach` /
:meth:`detach` follow the grasp.

Example:
    >>> checker = CollisionChecker(robot, world)
    >>> c = checker.clearance(Configuration(robot, q))
    >>> c.distance, c.pair                     # 0.043, ("wrist_roll_link", "shelf_a board@1.15")
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import coal
import numba
import numpy as np
import pinocchio as pin

from wbc.collision.allowed_pairs import adjacent
from wbc.collision.world_parts import WorldPart, object_shape, world_parts
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.grasp import gripper_links
from wbc.robot import Robot
from wbc.world import World

__all__ = ["KINDS", "Clearance", "CollisionChecker", "bounding_radius"]

KINDS = ("world", "grip", "held", "self")
TIE_TOLERANCE = 1e-6  # [m] pairs whose bound is this close above the best are measured too
SCENE_MARGIN = 1.0  # [m] the local scene reaches this far beyond the robot when built
SCENE_SLACK = 0.5  # [m] the scene is rebuilt when the robot comes this close to its edge


# coal's defaults: signed distances, nearest points; GJK started afresh on every call, so an
# answer depends on the two placements only, not on what was asked before (Pinocchio's
# GeometryData warm-starts each pair from its last answer: answers that differ by GJK's tolerance)
DISTANCE_REQUEST = coal.DistanceRequest()


@dataclass(frozen=True)
class Clearance:
    """The closest pair of one query.

    Attributes:
        distance: Signed distance [m] (< 0: penetration depth); +inf when there is no pair.
        pair: (robot link or ``"held <object>"``, world part or robot link).
        kind: ``"world"``, ``"grip"``, ``"held"`` or ``"self"``.
        p_a, p_b: The closest points of the pair's two shapes in the world [m].
        normal: Unit vector in the world along which the first shape would have to move to
            reach the second (coal's normal, from shape a to shape b; also when penetrating).
    """

    distance: float
    pair: tuple[str, str]
    kind: str
    p_a: np.ndarray
    p_b: np.ndarray
    normal: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def describe(self) -> str:
        """``"wrist_roll_link - shelf_a board@1.15: 0.043 m"``."""
        return f"{self.pair[0]} - {self.pair[1]}: {self.distance:.3f} m"



NO_PAIR = Clearance(np.inf, ("", ""), "", np.zeros(3), np.zeros(3))


@dataclass(frozen=True)
class _Placed:
    """A world part as the scene uses it (made once per part and pose, not per rebuild).

    Attributes:
        part: The part.
        T: Its placement as coal's transform.
        box_R: R^T of its bounding box (x_box = R^T x - offset), offset: R^T t of the box
            centre, half: the half extents [m]; exact: the part is that box.
    """

    part: WorldPart
    T: coal.Transform3s
    box_R: np.ndarray
    offset: np.ndarray
    half: np.ndarray
    exact: bool

    @staticmethod
    def of(part: WorldPart) -> _Placed:
        c_local, half = _local_box(part.shape)
        R = part.T_world_part.rotation
        t = part.T_world_part.translation + R @ c_local
        return _Placed(part, coal.Transform3s(part.T_world_part), R.T.copy(), R.T @ t, half,
                       isinstance(part.shape, coal.Box))


def bounding_radius(shape: coal.CollisionGeometry) -> float:
    """Radius [m] of a sphere about the shape's origin that contains it (exact for coal's
    centred primitives, the local AABB's otherwise)."""
    if isinstance(shape, coal.Sphere):
        return float(shape.radius)
    if isinstance(shape, coal.Box):
        return float(np.linalg.norm(shape.halfSide))
    if isinstance(shape, (coal.Cylinder, coal.Cone)):
        return float(np.hypot(shape.radius, shape.halfLength))
    if isinstance(shape, coal.Capsule):
        return float(shape.radius + shape.halfLength)
    shape.computeLocalAABB()
    box = shape.aabb_local
    corners = np.maximum(np.abs(np.asarray(box.min_)), np.abs(np.asarray(box.max_)))
    return float(np.linalg.norm(corners))


def _local_box(shape: coal.CollisionGeometry) -> tuple[np.ndarray, np.ndarray]:
    """(centre, half extents) of a box in the shape's frame that contains it [m]."""
    if isinstance(shape, coal.Box):
        return np.zeros(3), np.asarray(shape.halfSide, dtype=float).copy()
    if isinstance(shape, coal.Cylinder):
        r = float(shape.radius)
        return np.zeros(3), np.array([r, r, float(shape.halfLength)])
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


class CollisionChecker:
    """Distances and collision checks of a robot in a world (see the module docstring).

    Args:
        robot: The robot (its URDF's collision primitives, its ``allowed_collisions``).
        world: The world (read again by :meth:`sync`).

    Attributes:
        held: The attached object's name, or None.
        grip_links: The end effector's link and the finger links (they touch what they grasp).
    """

    def __init__(self, robot: Robot, world: World, scene_margin: float = SCENE_MARGIN):
        if not scene_margin > SCENE_SLACK:
            raise InvalidInputError(f"scene_margin must be > {SCENE_SLACK} m (SCENE_SLACK), "
                                    f"got {scene_margin!r}")
        self.robot = robot
        self.world = world
        self.held: str | None = None
        self._T_ee_held = pin.SE3.Identity()
        self._centre_model: pin.Model | None = None
        self._robot_geom = robot.geometry[1]
        model = robot.model
        self._link_of = [model.frames[g.parentFrame].name
                         for g in self._robot_geom.geometryObjects]
        self.grip_links = gripper_links(robot)
        self._scene_margin = float(scene_margin)
        self._static_parts = world_parts(world, objects=False)
        self._static_placed = [_Placed.of(p) for p in self._static_parts]
        self._object_placed: dict[str, _Placed] = {}  # by object, while its pose holds
        centres = [p.T_world_part.act(_local_box(p.shape)[0]) for p in self._static_parts]
        self._static_centre = np.array(centres).reshape(-1, 3)
        self._static_radius = np.array([bounding_radius(p.shape) for p in self._static_parts])
        spheres = np.vstack([np.zeros((1, 3)),  # the origin: an empty world has a box
                             self._static_centre - self._static_radius[:, None],
                             self._static_centre + self._static_radius[:, None]])
        self._static_lo, self._static_hi = spheres.min(axis=0), spheres.max(axis=0)
        self._objects_changed()
        self._scene_centre = np.zeros(3)  # A, on the floor
        self._scene_radius = -np.inf  # R [m]: an empty scene until the first query places it
        self._scene_all = False
        self._guarantee = -np.inf  # g [m]: answers at or below it are exact
        self._grow: float | None = None  # the next query grows the scene to cover this [m]
        self._synced = world.revision
        self._build_moving()
        self._build()

    # ------------------------------------------------------------------ building
    def _build_moving(self) -> None:
        """The moving shapes (the robot's, then the held object's) in a GeometryModel that
        places them (``updateGeometryPlacements``), their bounds' constants and the self pairs
        (moving-shape indexes). Built at start and when the grasp changes."""
        model, robot_objs = self.robot.model, self._robot_geom.geometryObjects
        geom = pin.GeometryModel()
        for g in robot_objs:
            geom.addGeometryObject(pin.GeometryObject(g))
        n_r = len(robot_objs)
        moving = list(self._link_of)
        held_obj = self._held_object()
        if held_obj is not None:
            geom.addGeometryObject(held_obj)
            moving.append(held_obj.name)
        self._geom, self._data = geom, pin.GeometryData(geom)
        # references into oMg (updateGeometryPlacements writes through them; coal.distance
        # takes an SE3 and converts it in C++: no coal.Transform3s per shape and query)
        self._oMg = list(self._data.oMg)
        self._moving = moving
        self._moving_shape = [g.geometry for g in geom.geometryObjects]
        self._n_moving = len(moving)
        self._radius = np.array([bounding_radius(g) for g in self._moving_shape])
        self._half = np.array([_local_box(g)[1] for g in self._moving_shape])
        self._build_centres(geom.geometryObjects)
        allowed = self.robot.allowed_collisions
        self._grip = np.array([self._link_of[i] in self.grip_links for i in range(n_r)])
        pairs = [] if allowed is None else [
            (i, j) for i, j in itertools.combinations(range(n_r), 2)
            if self._link_of[i] != self._link_of[j]
            and not adjacent(model, robot_objs[i].parentJoint, robot_objs[j].parentJoint)
            and tuple(sorted((self._link_of[i], self._link_of[j]))) not in allowed]
        if held_obj is not None and allowed is not None:
            pairs += [(i, n_r) for i in range(n_r) if not self._grip[i]]
        self._self_pairs = np.array(pairs, dtype=int).reshape(-1, 2)

    def _build(self) -> None:
        """The scene: the world's parts near the robot (not in any GeometryModel: a pair's
        distance is coal's on the two shapes at their placements), the pairs of every kind in
        KINDS order (robot shape i outer, part j inner, as numbered arrays), the bounds'
        constant arrays of the parts."""
        placed = [e for e in self._scene_parts() if e.part.name != self.held]
        parts = [e.part for e in placed]
        self._parts = parts
        self._object_poses = {p.name: p.T_world_part.homogeneous.copy()
                              for p in parts if p.movable}
        self._part_shape = [p.shape for p in parts]
        self._part_T = [e.T for e in placed]
        self._part_index = {p.name: j for j, p in enumerate(parts)}
        self._box_R = np.array([e.box_R for e in placed]).reshape(-1, 3, 3)
        self._box_offset = np.array([e.offset for e in placed]).reshape(-1, 3)
        self._box_half = np.array([e.half for e in placed]).reshape(-1, 3)
        self._box_exact = np.array([e.exact for e in placed], dtype=bool)
        n_r, n_p = len(self._link_of), len(parts)
        movable = np.array([p.movable for p in parts], dtype=bool)
        robot_i = np.repeat(np.arange(n_r), n_p)
        part_j = np.tile(np.arange(n_p), n_r)
        free = ~(self._grip[robot_i] & movable[part_j])  # the grip pairs are their own kind
        grip_i, objects = np.flatnonzero(self._grip), np.flatnonzero(movable)
        by_kind = {
            "world": (robot_i[free], part_j[free]),
            "grip": (np.repeat(grip_i, objects.size), np.tile(objects, grip_i.size)),
            "held": ((np.full(n_p, n_r), np.arange(n_p)) if self.held is not None
                     else (np.zeros(0, int), np.zeros(0, int))),
            "self": (self._self_pairs[:, 0], self._self_pairs[:, 1]),
        }
        self._slices: dict[str, slice] = {}
        k = 0
        for kind in KINDS:
            n = by_kind[kind][0].size
            self._slices[kind] = slice(k, k + n)
            k += n
        self._pa = np.concatenate([by_kind[kind][0] for kind in KINDS]).astype(int)
        self._pb = np.concatenate([by_kind[kind][1] for kind in KINDS]).astype(int)
        self._kind_id = np.concatenate([np.full(by_kind[kind][0].size, KINDS.index(kind))
                                        for kind in KINDS]).astype(np.int64)
        self._n_world = self._slices["self"].start  # moving shape vs part pairs come first
        self._link_pairs: dict[str, np.ndarray] = {}  # filled on first use
        self._results: dict[int, coal.DistanceResult] = {}

    @property
    def _pair_names(self) -> list[tuple[str, str]]:
        """Every pair's (moving shape's link or ``"held <object>"``, part or link) names."""
        return [self._pair_name(k) for k in range(self._pa.size)]

    @property
    def _kind_of(self) -> list[str]:
        """Every pair's kind."""
        return [KINDS[i] for i in self._kind_id]

    def _pair_name(self, k: int) -> tuple[str, str]:
        a, b = self._moving[self._pa[k]], int(self._pb[k])
        return a, (self._parts[b].name if k < self._n_world else self._moving[b])

    def _pairs_of_link(self, link: str) -> np.ndarray:
        """The world and grip pairs of a robot link's shapes (indexes, ascending)."""
        found = self._link_pairs.get(link)
        if found is None:
            shapes = np.array([name == link for name in self._link_of] + [False] * (
                self._n_moving - len(self._link_of)))
            found = np.flatnonzero(shapes[self._pa[:self._slices["held"].start]])
            self._link_pairs[link] = found
        return found

    def _scene_parts(self) -> list[_Placed]:
        """The static parts and the objects of the scene (module docstring), objects last."""
        A, R = self._scene_centre, self._scene_radius
        if self._scene_all:
            statics = self._static_placed
            names = list(self.world.objects)
        elif R < 0.0:  # not placed yet
            statics, names = [], []
        else:
            near = np.linalg.norm(self._static_centre - A, axis=1) - self._static_radius <= R
            statics = [p for p, k in zip(self._static_placed, near, strict=True) if k]
            names = self.world.objects_near(A, R + self._object_radius)
        return [*statics, *(self._object(n) for n in names)]

    def _object(self, name: str) -> _Placed:
        """Object ``name`` where the world has it now (made again only when it has moved:
        set_object_pose gives it a new pose object)."""
        T = self.world.objects[name].T_world_object
        placed = self._object_placed.get(name)
        if placed is None or placed.part.T_world_part is not T:
            placed = _Placed.of(WorldPart(name, object_shape(self.world.objects[name]), T,
                                          movable=True))
            self._object_placed[name] = placed
        return placed

    def _place_scene(self, centres: np.ndarray, grow: float | None = None) -> None:
        """Keep, move or grow the local scene for moving shapes with these centres (n, 3) [m]
        and set the guarantee g = R - rho (module docstring). ``grow``: an answer (or margin)
        of that many metres was above g, so R becomes rho + grow + SCENE_SLACK (> R: the
        answer is then exact), or doubles when there was no answer (covering every part once
        it reaches the world's extent). A scene is
        moved under the robot when the robot comes within SCENE_SLACK of its edge, or, grown,
        when the robot has moved SCENE_SLACK from its centre."""
        A, R = self._scene_centre, self._scene_radius
        if self._scene_all and R == np.inf:  # scene_margin = inf: every part, for good
            self._guarantee = np.inf
            return
        rho = float(np.max(np.linalg.norm(centres - A, axis=1) + self._radius))
        here = np.array([*np.mean(centres[:, :2], axis=0), 0.0])
        grown = R > rho + self._scene_margin
        if grow is not None and not self._scene_all:
            R = rho + grow + SCENE_SLACK if np.isfinite(grow) else 2.0 * max(R, rho)
        elif R - rho < SCENE_SLACK or (grown and np.hypot(*(here - A)[:2]) > SCENE_SLACK):
            A = here
            rho = float(np.max(np.linalg.norm(centres - A, axis=1) + self._radius))
            R = rho + self._scene_margin
        else:
            self._guarantee = np.inf if self._scene_all else R - rho
            return
        lo, hi = self._world_bounds()
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        self._scene_all = bool(R >= np.max(np.linalg.norm(corners - A, axis=1)))
        self._scene_centre, self._scene_radius = A, R
        self._guarantee = np.inf if self._scene_all else R - rho
        self._build()

    def _exact(self, distance: float, kinds) -> bool:
        """Is an answer of ``distance`` [m] (the closest pair found, or a margin) over these
        kinds the all-parts answer? Always for self pairs; else when at or below g. When not,
        the next query grows the scene to cover it (:meth:`_place_scene`)."""
        if self._scene_all or not set(kinds) - {"self"} or distance <= self._guarantee:
            return True
        self._grow = distance if self._grow is None else max(self._grow, distance)
        return False

    def _objects_changed(self) -> None:
        """The set of objects is new: their largest bounding radius r_obj and the box [m]
        holding their centres (kept holding them by :meth:`sync`; it only ever grows)."""
        objects = self.world.objects
        self._object_names = set(objects)
        kinds = {(o.shape, tuple(o.size)): o for o in objects.values()}  # a shape per kind
        self._object_radius = max((bounding_radius(object_shape(o)) for o in kinds.values()),
                                  default=0.0)
        p = np.array([o.T_world_object.translation for o in objects.values()]).reshape(-1, 3)
        self._objects_lo = p.min(axis=0) if len(p) else np.full(3, np.inf)
        self._objects_hi = p.max(axis=0) if len(p) else np.full(3, -np.inf)

    def _world_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """A box [m] holding every part: the statics' spheres and the objects' (+ r_obj)."""
        return (np.minimum(self._static_lo, self._objects_lo - self._object_radius),
                np.maximum(self._static_hi, self._objects_hi + self._object_radius))

    def _build_centres(self, objs) -> None:
        """The model whose Jacobian holds every moving shape's centre: the robot's model plus,
        per shape, a spherical joint at the shape's centre (a primitive's frame origin, a
        mesh's box centre), and one more on the end effector's joint for a held object (moved
        to the object's centre on each grasp). A revolute axis a through p has the spatial
        (WORLD) Jacobian column (p x a, a), so the three columns of the joint at p are
        ([p]_x R, R) and p = vee([p]_x R R^T): one ``computeJointJacobians`` gives every
        centre. Built once (a pin.Data of this model costs tens of ms)."""
        n_r = len(self._link_of)
        if self._centre_model is None:
            model = self.robot.model.copy()
            for g in objs[:n_r]:
                c, _ = _local_box(g.geometry)
                model.addJoint(g.parentJoint, pin.JointModelSpherical(),
                               g.placement * pin.SE3(np.eye(3), c), f"centre of {g.name}")
            ee = self.robot.model.frames[self.robot.model.getFrameId(self.robot.end_effector)]
            self._held_joint = model.addJoint(ee.parentJoint, pin.JointModelSpherical(),
                                              pin.SE3.Identity(), "centre of the held object")
            self._centre_model, self._centre_data = model, model.createData()
            self._q_centre = np.concatenate([pin.neutral(self.robot.model),
                                             np.tile([0.0, 0.0, 0.0, 1.0], n_r + 1)])
            self._centre_col = self.robot.model.nv
            self._nq = self.robot.model.nq
        if len(objs) > n_r:
            g = objs[n_r]
            c, _ = _local_box(g.geometry)
            self._centre_model.jointPlacements[self._held_joint] = \
                g.placement * pin.SE3(np.eye(3), c)

    def _held_object(self) -> pin.GeometryObject | None:
        if self.held is None:
            return None
        model = self.robot.model
        fid = model.getFrameId(self.robot.end_effector)
        frame = model.frames[fid]
        shape = object_shape(self.world.objects[self.held])
        return pin.GeometryObject(f"held {self.held}", frame.parentJoint, fid,
                                  frame.placement * self._T_ee_held, shape)

    # ------------------------------------------------------------------ the world changes
    def sync(self) -> bool:
        """Read the objects' poses from the world again (the parts move in place; objects
        added or removed, or one entering the scene, rebuild it); returns True when something
        changed. The cost depends on the objects moved, not on how many the world holds."""
        moved_names = self.world.moved_since(self._synced)
        self._synced = self.world.revision
        objects = self.world.objects
        if len(objects) != len(self._object_names) \
                or any(name not in self._object_names for name in moved_names):
            self._objects_changed()
            self._build()
            return True
        moved = False
        for name in moved_names:
            if name == self.held:
                continue
            T = objects[name].T_world_object
            self._objects_lo = np.minimum(self._objects_lo, T.translation)
            self._objects_hi = np.maximum(self._objects_hi, T.translation)
            j = self._part_index.get(name)
            if j is None:  # outside the scene: in it now?
                d = float(np.hypot(*(T.translation[:2] - self._scene_centre[:2])))
                if self._scene_all or d <= self._scene_radius + self._object_radius:
                    self._build()
                    return True
                continue
            if np.allclose(T.homogeneous, self._object_poses[name], atol=1e-9):
                continue
            moved = True
            self._object_poses[name] = T.homogeneous.copy()
            placed = self._object(name)
            self._parts[j], self._part_T[j] = placed.part, placed.T
            self._box_R[j], self._box_offset[j] = placed.box_R, placed.offset
            self._box_half[j], self._box_exact[j] = placed.half, placed.exact
        return moved

    def attach(self, name: str, T_ee_object: pin.SE3) -> None:
        """The gripper holds ``name`` at ``T_ee_object`` (its pose in the end-effector frame)."""
        self.held = name
        self._T_ee_held = T_ee_object.copy()
        self._build_moving()
        self._build()

    def attach_at(self, name: str, conf: Configuration) -> None:
        """Attach ``name`` where it is now relative to the end effector at ``conf``."""
        T_world_ee = conf.frame_placement(self.robot.end_effector)
        self.attach(name, T_world_ee.actInv(self.world.objects[name].T_world_object))

    def detach(self) -> None:
        """Nothing is held any more (the object is part of the world again, where it is)."""
        self.held = None
        self._build_moving()
        self._build()

    # ------------------------------------------------------------------ bounds, narrow phase
    @property
    def n_pairs(self) -> dict[str, int]:
        """Number of checked pairs of each kind (``held`` only while holding)."""
        return {kind: s.stop - s.start for kind, s in self._slices.items()
                if kind != "held" or self.held is not None}

    def _bounds(self, conf_or_q, kinds) -> np.ndarray:
        """Place the shapes at the configuration; the lower bound of every pair of the given
        kinds (module docstring), +inf for the other pairs."""
        if isinstance(conf_or_q, Configuration):
            q = conf_or_q.q
        else:
            q = np.asarray(conf_or_q, dtype=float)
            if q.shape != (self._nq,) or not np.all(np.isfinite(q)):
                raise InvalidInputError(f"CollisionChecker: q must be {self._nq} finite numbers "
                                        f"(the full model's configuration), got shape {q.shape}")
        qc = self._q_centre
        qc[:self._nq] = q
        model, data = self._centre_model, self._centre_data
        J = pin.computeJointJacobians(model, data, qc)
        c = _centres(J, self._centre_col, self._radius.size)
        self._place_scene(c, grow=self._grow)
        self._grow = None
        pin.updateGeometryPlacements(model, data, self._geom, self._data)
        lb = np.empty(self._pa.size)
        enabled = np.array([kind in kinds for kind in KINDS])
        self._lb_order = _lower_bounds(J, self._centre_col, c, self._box_R, self._box_offset,
                                       self._box_half, self._box_exact, self._radius,
                                       self._half, self._pa, self._pb, self._kind_id,
                                       enabled, self._n_world, lb)
        return lb

    def _distance(self, k: int) -> float:
        """Pair k's signed distance [m] (coal's GJK/EPA on the two shapes where they are)."""
        i, j = int(self._pa[k]), int(self._pb[k])
        if k < self._n_world:
            shape, T = self._part_shape[j], self._part_T[j]
        else:
            shape, T = self._moving_shape[j], self._oMg[j]
        result = coal.DistanceResult()
        coal.distance(self._moving_shape[i], self._oMg[i], shape, T, DISTANCE_REQUEST, result)
        self._results[k] = result
        return result.min_distance

    def _closest_of(self, lb: np.ndarray, subset: np.ndarray | None = None) -> Clearance:
        """The closest pair among ``subset`` (pair indexes; default all, ``lb`` then being
        the last :meth:`_bounds`' answer, whose pass found its smallest and second smallest
        bound) with finite bounds: the narrow phase in the order of the bounds until the next
        bound is above the best."""
        lb_s = lb if subset is None else lb[subset]
        if lb_s.size == 0:
            return NO_PAIR
        first = self._lb_order[0] if subset is None else int(lb_s.argmin())
        if lb_s[first] == np.inf:
            return NO_PAIR
        best_k = first if subset is None else int(subset[first])
        best = self._distance(best_k)
        if subset is None and self._lb_order[1] > best + TIE_TOLERANCE:
            return self._clearance(best_k)  # no other pair can be as close
        near = np.flatnonzero(lb_s <= best + TIE_TOLERANCE)
        if near.size > 1:
            for i in near[lb_s[near].argsort(kind="stable")]:
                if lb_s[i] > best + TIE_TOLERANCE:
                    break
                k = int(i) if subset is None else int(subset[i])
                if k == best_k:
                    continue
                d = self._distance(k)
                if d < best or (d == best and k < best_k):
                    best_k, best = k, d
        return self._clearance(best_k)

    def _clearance(self, k: int) -> Clearance:
        r = self._results[k]
        return Clearance(r.min_distance, self._pair_name(k), KINDS[self._kind_id[k]],
                         r.getNearestPoint1(), r.getNearestPoint2(), r.normal.copy())

    def _kind_pairs(self, kinds) -> np.ndarray:
        return np.concatenate([np.arange(self._slices[k].start, self._slices[k].stop)
                               for k in kinds if k in self._slices] or [np.zeros(0, int)])

    def _first_closer(self, lb: np.ndarray, s: slice, margin: float) -> bool:
        """Is a pair of the slice closer than ``margin``? Its bound is below it, then measured."""
        near = np.flatnonzero(lb[s] < margin)
        for i in near[np.argsort(lb[s][near])]:
            if self._distance(s.start + i) < margin:
                return True
        return False

    # ------------------------------------------------------------------ queries
    def clearance(self, conf_or_q, kinds: tuple[str, ...] = KINDS) -> Clearance:
        """The closest pair over the given kinds at a configuration (or q)."""
        while True:
            c = self._closest_of(self._bounds(conf_or_q, kinds))
            if self._exact(c.distance, kinds):
                return c

    def clearances(self, conf_or_q, kinds: tuple[str, ...] = KINDS,
                   max_distance: float = np.inf) -> dict[str, Clearance]:
        """The closest pair of each kind (``world``, ``grip``, ``held`` when holding,
        ``self``) that has pairs; a kind whose closest pair is farther than ``max_distance``
        [m] is left out (the scene need not reach farther: in a big world, asking how far the
        nearest of 10,000 boxes is would put them all in the scene)."""
        while True:
            lb = self._bounds(conf_or_q, kinds)
            out = {}
            for kind in kinds:
                s = self._slices.get(kind)
                if s is not None and s.stop > s.start:
                    out[kind] = self._closest_of(lb, np.arange(s.start, s.stop))
            if all([self._exact(min(out[k].distance if k in out else np.inf, max_distance),
                                (k,)) for k in kinds if k != "held" or self.held is not None]):
                return {k: c for k, c in out.items() if c.distance <= max_distance}

    def colliding(self, conf_or_q, margin: float = 0.0, kinds: tuple[str, ...] = KINDS,
                  ) -> Clearance | None:
        """The closest pair (of the first kind that has one closer than ``margin`` [m]), else
        None.

        Args:
            conf_or_q: A :class:`Configuration` (FK done) or a full q.
            margin: Required clearance [m]; 0 accepts touching, < 0 accepts that much
                penetration.
            kinds: Which pairs to check.
        """
        while True:
            lb = self._bounds(conf_or_q, kinds)
            if self._exact(margin, kinds):
                break
        for kind in kinds:
            s = self._slices.get(kind)
            if s is not None and self._first_closer(lb, s, margin):
                return self._closest_of(lb, np.arange(s.start, s.stop))
        return None

    def is_clear(self, conf_or_q, margin: float = 0.0, kinds: tuple[str, ...] = KINDS) -> bool:
        """True when every pair of the given kinds is at least ``margin`` [m] apart (only the
        pairs whose bound is below the margin are measured; stops at the first closer one)."""
        while True:
            lb = self._bounds(conf_or_q, kinds)
            if self._exact(margin, kinds):
                break
        return not any(self._first_closer(lb, self._slices[kind], margin)
                       for kind in kinds if kind in self._slices)

    def link_clearances(self, conf_or_q, links, kinds: tuple[str, ...] = ("world", "grip"),
                        max_distance: float = np.inf) -> dict[str, Clearance]:
        """Each link's closest pair with the world (its shapes against the parts of the given
        kinds: ``"world"`` alone leaves the gripper's links free to touch the objects they
        grasp; the held object's against the world under the name ``"held <object>"``, while
        it is held), for distance constraints: link name -> :class:`Clearance` (the link
        first in the pair). A link whose closest pair is farther than ``max_distance`` [m] is
        left out (a distance constraint's influence distance: the scene need not reach
        farther).

        Raises:
            KeyError: A link without a collision shape.
        """
        for link in links:
            if not link.startswith("held ") and link not in self._link_of:
                raise KeyError(f"link {link!r} has no collision shape; links with one: "
                               f"{', '.join(sorted(set(self._link_of)))}")
        while True:
            lb = self._bounds(conf_or_q, (*kinds, "held"))
            out = {}
            for link in links:
                if link.startswith("held "):
                    if self.held is None or link != f"held {self.held}":
                        continue
                    s = self._slices["held"]
                    out[link] = self._closest_of(lb, np.arange(s.start, s.stop))
                else:
                    out[link] = self._closest_of(lb, self._pairs_of_link(link))
            worst = max((min(c.distance, max_distance) for c in out.values()), default=0.0)
            if self._exact(worst, kinds):
                return {link: c for link, c in out.items()
                        if np.isfinite(c.distance) and c.distance <= max_distance}


@numba.njit(cache=True, inline="always")
def _box_gap(J, ki, hi, Rj, hj, t) -> float:
    """Largest separation of two oriented boxes along their six face normals: box i with
    axes the columns ki.. ki + 2 of J's angular rows and half extents hi, box j with axes the
    columns of Rj and half extents hj, centre j - centre i = t. A projection onto a unit axis
    shortens no distance: a lower bound of the signed distance."""
    D = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            D[a, b] = abs(J[3, ki + a] * Rj[0, b] + J[4, ki + a] * Rj[1, b]
                          + J[5, ki + a] * Rj[2, b])
    best = -np.inf
    for a in range(3):
        g = abs(J[3, ki + a] * t[0] + J[4, ki + a] * t[1] + J[5, ki + a] * t[2]) - hi[a]
        for b in range(3):
            g -= hj[b] * D[a, b]
        best = max(best, g)
    for b in range(3):
        g = abs(Rj[0, b] * t[0] + Rj[1, b] * t[1] + Rj[2, b] * t[2]) - hj[b]
        for a in range(3):
            g -= hi[a] * D[a, b]
        best = max(best, g)
    return best


@numba.njit(cache=True)
def _centres(J, col, n):
    """The centres (n, 3) [m] of the n moving shapes from the spatial Jacobian J: shape s has
    its centre's spherical joint in the columns col + 3 s .. + 2, angular rows R, linear rows
    L = [p]_x R, so p = vee(L R^T) (a revolute axis a through p has the column (p x a, a))."""
    c = np.empty((n, 3))
    for s in range(n):
        k = col + 3 * s
        c[s, 0] = J[2, k] * J[4, k] + J[2, k + 1] * J[4, k + 1] + J[2, k + 2] * J[4, k + 2]
        c[s, 1] = J[0, k] * J[5, k] + J[0, k + 1] * J[5, k + 1] + J[0, k + 2] * J[5, k + 2]
        c[s, 2] = J[1, k] * J[3, k] + J[1, k + 1] * J[3, k + 1] + J[1, k + 2] * J[3, k + 2]
    return c


@numba.njit(cache=True)
def _lower_bounds(J, col, c, box_R, box_offset, box_half, box_exact, radius, half, pa, pb,
                  kind, enabled, n_world, out):
    """Every pair's lower bound into ``out`` (module docstring), +inf for the pairs of the
    kinds not ``enabled`` (by kind index); returns (the pair with the smallest bound, the
    second smallest bound).

    The moving shape s has its centre c[s] (:func:`_centres`) and its axes R in the angular
    rows of the spatial Jacobian J, columns col + 3 s .. + 2.

    First every pair's sphere bound (pairs < n_world: shape pa vs box pb; the others: shape pa
    vs shape pb: three dot products a pair). The centre of a shape is inside it, so each
    kind's best distance is at most the smallest distance of a shape's centre to an exact box
    (or to another shape's centre); only the pairs whose bound is below that are refined with
    the separation along all six face normals of the two oriented boxes (:func:`_box_gap`).
    A pair left unrefined has a bound at or above its kind's best distance: a weaker bound
    can only cost narrow-phase calls, never a wrong answer.
    """
    upper = np.full(4, np.inf)
    for p in range(n_world):
        if not enabled[kind[p]]:
            out[p] = np.inf
            continue
        i, j = pa[p], pb[p]
        outside, inside = 0.0, -np.inf
        for a in range(3):
            x = (box_R[j, a, 0] * c[i, 0] + box_R[j, a, 1] * c[i, 1]
                 + box_R[j, a, 2] * c[i, 2] - box_offset[j, a])
            gap = abs(x) - box_half[j, a]
            if gap > 0.0:
                outside += gap * gap
            if gap > inside:
                inside = gap
        centre = np.sqrt(outside) if outside > 0.0 else inside
        if box_exact[j] and centre < upper[kind[p]]:
            upper[kind[p]] = max(centre, 0.0)
        out[p] = centre - radius[i]
    t = np.empty(3)
    for p in range(n_world, out.size):
        if not enabled[kind[p]]:
            out[p] = np.inf
            continue
        i, j = pa[p], pb[p]
        for a in range(3):
            t[a] = c[j, a] - c[i, a]
        d = np.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
        upper[kind[p]] = min(upper[kind[p]], d)
        out[p] = d - radius[i] - radius[j]
    Rj = np.empty((3, 3))
    for p in range(out.size):
        if out[p] >= upper[kind[p]]:
            continue
        i, j = pa[p], pb[p]
        if p < n_world:
            for a in range(3):
                t[a] = box_offset[j, a]
                for b in range(3):
                    Rj[a, b] = box_R[j, b, a]
            # the box centre in the world: R (R^T t)
            t0 = Rj[0, 0] * t[0] + Rj[0, 1] * t[1] + Rj[0, 2] * t[2] - c[i, 0]
            t1 = Rj[1, 0] * t[0] + Rj[1, 1] * t[1] + Rj[1, 2] * t[2] - c[i, 1]
            t2 = Rj[2, 0] * t[0] + Rj[2, 1] * t[1] + Rj[2, 2] * t[2] - c[i, 2]
            t[0], t[1], t[2] = t0, t1, t2
            out[p] = max(out[p], _box_gap(J, col + 3 * i, half[i], Rj, box_half[j], t))
        else:
            kj = col + 3 * j
            for a in range(3):
                t[a] = c[j, a] - c[i, a]
                for b in range(3):
                    Rj[a, b] = J[3 + a, kj + b]
            out[p] = max(out[p], _box_gap(J, col + 3 * i, half[i], Rj, half[j], t))
    first, second = 0, np.inf
    for p in range(out.size):
        if out[p] < out[first]:
            first, second = p, out[first]
        elif p != first and out[p] < second:
            second = out[p]
    return first, second
