"""Ordinary layouts nobody tuned (tests/data/layout_*.yaml): a shelf facing east, a shelf facing
north with a tote on the floor, a 1.5 kg box. Each run must succeed at the first grasp, keep the
pads out of the object in every logged frame, and report in-zone claims its log supports; what
the fixed standoff (base_placement: standoff) cannot do (the floor tote, a top board) must fail
saying why."""

from pathlib import Path

import pytest
import yaml
from contact_check import check_zone_claims, pad_penetration

from wbc import scenario
from wbc.runner import run

DATA = Path(__file__).resolve().parent / "data"
LAYOUTS = sorted(DATA.glob("layout_*.yaml"))
# From the fixed standoff the floor tote is out of reach: its place pose (level gripper, the box
# 5 cm above the 0.3 m rim) puts the wrist into the robot's own base; the default base placement
# stands where it does not.
DONE = LAYOUTS


@pytest.fixture(autouse=True)
def zone_claims(monkeypatch):
    return check_zone_claims(monkeypatch)


def test_the_layouts_are_there():
    assert {p.stem for p in LAYOUTS} == {"layout_shelf_east", "layout_north_floor_tote",
                                          "layout_heavy_box"}


@pytest.mark.parametrize("path", DONE, ids=[p.stem for p in DONE])
def test_an_untuned_layout_picks_and_places_with_one_grasp(path, zone_claims):
    s = scenario.load(path)
    result = run(s)
    report = result.report
    assert report.success, report.failure_reason
    (name, claim), = report.objects.items()
    assert claim["in_zone"] == s.task[1].args["zone"]
    events = " ".join(text for _, text in report.events)
    assert "missed" not in events  # no re-grasp
    worst = pad_penetration(result.context.robot, result.log, s.world())
    assert worst[name] <= 1e-3, worst
    assert len(zone_claims) == 1


def test_the_floor_tote_from_the_standoff_fails_naming_the_pose_and_what_blocks_it(zone_claims,
                                                                                   tmp_path):
    doc = yaml.safe_load((DATA / "layout_north_floor_tote.yaml").read_text())
    doc["task"][1]["place"]["base_placement"] = "standoff"
    path = tmp_path / "tote.yaml"
    path.write_text(yaml.safe_dump(doc))
    report = run(scenario.load(path)).report
    assert not report.success
    assert "pre_place" in report.failure_reason and "blocks the base_link" in report.failure_reason
    assert report.objects["can_1"]["in_zone"] is None  # still held: in no drop zone
    assert len(zone_claims) == 1


def test_a_box_on_a_top_board_out_of_reach_of_the_standoff_fails_saying_why(tmp_path):
    """The fixed standoff (base_placement: standoff) cannot reach the top board; the default
    placement can (tests/task/test_base_placement.py)."""
    doc = yaml.safe_load((DATA / "layout_heavy_box.yaml").read_text())
    doc["world"]["objects"][0]["pose"] = [7.45, 7.45, 1.22, 0.0]  # on the 1.15 m board
    doc["task"][0]["pick"]["base_placement"] = "standoff"
    path = tmp_path / "top.yaml"
    path.write_text(yaml.safe_dump(doc))
    report = run(scenario.load(path)).report
    assert not report.success
    # which pose, where the base and torso stood, and why: the level gripper would need the
    # shoulder to lift past its limit (the target is within the straight arm's length)
    assert "the pre_grasp pose at (7.45, 7.30, 1.22) m" in report.failure_reason
    assert "beyond the joint limits" in report.failure_reason
    assert "shoulder_lift_joint -1.221 rad in [-1.221, 1.518]" in report.failure_reason
