"""Sweep pieces: seeds, distributions, the runs file, the summary statistics."""

import json
import math

import numpy as np
import pytest

from wbc import scenario
from wbc.errors import InvalidInputError
from wbc.overrides import parse_assignment
from wbc.sweep import Sweep, parse_vary, read_runs, replay_command, run_seed, summarise, wilson


def test_run_seeds_are_deterministic_and_distinct():
    seeds = [run_seed(0, i) for i in range(2000)]
    assert seeds == [run_seed(0, i) for i in range(2000)]
    assert len(set(seeds)) == 2000
    assert run_seed(1, 0) != run_seed(0, 0)
    assert all(0 <= s < 2**31 for s in seeds)


def test_vary_parses_and_refuses_bad_distributions():
    path, d = parse_vary("world.objects.box_1.pose.0=uniform(-0.05, 0.05)")
    assert path == "world.objects.box_1.pose.0" and (d.kind, d.a, d.b) == ("uniform", -0.05, 0.05)
    assert parse_vary("faults.wheel_slip=normal(0.02,0.01)")[1].kind == "normal"
    for bad in ("x=uniform(1,0)", "x=normal(0,-1)", "x=gauss(0,1)", "x=uniform(a,1)",
                "x=uniform(0,inf)", "=uniform(0,1)", "x"):
        with pytest.raises(InvalidInputError, match="--vary"):
            parse_vary(bad)


def test_draws_are_added_to_the_fields_value_and_replay_exactly(short_scenario):
    base = scenario.load(short_scenario)
    sweep = Sweep(base, str(short_scenario), 200,
                  [parse_vary("world.objects.crate.pose.0=uniform(-0.05,0.05)"),
                   parse_vary("faults.wheel_slip=uniform(0,0.1)")],
                  [parse_assignment("faults.joint_noise=0.001")])
    runs = [sweep.run(i) for i in range(200)]
    x = np.array([dict(r.overrides)["world.objects.crate.pose.0"] for r in runs])
    slip = np.array([dict(r.overrides)["faults.wheel_slip"] for r in runs])
    assert np.all(np.abs(x - 2.6) <= 0.05) and np.std(x) > 0.02   # around the scenario's 2.6
    assert np.all((slip >= 0) & (slip <= 0.1))                      # absent field: from 0
    assert all(dict(r.overrides)["faults.joint_noise"] == 0.001 for r in runs)
    assert sweep.run(7) == runs[7]                                   # deterministic
    record = {"seed": runs[7].seed, "overrides": dict(runs[7].overrides)}
    cmd = replay_command(str(short_scenario), record).split()
    assert cmd[:5] == ["wbc", "run", str(short_scenario), "--seed", str(runs[7].seed)]
    sets = [parse_assignment(cmd[k + 1]) for k, a in enumerate(cmd) if a == "--set"]
    assert dict(sets) == dict(runs[7].overrides)                     # exact floats
    with pytest.raises(InvalidInputError, match="not a number"):
        Sweep(base, "s", 2, [parse_vary("robot.name=uniform(0,1)")])
    with pytest.raises(InvalidInputError, match="--n"):
        Sweep(base, "s", 0)


def test_a_torn_last_line_is_dropped_and_cut(tmp_path):
    path = tmp_path / "runs.jsonl"
    lines = [json.dumps({"index": i, "success": True}) for i in range(3)]
    path.write_text("\n".join(lines) + "\n" + '{"index": 3, "succ')
    records = read_runs(path)
    assert [r["index"] for r in records] == [0, 1, 2]
    assert path.read_text() == "\n".join(lines) + "\n"


def test_wilson_interval_and_summary():
    lo, hi = wilson(99, 100)  # textbook values of the Wilson score interval
    assert lo == pytest.approx(0.94554, abs=1e-4) and hi == pytest.approx(0.99823, abs=1e-4)
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == pytest.approx(1.0)
    records = [{"index": i, "success": i % 4 != 0, "wall_time_s": float(i),
                "failure_reason": None if i % 4 else f"gap {i / 100:.3f} m too small",
                "metrics": {"m": float(i)}} for i in range(100)]
    s = summarise(records, 120)
    assert (s["n"], s["n_planned"], s["successes"]) == (100, 120, 75)
    assert s["success_rate"] == 0.75
    assert s["failure_reasons"] == {"gap # m too small": 25}  # one cause, one entry
    assert s["metrics"]["m"]["p50"] == pytest.approx(49.5)
    assert s["metrics"]["m"]["p95"] == pytest.approx(np.percentile(np.arange(100), 95))
    assert s["failed_runs"] == list(range(0, 100, 4))
    assert math.isclose(s["metrics"]["wall_time_s"]["mean"], 49.5)
