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
     "world.objects[0].size: expected 3 positive numbers <= 5, got [0.1, -0.2]"),
    ("version", 2, "version: expected 1, got 2"),
    ("robot.name", "fetchh", "robot.name: expected one of fetch, tiago"),
    ("robot.pose", "dance", "robot.pose: expected one of home, ready, tuck, got 'dance'"),
    ("world.objects.0.shape", "sphere", "world.objects[0].shape: expected one of box, cylinder"),
    ("world.objects.0.mass", -1, "world.objects[0].mass: expected a number in (0, 1000], got -1"),
    ("world.objects.0.pose", [9.0, 7.45, 1.2, 0.0],
     "world.objects[0].pose: the object's bottom is at z = 1.120 m"),
    ("robot.start", {"x": 30.0, "y": 1.0}, "robot.start: (30, 1) is outside the map"),
    ("robot.start", {"x": 6.0, "y": 4.5}, "robot.start: the robot's footprint"),
    ("task.0.pick.object", "box_9", "task[0].pick.object: expected one of the world's objects "
                                    "(box_1), got 'box_9'"),
    ("task.1.place.zone", "bin_7", "task[1].place.zone: expected one of the world's zones"),
    ("planner.heuristic", "straight", "planner.heuristic: expected one of octile"),
    ("sim.dt", 0.0, "sim.dt: expected a number in [1e-05, 0.01], got 0.0"),
    ("sim.seed", -3, "sim.seed: expected an integer in [0, 4294967295], got -3"),
    ("control.arm", "magic", "control.arm: expected one of pid, computed_torque, whole_body"),
    ("control.whole_body", {"level": "jerk"},
     "control.whole_body.level: expected one of velocity, torque, got 'jerk'"),
    ("control.whole_body", {"ee_gain": -1.0},
     "control.whole_body.ee_gain: expected a finite number >= 0"),
    ("control.whole_body", {"ee_gian": 1.0},
     "control.whole_body.ee_gian: unknown key (did you mean 'ee_gain'?)"),
    ("world.shelves.0.boards", [0.35, 2.0], "world.shelves[0].boards[1]: expected a number in"),
    ("world.zones.0.size", [0.4],
     "world.zones[0].size: expected 2 positive numbers <= 10000, got [0.4]"),
    ("world.map.size", _DELETE, "world.map.size: missing"),
    ("task", [], "task: expected at least one step"),
    ("world.obstacles.0.rectangle.height", -1.0,
     "world.obstacles[0].rectangle.height: expected a number in (0, 20], got -1.0"),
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


def test_a_gripper_path_step_is_validated_and_needs_whole_body_control(tmp_path):
    doc = base_doc()
    doc["task"] = [{"gripper_path": {"segments": [{"line": [1.0, 0.0, 0.0]},
                                                  {"arc": {"center": [0.0, 0.5], "angle": 1.0}}],
                                     "speed": 0.2}}]
    doc["control"]["arm"] = "whole_body"
    sc = scenario.load(write(tmp_path, doc))
    assert sc.task[0].args["segments"][1]["arc"]["angle"] == 1.0
    doc["control"]["arm"] = "computed_torque"
    with pytest.raises(ScenarioError, match=r"task\[0\]\.gripper_path: .*control\.arm: whole_body"):
        scenario.load(write(tmp_path, doc))
    doc["control"]["arm"] = "whole_body"
    doc["task"][0]["gripper_path"]["segments"] = [{"line": [1.0, 0.0]}]
    with pytest.raises(ScenarioError, match=r"task\[0\]\.gripper_path\.segments\[0\]\.line"):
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


