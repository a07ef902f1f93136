"""Run a shipped scenario from Python: the warehouse pick-and-place, its report and playback.

The same run as ``wbc run warehouse_pick``: Fetch plans around the rack with A*, drives to the
shelf, picks the box, drives to the bin and drops it in, simulated at 1 kHz. ``run`` is a pure
function of (scenario, seed): the result holds the report (success, the state machine's
timeline, metrics, where each object ended) and the log of every channel at 100 Hz. Pass
another name (``python examples/run_scenario.py base_navigation``) to run another scenario.

    python examples/run_scenario.py             # opens the report
    WBC_HEADLESS=1 python examples/run_scenario.py   # only writes the run directory
"""

from __future__ import annotations

import os
import shutil
import sys
import webbrowser
from pathlib import Path

from wbc import scenario
from wbc.runner import run
from wbc.scenarios import available, resolve
from wbc.viz.display import headless

OUT = Path(os.environ.get("WBC_EXAMPLES_OUT", "runs/examples")) / "run_scenario"


def main(name: str = "warehouse_pick") -> dict:
    print(f"shipped scenarios: {', '.join(available())}")
    s = scenario.load(resolve(name))
    run_dir = OUT / s.name
    shutil.rmtree(run_dir, ignore_errors=True)  # this example's own folder: start afresh
    result = run(s, run_dir, seed=0)
    report = result.report
    print(f"{s.name}: {'succeeded' if report.success else 'FAILED: ' + report.failure_reason}"
          f" in {report.sim_time_s:.1f} s simulated ({report.wall_time_s:.1f} s wall)")
    for row in report.fsm:
        print(f"  {row['t_start']:7.2f} s  {row['state']:18s} {row['outcome'] or ''}")
    for obj, where in report.objects.items():
        print(f"  {obj} ended in zone {where['in_zone']}")
    page = run_dir / "report.html"
    if not headless():
        webbrowser.open(page.resolve().as_uri())
    print(f"report: {page}\nplayback: {run_dir / 'playback.html'}")
    return {"success": report.success, "report": page, "result": result}


if __name__ == "__main__":
    main(*sys.argv[1:2])
