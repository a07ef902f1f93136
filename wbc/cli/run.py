"""``wbc run``: simulate a scenario into a run directory, with a progress bar and a summary.

The run itself is :func:`wbc.runner.run` (a pure function of scenario and seed); this module is
what a person sees around it: the run directory's safety check (a non-empty folder is refused
unless ``--force``, which clears it first), the progress bar on stderr, the optional live view
(``--viz``: waits a bounded time for a browser, shows the clock and the task's state, keeps
serving after the run until Ctrl-C) and the summary naming the report and playback files.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from wbc.cli.scenarios import load
from wbc.errors import InvalidInputError
from wbc.report import RunReport

EXIT_OK, EXIT_TASK_FAILED = 0, 1
VIZ_WAIT_S = 30.0  # [s] default wait for a browser to open the live view


def prepare_run_dir(run_dir: Path, force: bool) -> None:
    """Make sure the run directory is empty: refuse a non-empty one unless ``force``.

    With ``force`` the folder's contents are deleted, but never for the current directory,
    the home directory, a filesystem root or a folder holding a ``.git``.

    Raises:
        InvalidInputError: Not a directory, not empty without ``force``, or unsafe to clear.
    """
    if not run_dir.exists():
        return
    if not run_dir.is_dir():
        raise InvalidInputError(f"--out {run_dir}: exists and is not a directory")
    if not any(run_dir.iterdir()):
        return
    if not force:
        raise InvalidInputError(f"--out {run_dir}: the folder is not empty (an earlier run?); "
                                f"pass --force to clear it, or choose another --out")
    resolved = run_dir.resolve()
    unsafe = {Path.cwd().resolve(), Path.home().resolve(), Path(resolved.anchor)}
    if resolved in unsafe or (resolved / ".git").exists():
        raise InvalidInputError(f"--out {run_dir}: refusing to clear this folder with --force "
                                f"(the current, home or root directory, or a git checkout)")
    for child in resolved.iterdir():
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def _format_duration(seconds: float) -> str:
    seconds = max(0.0, float(seconds))
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}:{s:02d}"


class ProgressBar:
    """One line on stderr: the task's progress through its states, simulated time, wall time
    elapsed, the estimated time left and the current state.

    The fraction is the share of the task's states begun; the ETA extrapolates the wall time
    per fraction so far, elapsed (1 - f) / f. :meth:`finish` draws the bar at 100 %. On a
    terminal the line updates in place; elsewhere one line is printed per state.

    Args:
        width: Characters of the bar.
        stream: Where to write (default stderr).
        clock: Wall clock [s] (injectable for tests).
    """

    def __init__(self, width: int = 30, stream=None, clock=time.monotonic):
        self.width = width
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.clock = clock
        self.start = clock()
        self.last = ""
        self._state: str | None = None
        self.fraction = 0.0

    def line(self, t: float, fraction: float, state: str | None) -> str:
        """The text of the bar for simulated time t [s], fraction in [0, 1] and a state."""
        f = min(1.0, max(0.0, fraction))
        n = int(round(f * self.width))
        elapsed = self.clock() - self.start
        eta = f"{_format_duration(elapsed * (1.0 - f) / f)}" if f > 0 else "?"
        return (f"[{'#' * n}{'.' * (self.width - n)}] {100 * f:3.0f} %  t = {t:6.1f} s  "
                f"elapsed {_format_duration(elapsed)}  eta {eta}  {state or ''}").rstrip()

    def __call__(self, t: float, fraction: float, state: str | None) -> None:
        """Redraw (terminal) or print on a state change (elsewhere) the bar of :meth:`line`."""
        self.fraction = fraction
        text = self.line(t, fraction, state)
        if self.tty:
            self.stream.write("\r" + text.ljust(len(self.last)))
        elif state != self._state:
            self.stream.write(text + "\n")
        self._state = state
        self.last = text
        self.stream.flush()

    def finish(self, t: float, state: str) -> None:
        """Draw the bar at 100 % (the run is over, whatever its outcome) and end the line."""
        text = self.line(t, 1.0, state)
        self.stream.write(("\r" + text.ljust(len(self.last)) if self.tty else text) + "\n")
        self.stream.flush()
        self.last = ""


def summary(r: RunReport, run_dir: Path) -> str:
    """The lines printed after a run: outcome, times, tracking metrics, where each object ended
    and the files to open."""
    lines = [("SUCCESS" if r.success else f"FAILED: {r.failure_reason}"),
             f"  task time {r.sim_time_s:.2f} s simulated, {r.wall_time_s:.1f} s wall"]
    for key, value in r.metrics.get("tracking", {}).items():
        lines.append(f"  {key} = {value:.3g}")
    labels = {"world": "robot vs world", "grip": "gripper vs objects",
              "held": "held object vs world", "self": "robot vs itself"}
    for kind, c in r.metrics.get("min_clearance_m", {}).items():
        lines.append(f"  min clearance, {labels.get(kind, kind)}: {1000 * c['distance_m']:.1f} mm "
                     f"({c['pair'][0]} - {c['pair'][1]}, t = {c['t']:.2f} s)")
    for name, obj in r.objects.items():
        zone = obj.get("in_zone")
        lines.append(f"  {name}: " + (f"in zone {zone}" if zone else "in no drop zone"))
    lines.append(f"  report:   {run_dir / 'report.html'}  (text: report.md)")
    if r.playback:
        lines.append(f"  playback: {run_dir / r.playback}")
    return "\n".join(lines)


def _live_viewer(scenario, realtime_factor: float, wait_s: float):
    from wbc.robot import load_robot
    from wbc.viz.live import LiveViewer

    viewer = LiveViewer(load_robot(scenario.robot.name), scenario.world(),
                        realtime_factor=realtime_factor)
    print(f"live view: {viewer.url}", flush=True)
    if wait_s > 0:
        print(f"  waiting up to {wait_s:g} s for a browser to open it ...", flush=True)
        if not viewer.wait_for_browser(wait_s):
            print("  no browser yet; running anyway (open the page to follow along)",
                  flush=True)
    return viewer


def serve_until_interrupted(viewer, poll_s: float = 0.5) -> None:
    """Keep the live view's server up until Ctrl-C (or until the server exits)."""
    print(f"live view still at {viewer.url}  (Ctrl-C to stop)", flush=True)
    try:
        while viewer.server.running:
            time.sleep(poll_s)
    except KeyboardInterrupt:
        pass


