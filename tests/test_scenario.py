"""Scenario validation: every kind of mistake gets a message naming file, field and expectation."""

from pathlib import Path

import pytest
import yaml

from wbc import scenario
from wbc.scenario import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "warehouse_pick.yaml"


def base_doc():
    return yaml.safe_load(DEMO.read_text())


def write(tmp_path, doc, name="x.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc) if not isinstance(doc, str) else doc)
    return p


def test_shipped_scenarios_validate():
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        s = scenario.load(path)
        assert s.task, path


def test_demo_scenario_fields():
    s = scenario.load(DEMO)
    assert s.robot.name == "fetch" and s.robot.start == (1.5, 1.5, 0.0)
    assert [st.kind for st in s.task] == ["pick", "place"]
    assert s.objects[0].name == "box_1" and s.objects[0].size == (0.06, 0.06, 0.16)
    assert s.sim.dt == 0.001 and s.planner.connectivity == 8
    w = s.world()
    assert set(w.objects) == {"box_1"} and set(w.zones) == {"bin_1"}


def _set(doc, path, value):
    keys = path.split(".")
    node = doc
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = keys[-1]
    if value is _DELETE:
        del node[last]
    elif last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value


_DELETE = object()

MISTAKES = [
    # (field to change, new value, expected message fragment)
    ("world.objects.0.size", [0.1, -0.2],
     "world.objects[0].size: expected 3 positive numbers, got [0.1, -0.2]"),
    ("version", 2, "version: expected 1, got 2"),
    ("robot.name", "fetchh", "robot.name: expected one of fetch, tiago"),
    ("robot.pose", "dance", "robot.pose: expected one of home, ready, tuck, got 'dance'"),
    ("world.objects.0.shape", "sphere", "world.objects[0].shape: expected one of box, cylinder"),
    ("world.objects.0.mass", -1, "world.objects[0].mass: expected a number > 0, got -1"),
    ("world.objects.0.pose", [9.0, 7.45, 1.2, 0.0],
     "world.objects[0].pose: the object's bottom is at z = 1.120 m"),
    ("robot.start", {"x": 30.0, "y": 1.0}, "robot.start: (30, 1) is outside the map"),
    ("robot.start", {"x": 6.0, "y": 4.5}, "robot.start: the robot's footprint"),
    ("task.0.pick.object", "box_9", "task[0].pick.object: expected one of the world's objects "
                                    "(box_1), got 'box_9'"),
    ("task.1.place.zone", "bin_7", "task[1].place.zone: expected one of the world's zones"),
    ("planner.heuristic", "straight", "planner.heuristic: expected one of octile"),
    ("sim.dt", 0.0, "sim.dt: expected a number in [1e-05, 0.01], got 0.0"),
    ("sim.seed", -3, "sim.seed: expected a non-negative integer, got -3"),
    ("control.arm", "magic", "control.arm: expected one of pid, computed_torque, whole_body"),
    ("control.whole_body", {"level": "jerk"},
     "control.whole_body.level: expected one of velocity, torque, got 'jerk'"),
    ("control.whole_body", {"ee_gain": -1.0},
     "control.whole_body.ee_gain: expected a finite number >= 0"),
    ("control.whole_body", {"ee_gian": 1.0},
     "control.whole_body.ee_gian: unknown key (did you mean 'ee_gain'?)"),
    ("world.shelves.0.boards", [0.35, 2.0], "world.shelves[0].boards[1]: expected a number in"),
    ("world.zones.0.size", [0.4], "world.zones[0].size: expected 2 positive numbers, got [0.4]"),
    ("world.map.size", _DELETE, "world.map.size: missing"),
    ("task", [], "task: expected at least one step"),
    ("world.obstacles.0.rectangle.height", -1.0,
     "world.obstacles[0].rectangle.height: expected a number > 0, got -1.0"),
]


@pytest.mark.parametrize("field,value,message", MISTAKES, ids=[m[0] for m in MISTAKES])
def test_each_mistake_names_file_field_and_expectation(tmp_path, field, value, message):
    doc = base_doc()
    _set(doc, field, value)
    path = write(tmp_path, doc)
    with pytest.raises(ScenarioError) as err:
        scenario.load(path)
    text = str(err.value)
    assert text.startswith(f"{path}: "), text
    assert message in text, text


def test_a_whole_body_section_selects_the_whole_body_controller(tmp_path):
    doc = base_doc()
    doc["control"].pop("arm", None)
    doc["control"]["whole_body"] = {"level": "velocity", "ee_gain": 15.0}
    sc = scenario.load(write(tmp_path, doc))
    assert sc.control.arm == "whole_body" and sc.control.whole_body.ee_gain == 15.0
    doc["control"]["arm"] = "pid"
    with pytest.raises(ScenarioError, match=r"control\.whole_body: applies to arm: whole_body"):
        scenario.load(write(tmp_path, doc))


def test_typos_in_keys_are_rejected_with_a_suggestion(tmp_path):
    doc = base_doc()
    doc["world"]["objects"][0]["frction"] = doc["world"]["objects"][0].pop("friction")
    path = write(tmp_path, doc)
    with pytest.raises(ScenarioError, match=r"world\.objects\[0\]\.frction: unknown key "
                                            r"\(did you mean 'friction'\?\)"):
        scenario.load(path)
    doc = base_doc()
    doc["simulation"] = {}
    with pytest.raises(ScenarioError, match=r"simulation: unknown key"):
        scenario.load(write(tmp_path, doc))


def test_broken_yaml_and_missing_file(tmp_path):
    path = write(tmp_path, "version: 1\nrobot: {name: fetch\n")
    with pytest.raises(ScenarioError, match=r"x\.yaml: not valid YAML: line \d+"):
        scenario.load(path)
    with pytest.raises(ScenarioError, match="file not found"):
        scenario.load(tmp_path / "nope.yaml")


def test_place_before_pick_is_rejected(tmp_path):
    doc = base_doc()
    doc["task"] = [{"place": {"zone": "bin_1"}}]
    with pytest.raises(ScenarioError, match=r"task\[0\]\.place: nothing is held"):
        scenario.load(write(tmp_path, doc))


def test_scenario_errors_are_value_errors():
    assert issubclass(ScenarioError, ValueError)


def test_a_ros_map_file_gives_the_world_its_extent(tmp_path):
    # A 4 m x 3 m map at 0.05 m with a wall; PGM row 0 is the top (highest y).
    w, h = 80, 60
    pixels = bytearray([254] * (w * h))
    for row in range(h):
        for col in range(38, 42):
            if row > 20:  # the wall leaves a gap at the top
                pixels[row * w + col] = 0
    (tmp_path / "map.pgm").write_bytes(f"P5\n{w} {h}\n255\n".encode() + bytes(pixels))
    (tmp_path / "map.yaml").write_text(
        "image: map.pgm\nresolution: 0.05\norigin: [-1.0, -0.5, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    doc = {"version": 1, "robot": {"name": "fetch", "start": {"x": 0.0, "y": 0.0}},
           "world": {"map": {"file": "map.yaml"}},
           "task": [{"go_to": {"pose": [2.5, 0.0, 0.0]}}]}
    s = scenario.load(write(tmp_path, doc))
    assert s.map.size == pytest.approx((4.0, 3.0)) and s.map.origin == pytest.approx((-1.0, -0.5))
    assert s.map.resolution == pytest.approx(0.05)
    from wbc.runner import run

    result = run(s)  # the base drives around the wall, through the gap at the top
    assert result.report.success, result.report.failure_reason
    assert result.report.metrics["base_route_m"] > 3.0  # longer than the straight 2.5 m
    doc["task"] = [{"go_to": {"pose": [3.5, 0.0, 0.0]}}]
    with pytest.raises(ScenarioError, match=r"task\[0\]\.go_to\.pose: \(3\.5, 0\) is outside"):
        scenario.load(write(tmp_path, doc))
    (tmp_path / "bad.yaml").write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    doc["world"]["map"]["file"] = "bad.yaml"
    with pytest.raises(ScenarioError, match=r"world\.map\.file: not a valid ROS map"):
        scenario.load(write(tmp_path, doc))