# ------------------------------------------------------------------------------ bad input (#14)
BAD_VALUES = [
    # (field, value, message fragment): each was accepted or crashed before
    ("world.map", {"size": [1e6, 1e6], "resolution": 0.001}, "world.map.size: expected 2 "
                                                              "positive numbers <= 10000"),
    ("world.map", {"size": [9000.0, 9000.0], "resolution": 0.005},
     "world.map: 9000 m x 9000 m at 0.005 m is 3,240,000,000,000 cells"),
    ("world.map", {"size": [400.0, 400.0], "resolution": 0.005}, "at most 4,000,000"),
    ("sim.time_limit", 1.0e306, "sim.time_limit: expected a number in (0, 3600]"),
    ("sim", {"dt": 1e-5, "time_limit": 300.0}, "sim.time_limit: 300 s at dt = 1e-05 s is "
                                                "30,000,000 steps; at most 20,000,000"),
    ("control.gains", {"computed_torque": {"kp": "high"}},
     "control.gains.computed_torque.kp: expected a number, got 'high'"),
    ("control.gains", {"computed_torque": {"kp": 10.0, "kd": 1.0, "ki": 50.0}},
     "control.gains.computed_torque: expected ki < kd kp"),
    ("control.gains", {"pid": {"elbow_joint": {"kp": 1, "ki": 0, "kd": 1}}},
     "control.gains.pid.elbow_joint: unknown key (did you mean 'elbow_flex_joint'?)"),
    ("control.gains", {"base": {"kx": 1.0, "k_y": 2.0}},
     "control.gains.base.k_y: unknown key (did you mean 'ky'?)"),
    ("control.gains", {"wheel_velocity": {"kp": -1.0}},
     "control.gains.wheel_velocity.kp: expected a number in [0, 1e+06]"),
    ("name", "x" * 100_000, "line 7, column 7: a value of 100000 characters"),
    ("name", "x" * 1_000, "name: expected at most 64 characters, got 1000"),
    ("name", "../../x", "name: expected letters, digits"),
    ("name", 5, "name: expected a non-empty string, got 5"),
    ("description", ["a"], "description: expected a non-empty string, got [a]"),
    ("version", True, "version: expected 1, got true"),
    ("version", 1.0, "version: expected 1, got 1.0"),
    ("world.objects.0.pose", [9.0, 7.83, 0.83, 0.0],
     "world.objects[0].pose: the object is inside world.shelves[0] (shelf_a) back panel"),
    ("world.objects.0.pose", [10.5, 2.0, 0.08, 0.0],
     "world.objects[0].pose: the object is inside world.obstacles[1]"),
    ("world.zones.0.center", [11.9, 7.0, 0.45], "world.zones[0]: its area"),
    ("world.zones.0.center", [2.0, 7.0, -0.5], "world.zones[0].center: its floor z = -0.5 m"),
    ("world.zones.0.center", [4.0, 7.8, 0.45],
     "world.zones[0]: the zone overlaps world.obstacles[2]"),
    ("task", [{"go_to": {"pose": [6.0, 4.5, 0.0]}}],
     "task[0].go_to.pose: the robot's footprint (radius 0.3 m) at (6, 4.5) overlaps "
     "world.obstacles[0]"),
    ("task", [{"go_to": {"pose": [2.0, 7.0, 0.0]}}], "overlaps world.zones[0] (bin_1)"),
    ("task", [{"go_to": {"pose": [12.5, 1.0, 0.0]}}], "task[0].go_to.pose: (12.5, 1) is outside"),
    ("task", [{"reach": {"pose": [9.0, 7.6, 0.74, 0, 0, 0]}}],
     "task[0].reach.pose: (9, 7.6, 0.74) is inside world.shelves[0] (shelf_a) board at 0.75 m"),
    ("robot.start", {"x": 1.5, "y": 1.5, "yaw": 100.0}, "robot.start.yaw: expected a number in"),
    ("world.objects.0.size", [0.06, 0.06, 1e300], "expected 3 positive numbers <= 5"),
    ("planner.connectivity", True, "planner.connectivity: expected 4 or 8, got true"),
    ("sim.log_rate_hz", 1000.0, None),  # fine for one object
]


