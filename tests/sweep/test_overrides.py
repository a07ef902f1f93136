"""PATH=VALUE overrides: by key, index and element name; re-validated like a file."""

from pathlib import Path

import pytest

from wbc import scenario
from wbc.errors import InvalidInputError
from wbc.overrides import apply, format_value, parse_assignment, with_overrides
from wbc.scenario import ScenarioError

DEMO = Path(__file__).resolve().parents[2] / "scenarios" / "warehouse_pick.yaml"


@pytest.fixture(scope="module")
def demo():
    return scenario.load(DEMO)


def test_paths_by_name_index_and_new_mappings(demo):
    doc = apply(demo.raw, [("world.objects.box_1.pose.0", 9.02), ("task.0.pick.effort", 40.0),
                           ("faults.wheel_slip", 0.05)])
    assert doc["world"]["objects"][0]["pose"][0] == 9.02
    assert doc["task"][0]["pick"]["effort"] == 40.0
    assert doc["faults"] == {"wheel_slip": 0.05}
    assert demo.raw["world"]["objects"][0]["pose"][0] == 9.0  # the original is untouched
    s = with_overrides(demo, [("world.objects.0.pose.1", 7.47), ("faults.wheel_slip", 0.05)])
    assert s.objects[0].T_world_object.translation[1] == pytest.approx(7.47)
    assert s.faults.wheel_slip == 0.05


def test_bad_paths_and_values_are_named(demo):
    with pytest.raises(InvalidInputError, match="no list element named 'box_9'"):
        apply(demo.raw, [("world.objects.box_9.pose.0", 1.0)])
    with pytest.raises(InvalidInputError, match="index 5 is beyond the list of 4"):
        apply(demo.raw, [("world.objects.box_1.pose.5", 1.0)])
    with pytest.raises(InvalidInputError, match="sim.dt is a value"):
        apply(demo.raw, [("sim.dt.x", 1.0)])
    with pytest.raises(InvalidInputError, match="expected PATH=VALUE"):
        parse_assignment("sim.dt")
    with pytest.raises(InvalidInputError, match="expected PATH=VALUE"):
        parse_assignment("sim..dt=1")
    # The result is validated like a file: the field and the expectation are named.
    with pytest.raises(ScenarioError, match=r"sim.time_limit: expected a number in \(0, "):
        with_overrides(demo, [parse_assignment("sim.time_limit=-1")])


def test_values_round_trip_through_their_text():
    for value in (0.1 + 0.2, 9.000000000000002, -3, True, [0.01, 0.02], "fetch",
                  {"joint": "shoulder_lift_joint", "effort_scale": 0.5}):
        assert parse_assignment(f"a.b={format_value(value)}")[1] == value
