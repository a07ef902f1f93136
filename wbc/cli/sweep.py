"""``wbc sweep``: many runs of one scenario with drawn seeds, perturbations and fault levels.

See :mod:`wbc.sweep` for the seeds, the distributions and the files. Prints one line per
finished run, the summary table, and for every failed run the ``wbc run`` command that replays
it alone. Exit 0 when every run succeeded, 1 when some failed, 2 for invalid input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from wbc.cli.scenarios import load

EXIT_OK, EXIT_TASK_FAILED = 0, 1


def sweep_cli(scenario: str, n: int, vary: Sequence[str] = (), workers: int = 1,
              backend: str = "local", address: str | None = None, out: str | None = None,
              resume: bool = False, quiet: bool = False, overrides: Sequence[str] = ()) -> int:
    """``wbc sweep`` (see the module docstring); returns the exit code."""
    from wbc.overrides import parse_assignment
    from wbc.sweep import Sweep, parse_vary, read_runs, replay_command, sweep, table

    base = load(scenario)
    definition = Sweep(base, scenario, n, [parse_vary(v) for v in vary],
                       [parse_assignment(o) for o in overrides])
    out_dir = Path(out) if out else Path("runs") / f"sweep_{base.name}"

    def on_run(record: dict, done: int, total: int) -> None:
        if quiet:
            return
        outcome = "ok" if record["success"] else f"FAILED: {record['failure_reason']}"
        print(f"[{done}/{total}] run {record['index']} seed {record['seed']} "
              f"{record['wall_time_s']:.1f} s  {outcome}", flush=True)

    summary = sweep(definition, out_dir, workers=workers, backend=backend, address=address,
                    resume=resume, on_run=on_run)
    print(table(summary))
    records = {r["index"]: r for r in read_runs(out_dir / "runs.jsonl")}
    if summary["failed_runs"]:
        print("\nfailed runs (each replays alone):")
        for i in summary["failed_runs"]:
            r = records[i]
            print(f"  run {i}: {r['failure_reason']}\n    {replay_command(scenario, r)}")
    print(f"\n{out_dir / 'summary.json'}, {out_dir / 'summary.md'}, {out_dir / 'sweep.png'}, "
          f"{out_dir / 'runs.jsonl'}", file=sys.stderr)
    return EXIT_OK if summary["successes"] == summary["n"] else EXIT_TASK_FAILED


def _sweep(args: argparse.Namespace) -> int:
    return sweep_cli(args.scenario, args.n, args.vary, args.workers, args.backend,
                     args.address, args.out, args.resume, args.quiet, args.set)


def add_parsers(sub) -> None:
    """Add the ``sweep`` subcommand to the CLI's subparsers ``sub``."""
    p = sub.add_parser("sweep", help="many runs of a scenario: success rate, failure reasons, "
                                     "metric spreads",
                       description="Run a scenario N times, each with its own seed (and "
                                   "perturbations drawn per run); write runs.jsonl (appended "
                                   "as each run ends), summary.json, summary.md and sweep.png.")
    p.add_argument("scenario", help="scenario YAML file or shipped scenario name")
    p.add_argument("--n", type=int, required=True, help="number of runs")
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a field in every run, e.g. faults.wheel_slip=0.05 "
                        "(repeatable; as `wbc run --set`)")
    p.add_argument("--vary", action="append", default=[], metavar="PATH=DIST",
                   help="add a draw to a numeric field per run: uniform(a,b) or "
                        "normal(mean,std), e.g. world.objects.box_1.pose.0=uniform(-0.05,0.05) "
                        "or faults.wheel_slip=uniform(0,0.1) (repeatable)")
    p.add_argument("--workers", type=int, default=1, help="parallel runs (default 1)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: a process pool; ray: a Ray cluster (pip install 'wbc[ray]')")
    p.add_argument("--address", default=None,
                   help="with --backend ray: the cluster's address (default: start a local "
                        "instance on 127.0.0.1)")
    p.add_argument("--out", default=None, help="sweep folder (default runs/sweep_<name>)")
    p.add_argument("--resume", action="store_true",
                   help="continue the sweep in --out: run only the runs not in runs.jsonl")
    p.add_argument("--quiet", action="store_true", help="no line per run")
    p.set_defaults(func=_sweep)
