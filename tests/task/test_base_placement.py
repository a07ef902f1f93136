"""Base placement end to end: a pick reaches an object on every board (0.35, 0.75, 1.15 m) of
the demo's shelf in all four shelf orientations, and a place after a pick from the lowest board
succeeds (the torso rises again for it). The fixed standoff (base_placement: standoff) does not
reach the top board nor, from tuck, the lowest (tests/test_layouts.py)."""

import numpy as np
import pytest
import yaml

from wbc import scenario
from wbc.runner import run

BOARDS = (0.35, 0.75, 1.15)  # [m] the demo shelf's boards (scenarios/warehouse_pick.yaml)
HALF = 0.08  # [m] half the demo box's height


def _layout(tmp_path, shelf_yaw_deg: float, board: float, place: bool) -> scenario.Scenario:
    """The demo's shelf (0.5 x 1.2 x 1.6 m) alone in a room, turned to ``shelf_yaw_deg``, the
    demo's box on ``board`` 0.15 m behind the front, the robot starting 2 m out and 1 m aside
    (facing +x, whatever the shelf's heading), a bin beside the start."""
    yaw = np.deg2rad(shelf_yaw_deg)
    c = np.array([6.0, 4.5])
    n = np.array([np.cos(yaw), np.sin(yaw)])  # the open side's outward normal
    side = np.array([-n[1], n[0]])
    p = c + 0.10 * n
    start = c + 2.0 * n + 1.0 * side
    zone = start + 1.0 * side
    doc = {
        "version": 1, "name": f"placement_{int(shelf_yaw_deg)}_{board}",
        "description": "base placement over the boards and orientations",
        "robot": {"name": "fetch", "pose": "tuck",
                  "start": {"x": float(start[0]), "y": float(start[1]), "yaw": 0.0}},
        "world": {
            "map": {"size": [12.0, 9.0], "resolution": 0.05, "origin": [0.0, 0.0]},
            "shelves": [{"name": "s", "center": c.tolist(), "yaw": float(yaw),
                         "size": [0.5, 1.2, 1.6], "boards": list(BOARDS)}],
            "objects": [{"name": "box_1", "shape": "box", "size": [0.06, 0.06, 0.16],
                         "mass": 0.5, "friction": 0.6,
                         "pose": [float(p[0]), float(p[1]), board + HALF, 0.0]}],
            "zones": [{"name": "bin_1", "center": [float(zone[0]), float(zone[1]), 0.45],
                       "size": [0.4, 0.4], "wall_height": 0.15}]},
        "task": [{"pick": {"object": "box_1"}}] + ([{"place": {"zone": "bin_1"}}] if place
                                                   else []),
        "control": {"arm": "computed_torque", "base": "kanayama", "rate_hz": 200},
        "sim": {"dt": 0.001, "time_limit": 120.0, "seed": 0, "log_rate_hz": 10.0},
        "output": {"plots": False, "playback": False},
    }
    path = tmp_path / "layout.yaml"
    path.write_text(yaml.safe_dump(doc))
    return scenario.load(path)


def _states(report) -> list[str]:
    return [row["state"] for row in report.fsm]


@pytest.mark.parametrize("board", BOARDS)
@pytest.mark.parametrize("shelf_yaw_deg", [0, 90, 180, 270])
def test_a_pick_reaches_every_board_in_every_shelf_orientation(tmp_path, shelf_yaw_deg, board):
    result = run(_layout(tmp_path, shelf_yaw_deg, board, place=False))
    report = result.report
    assert report.success, report.failure_reason
    events = " ".join(text for _, text in report.events)
    assert "base placement (" in events  # the default: auto
    assert "grasped 'box_1'" in events and "missed" not in events
    assert ["pick/lift", "pick/retreat", "pick/stow"] == _states(report)[-4:-1]
    # held, carried out of the shelf (stowed)
    assert result.context.held == "box_1"
    world = result.context.world
    assert not world.shelves["s"].contains_xy(
        world.objects["box_1"].T_world_object.translation[:2])
    # the torso where the placement put it: low for the lowest board, high for the top
    placement = result.context.placement
    assert placement is not None
    torso = {0.35: (0.0, 0.2), 0.75: (0.0, 0.386), 1.15: (0.2, 0.386)}[board]
    assert torso[0] <= placement.torso <= torso[1]


def test_a_place_after_a_pick_from_the_lowest_board_is_not_driven_through_the_bin_wall(tmp_path):
    """The base's route to the bin keeps its footprint clear, not the box stowed 0.55 m ahead
    of it: turning in beside the bin that box would sweep through the bin's wall (15 mm deep
    in the log before drives were checked, the run reported a success). The drive's check
    refuses it and names the wall; planning the route with the load is not done."""
    result = run(_layout(tmp_path, 0, BOARDS[0], place=True))
    report = result.report
    assert not report.success
    assert report.failure_reason.startswith("place/plan_base: the drive collides with the arm "
                                            "as it is (held box_1 - bin_1 wall")
    assert report.metrics["min_clearance_m"]["held"]["distance_m"] >= -1e-3
    # the place stood where its own placement said, with its own torso
    notes = [text for _, text in report.events if text.startswith("base placement")]
    assert len(notes) == 2
