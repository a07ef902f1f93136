"""The main job end to end: the warehouse pick-and-place, its failures, its outputs, the CLI."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from contact_check import check_zone_claims, pad_penetration

import wbc
from wbc import scenario
from wbc.cli import main as wbc_main
from wbc.log import RunLog
from wbc.runner import run

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "warehouse_pick.yaml"

PICK_PLACE_STATES = [
    "check_status",
    "pick/plan_base", "pick/navigate", "pick/raise_torso", "pick/pre_grasp", "pick/approach",
    "pick/grasp", "pick/lift", "pick/retreat", "pick/stow",
    "place/plan_base", "place/navigate", "place/raise_torso", "place/pre_place", "place/place",
    "place/release", "place/retreat", "place/tuck",
    "done",
]


@pytest.fixture(scope="module", autouse=True)
def zone_claims():
    """Every run in this module checks its report's in-zone claims against its log."""
    with pytest.MonkeyPatch.context() as mp:
        yield check_zone_claims(mp)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return run(scenario.load(DEMO), out), out


def variant(tmp_path, edit, name="variant.yaml", outputs=False):
    doc = yaml.safe_load(DEMO.read_text())
    edit(doc)
    doc["output"] = {"plots": outputs, "playback": outputs}
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def test_demo_picks_the_box_and_places_it_in_the_bin(demo):
    result, _ = demo
    report = result.report
    assert report.success, report.failure_reason
    assert report.failure_reason is None
    assert report.objects["box_1"]["in_zone"] == "bin_1"
    # The box rests on the bin's floor (z = 0.45) with its half height 0.08 m.
    assert report.objects["box_1"]["final_pose"][2] == pytest.approx(0.53, abs=1e-6)
    assert [row["state"] for row in report.fsm] == PICK_PLACE_STATES
    times = [(row["t_start"], row["t_end"]) for row in report.fsm]
    assert all(a <= b for a, b in times)
    assert all(times[k][1] == pytest.approx(times[k + 1][0]) for k in range(len(times) - 1))


def test_demo_pads_never_enter_the_box_in_any_logged_frame(demo):
    """coal's signed distance between the finger links' collision boxes and the box, at every
    frame of the saved log (100 Hz, the whole run)."""
    result, out = demo
    log = RunLog.load(out / "log.npz")
    assert len(log) > 5000
    worst = pad_penetration(wbc.load_robot("fetch"), log, scenario.load(DEMO).world())
    assert worst["box_1"] <= 1e-3, worst
    assert "grasp of 'box_1' missed" not in " ".join(t for _, t in result.report.events)


def test_demo_with_pid_arm_control_completes(tmp_path):
    def pid(doc):
        doc["control"]["arm"] = "pid"
    result = run(scenario.load(variant(tmp_path, pid)))
    assert result.report.success, result.report.failure_reason
    assert result.report.objects["box_1"]["in_zone"] == "bin_1"
    worst = pad_penetration(result.context.robot, result.log, scenario.load(DEMO).world())
    assert worst["box_1"] <= 1e-3, worst


def test_in_zone_claims_were_checked_against_the_logs(zone_claims, demo):
    assert len(zone_claims) >= 1 and zone_claims[0]["box_1"]["in_zone"] == "bin_1"


def test_demo_tracks_well_and_never_slips_sideways(demo):
    tracking = demo[0].report.metrics["tracking"]
    assert tracking["computed_torque_rms_rad"] < 5e-3
    assert tracking["base_rms_cross_track_m"] < 0.02
    assert tracking["base_final_pos_err_m"] < 0.01
    assert tracking["max_lateral_velocity_mps"] < 1e-9


def test_demo_straight_motions_have_smooth_joint_accelerations(demo):
    """The straight gripper motions are straight lines with a quintic time scaling followed by
    differential IK: each arm joint's reference acceleration rises and falls a few times, it
    does not swing at every via point (IK waypoints gave 14-15 sign changes per motion)."""
    result = demo[0]
    a, t = result.log.channel("a_ref"), result.log.t
    straight = ("pick/approach", "pick/lift", "pick/retreat", "place/place", "place/retreat")
    rows = [row for row in result.report.fsm if row["state"] in straight]
    assert len(rows) == len(straight)
    for row in rows:
        during = (t >= row["t_start"]) & (t <= row["t_end"])
        for j in range(a.shape[1]):
            x = a[during, j]
            big = x[np.abs(x) > 0.05 * max(np.abs(x).max(), 1e-6)]
            assert np.count_nonzero(np.diff(np.sign(big))) <= 4, (row["state"], j)


def test_demo_run_directory(demo):
    _, out = demo
    for name in ("report.json", "report.md", "report.html", "log.npz", "playback.html"):
        assert (out / name).is_file(), name
    data = json.loads((out / "report.json").read_text())
    assert set(data) >= {"scenario", "robot", "seed", "success", "failure_reason", "fsm",
                         "metrics", "objects", "wall_time_s"}
    assert data["success"] is True and data["robot"] == "fetch" and data["seed"] == 0
    assert len(data["objects"]["box_1"]["final_pose"]) == 7
    md = (out / "report.md").read_text()
    assert "succeeded" in md and "playback.html" in md and "plots/base_path.png" in md
    assert len(list((out / "plots").glob("*.png"))) >= 5


