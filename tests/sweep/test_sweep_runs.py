"""Sweeps end to end on a short scenario: pool and Ray backends, replay, resume after a kill."""

import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from wbc import scenario
from wbc.cli import main as wbc_main
from wbc.overrides import parse_assignment, with_overrides
from wbc.runner import run
from wbc.sweep import Sweep, parse_vary, read_runs, sweep

VARY = ["world.objects.crate.pose.0=uniform(-0.05,0.05)", "faults.wheel_slip=uniform(0,0.1)"]
FIXED = ["faults.joint_noise=0.001", "faults.odometry_noise=0.002"]


def definition(path, n):
    return Sweep(scenario.load(path), str(path), n, [parse_vary(v) for v in VARY],
                 [parse_assignment(s) for s in FIXED])


def test_a_pool_sweep_writes_every_run_and_each_replays_alone(short_scenario, tmp_path):
    out = tmp_path / "sweep"
    summary = sweep(definition(short_scenario, 3), out, workers=2)
    records = read_runs(out / "runs.jsonl")
    assert sorted(r["index"] for r in records) == [0, 1, 2]
    assert summary["n"] == 3 and summary["successes"] == 3 and summary["success_rate"] == 1.0
    assert {"sim_time_s", "base_final_pos_err_m"} <= set(summary["metrics"])
    assert json.loads((out / "summary.json").read_text())["n"] == 3
    assert (out / "sweep.png").stat().st_size > 1000 and "| metric |" in (
        out / "summary.md").read_text()
    r = next(r for r in records if r["index"] == 1)
    assert set(r) == {"index", "seed", "success", "failure_reason", "wall_time_s", "metrics",
                      "overrides"}
    alone = run(with_overrides(scenario.load(short_scenario), list(r["overrides"].items())),
                seed=r["seed"]).report
    assert alone.success == r["success"]
    assert alone.sim_time_s == pytest.approx(r["metrics"]["sim_time_s"], abs=1e-9)
    assert alone.metrics["tracking"]["base_final_pos_err_m"] == pytest.approx(
        r["metrics"]["base_final_pos_err_m"], abs=1e-6)
    with pytest.raises(ValueError, match="not empty; pass --resume"):
        sweep(definition(short_scenario, 3), out)
    with pytest.raises(ValueError, match="describes another sweep"):
        sweep(definition(short_scenario, 4), out, resume=True)


def test_the_local_warm_up_loads_the_kernels_the_workers_inherit(short_scenario, tmp_path):
    # A fresh process: nothing compiled or loaded; after warm_up the simulator's and the
    # controllers' kernels are (a forked worker inherits them), and nothing was recorded.
    code = f"""
from wbc.sweep import RunSpec, warm_up
from wbc.sim import simulator
from wbc.control import computed_torque, wheel_velocity
kernels = [simulator._step_kernel, computed_torque._computed_torque,
           wheel_velocity._pi_kernel]
assert not any(k.signatures for k in kernels)
assert warm_up(RunSpec({str(short_scenario)!r}, 0, 7, ())) > 0
assert all(k.signatures for k in kernels), [k.__name__ for k in kernels if not k.signatures]
"""
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path, timeout=300)
    summary = sweep(definition(short_scenario, 2), tmp_path / "s", workers=1)
    assert summary["invocation"]["warm_up_s"] > 0
    assert sorted(r["index"] for r in read_runs(tmp_path / "s" / "runs.jsonl")) == [0, 1]


def test_failed_runs_are_printed_with_their_replay_command(short_scenario, tmp_path, capsys):
    code = wbc_main(["sweep", str(short_scenario), "--n", "2", "--out", str(tmp_path / "s"),
                     "--set", "sim.time_limit=0.3", "--quiet"])
    out = capsys.readouterr().out
    assert code == 1
    assert "time limit of # s reached in state" in out  # grouped reason in the table
    seed = read_runs(tmp_path / "s" / "runs.jsonl")[0]["seed"]
    assert f"wbc run {short_scenario} --seed " in out and f"--seed {seed}" in out
    assert "--set sim.time_limit=0.3" in out


def test_resume_after_a_kill_loses_no_finished_run(short_scenario, tmp_path):
    out = tmp_path / "killed"
    n = 5
    cmd = [sys.executable, "-m", "wbc", "sweep", str(short_scenario), "--n", str(n),
           "--workers", "1", "--out", str(out), "--quiet"]
    for v in VARY:
        cmd += ["--vary", v]
    for s in FIXED:
        cmd += ["--set", s]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    runs = out / "runs.jsonl"
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if runs.is_file() and runs.read_text().count("\n") >= 2:
                break
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    before = runs.read_bytes()
    finished = [json.loads(line) for line in before.splitlines(keepends=True)
                if line.endswith(b"\n")]
    assert 2 <= len(finished) < n, "the kill came too late to test a resume"
    summary = sweep(definition(short_scenario, n), out, resume=True)
    after = runs.read_bytes()
    assert after.startswith(before)  # every finished run kept, byte for byte
    indices = [r["index"] for r in read_runs(runs)]
    assert sorted(indices) == list(range(n))  # each run once
    assert summary["invocation"]["runs"] == n - len(finished)  # only the missing ones ran
    assert summary["n"] == n


def listening_not_on_loopback() -> list[str]:
    out = subprocess.run(["ss", "-Hltnp"], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if ("ray" in line or "gcs_server" in line)
            and "127.0.0.1" not in line.split()[3]]


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed")
def test_the_ray_backend_runs_the_same_runs_on_a_local_instance(short_scenario, tmp_path):
    seen = []

    def on_run(record, done, total):
        if shutil.which("ss"):
            seen.extend(listening_not_on_loopback())

    summary = sweep(definition(short_scenario, 2), tmp_path / "ray", workers=2, backend="ray",
                    on_run=on_run)
    assert seen == []  # every Ray server of the local instance on 127.0.0.1
    local = sweep(definition(short_scenario, 2), tmp_path / "local", workers=1)
    by_ray = {r["index"]: r for r in read_runs(tmp_path / "ray" / "runs.jsonl")}
    by_pool = {r["index"]: r for r in read_runs(tmp_path / "local" / "runs.jsonl")}
    assert summary["n"] == 2 and summary["invocation"]["backend"] == "ray"
    for i in (0, 1):
        assert by_ray[i]["seed"] == by_pool[i]["seed"]
        assert by_ray[i]["overrides"] == by_pool[i]["overrides"]
        assert by_ray[i]["metrics"] == by_pool[i]["metrics"]  # deterministic: same numbers
    assert local["successes"] == summary["successes"]
