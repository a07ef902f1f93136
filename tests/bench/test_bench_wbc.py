"""wbc bench wbc: the drive-and-reach path, the JSON of issue 11 (figures checked, not timings)."""

import json

from wbc.bench import wbc as bench


def test_kinematic_velocity_run_writes_the_issue_json(tmp_path):
    out = tmp_path / "wbc.json"
    assert bench.main(["--levels", "velocity", "--no-closed-loop", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert set(data) == {"machine", "path", "solvers"}
    s = data["solvers"]["wbc_velocity"]
    for key in ("tick_median_ms", "tick_p95_ms", "ee_rms_pos_err_m", "ee_rms_rot_err_rad",
                "max_lateral_velocity_mps"):
        assert key in s
    assert s["ee_rms_pos_err_m"] < 5e-4 and s["ee_rms_rot_err_rad"] < 1e-3
    assert s["max_lateral_velocity_mps"] == 0.0
    assert "status" in data["solvers"]["placo"]  # said, not faked


def test_bad_levels_exit_2():
    assert bench.main(["--levels", "jerk"]) == 2
