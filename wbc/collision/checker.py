"""The robot (and what it holds) against the world and against itself: distances and checks.

Three pin.GeometryModel s, one per kind of pair, each answered by Pinocchio + coal in C++:

* ``"world"``: every collision shape of the robot (the URDF's primitives, Pinocchio's
  collision GeometryModel) against every part of the world (:func:`world_parts`), but
* ``"grip"``: the end effector's and the fingers' shapes against the objects (where a grasp
  touches by design: the finger-object contact of the physics);
* ``"held"``: the held object, attached to the end effector at the pose it had when grasped,
  against the world (minus itself) and against the robot's links but the end effector's and the
  fingers' (they hold it);
* ``"self"``: the robot's shapes pairwise, minus adjacent links and the
  ``allowed_collisions`` of robot.yaml (pairs that can never meet); a robot whose robot.yaml has
  no reviewed ``collision:`` block is not checked against itself.

A distance is signed: > 0 the separation, < 0 the penetration depth [m] (coal's GJK/EPA).

Two kinds of query:

* :meth:`CollisionChecker.clearance`: the minimum distance and the closest pair over every
  kind (or one kind): a broad phase (coal's dynamic AABB tree with a cutoff as its margin)
  picks the pairs that can be the closest, GJK/EPA measures them;
* :meth:`CollisionChecker.is_clear` / :meth:`CollisionChecker.colliding`: is any pair closer
  than a margin? (the state validity test of IK answers, motion checks and the joint-space
  planner): ``pin.computeCollisions`` with the margin as coal's security margin through a broad
  phase (a dynamic AABB tree), stopping at the first pair.

The world's objects move: :meth:`CollisionChecker.sync` reads their poses from the world (the
task calls it before it checks a motion); :meth:`attach` / :meth:`detach` follow the grasp.

Example:
    >>> checker = CollisionChecker(robot, world)
    >>> c = checker.clearance(Configuration(robot, q))
    >>> c.distance, c.pair                     # 0.043, ("wrist_roll_link", "shelf_a board@1.15")
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from wbc.collision.allowed_pairs import adjacent
from wbc.collision.world_parts import WorldPart, object_shape, world_parts
from wbc.configuration import Configuration
from wbc.robot import Robot
from wbc.world import World

__all__ = ["KINDS", "Clearance", "CollisionChecker"]

KINDS = ("world", "grip", "held", "self")
BROAD_PHASE_REACH = 0.1  # [m] the broad phase finds every pair closer than this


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


class _Group:
    """One GeometryModel with its data and the names of each pair's two sides."""

    def __init__(self, kind: str, geom: pin.GeometryModel, names: list[str],
                 pairs: list[tuple[int, int]]):
        self.kind = kind
        self.geom = geom
        for i, j in pairs:
            geom.addCollisionPair(pin.CollisionPair(i, j))
        self.pair_names = [(names[i], names[j]) for i, j in pairs]
        self.data = pin.GeometryData(geom)
        self.margin = 0.0
        self._model: pin.Model | None = None
        self._broad_phase = None

    @property
    def n_pairs(self) -> int:
        return len(self.pair_names)

    def place(self, model: pin.Model, data: pin.Data) -> None:
        self._model = model
        pin.updateGeometryPlacements(model, data, self.geom, self.data)

    def closest(self) -> Clearance:
        """The closest pair (after :meth:`place`). Broad phase first: the AABB tree collects (in
        C++) a superset of the pairs within ``BROAD_PHASE_REACH``; when the closest of those is
        within the reach it is the closest of all (every other pair is farther). When no pair is
        that close, every pair (``pin.computeDistances``, which returns the closest)."""
        if not self.pair_names:
            return NO_PAIR
        manager = self._margin_to(BROAD_PHASE_REACH)
        manager.update(False)
        collect = pin.CollisionCallBackCollect(self.geom, self.data, len(self.pair_names))
        pin.computeCollisions(manager, collect)
        best, k = np.inf, -1
        for i in collect.pair_indexes:  # a superset of the pairs within the reach
            d = pin.computeDistance(self.geom, self.data, i).min_distance
            if d < best:
                best, k = d, i
        if best >= BROAD_PHASE_REACH:  # nothing that close: the closest may be any pair
            k = pin.computeDistances(self.geom, self.data)
        r = self.data.distanceResults[k]
        return Clearance(float(r.min_distance), self.pair_names[k], self.kind,
                         np.array(r.getNearestPoint1()), np.array(r.getNearestPoint2()),
                         np.array(r.normal))

    def _margin_to(self, margin: float) -> pin.BroadPhaseManager_DynamicAABBTreeCollisionManager:
        """Set every pair's security margin [m]; returns the broad-phase manager (built on
        first use)."""
        manager = self._broad_phase
        if manager is None:
            manager = self._broad_phase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(
                self._model, self.geom, self.data)
            # Grow every shape's bounding boxes by half the reach: two shapes closer than the
            # reach then have overlapping boxes (their midpoint is in both), so the tree finds
            # every pair within a margin up to the reach (coal's tree ignores the margin).
            r = 0.5 * BROAD_PHASE_REACH
            for g in self.geom.geometryObjects:
                shape = g.geometry
                box = shape.aabb_local
                shape.aabb_local = coal.AABB(np.asarray(box.min_) - r, np.asarray(box.max_) + r)
                shape.aabb_radius = shape.aabb_radius + r
            manager.update(False)
        if margin != self.margin:
            n = len(self.geom.geometryObjects)
            self.data.setSecurityMargins(self.geom, np.full((n, n), margin))
            self.margin = margin
        return manager

    def colliding(self, margin: float) -> bool:
        """Is a pair closer than ``margin``? (after :meth:`place`). A dynamic AABB tree (coal's,
        through Pinocchio's broad-phase manager, which honours the security margin) keeps the
        narrow phase to the pairs whose boxes come within the margin."""
        if not self.pair_names:
            return False
        if margin > BROAD_PHASE_REACH:
            self._margin_to(margin)
            return bool(pin.computeCollisions(self.geom, self.data, True))
        manager = self._margin_to(margin)
        manager.update(False)
        return bool(pin.computeCollisions(manager, True))


