"""The ``wbc`` command as a user meets it: ``python -m wbc``, --version, help on every argument,
shipped scenarios by name, the run directory's safety check, the progress bar and summary,
``wbc plan`` on a pick-and-place, ``--viz`` serving until Ctrl-C."""

from __future__ import annotations

import argparse
import io
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import wbc
from wbc import scenario as scenario_mod
from wbc.cli import build_parser
from wbc.cli import main as wbc_main
from wbc.cli.plan import plan_legs
from wbc.cli.run import ProgressBar, prepare_run_dir, summary
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.report import RunReport
from wbc.scenarios import available, resolve, scenarios_dir

ROOT = Path(__file__).resolve().parents[2]


def test_python_dash_m_wbc_prints_the_version():
    out = subprocess.run([sys.executable, "-m", "wbc", "--version"], capture_output=True,
                         text=True, timeout=60, check=True).stdout
    assert out.strip() == f"wbc {wbc.__version__}"


def _subparsers(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            yield from action.choices.items()


def test_every_argument_of_every_command_has_help():
    commands = dict(_subparsers(build_parser()))
    assert {"run", "validate", "scenarios", "view", "plan", "dh", "robots", "bench"} <= set(
        commands)
    missing = [f"{name} {a.dest}" for name, p in commands.items() for a in p._actions
               if not isinstance(a, argparse._HelpAction) and not (a.help or "").strip()]
    assert missing == []
    assert all(p.description for p in commands.values())


def test_shipped_scenarios_are_listed_and_resolve_by_name(capsys):
    names = available()
    assert {"warehouse_pick", "arm_reach", "base_navigation", "astar_heuristics"} <= set(names)
    assert scenarios_dir().resolve() == (ROOT / "scenarios").resolve()
    assert resolve("warehouse_pick") == scenarios_dir() / "warehouse_pick.yaml"
    assert resolve("warehouse_pick.yaml") == scenarios_dir() / "warehouse_pick.yaml"
    with pytest.raises(UnknownNameError, match="warehouse_pick"):
        resolve("warehouse_pik")
    assert wbc_main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in names)
    assert wbc_main(["validate", "warehouse_pick"]) == 0