def test_same_seed_gives_identical_metrics(demo, tmp_path):
    again = run(scenario.load(variant(tmp_path, lambda d: None)))
    first = demo[0].report
    assert again.report.metrics == first.metrics
    assert again.report.fsm == first.fsm
    assert again.report.objects == first.objects


def test_too_little_effort_slips_and_fails_honestly(tmp_path):
    def weak(doc):
        doc["task"][0]["pick"]["effort"] = 3.0  # 2 * 0.6 * 3 N = 3.6 N < 1.5 * 0.5 kg * g
    result = run(scenario.load(variant(tmp_path, weak)))
    r = result.report
    assert not r.success
    assert "slipped" in r.failure_reason and "3.6 N" in r.failure_reason
    assert "effort" in r.failure_reason  # what to change
    assert r.fsm[-1]["state"] == "failed"
    assert r.objects["box_1"]["in_zone"] is None


def test_unreachable_object_fails_with_a_reason_and_exit_code_1(tmp_path, capsys):
    def deep(doc):
        shelf = doc["world"]["shelves"][0]
        shelf["size"] = [1.8, 1.2, 1.6]  # a deep shelf: the box sits 1.6 m behind its front
        shelf["center"] = [9.0, 8.1]
        doc["world"]["map"]["size"] = [12.0, 9.5]
        doc["world"]["objects"][0]["pose"] = [9.0, 8.85, 0.83, 0.0]
    path = variant(tmp_path, deep)
    code = wbc_main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 1
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert not report["success"]
    # and says why: every base pose near enough to reach the box stands inside the shelf
    assert "no base placement reaches the gripper pose at (9.00, 8.85, 0.83) m" in \
        report["failure_reason"]
    assert "180 blocked or outside the map on the inflated grid" in report["failure_reason"]
    assert report["fsm"][-1]["state"] == "failed"
    assert "FAILED" in capsys.readouterr().out


def test_invalid_scenario_exits_2_with_the_message(tmp_path, capsys):
    def typo(doc):
        doc["world"]["objects"][0]["size"] = [0.1, -0.2]
    path = variant(tmp_path, typo)
    assert wbc_main(["run", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "world.objects[0].size: expected 3 positive numbers <= 5, got [0.1, -0.2]" in err
    assert wbc_main(["validate", str(path)]) == 2


def test_validate_and_robots_commands(capsys):
    assert wbc_main(["validate", str(DEMO)]) == 0
    assert "valid" in capsys.readouterr().out
    assert wbc_main(["robots"]) == 0
    out = capsys.readouterr().out
    assert "fetch" in out and "tiago" in out


def test_dh_command_prints_json(capsys):
    assert wbc_main(["dh", "fetch", "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert table["base"] == "torso_lift_link" and table["tip"] == "gripper_link"
    assert len(table["rows"]) == 7


def test_bench_commands_dispatch(tmp_path):
    out = tmp_path / "ik.json"
    assert wbc_main(["bench", "ik", "--n", "20", "--solvers", "racing,pseudoinverse",
                     "--timeout", "0.5", "--json", str(out)]) == 0  # answers, not speed
    data = json.loads(out.read_text())
    assert data["n"] == 20 and data["solvers"]["racing"]["success_pct"] >= 95.0
    assert "machine" in data


def test_tiago_drives_a_route_with_the_same_code(tmp_path):
    doc = yaml.safe_load((ROOT / "scenarios" / "base_navigation.yaml").read_text())
    doc["robot"].update(name="tiago", pose="home")
    doc["output"] = {"plots": False, "playback": False}
    path = tmp_path / "tiago.yaml"
    path.write_text(yaml.safe_dump(doc))
    report = run(scenario.load(path)).report
    assert report.success, report.failure_reason
    assert report.robot == "tiago"
    assert report.metrics["tracking"]["base_final_pos_err_m"] < 0.01
    assert report.metrics["tracking"]["max_lateral_velocity_mps"] < 1e-9


def test_a_pick_needs_a_robot_with_a_gripper(tmp_path):
    def tiago(doc):
        doc["robot"].update(name="tiago", pose="home")
    with pytest.raises(scenario.ScenarioError, match=r"task\[0\]\.pick: robot 'tiago' has no "
                                                     r"gripper"):
        scenario.load(variant(tmp_path, tiago))


def test_an_interrupted_run_keeps_its_log_and_report(tmp_path, monkeypatch):
    from wbc.log import RunLog
    from wbc.sim.simulator import Simulator

    calls = {"n": 0}
    step = Simulator.step

    def failing_step(self, tau):
        calls["n"] += 1
        if calls["n"] == 3000:
            raise KeyboardInterrupt
        return step(self, tau)

    monkeypatch.setattr(Simulator, "step", failing_step)
    s = scenario.load(variant(tmp_path, lambda d: None))
    with pytest.raises(KeyboardInterrupt):
        run(s, tmp_path / "out")
    log = RunLog.load(tmp_path / "out" / "log.npz")
    assert 295 <= len(log) <= 305 and log.t[-1] == pytest.approx(2.99, abs=0.02)  # 100 Hz
    assert "KeyboardInterrupt" in log.meta["error"]
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["success"] is False and "KeyboardInterrupt" in report["failure_reason"]
    assert report["sim_time_s"] == pytest.approx(3.0, abs=0.01)
    assert report["fsm"][0]["state"] == "check_status"  # the timeline up to the interruption
