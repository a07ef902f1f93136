"""Monte-Carlo sweeps: N runs of one scenario, each with its own seed and drawn perturbations.

    wbc sweep SCENARIO --n N [--set PATH=VALUE ...] [--vary PATH=DIST ...] [--workers K]
              [--backend local|ray] [--address ADDR] [--out DIR] [--resume]

Run i (0 <= i < N) gets the seed :func:`run_seed` (scenario seed, i): its IK restarts and its
faults (:mod:`wbc.sim.faults`) derive from it. Each ``--vary PATH=DIST`` draws, for run i, a value
from DIST (``uniform(a,b)`` or ``normal(mean,std)``) with a generator of (scenario seed, i) and
ADDS it to the field's value in the scenario (0 where the field is absent, e.g. a fault level),
so ``world.objects.box_1.pose.0=uniform(-0.05,0.05)`` moves box_1 by up to 5 cm along x. The
absolute values, after the ``--set`` ones (the same in every run, e.g. fault levels), are the
run's ``overrides``: ``wbc run SCENARIO --seed S --set PATH=VALUE ...``
(:func:`replay_command`) replays run i alone, exactly.

Outputs in DIR:

* ``sweep.json``: what the sweep is (scenario, n, seed, vary), checked again by ``--resume``;
* ``runs.jsonl``: one JSON line per finished run, appended (and flushed to disk) as each ends,
  in completion order: ``index, seed, success, failure_reason, wall_time_s, metrics,
  overrides``. An interrupted sweep loses no finished run; ``--resume`` runs only the missing
  indices (a torn last line from a kill is dropped and that run redone);
* ``summary.json``: ``n, successes, success_rate, ci95`` (Wilson score interval, 95 %),
  ``failure_reasons`` (count per reason, numbers masked so one cause is one entry), per-metric
  ``mean, p5, p50, p95``, and the throughput of this invocation; ``summary.md`` (the table) and
  ``sweep.png`` (the plot).

Backends: ``local`` is a process pool of K workers on this machine, forked from this process
after one short unrecorded warm-up run (:func:`warm_up`: the runner's imports and every numba
kernel loaded once, not once per worker; the invocation's ``wall_time_s`` starts after it and
``warm_up_s`` reports it); ``ray`` (the optional
``ray`` extra) submits the same runs to a Ray cluster at ``--address``, or starts a local Ray
instance bound to 127.0.0.1 with K CPUs when no address is given.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbc.errors import InvalidInputError
from wbc.overrides import apply, format_value, split_assignment, with_overrides
from wbc.scenario import Scenario

__all__ = ["Distribution", "RunSpec", "Sweep", "execute", "parse_vary", "read_runs",
           "replay_command", "run_seed", "summarise", "sweep", "table", "warm_up", "wilson",
           "write_summary"]

VARY_STREAM = 0x5EE9  # third word of a run's perturbation seed sequence
MAX_RUNS = 1_000_000
_RAY_CLUSTER_SWITCH = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
_DIST = re.compile(r"^\s*(uniform|normal)\s*\(\s*([^,()]+)\s*,\s*([^,()]+)\s*\)\s*$")


def run_seed(scenario_seed: int, index: int) -> int:
    """The seed of run ``index`` of a sweep of a scenario seeded ``scenario_seed``: a 31-bit
    word of ``SeedSequence([scenario_seed, index])`` (independent streams for every pair)."""
    return int(np.random.SeedSequence([int(scenario_seed), int(index)]).generate_state(1)[0]
               >> 1)


@dataclass(frozen=True)
class Distribution:
    """``uniform(a, b)``: U(a, b); ``normal(a, b)``: N(a, b^2) (b the standard deviation)."""

    kind: str
    a: float
    b: float

    def sample(self, rng: np.random.Generator) -> float:
        """One draw from ``rng``."""
        if self.kind == "uniform":
            return float(rng.uniform(self.a, self.b))
        return float(rng.normal(self.a, self.b))

    def __str__(self) -> str:
        return f"{self.kind}({self.a:g},{self.b:g})"


def parse_vary(text: str) -> tuple[str, Distribution]:
    """``"PATH=uniform(a,b)"`` or ``"PATH=normal(mean,std)"`` -> (path, distribution).

    Raises:
        InvalidInputError: Not of that form, non-finite numbers, b < a (uniform) or std < 0.
    """
    path, raw = split_assignment(text, "--vary")
    m = _DIST.match(raw)
    if not m:
        raise InvalidInputError(f"--vary {text!r}: expected PATH=uniform(a,b) or "
                                f"PATH=normal(mean,std)")
    try:
        a, b = float(m.group(2)), float(m.group(3))
    except ValueError as exc:
        raise InvalidInputError(f"--vary {text!r}: the bounds must be numbers") from exc
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InvalidInputError(f"--vary {text!r}: the bounds must be finite")
    if m.group(1) == "uniform" and b < a:
        raise InvalidInputError(f"--vary {text!r}: uniform(a,b) needs a <= b")
    if m.group(1) == "normal" and b < 0:
        raise InvalidInputError(f"--vary {text!r}: normal(mean,std) needs std >= 0")
    return path, Distribution(m.group(1), a, b)


def _base_value(raw: dict, path: str) -> float:
    """The numeric value at ``path`` in a scenario document (0 where it is absent)."""
    node: Any = raw
    for part in path.split("."):
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list):
            k = next((i for i, x in enumerate(node) if isinstance(x, dict)
                      and x.get("name") == part), None)
            if k is None and part.lstrip("-").isdigit() and -len(node) <= int(part) < len(node):
                k = int(part)
            node = node[k] if k is not None else None
        else:
            node = None
        if node is None:
            return 0.0
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise InvalidInputError(f"--vary {path}: the field holds {node!r}, not a number")
    return float(node)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its index, seed and absolute overrides ``[(path, value)]``."""

    scenario: str
    index: int
    seed: int
    overrides: tuple[tuple[str, Any], ...]