class CollisionChecker:
    """Distances and collision checks of a robot in a world (see the module docstring).

    Args:
        robot: The robot (its URDF's collision primitives, its ``allowed_collisions``).
        world: The world (read again by :meth:`sync`).

    Attributes:
        held: The attached object's name, or None.
    """

    def __init__(self, robot: Robot, world: World):
        self.robot = robot
        self.world = world
        self.held: str | None = None
        self._T_ee_held = pin.SE3.Identity()
        self._robot_geom = robot.geometry[1]
        model = robot.model
        self._link_of = [model.frames[g.parentFrame].name
                         for g in self._robot_geom.geometryObjects]
        self._grip_links = self._gripper_links()
        self._object_poses: dict[str, np.ndarray] = {}
        self._groups: dict[str, _Group] = {}
        self._link_groups: dict[str, _Group] = {}
        self._build()

    # ------------------------------------------------------------------ building
    def _gripper_links(self) -> set[str]:
        """The end effector's link and the links the fingers move (they hold the object)."""
        model = self.robot.model
        ee = model.frames[model.getFrameId(self.robot.end_effector)]
        links = {model.frames[ee.parentFrame].name, self.robot.end_effector}
        ee_joint = ee.parentJoint
        for frame in model.frames:
            if frame.type == pin.FrameType.BODY and frame.parentJoint != 0:
                j = frame.parentJoint
                if j == ee_joint or model.parents[j] == ee_joint:
                    links.add(frame.name)
        return links

    def _robot_objects(self) -> list[pin.GeometryObject]:
        """Copies of the robot's collision objects with their own shapes (the broad phase
        grows a shape's bounding box)."""
        out = []
        for g in self._robot_geom.geometryObjects:
            obj = pin.GeometryObject(g)
            obj.geometry = g.geometry.clone()
            out.append(obj)
        return out

    def _build(self) -> None:
        self._link_groups = {}
        parts = [p for p in world_parts(self.world) if p.name != self.held]
        self._parts = parts
        self._object_poses = {n: o.T_world_object.homogeneous.copy()
                              for n, o in self.world.objects.items()}
        robot_objs = self._robot_objects()
        n_r = len(robot_objs)

        # robot vs world
        geom = pin.GeometryModel()
        for g in robot_objs:
            geom.addGeometryObject(g)
        for part in parts:
            geom.addGeometryObject(_static(part))
        names = self._link_of + [p.name for p in parts]
        pairs = [(i, n_r + j) for i in range(n_r) for j in range(len(parts))]
        grip = [(i, j) for i, j in pairs
                if self._link_of[i] in self._grip_links and parts[j - n_r].movable]
        self._groups["world"] = _Group("world", geom, names, [p for p in pairs if p not in grip])
        geom = pin.GeometryModel()
        for g in self._robot_objects():
            geom.addGeometryObject(g)
        for part in parts:
            geom.addGeometryObject(_static(part))
        self._groups["grip"] = _Group("grip", geom, names, grip)

        # robot vs itself (+ the held object vs the robot's non-gripper links)
        geom = pin.GeometryModel()
        for g in self._robot_objects():
            geom.addGeometryObject(g)
        allowed = self.robot.allowed_collisions
        model, objs = self.robot.model, self._robot_geom.geometryObjects
        pairs = [] if allowed is None else [
                 (i, j) for i, j in itertools.combinations(range(n_r), 2)
                 if self._link_of[i] != self._link_of[j]
                 and not adjacent(model, objs[i].parentJoint, objs[j].parentJoint)
                 and tuple(sorted((self._link_of[i], self._link_of[j]))) not in allowed]
        names = list(self._link_of)
        held_obj = self._held_object()
        if held_obj is not None:
            geom.addGeometryObject(held_obj)
            names.append(held_obj.name)
            pairs += [(i, n_r) for i in range(n_r) if self._link_of[i] not in self._grip_links]
        self._groups["self"] = _Group("self", geom, names, pairs)

        # held object vs world
        if held_obj is not None:
            geom = pin.GeometryModel()
            geom.addGeometryObject(self._held_object())
            for part in parts:
                geom.addGeometryObject(_static(part))
            names = [held_obj.name] + [p.name for p in parts]
            self._groups["held"] = _Group("held", geom, names,
                                          [(0, 1 + j) for j in range(len(parts))])
        else:
            self._groups.pop("held", None)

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
        """Read the objects' poses from the world again (rebuilds when one moved); returns True
        when something changed."""
        moved = any(name != self.held and not np.allclose(
            obj.T_world_object.homogeneous, self._object_poses.get(name, np.zeros((4, 4))),
            atol=1e-9) for name, obj in self.world.objects.items())
        if moved or set(self.world.objects) != set(self._object_poses):
            self._build()
            return True
        return False

    def attach(self, name: str, T_ee_object: pin.SE3) -> None:
        """The gripper holds ``name`` at ``T_ee_object`` (its pose in the end-effector frame)."""
        self.held = name
        self._T_ee_held = T_ee_object.copy()
        self._build()

    def attach_at(self, name: str, conf: Configuration) -> None:
        """Attach ``name`` where it is now relative to the end effector at ``conf``."""
        T_world_ee = conf.frame_placement(self.robot.end_effector)
        self.attach(name, T_world_ee.actInv(self.world.objects[name].T_world_object))

    def detach(self) -> None:
        """Nothing is held any more (the object is part of the world again, where it is)."""
        self.held = None
        self._build()

    # ------------------------------------------------------------------ queries
    @property
    def n_pairs(self) -> dict[str, int]:
        """Number of checked pairs of each kind."""
        return {kind: g.n_pairs for kind, g in self._groups.items()}

    def _conf(self, conf_or_q) -> Configuration:
        if isinstance(conf_or_q, Configuration):
            return conf_or_q
        return Configuration(self.robot, conf_or_q)

    def clearance(self, conf_or_q, kinds: tuple[str, ...] = KINDS) -> Clearance:
        """The closest pair over the given kinds at a configuration (or q)."""
        best = NO_PAIR
        for c in self.clearances(conf_or_q, kinds).values():
            if c.distance < best.distance:
                best = c
        return best

    def clearances(self, conf_or_q, kinds: tuple[str, ...] = KINDS) -> dict[str, Clearance]:
        """The closest pair of each kind (``world``, ``grip``, ``held`` when holding,
        ``self``) that has pairs."""
        conf = self._conf(conf_or_q)
        out = {}
        for kind in kinds:
            group = self._groups.get(kind)
            if group is not None and group.n_pairs:
                group.place(self.robot.model, conf.data)
                out[kind] = group.closest()
        return out

    def colliding(self, conf_or_q, margin: float = 0.0, kinds: tuple[str, ...] = KINDS,
                  ) -> Clearance | None:
        """The closest pair when some pair is closer than ``margin`` [m], else None.

        Args:
            conf_or_q: A :class:`Configuration` (FK done) or a full q.
            margin: Required clearance [m]; 0 accepts touching, < 0 accepts that much
                penetration.
            kinds: Which pairs to check.
        """
        conf = self._conf(conf_or_q)
        for kind in kinds:
            group = self._groups.get(kind)
            if group is None:
                continue
            group.place(self.robot.model, conf.data)
            if group.colliding(margin):
                return group.closest()
        return None

    def link_clearances(self, conf_or_q, links) -> dict[str, Clearance]:
        """Each link's closest pair with the world (its shapes against every part; the held
        object's against the world under the name ``"held <object>"``), for distance
        constraints: link name -> :class:`Clearance` (the link first in the pair)."""
        conf = self._conf(conf_or_q)
        out = {}
        for link in links:
            if link.startswith("held "):
                group = self._groups.get("held")
                if group is None or group.geom.geometryObjects[0].name != link:
                    continue
            else:
                group = self._link_groups.get(link)
                if group is None:
                    group = self._link_group(link)
            group.place(self.robot.model, conf.data)
            out[link] = group.closest()
        return out

    def _link_group(self, link: str) -> _Group:
        objs = [g for g, name in zip(self._robot_objects(), self._link_of, strict=True)
                if name == link]
        if not objs:
            raise KeyError(f"link {link!r} has no collision shape; links with one: "
                           f"{', '.join(sorted(set(self._link_of)))}")
        geom = pin.GeometryModel()
        for g in objs:
            geom.addGeometryObject(g)
        for part in self._parts:
            geom.addGeometryObject(_static(part))
        names = [link] * len(objs) + [p.name for p in self._parts]
        pairs = [(i, len(objs) + j) for i in range(len(objs)) for j in range(len(self._parts))]
        group = self._link_groups[link] = _Group("world", geom, names, pairs)
        return group

    def is_clear(self, conf_or_q, margin: float = 0.0, kinds: tuple[str, ...] = KINDS) -> bool:
        """True when every pair of the given kinds is at least ``margin`` [m] apart (the fast
        test: coal stops at the first pair closer than the margin)."""
        conf = self._conf(conf_or_q)
        for kind in kinds:
            group = self._groups.get(kind)
            if group is not None:
                group.place(self.robot.model, conf.data)
                if group.colliding(margin):
                    return False
        return True


def _static(part: WorldPart) -> pin.GeometryObject:
    """A world part as a geometry object fixed to the universe."""
    return pin.GeometryObject(part.name, 0, 0, part.T_world_part, part.shape)
