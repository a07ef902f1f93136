"""A pick whose direct approach a part of the world blocks tries other base placements, then
other approach directions, and picks the object along the first one that is clear."""

from pathlib import Path

import pytest

from wbc import scenario
from wbc.runner import run
from wbc.scenarios import __file__ as _scenarios

DEMO = Path(_scenarios).parent / "warehouse_pick.yaml"
# A can 12 cm deep on shelf_a's middle board, a narrow box in front of it and 6 cm to its
# left (seen from the aisle): straight in along the shelf's normal (from any base placement
# along the shelf) the right finger meets the box; turned +0.35 rad, the gripper comes in
# from the right of it.
OBJECTS = """\
    - {name: box_1, shape: cylinder, size: [0.03, 0.16], mass: 0.4, friction: 0.8,
       pose: [9.0, 7.62, 0.83, 0.0]}
    - {name: blocker, shape: box, size: [0.04, 0.04, 0.2], mass: 0.5, friction: 0.6,
       pose: [8.94, 7.45, 0.85, 0.0]}
"""


def _blocked_front(tmp_path_factory, placement: str):
    src = DEMO.read_text()
    text = src[:src.index("    - name: box_1")] + OBJECTS + src[src.index("  zones:"):]
    start = text.index("task:")
    text = (text[:start] + f"task:\n  - pick: {{object: box_1, base_placement: {placement}}}\n"
            + text[text.index("\n\n", start):])
    text = text.replace("plots: true", "plots: false").replace("playback: true", "playback: false")
    path = tmp_path_factory.mktemp("layout") / "blocked_front.yaml"
    path.write_text(text.replace("name: warehouse_pick", "name: blocked_front"))
    return run(scenario.load(path))


@pytest.fixture(scope="module")
def blocked_front(tmp_path_factory):
    """From the fixed standoff (the recoveries move the base, then turn the approach)."""
    return _blocked_front(tmp_path_factory, "standoff")


def test_the_base_placement_finds_no_direct_approach_and_picks_along_a_turned_one(
        tmp_path_factory):
    result = _blocked_front(tmp_path_factory, "auto")
    events = [text for _, text in result.context.events]
    turned = [e for e in events if "approaching turned" in e]
    assert turned, events
    # no base pose reaches the can straight in: the placement named the blocker
    assert "no base placement reaches" in turned[0] and "blocker blocks the" in turned[0]
    assert result.report.success, result.report.failure_reason
    assert events.index(turned[0]) < next(k for k, e in enumerate(events) if "grasped" in e)
    for kind, c in result.report.metrics["min_clearance_m"].items():
        if kind != "grip":
            assert c["distance_m"] >= -0.001, (kind, c)


def test_the_direct_approach_is_blocked_and_a_turned_one_picks_the_can(blocked_front):
    result = blocked_front
    events = [text for _, text in result.context.events]
    blocked = [e for e in events if "blocker blocks the" in e]
    assert blocked, events  # the direct approach named what blocks it
    assert any("moving the base" in e for e in blocked)  # the base shifts were tried first
    turned = [e for e in events if "approaching turned" in e]
    assert turned, events
    assert result.report.success, result.report.failure_reason
    assert any("grasped 'box_1'" in e for e in events)
    # grasped after turning, and never through the blocker
    assert events.index(turned[-1]) < next(k for k, e in enumerate(events) if "grasped" in e)
    for kind, c in result.report.metrics["min_clearance_m"].items():
        if kind != "grip":
            assert c["distance_m"] >= -0.001, (kind, c)
