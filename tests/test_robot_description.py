"""robot.yaml loading: unknown keys, wrong types and names that are paths are refused clearly."""

from pathlib import Path

import pytest

from wbc.errors import UnknownNameError
from wbc.robot import RobotDescriptionError, load_robot, robots_dir

FETCH = Path(robots_dir()) / "fetch"


def fetch_yaml(tmp_path, old: str, new: str) -> Path:
    text = (FETCH / "robot.yaml").read_text()
    assert old in text
    text = text.replace("urdf: fetch.urdf", f"urdf: {FETCH / 'fetch.urdf'}").replace(old, new)
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("old,new,message", [
    ("end_effector: gripper_link", "end_efector: gripper_link",
     r"end_efector: unknown key \(did you mean 'end_effector'\?\)"),
    ("  footprint_radius: 0.30", "  footprint_radis: 0.30",
     r"base\.footprint_radis: unknown key \(did you mean 'footprint_radius'\?\)"),
    ("    v_max: 1.0", "    vmax: 1.0",
     r"base\.limits\.vmax: unknown key \(did you mean 'v_max'\?\)"),
    ("  max_effort: 60.0", "  max_efort: 60.0",
     r"gripper\.max_efort: unknown key \(did you mean 'max_effort'\?\)"),
    ("  wheel_radius: 0.0613", "  wheel_radius: big",
     r"base\.wheel_radius: expected a number, got 'big'"),
    ("    elbow_flex_joint: 1.72", "    elbow_flex_joint: [1]",
     r"poses\.tuck\.elbow_flex_joint: expected a number, got \[1\]"),
    ("  torso: [torso_lift_joint]", "  torso: [torso_joint]",
     r"groups\.torso\[0\]: unknown joint 'torso_joint'"),
    ("gains:", "gains:\n  magic: {}\n", r"gains\.magic: unknown key"),
    ("name: fetch", "name: fetch\nname: again", r"duplicate key 'name'"),
])
def test_a_bad_robot_yaml_names_the_field(tmp_path, old, new, message):
    path = fetch_yaml(tmp_path, old, new)
    with pytest.raises(RobotDescriptionError, match=rf"{path}: .*{message}"):
        load_robot(path)


def test_a_robot_name_cannot_walk_out_of_the_robots_folder():
    assert load_robot("fetch").name == "fetch"
    for name in ("../robots/fetch", "fetch/../fetch", "./fetch", "/fetch", ""):
        with pytest.raises(UnknownNameError, match="valid robots: fetch, tiago"):
            load_robot(name)
    with pytest.raises(RobotDescriptionError, match="robot description not found"):
        load_robot("no/such/robot.yaml")
    with pytest.raises(Exception, match="name_or_path: expected a robot name or a path"):
        load_robot(3)