@pytest.mark.parametrize("field,value,message", BAD_VALUES,
                         ids=[f"{m[0]}-{i}" for i, m in enumerate(BAD_VALUES)])
def test_bad_values_are_refused_naming_the_field(tmp_path, field, value, message):
    doc = base_doc()
    _set(doc, field, value)
    path = write(tmp_path, doc)
    if message is None:
        scenario.load(path)
        return
    with pytest.raises(ScenarioError) as err:
        scenario.load(path)
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value), str(err.value)


def test_two_objects_in_one_place_are_refused(tmp_path):
    doc = base_doc()
    twin = dict(doc["world"]["objects"][0], name="box_2")
    twin["pose"] = [9.03, 7.45, 0.83, 0.3]
    doc["world"]["objects"].append(twin)
    with pytest.raises(ScenarioError, match=r"world\.objects\[1\]\.pose: the object overlaps "
                                            r"world\.objects\[0\] \(box_1\)"):
        scenario.load(write(tmp_path, doc))
    twin["pose"] = [9.2, 7.45, 0.83, 0.0]  # side by side on the board: fine
    scenario.load(write(tmp_path, doc))


def test_file_level_problems_say_what_and_where(tmp_path):
    text = DEMO.read_text()
    cases = [
        (b"\xff" + text.encode(), r"x\.yaml: not UTF-8 text \(byte 0xff at line 1\)"),
        (b"", r"x\.yaml: the file is empty"),
        ((text + "\ntask:\n  - go_to: {pose: [2, 2, 0]}\n").encode(),
         r"duplicate key 'task' \(first at line \d+, again at line \d+\)"),
        (text.replace("description: Fetch picks", "description: !!float Fetch picks").encode(),
         r"line \d+, column \d+: 'Fetch picks.*' is not a number"),
        (text.replace("seed: 0 ", "seed: " + "9" * 30 + " ").encode(), r"out of range"),
        (text.replace("dt: 0.001", "dt: 1e-3").encode(), None),
    ]
    for data, message in cases:
        path = tmp_path / "x.yaml"
        path.write_bytes(data)
        if message is None:
            assert scenario.load(path).sim.dt == 0.001
            continue
        with pytest.raises(ScenarioError, match=message):
            scenario.load(path)


def test_an_alias_bomb_in_the_description_is_refused_fast(tmp_path):
    lines = ['a0: &a0 "lol lol lol lol"']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 8)]
    text = "\n".join(lines) + "\n" + DEMO.read_text().replace(
        "description: Fetch picks", "description: *a7  # 9**7 copies\nx_description: Fetch")
    path = write(tmp_path, text)
    assert path.stat().st_size < 10_000  # a few KB: the demo with its comments and the bomb
    with pytest.raises(ScenarioError, match="holds more than 1,000,000 values once aliases"):
        scenario.load(path)


def test_the_run_folder_name_stays_under_runs(tmp_path):
    doc = base_doc()
    del doc["name"]
    s = scenario.load(write(tmp_path, doc, name="..my scen ario!.yaml"))
    assert s.name == "my_scen_ario_"
    doc["name"] = "ok-name_1.2"
    assert scenario.load(write(tmp_path, doc)).name == "ok-name_1.2"


