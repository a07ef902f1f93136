"""Benchmark: does a world full of stored objects cost more than the demo?

The demo warehouse (``scenarios/warehouse_pick.yaml``) gets a storage hall behind a wall north of
it (the map grows from 9 m to 16.5 m along y): rows of long shelves, five boards each, holding
``--boxes`` boxes that nothing touches (9,999 by default: with the demo's box, the 10,000
objects a scenario may hold). The task is the demo's. Timed, for
the demo and for the storage variant, same seed:

* validation: parsing and checking the scenario document (:func:`wbc.scenario.parse`);
* the run: :func:`wbc.runner.run` without outputs (the simulation loop, the task's planning),
  and with every output (log, report, plots, playback) into a temporary folder.

Target (issue 14): the storage run costs at most 1.5x the demo's wall time, and validates in
under 5 s. The two must also agree on the outcome (the stored boxes change nothing).

Run: ``wbc bench storage [--boxes N] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

import wbc.scenarios
from wbc.bench.common import machine_info, write_json
from wbc.report import RunReport
from wbc.scenario import Scenario

__all__ = ["main", "storage_document"]

DEMO = Path(wbc.scenarios.__file__).parent / "warehouse_pick.yaml"
HALL_Y0 = 9.5  # [m] where the storage hall begins (a wall at y = 9.15 closes it off)
ROW_PITCH = 0.9  # [m] between shelf rows
SHELF: dict[str, Any] = {"size": [0.5, 5.0, 1.8], "boards": [0.3, 0.6, 0.9, 1.2, 1.5]}
BOX: dict[str, Any] = {"shape": "box", "size": [0.06, 0.06, 0.16], "mass": 0.5, "friction": 0.6}
PITCH = 0.08  # [m] between stored boxes along a board


def storage_document(boxes: int = 9_999, demo: Path = DEMO) -> dict:
    """The demo's scenario document with a storage hall holding ``boxes`` boxes."""
    doc = yaml.safe_load(demo.read_text())
    per_board = 2 * int(SHELF["size"][1] // PITCH - 2)  # two rows deep
    per_shelf = per_board * len(SHELF["boards"])
    shelves = math.ceil(boxes / per_shelf)
    rows = math.ceil(shelves / 2)
    size_x = doc["world"]["map"]["size"][0]
    doc["world"]["map"]["size"] = [size_x, HALL_Y0 + rows * ROW_PITCH + 0.6]
    doc["world"]["obstacles"].append(
        {"rectangle": {"center": [size_x / 2, HALL_Y0 - 0.35], "size": [size_x, 0.3],
                       "height": 2.5}})
    objects = doc["world"]["objects"]
    n = 0
    for s in range(shelves):
        cx = 3.0 if s % 2 == 0 else 9.0
        cy = HALL_Y0 + 0.3 + (s // 2) * ROW_PITCH
        doc["world"]["shelves"].append({"name": f"storage_{s:03d}", "center": [cx, cy],
                                        "yaw": -math.pi / 2, **SHELF})
        along = [(k - (per_board // 2 - 1) / 2) * PITCH for k in range(per_board // 2)]
        for board in SHELF["boards"]:
            for depth in (-0.12, 0.12):  # the shelf's local x is -y in the world
                for a in along:
                    if n == boxes:
                        return doc
                    objects.append({"name": f"stored_{n:05d}", **BOX,
                                    "pose": [round(cx + a, 4), round(cy - depth, 4),
                                             round(board + 0.5 * BOX["size"][2], 4), 0.0]})
                    n += 1
    return doc


def _time_validation(doc: dict, label: str) -> tuple[Scenario, float]:
    from wbc.scenario import parse

    t0 = time.perf_counter()
    scenario = parse(doc, label, base_dir=DEMO.parent)
    return scenario, time.perf_counter() - t0


def _time_run(scenario: Scenario, outputs: bool) -> tuple[float, RunReport]:
    from wbc.runner import run

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = run(scenario, Path(tmp) / "run" if outputs else None).report
        return time.perf_counter() - t0, report


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print a table, optionally write JSON."""
    parser = argparse.ArgumentParser(prog="wbc bench storage", description=__doc__.split("\n")[0])
    parser.add_argument("--boxes", type=int, default=9_999,
                        help="stored boxes (default 9999: 10,000 objects with the demo's box)")
    parser.add_argument("--no-outputs", action="store_true",
                        help="time the runs without outputs only")
    parser.add_argument("--json", default=None, help="write the results here")
    args = parser.parse_args(argv)
    demo_doc = yaml.safe_load(DEMO.read_text())
    demo, demo_validate = _time_validation(demo_doc, str(DEMO))
    storage, storage_validate = _time_validation(storage_document(args.boxes), "storage")
    _time_run(demo, outputs=False)  # warm-up: imports, numba caches
    rows = {"validate_s": (demo_validate, storage_validate)}
    reports = {}
    for outputs in ((False,) if args.no_outputs else (False, True)):
        key = "run_with_outputs_s" if outputs else "run_s"
        t_demo, reports["demo"] = _time_run(demo, outputs)
        t_storage, reports["storage"] = _time_run(storage, outputs)
        rows[key] = (t_demo, t_storage)
    same = (reports["demo"].success == reports["storage"].success
            and reports["demo"].sim_time_s == reports["storage"].sim_time_s)
    print(f"demo: {len(demo.objects)} objects; storage: {len(storage.objects)} objects "
          f"({len(storage.shelves)} shelves); same outcome: {same}")
    print(f"{'':22s} {'demo':>9s} {'storage':>9s} {'ratio':>7s}")
    for key, (a, b) in rows.items():
        print(f"{key:22s} {a:9.2f} {b:9.2f} {b / a:7.2f}")
    if args.json:
        write_json(args.json, {"machine": machine_info(("numpy", "pinocchio", "numba", "wbc")),
                               "boxes": args.boxes, "same_outcome": same,
                               "results": {k: {"demo": a, "storage": b, "ratio": b / a}
                                           for k, (a, b) in rows.items()}})
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
