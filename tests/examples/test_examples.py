"""Every example runs as ``python examples/NAME.py`` headless (``WBC_HEADLESS=1``: it writes its
pages and figures instead of opening a browser), and says what a user should see."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted(p.stem for p in (ROOT / "examples").glob("*.py"))
TIMEOUT_S = 600  # a safety net only: the examples take seconds to about a minute here


def run_example(name: str, out: Path) -> str:
    env = {**os.environ, "WBC_HEADLESS": "1", "WBC_EXAMPLES_OUT": str(out)}
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / f"{name}.py")], env=env,
                          cwd=out, capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout


def test_there_are_at_least_four_examples():
    assert len(EXAMPLES) >= 4, EXAMPLES


def _page_ok(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert path.stat().st_size > 100_000 and "window.wbcPlayback" in text


@pytest.mark.parametrize("name", EXAMPLES)
def test_example_runs_headless(name, tmp_path):
    out = run_example(name, tmp_path)
    folder = tmp_path / name
    if name == "ik_to_target":
        assert "IK: success=True" in out
        err_mm = float(re.search(r"the gripper is ([0-9.]+) mm from the target", out).group(1))
        assert err_mm < 0.01
        _page_ok(folder / "view.html")
    elif name == "computed_torque_reach":
        rms = float(re.search(r"RMS tracking error ([0-9.e+-]+) rad", out).group(1))
        assert rms < 1e-3
        assert (folder / "tracking.png").stat().st_size > 20_000
        _page_ok(folder / "playback.html")
    elif name == "astar_on_ros_map":
        assert "every point free: True" in out
        assert (folder / "path.png").stat().st_size > 20_000
        _page_ok(folder / "view.html")
    elif name == "drive_and_reach":
        m = re.search(r"gripper position error RMS ([0-9.]+) mm, max ([0-9.]+) mm; base drove "
                      r"([0-9.]+) m and turned (-?[0-9]+) deg", out)
        rms_mm, max_mm, driven_m, turned_deg = (float(x) for x in m.groups())
        assert rms_mm < 2.0 and max_mm < 10.0  # the gripper follows its path...
        assert driven_m > 3.0 and turned_deg > 45  # ...because the base drives and turns
        assert (folder / "paths.png").stat().st_size > 20_000
        _page_ok(folder / "playback.html")
    elif name == "run_scenario":
        assert "warehouse_pick: succeeded" in out and "box_1 ended in zone bin_1" in out
        _page_ok(folder / "warehouse_pick" / "playback.html")
        assert (folder / "warehouse_pick" / "report.html").is_file()
    else:
        pytest.fail(f"no check written for example {name!r}")
