"""Independent checks of a run's log: how deep the finger pads went into an object, and whether
the report's in-zone claims match the logged object poses.

Zone claims: from the log's last row, an object is in zone Z exactly when it is not held
(``held`` channel), at rest (the same pose in the last two rows) and Z holds it at its logged
pose (footprint inside the walls, bottom between floor and rim: :meth:`wbc.world.DropZone.holds`).

Penetration: the finger links' collision boxes from the URDF (Pinocchio's collision model, not
the contact model's pad description) against each object's primitive, by coal's signed distance
(negative inside): ``penetration = max(0, -distance)`` [m] at every logged frame.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from wbc.world import World


def zone_claims_problems(report_objects: dict, log, world: World) -> list[str]:
    """Where the report's ``in_zone`` disagrees with the logged poses (empty: none)."""
    problems = []
    held_last = log.channel("held")[-1, 0] > 0.5 if "held" in log.channel_names else False
    for name, claim in report_objects.items():
        poses = log.channel(f"object/{name}")
        x, y, z, qx, qy, qz, qw = poses[-1]
        R = pin.Quaternion(qw, qx, qy, qz).toRotationMatrix()
        obj = world.objects[name]
        logged = type(obj)(obj.name, obj.shape, obj.size, obj.mass, obj.friction,
                           pin.SE3(R, np.array([x, y, z])))
        at_rest = len(poses) < 2 or np.allclose(poses[-1], poses[-2], atol=1e-9)
        holding = [zone.name for zone in world.zones.values() if zone.holds(logged)]
        if claim["in_zone"] is None:
            if holding and at_rest and not held_last:
                problems.append(f"{name}: reported in no zone, logged at rest in {holding}")
        elif held_last or not at_rest or claim["in_zone"] not in holding:
            problems.append(f"{name}: reported in {claim['in_zone']!r} but logged "
                            f"{'held' if held_last else 'moving' if not at_rest else 'outside'}"
                            f" at {[round(v, 4) for v in (x, y, z)]}")
    return problems


def _shape(obj) -> coal.CollisionGeometry:
    if obj.shape == "box":
        return coal.Box(*obj.size)
    return coal.Cylinder(obj.size[0], obj.size[1])


def pad_penetration(robot, log, world: World) -> dict[str, float]:
    """Largest penetration [m] of either finger link into each object over the log's frames."""
    _, collision = robot.geometry
    data = robot.model.createData()
    gdata = collision.createData()
    fingers = [k for k, g in enumerate(collision.geometryObjects)
               if robot.model.frames[g.parentFrame].name.endswith("finger_link")]
    assert len(fingers) == 2, [g.name for g in collision.geometryObjects]
    shapes = {name: _shape(obj) for name, obj in world.objects.items()}
    poses = {name: log.channel(f"object/{name}") for name in world.objects}
    worst = dict.fromkeys(world.objects, 0.0)
    req = coal.DistanceRequest()
    for i in range(len(log)):
        q = log.q[i]
        pin.forwardKinematics(robot.model, data, q)
        pin.updateGeometryPlacements(robot.model, data, collision, gdata)
        for name, shape in shapes.items():
            x, y, z, qx, qy, qz, qw = poses[name][i]
            R = pin.Quaternion(qw, qx, qy, qz).toRotationMatrix()
            T_obj = coal.Transform3s(R, np.array([x, y, z]))
            for k in fingers:
                M = gdata.oMg[k]
                res = coal.DistanceResult()
                d = coal.distance(collision.geometryObjects[k].geometry,
                                  coal.Transform3s(M.rotation, M.translation), shape, T_obj, req,
                                  res)
                worst[name] = max(worst[name], -d)
    return worst


def check_zone_claims(monkeypatch) -> list:
    """Make every run of ``wbc.runner.run`` in a test check its report's in-zone claims against
    its log (:func:`zone_claims_problems`), failing the run on a mismatch; returns the list of
    checked runs' object claims (to see that runs were checked)."""
    import wbc.runner

    original = wbc.runner._report
    checked = []

    def report(scenario, ctx, fsm, log, *args, **kwargs):
        result = original(scenario, ctx, fsm, log, *args, **kwargs)
        problems = zone_claims_problems(result.objects, log, scenario.world())
        assert not problems, problems
        checked.append(result.objects)
        return result

    monkeypatch.setattr(wbc.runner, "_report", report)
    return checked