def run_cli(path: str, out: str | None = None, seed: int | None = None, viz: bool = False,
            realtime_factor: float = 1.0, progress: bool = True, force: bool = False,
            viz_wait: float = VIZ_WAIT_S, overrides: Sequence[str] = ()) -> int:
    """``wbc run``: exit 0 on success, 1 when the task failed (bad input raises
    :class:`InvalidInputError`, exit 2). ``overrides`` are ``PATH=VALUE`` texts
    (:mod:`wbc.overrides`)."""
    from wbc.overrides import parse_assignment, with_overrides
    from wbc.runner import run

    scenario = with_overrides(load(path), [parse_assignment(o) for o in overrides])
    run_dir = Path(out) if out else Path("runs") / scenario.name
    prepare_run_dir(run_dir, force)
    viewer = _live_viewer(scenario, realtime_factor, viz_wait) if viz else None
    bar = ProgressBar() if progress else None

    def on_progress(t: float, fraction: float, state: str | None) -> None:
        if bar is not None:
            bar(t, fraction, state)
        if viewer is not None:
            viewer.show_status(t, state)

    try:
        result = run(scenario, run_dir, seed=seed, viewer=viewer,
                     progress=on_progress if (bar or viewer) else None)
        r = result.report
        if bar is not None:
            bar.finish(r.sim_time_s, "done" if r.success else "failed")
        if viewer is not None:
            viewer.show_status(r.sim_time_s, "done" if r.success else "failed")
        print(summary(r, run_dir))
        if viewer is not None:
            serve_until_interrupted(viewer)
    finally:
        if viewer is not None:
            viewer.close()
    return EXIT_OK if r.success else EXIT_TASK_FAILED


def _run(args: argparse.Namespace) -> int:
    return run_cli(args.scenario, out=args.out, seed=args.seed, viz=args.viz,
                   realtime_factor=args.realtime_factor, progress=not args.quiet,
                   force=args.force, viz_wait=args.viz_wait, overrides=args.set)


def add_parsers(sub) -> None:
    """Add the ``run`` subcommand to the CLI's subparsers ``sub``."""
    p = sub.add_parser("run", help="simulate a scenario and write a run directory",
                       description="Simulate a scenario; write report.html, report.md, "
                                   "report.json, plots/, log.npz and playback.html.")
    p.add_argument("scenario", help="scenario YAML file or shipped scenario name, e.g. "
                                    "warehouse_pick (see `wbc scenarios`)")
    p.add_argument("--out", default=None,
                   help="run directory (default runs/<scenario name>); must be empty or absent")
    p.add_argument("--force", action="store_true",
                   help="clear a non-empty run directory first instead of refusing it")
    p.add_argument("--seed", type=int, default=None, help="override the scenario's sim.seed")
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scenario field before validation, e.g. "
                        "world.objects.box_1.pose.0=9.02 or faults.wheel_slip=0.05 (repeatable)")
    p.add_argument("--viz", action="store_true",
                   help="live view in the browser (a Meshcat server on 127.0.0.1); keeps "
                        "serving after the run until Ctrl-C")
    p.add_argument("--viz-wait", type=float, default=VIZ_WAIT_S, metavar="SECONDS",
                   help=f"with --viz: wait at most this long for a browser before starting "
                        f"(default {VIZ_WAIT_S:g}; 0: do not wait)")
    p.add_argument("--realtime-factor", type=float, default=1.0,
                   help="with --viz: simulated seconds per wall-clock second (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)
