"""Collision avoidance as velocity dampers on the closest pairs (distance constraints).

For each monitored link (and the held object), its closest pair with the world at distance d
(:meth:`wbc.collision.CollisionChecker.link_clearances`; the gripper's links against the fixed
world only: they may touch the object they grasp), with p the link's closest point and n
the unit normal from the link toward the obstacle (coal's), the distance changes at

    d_dot = -n^T v_p,     v_p = (J_lin - [p - o]_x J_ang) S nu

(the world does not move; o the link frame's origin, J its LOCAL_WORLD_ALIGNED Jacobian). The
damper (Faverjon & Tournassoud 1987, Kanoun et al. 2011; pink's and PlaCo's collision
avoidance) lets the distance shrink at most exponentially toward a safety distance d_s,

    d_dot >= -gain (d - d_s)   <=>   n^T J_p S nu <= gain (d - d_s),

only once the pair is within the influence distance d_i; a row with d > d_i keeps its place
with a large h (the QP keeps its shape). Inside d_s the row asks a link to back away, no
faster than ``recovery_speed``; the held object's row only forbids it to come closer
(``h = max(gain (d - d_s), 0)``): it is grasped resting on its support, inside d_s by
design, and a push off it the moment the grasp closes would be a velocity step at the start
of the lift (the joints' tracking overshoots it: the torso by 8-11 % of its speed limit).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.wholebody.limits.limit import Limit

__all__ = ["CollisionDistanceLimit"]

INACTIVE = 1e6  # h of a row whose pair is beyond the influence distance


class CollisionDistanceLimit(Limit):
    """Distance dampers between monitored links and the world (module docstring).

    Args:
        checker: The collision checker (its robot, world and grasp; keep it synced).
        links: Links to keep away from the world (default: the arm's links with a shape, the
            end effector's and the fingers'); ``"held <object>"`` adds the held object's row
            (inactive while it is not held).
        gain: Damper rate [1/s], > 0.
        safety: Safety distance d_s [m], >= 0.
        influence: Influence distance d_i [m], > d_s.
        recovery_speed: Largest speed asked of a link inside d_s [m/s], > 0.
    """

    def __init__(self, checker: CollisionChecker, links: Sequence[str] | None = None,
                 gain: float = 5.0, safety: float = 0.01, influence: float = 0.10,
                 recovery_speed: float = 0.05):
        for name, value, ok in (("gain", gain, gain > 0), ("safety", safety, safety >= 0),
                                ("influence", influence, influence > safety),
                                ("recovery_speed", recovery_speed, recovery_speed > 0)):
            if not (np.isfinite(value) and ok):
                raise InvalidInputError(f"CollisionDistanceLimit.{name}: got {value!r}")
        self.checker = checker
        robot = checker.robot
        if links is None:
            arm = set(robot.groups["arm"].joints) if "arm" in robot.groups else set()
            model = robot.model
            shaped = {model.frames[g.parentFrame].name for g in robot.geometry[1].geometryObjects}
            links = [f.name for f in model.frames
                     if f.type == pin.FrameType.BODY and f.name in shaped
                     and (model.names[f.parentJoint] in arm or f.name in checker.grip_links)]
        self.links = tuple(links)
        self.gain, self.safety, self.influence = float(gain), float(safety), float(influence)
        self.recovery_speed = float(recovery_speed)
        self._rows = tuple(f"distance[{link}]" for link in self.links)

    @property
    def rows(self) -> tuple[str, ...]:
        """``distance[link]`` rows, one per monitored link."""
        return self._rows

    def inequalities(self, conf: Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``G nu <= h``: ``n^T J_p S nu <= max(gain (d - d_s), -recovery_speed)`` (the held
        object's: ``max(gain (d - d_s), 0)``) for the pairs within the influence distance,
        ``0 nu <= INACTIVE`` for the others."""
        n_nu = conf.reduced.n
        G = np.zeros((len(self.links), n_nu))
        h = np.full(len(self.links), INACTIVE)
        found = self.checker.link_clearances(conf, self.links, ("world",),
                                             max_distance=self.influence)
        ee = self.checker.robot.end_effector
        for row, link in enumerate(self.links):
            c = found.get(link)
            if c is None or c.distance > self.influence:
                continue
            frame = ee if link.startswith("held ") else link
            J = conf.frame_jacobian_nu(frame)  # (6, n_nu) at the frame's origin, world axes
            r = c.p_a - conf.frame_placement(frame).translation
            J_p = J[:3] - pin.skew(r) @ J[3:]
            n = c.normal / max(np.linalg.norm(c.normal), 1e-12)
            G[row] = n @ J_p
            floor = 0.0 if link.startswith("held ") else -self.recovery_speed
            h[row] = max(self.gain * (c.distance - self.safety), floor)
        return G, h