def test_an_unknown_scenario_name_exits_2_listing_the_shipped_ones(capsys):
    assert wbc_main(["run", "no_such_scenario", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "unknown scenario 'no_such_scenario'" in err and "warehouse_pick" in err


def test_a_non_empty_run_directory_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "run"
    prepare_run_dir(out, force=False)  # absent: fine
    out.mkdir()
    prepare_run_dir(out, force=False)  # empty: fine
    (out / "stale.png").write_text("old")
    (out / "plots").mkdir()
    (out / "plots" / "old.png").write_text("old")
    with pytest.raises(InvalidInputError, match="--force"):
        prepare_run_dir(out, force=False)
    assert wbc_main(["run", "arm_reach", "--out", str(out), "--quiet"]) == 2
    assert "not empty" in capsys.readouterr().err and (out / "stale.png").exists()
    prepare_run_dir(out, force=True)
    assert out.is_dir() and list(out.iterdir()) == []
    (tmp_path / ".git").mkdir()
    (tmp_path / "x").write_text("keep")
    with pytest.raises(InvalidInputError, match="refusing"):
        prepare_run_dir(tmp_path, force=True)
    assert (tmp_path / "x").exists()


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_progress_bar_shows_elapsed_and_eta_and_ends_at_100_percent():
    clock, stream = _Clock(), io.StringIO()
    bar = ProgressBar(width=20, stream=stream, clock=clock)
    clock.now += 10.0
    bar(5.0, 0.25, "pick/navigate")  # 10 s for a quarter: 30 s to go
    clock.now += 50.0
    bar(40.0, 0.9, "place/tuck")
    bar.finish(57.3, "done")
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("[#####...............]  25 %")
    assert "elapsed 0:10" in lines[0] and "eta 0:30" in lines[0] and "pick/navigate" in lines[0]
    assert lines[-1].startswith("[" + "#" * 20 + "] 100 %")
    assert "t =   57.3 s" in lines[-1] and "elapsed 1:00" in lines[-1] and "eta 0:00" in lines[-1]


def test_summary_names_report_html_and_objects_outside_zones(tmp_path):
    r = RunReport(scenario="s.yaml", robot="fetch", seed=0, success=False,
                  failure_reason="time limit", fsm=[], metrics={}, wall_time_s=1.0,
                  objects={"box_1": {"in_zone": None}, "can_1": {"in_zone": "bin_1"}},
                  events=[], sim_time_s=3.0)
    r.playback = "playback.html"
    text = summary(r, tmp_path)
    assert f"report:   {tmp_path / 'report.html'}" in text
    assert "box_1: in no drop zone" in text and "can_1: in zone bin_1" in text
    assert "None" not in text and "report.md" in text


def test_plan_covers_each_base_leg_of_a_pick_and_place(tmp_path, capsys):
    s = scenario_mod.load(resolve("warehouse_pick"))
    legs, grid, inflated = plan_legs(s)
    assert [leg.name for leg in legs] == ["pick/plan_base", "place/plan_base"]
    np.testing.assert_allclose(legs[0].start, s.robot.start)
    np.testing.assert_allclose(legs[1].start, legs[0].goal)  # each leg starts at the last goal
    world = s.world()
    shelf, box = world.shelves["shelf_a"], world.objects["box_1"]
    # the pick leg ends at the task's base placement (wbc.planning.placement): in front of the
    # shelf's open side, among the candidate distances from the box; the place leg likewise
    # beside the bin
    goal = legs[0].goal
    n = np.array([np.cos(shelf.yaw), np.sin(shelf.yaw)])
    d = goal[:2] - box.T_world_object.translation[:2]
    assert 0.45 - 1e-9 <= np.linalg.norm(d) <= 1.0 + 1e-9 and np.dot(d, n) > 0.4
    zone = world.zones["bin_1"]
    assert 0.45 - 1e-9 <= np.linalg.norm(legs[1].goal[:2] - np.asarray(zone.center[:2])) \
        <= 1.0 + 1e-9
    for leg in legs:  # every driven point is free in the inflated grid
        xy = leg.trajectory.path_xy
        assert all(inflated.is_free_world(p) for p in xy[:: max(1, len(xy) // 200)])
        assert leg.result.cost_m > 1.0 and leg.trajectory.duration > 1.0
    out = tmp_path / "plan"
    assert wbc_main(["plan", "warehouse_pick", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "pick/plan_base" in text and "place/plan_base" in text
    assert (out / "base_legs.png").stat().st_size > 10_000
    rows = json.loads((out / "base_legs.json").read_text())
    assert [r["leg"] for r in rows] == ["pick/plan_base", "place/plan_base"]
    assert rows[0]["cost_m"] == pytest.approx(legs[0].result.cost_m)


def test_plan_of_a_task_without_base_legs_exits_2(capsys):
    assert wbc_main(["plan", "arm_reach", "--out", "/nonexistent/never"]) == 2
    assert "nothing to plan" in capsys.readouterr().err


def test_viz_waits_for_a_browser_then_serves_until_ctrl_c(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "wbc", "run", "arm_reach", "--out", str(tmp_path / "run"),
         "--viz", "--viz-wait", "1", "--realtime-factor", "1000", "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        # A shell that started us in the background ignores SIGINT, and its children inherit
        # that: give the CLI the default disposition a terminal's Ctrl-C meets.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines = []
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if "Ctrl-C to stop" in line:
                break
        text = "".join(lines)
        assert "live view: http://127.0.0.1:" in text
        assert "waiting up to 1 s for a browser" in text and "no browser yet" in text
        assert "Ctrl-C to stop" in text, text + (proc.stderr.read() if proc.poll() is not None
                                                 else "")
        time.sleep(1.0)
        assert proc.poll() is None, "the server stopped before Ctrl-C"
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