def test_relative_paths_resolve_against_the_scenario_folder(tmp_path, monkeypatch):
    robots = tmp_path / "robots"
    robots.mkdir()
    fetch = ROOT / "robots" / "fetch"
    (robots / "mine.yaml").write_text((fetch / "robot.yaml").read_text().replace(
        "urdf: fetch.urdf", f"urdf: {fetch / 'fetch.urdf'}"))
    folder = tmp_path / "scen"
    folder.mkdir()
    doc = base_doc()
    doc["robot"]["name"] = "../robots/mine.yaml"
    path = write(folder, doc)
    monkeypatch.chdir(ROOT)  # neither the working directory...
    assert scenario.load(path).robot.name == str(folder / "../robots/mine.yaml")
    doc["robot"]["name"] = "mine.yaml"  # ...nor the robots folder is searched
    with pytest.raises(ScenarioError) as err:
        scenario.load(write(folder, doc))
    text = str(err.value)
    assert text.startswith(f"{folder / 'x.yaml'}: robot.name: robot description not found: "
                           f"{folder / 'mine.yaml'}"), text
    assert "resolves against the scenario's folder" in text
    (robots / "broken.yaml").write_text("name: x\nurdf: nowhere.urdf\n")
    doc["robot"]["name"] = "../robots/broken.yaml"
    with pytest.raises(ScenarioError, match=r"x\.yaml: robot\.name: .*broken\.yaml: "):
        scenario.load(write(folder, doc))


def _ros_map(tmp_path, yaml_text, pgm=None):
    if pgm is not None:
        (tmp_path / "m.pgm").write_bytes(pgm)
    (tmp_path / "m.yaml").write_text(yaml_text)
    doc = {"version": 1, "robot": {"name": "fetch", "start": {"x": 0.5, "y": 0.5}},
           "world": {"map": {"file": "m.yaml"}}, "task": [{"go_to": {"pose": [1.0, 0.5, 0]}}]}
    return scenario.load(write(tmp_path, doc))


GOOD_PGM = b"P5\n40 20\n255\n" + bytes([254] * 800)


@pytest.mark.parametrize("yaml_text,pgm,message", [
    ("image: m.pgm\nresolution: 0.05\norigin: abc\n", GOOD_PGM, r"origin: expected \[x, y, yaw\]"),
    ("image: m.pgm\nresolution: [1]\norigin: [0, 0, 0]\n", GOOD_PGM, r"resolution: expected a"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\n", GOOD_PGM, r"negate"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmodee: raw\n", GOOD_PGM,
     r"modee: unknown key \(did you mean 'mode'\?\)"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", b"P5\n4x 2\n255\n1234", r"bad PGM header"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", b"P5\n99999 99999\n255\n",
     r"99999x99999 pixels; at most"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", b"P2\n2 1\n255\n1 x\n", r"P2 pixels"),
    ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n", b"P5\n40 20\n255\n\x01", r"PGM has"),
    ("image: m.png\nresolution: 0.05\norigin: [0, 0]\n", None, r"image not found"),
    ("- not a mapping\n", None, r"expected a YAML mapping"),
])
def test_a_malformed_ros_map_is_a_scenario_error(tmp_path, yaml_text, pgm, message):
    with pytest.raises(ScenarioError, match=r"world\.map\.file: not a valid ROS map: .*" + message):
        _ros_map(tmp_path, yaml_text, pgm)


def test_a_png_that_is_no_image_and_a_go_to_into_a_mapped_wall(tmp_path):
    (tmp_path / "m.png").write_bytes(b"not a png")
    with pytest.raises(ScenarioError, match=r"not a readable image"):
        _ros_map(tmp_path, "image: m.png\nresolution: 0.05\norigin: [0, 0]\n")
    pixels = bytearray([254] * 800)
    for row in range(20):
        pixels[row * 40 + 20] = 0  # a wall at x = 1.0 .. 1.05 m
    with pytest.raises(ScenarioError, match=r"task\[0\]\.go_to\.pose: .*covers occupied"):
        _ros_map(tmp_path, "image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n",
                 b"P5\n40 20\n255\n" + bytes(pixels))


def test_wbc_validate_exits_2_on_bad_bytes_and_0_on_the_demo(tmp_path, capsys):
    from wbc.cli import main

    path = tmp_path / "x.yaml"
    path.write_bytes(b"version: 1\nname: \xff\xfe\n")
    assert main(["validate", str(path)]) == 2
    assert "not UTF-8 text (byte 0xff at line 2)" in capsys.readouterr().err
    assert main(["validate", str(DEMO)]) == 0