@dataclass
class Sweep:
    """A sweep's definition (``sweep.json``) and its runs.

    Args:
        scenario: The validated base scenario.
        source: How the user named it (file or shipped name), for replay commands.
        n: Number of runs.
        vary: ``[(path, distribution)]``.
        fixed: ``[(path, value)]`` set in every run (``--set``), applied before ``vary``.
    """

    scenario: Scenario
    source: str
    n: int
    vary: list[tuple[str, Distribution]] = field(default_factory=list)
    fixed: list[tuple[str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, int) or not 1 <= self.n <= MAX_RUNS:
            raise InvalidInputError(f"--n: expected an integer in [1, {MAX_RUNS}], got "
                                    f"{self.n!r}")
        with_overrides(self.scenario, self.fixed)  # validates the fixed overrides once
        raw = apply(self.scenario.raw, self.fixed)
        self._base = {path: _base_value(raw, path) for path, _ in self.vary}

    @property
    def definition(self) -> dict[str, Any]:
        """The sweep as ``sweep.json`` stores it (what ``--resume`` must match)."""
        return {"scenario": self.source, "n": self.n, "seed": self.scenario.sim.seed,
                "set": [f"{p}={format_value(v)}" for p, v in self.fixed],
                "vary": [f"{p}={d}" for p, d in self.vary]}

    def run(self, index: int) -> RunSpec:
        """Run ``index``: its seed, the fixed overrides and its drawn ones."""
        seed0 = self.scenario.sim.seed
        rng = np.random.default_rng(np.random.SeedSequence([seed0, index, VARY_STREAM]))
        drawn = [(path, self._base[path] + dist.sample(rng)) for path, dist in self.vary]
        return RunSpec(self.source, index, run_seed(seed0, index),
                       tuple(self.fixed) + tuple(drawn))


def replay_command(source: str, run: dict[str, Any]) -> str:
    """The ``wbc run`` command that replays one run alone."""
    parts = ["wbc", "run", source, "--seed", str(run["seed"])]
    for path, value in run["overrides"].items():
        parts += ["--set", f"{path}={format_value(value)}"]
    return " ".join(shlex.quote(p) for p in parts)


# ------------------------------------------------------------------------------ one run
_SCENARIOS: dict[str, Scenario] = {}


def execute(spec: RunSpec) -> dict[str, Any]:
    """Run one sweep run (in a worker) and return its ``runs.jsonl`` record. Any exception is a
    failed run with its type and message as the reason: one bad run never stops a sweep."""
    from wbc.cli.scenarios import load
    from wbc.runner import run

    wall0 = time.perf_counter()
    record: dict[str, Any] = {"index": spec.index, "seed": spec.seed,
                              "overrides": {p: v for p, v in spec.overrides}}
    try:
        if spec.scenario not in _SCENARIOS:
            _SCENARIOS[spec.scenario] = load(spec.scenario)
        scenario = with_overrides(_SCENARIOS[spec.scenario], spec.overrides)
        report = run(scenario, None, seed=spec.seed).report
        record.update(success=bool(report.success), failure_reason=report.failure_reason,
                      metrics=_run_metrics(report))
    except Exception as exc:  # noqa: BLE001 - recorded as the run's failure, never hidden
        record.update(success=False, failure_reason=f"error: {type(exc).__name__}: {exc}",
                      metrics={})
    record["wall_time_s"] = round(time.perf_counter() - wall0, 3)
    return record


def _run_metrics(report) -> dict[str, float]:
    metrics = {k: float(v) for k, v in report.metrics.get("tracking", {}).items()}
    metrics["sim_time_s"] = float(report.sim_time_s)
    if "base_route_m" in report.metrics:
        metrics["base_route_m"] = float(report.metrics["base_route_m"])
    for kind, c in report.metrics.get("min_clearance_m", {}).items():  # robot/held vs world...
        if isinstance(c, dict) and "distance_m" in c:
            metrics[f"min_clearance_{kind}_m"] = float(c["distance_m"])
    metrics["recoveries"] = float(sum(1 for row in report.fsm if row["outcome"] in
                                      ("retry", "replan", "regrasp")))
    return {k: round(v, 6) for k, v in metrics.items() if math.isfinite(v)}


# ------------------------------------------------------------------------------ backends
WARM_UP_TIME = 0.05  # [s] simulated by the local backend's warm-up run (not recorded)


def warm_up(spec: RunSpec) -> float:
    """Prepare this process for runs like ``spec`` and return the wall time it took [s]:
    import the runner and do one short unrecorded run (``sim.time_limit`` =
    :data:`WARM_UP_TIME`), which loads every numba kernel a run calls from numba's cache
    (about 1 to 3 s of CPU in a fresh process: numba's typing registry, then each kernel), the
    robot and the scenario. The local backend calls it once before forking its workers, so they
    all start warm instead of each paying it; its result is not a run of the sweep."""
    t0 = time.perf_counter()
    import wbc.cli.scenarios  # noqa: F401
    import wbc.runner  # noqa: F401

    execute(RunSpec(spec.scenario, -1, spec.seed,
                    spec.overrides + (("sim.time_limit", WARM_UP_TIME),)))
    return time.perf_counter() - t0


def _local(specs: list[RunSpec], workers: int) -> Iterator[dict[str, Any]]:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    ctx = multiprocessing.get_context("fork")  # the workers inherit the warm-up (sweep())
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        pending = {pool.submit(execute, s) for s in specs}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
        finally:
            for future in pending:
                future.cancel()


def _ray(specs: list[RunSpec], workers: int, address: str | None) -> Iterator[dict[str, Any]]:
    if address is None:
        # A local instance on the loopback interface only: Ray takes the node's address from
        # its "cluster" switch (off: localhost, and every server then binds to 127.0.0.1),
        # read from the environment at import and by its processes (so set both).
        os.environ[_RAY_CLUSTER_SWITCH] = "0"
    try:
        import ray
        from ray._private import ray_constants
    except ImportError as exc:
        raise InvalidInputError("--backend ray: Ray is not installed (pip install "
                                "'wbc[ray]')") from exc
    started = not ray.is_initialized()
    if started:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray_constants.ENABLE_RAY_CLUSTER = False
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=1, max_retries=0)(execute)
    try:
        pending = [remote.remote(s) for s in specs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


# ------------------------------------------------------------------------------ the sweep
def sweep(definition: Sweep, out: Path, workers: int = 1, backend: str = "local",
          address: str | None = None, resume: bool = False,
          on_run: Callable[[dict[str, Any], int, int], None] | None = None) -> dict[str, Any]:
    """Run the missing runs of a sweep into ``out``; returns the summary (also written).

    Args:
        definition: What to run.
        out: The sweep folder.
        workers: Parallel runs (processes, or Ray CPUs of a local instance).
        backend: ``local`` or ``ray``.
        address: A Ray cluster's address (``ray`` only; default: start a local instance).
        resume: Continue the sweep in ``out`` (its ``sweep.json`` must match).
        on_run: Called with (record, done, total) after each run is on disk.

    Raises:
        InvalidInputError: Bad options, a non-empty ``out`` without ``resume``, or a ``resume``
            of a different sweep.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise InvalidInputError(f"--workers: expected an integer in [1, 256], got {workers!r}")
    if backend not in ("local", "ray"):
        raise InvalidInputError(f"--backend: expected local or ray, got {backend!r}")
    if address is not None and backend != "ray":
        raise InvalidInputError("--address: only with --backend ray")
    out = Path(out)
    runs_path, def_path = out / "runs.jsonl", out / "sweep.json"
    if resume:
        if not def_path.is_file():
            raise InvalidInputError(f"--resume: {def_path} not found (no sweep to resume)")
        previous = json.loads(def_path.read_text())
        if previous != definition.definition:
            raise InvalidInputError(f"--resume: {def_path} describes another sweep "
                                    f"({previous}); this one is {definition.definition}")
    elif out.exists() and any(out.iterdir()):
        raise InvalidInputError(f"--out {out}: the folder is not empty; pass --resume to "
                                f"continue the sweep in it, or choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    def_path.write_text(json.dumps(definition.definition, indent=1) + "\n")
    records = read_runs(runs_path)
    done = {r["index"] for r in records}
    todo = [definition.run(i) for i in range(definition.n) if i not in done]
    # The local workers fork from this process: warm it first (imports, numba kernels), once.
    setup = warm_up(todo[0]) if backend == "local" and todo else 0.0
    wall0 = time.perf_counter()
    source = (_local(todo, workers) if backend == "local"
              else _ray(todo, workers, address))
    with runs_path.open("a") as f:
        for record in source:
            f.write(json.dumps(record) + "\n")
            f.flush()
            os.fsync(f.fileno())
            records.append(record)
            if on_run is not None:
                on_run(record, len(records), definition.n)
    wall = time.perf_counter() - wall0
    summary = summarise(records, definition.n)
    summary["invocation"] = {"backend": backend, "workers": workers, "runs": len(todo),
                             "wall_time_s": round(wall, 3), "warm_up_s": round(setup, 3),
                             "runs_per_s": round(len(todo) / wall, 5) if todo and wall > 0
                             else None}
    write_summary(summary, records, out, definition.source)
    return summary


def read_runs(path: Path) -> list[dict[str, Any]]:
    """The finished runs of ``runs.jsonl`` (a torn last line is dropped and the file cut back
    to its last complete line; a later duplicate of an index is ignored)."""
    if not path.is_file():
        return []
    text = path.read_bytes()
    records, seen, good = [], set(), 0
    pos = 0
    for line in text.splitlines(keepends=True):
        try:
            record = json.loads(line)
            complete = line.endswith(b"\n") and isinstance(record, dict) and "index" in record
        except ValueError:
            complete = False
        if not complete:
            break
        pos += len(line)
        good = pos
        if record["index"] not in seen:
            seen.add(record["index"])
            records.append(record)
    if good != len(text):
        with path.open("r+b") as f:
            f.truncate(good)
    return records


# ------------------------------------------------------------------------------ summary
def wilson(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % for the default z)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def _reason_kind(reason: str | None) -> str:
    return re.sub(r"-?\d+(\.\d+)?(e-?\d+)?", "#", reason or "unknown")


def summarise(records: Iterable[dict[str, Any]], n_planned: int) -> dict[str, Any]:
    """The summary of finished runs (see the module docstring)."""
    records = sorted(records, key=lambda r: r["index"])
    n = len(records)
    successes = sum(1 for r in records if r["success"])
    reasons: dict[str, int] = {}
    for r in records:
        if not r["success"]:
            kind = _reason_kind(r.get("failure_reason"))
            reasons[kind] = reasons.get(kind, 0) + 1
    columns: dict[str, list[float]] = {"wall_time_s": [float(r["wall_time_s"]) for r in records]}
    for r in records:
        for k, v in r.get("metrics", {}).items():
            columns.setdefault(k, []).append(float(v))
    metrics = {k: {"mean": float(np.mean(v)), "p5": float(np.percentile(v, 5)),
                   "p50": float(np.percentile(v, 50)), "p95": float(np.percentile(v, 95)),
                   "n": len(v)} for k, v in sorted(columns.items()) if v}
    lo, hi = wilson(successes, n)
    return {"n": n, "n_planned": n_planned, "successes": successes,
            "success_rate": successes / n if n else None, "ci95": [lo, hi],
            "failure_reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
            "metrics": metrics,
            "failed_runs": [r["index"] for r in records if not r["success"]]}


def table(summary: dict[str, Any]) -> str:
    """The summary as a Markdown table (success first, then every metric)."""
    rate = summary["success_rate"]
    lo, hi = summary["ci95"]
    lines = [f"runs: {summary['n']} of {summary['n_planned']}, successes: "
             f"{summary['successes']}"
             + (f" ({100 * rate:.1f} %, 95 % CI {100 * lo:.1f}-{100 * hi:.1f} %)"
                if rate is not None else ""), "",
             "| metric | mean | p5 | p50 | p95 |", "|---|---:|---:|---:|---:|"]
    for k, m in summary["metrics"].items():
        lines.append(f"| {k} | {m['mean']:.4g} | {m['p5']:.4g} | {m['p50']:.4g} | "
                     f"{m['p95']:.4g} |")
    if summary["failure_reasons"]:
        lines += ["", "| failure reason | runs |", "|---|---:|"]
        lines += [f"| {k} | {c} |" for k, c in summary["failure_reasons"].items()]
    inv = summary.get("invocation")
    if inv and inv.get("runs_per_s"):
        lines += ["", f"this invocation: {inv['runs']} runs in {inv['wall_time_s']:.1f} s on "
                      f"{inv['workers']} {inv['backend']} worker(s): {inv['runs_per_s']:.4g} "
                      f"runs/s (after a {inv.get('warm_up_s', 0.0):.1f} s warm-up)"]
    return "\n".join(lines)


def write_summary(summary: dict[str, Any], records: list[dict[str, Any]], out: Path,
                  source: str) -> None:
    """summary.json, summary.md (table + replay commands of the failed runs), sweep.png."""
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    failed = sorted((r for r in records if not r["success"]), key=lambda r: r["index"])
    md = [f"# Sweep of {source}", "", table(summary)]
    if failed:
        md += ["", "## Failed runs (replay each alone)", ""]
        md += [f"- run {r['index']}: {r['failure_reason']}  \n  `{replay_command(source, r)}`"
               for r in failed]
    (out / "summary.md").write_text("\n".join(md) + "\n")
    _plot(summary, records, out / "sweep.png")


def _plot(summary: dict[str, Any], records: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    records = sorted(records, key=lambda r: r["index"])
    keys = [k for k in summary["metrics"] if k != "recoveries"][:5]
    fig, axes = plt.subplots(1, len(keys) + 1, figsize=(3.2 * (len(keys) + 1), 3.0))
    ok = np.array([r["success"] for r in records], dtype=float)
    ax = axes[0]
    if len(ok):
        k = np.arange(1, len(ok) + 1)
        rate = np.cumsum(ok) / k
        band = np.array([wilson(int(s), int(n)) for s, n in zip(np.cumsum(ok), k, strict=True)])
        ax.fill_between(k, band[:, 0], band[:, 1], alpha=0.3, label="95 % CI")
        ax.plot(k, rate, label="success rate")
    ax.set_xlabel("runs (by index)")
    ax.set_ylim(0, 1.02)
    ax.set_title("success rate")
    ax.legend(fontsize=7, loc="lower right")
    for ax, key in zip(axes[1:], keys, strict=True):
        for success, color in ((True, "tab:blue"), (False, "tab:red")):
            v = [r["wall_time_s"] if key == "wall_time_s" else r["metrics"].get(key)
                 for r in records if r["success"] == success]
            v = [x for x in v if x is not None]
            if v:
                ax.hist(v, bins=20, color=color, alpha=0.7,
                        label="success" if success else "failed")
        ax.set_title(key, fontsize=8)
        ax.tick_params(labelsize=7)
    if len(axes) > 1:
        axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)

