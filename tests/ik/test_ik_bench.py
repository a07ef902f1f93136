"""The IK benchmark runs end to end on a few targets and writes the documented JSON."""

from __future__ import annotations

import json

from wbc.bench.ik import main

KEYS = {"success_pct", "mean_ms", "median_ms", "p95_ms", "max_pos_err_m", "max_rot_err_rad"}


def test_bench_writes_table_and_json(tmp_path, capsys):
    out = tmp_path / "ik.json"
    # A generous budget: this checks the answers and the JSON, not the speed (a shared machine
    # can stretch the 5 ms default past what a solve needs).
    assert main(["--robot", "panda", "--n", "15", "--seed", "1", "--timeout", "0.5",
                 "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert "racing" in table and "pseudoinverse" in table and "sqp" in table
    data = json.loads(out.read_text())
    assert data["n"] == 15 and data["robot"] == "panda"
    assert (data["base"], data["tip"]) == ("panda_link0", "panda_link8")
    assert {"cpu_count", "python", "pinocchio"} <= set(data["machine"])
    for name in ("racing", "pseudoinverse", "sqp"):
        stats = data["solvers"][name]
        assert KEYS <= set(stats)
        assert stats["success_pct"] >= 90.0
        assert stats["max_pos_err_m"] <= 2e-5  # |e_xyz| with each component within 1e-5


def test_bench_rejects_bad_arguments(capsys):
    assert main(["--robot", "no_such_robot.urdf"]) == 2
    assert main(["--n", "0"]) == 2
    assert "error" in capsys.readouterr().err
