"""Every shipped scenario, every logged frame: no penetration deeper than 1 mm (robot links vs
the world, the held object vs the world, the robot vs itself), and the demo's box clears the
bin's walls on its way in."""

from pathlib import Path

import numpy as np
import pytest

import wbc
from wbc import metrics, scenario
from wbc.runner import run
from wbc.world import World

SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "scenarios").glob("*.yaml"))
DEPTH = 0.001  # [m] the deepest penetration allowed
KINDS = ("world", "held", "self")  # ("grip", the fingers on the object they grasp: contact)


@pytest.fixture(scope="module", params=SCENARIOS, ids=lambda p: p.stem)
def shipped(request):
    s = scenario.load(request.param)
    result = run(s)
    return s, result


def test_no_frame_penetrates_deeper_than_a_millimetre(shipped):
    s, result = shipped
    robot = wbc.load_robot(s.robot.name)
    trace = metrics.clearance(robot, s.world(), result.log)
    for kind in KINDS:
        if kind not in trace.minimum:
            continue
        d = trace.distance[kind]
        worst = int(np.argmin(d))
        assert d[worst] >= -DEPTH, (f"{s.name}: {kind} {trace.minimum[kind].describe()} at "
                                    f"t = {trace.t_min[kind]:.2f} s")
    # the report says the same
    for kind, c in result.report.metrics["min_clearance_m"].items():
        if kind in KINDS:
            assert c["distance_m"] >= -DEPTH and c["distance_m"] == pytest.approx(
                trace.minimum[kind].distance, abs=1e-6)


def test_the_held_box_clears_the_bin_walls_on_its_way_in(shipped):
    s, result = shipped
    if not any(step.kind == "place" for step in s.task):
        pytest.skip("no place step")
    assert result.report.success
    robot = wbc.load_robot(s.robot.name)
    full = s.world()
    for zone in full.zones.values():  # the bin alone: every held-object pair is the bin's
        bin_only = World(size_xy=full.size_xy, origin_xy=full.origin_xy,
                         objects=dict(full.objects), zones={zone.name: zone})
        trace = metrics.clearance(robot, bin_only, result.log)
        held = trace.minimum["held"]
        assert held.pair[1].startswith(zone.name)
        assert held.distance > 0.0, held.describe()
        in_bin = [name for name, obj in result.report.objects.items()
                  if obj["in_zone"] == zone.name]
        assert in_bin  # and the box did go in
