"""Picks the shipped demo was not tuned for, each one field of it changed: a box too deep for
the grasp at its centre, the bottom board (the stow under the board above), and a drive with
the arm left out at a shelf. Each must succeed with nothing more than 1 mm inside anything in
any logged frame (report.json ``min_clearance_m``, measured on every frame)."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

import wbc
from wbc import scenario
from wbc.grasp import palm_front
from wbc.runner import run
from wbc.task import targets
from wbc.world import WorldObject

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def _demo(tmp_path, edit) -> Path:
    doc = yaml.safe_load((SCENARIOS / "warehouse_pick.yaml").read_text(encoding="utf-8"))
    doc["output"] = {"plots": False, "playback": False}
    edit(doc)
    path = tmp_path / "variant.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def _clear(report):
    worst = {kind: c["distance_m"] for kind, c in report.metrics["min_clearance_m"].items()}
    assert min(worst.values()) >= -1e-3, worst


def test_the_palm_front_is_the_fetch_palm_box_face():
    # robots/fetch/fetch.urdf: gripper_link's box 0.1 m long centred 0.085 m behind the frame
    assert palm_front(wbc.load_robot("fetch")) == pytest.approx(-0.035)


@pytest.mark.parametrize("depth,shift", [(0.06, 0.0), (0.076, 0.005), (0.30, 0.03)])
def test_a_deep_object_is_grasped_off_its_centre_with_the_palm_clear(depth, shift):
    box = WorldObject("b", "box", (0.06, depth, 0.16), 0.5, 0.6,
                      pin.SE3(np.eye(3), np.array([1.0, 2.0, 0.8])))
    approach = np.array([0.0, 1.0, 0.0])  # along the box's y: its depth
    p = targets.grasp_point(box, approach, palm_front=-0.035, reach=0.03)
    # the palm 2 mm off the near face (h - s = 0.035 - 0.002), at most the pads' half length
    assert p == pytest.approx([1.0, 2.0 - shift, 0.8])


def test_a_box_too_deep_for_a_centred_grasp_is_picked(tmp_path):
    path = _demo(tmp_path, lambda d: d["world"]["objects"][0].update(size=[0.06, 0.076, 0.16]))
    report = run(scenario.load(path)).report
    assert report.success, report.failure_reason
    assert report.objects["box_1"]["in_zone"] == "bin_1"
    _clear(report)


def test_a_box_on_the_bottom_board_is_stowed_below_the_board_above(tmp_path):
    path = _demo(tmp_path, lambda d: d["world"]["objects"][0].update(pose=[9.0, 7.45, 0.43, 0.0]))
    report = run(scenario.load(path)).report
    assert report.success, report.failure_reason
    assert report.objects["box_1"]["in_zone"] == "bin_1"
    assert any("stowing" in text and "lower" in text for _, text in report.events)
    _clear(report)


def test_a_drive_with_the_arm_in_a_shelf_stows_it_first(tmp_path):
    """The gripper reaches 15 cm into shelf_a, then the base drives off turning right: with the
    arm left out it would sweep through the shelf's side panel (70 mm deep before the check)."""
    def edit(d):
        d["robot"].update(start={"x": 9.3, "y": 6.6, "yaw": float(np.pi / 2)}, pose="tuck")
        d["task"] = [{"reach": {"pose": [9.4, 7.5, 0.95, 0.0, 0.0, float(np.pi / 2)]}},
                     {"go_to": {"pose": {"x": 11.3, "y": 6.3, "yaw": 0.0}}}]
    report = run(scenario.load(_demo(tmp_path, edit))).report
    assert report.success, report.failure_reason
    stowed = [text for _, text in report.events if "the arm stows first" in text]
    assert stowed and "shelf_a side +y" in stowed[0]
    _clear(report)
