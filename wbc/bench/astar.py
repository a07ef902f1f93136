"""``wbc bench astar``: wbc's A* against libtcod's C pathfinder on MovingAI benchmark maps.

For every ``.map`` in the folder (with its ``.scen`` files, named ``<map>.map.scen`` or
``<map>-even-N.scen`` / ``<map>-random-N.scen``; the map is found from the scenario's map
column by base name, else from the scenario's file name), every problem (or an even sample
across buckets with ``--max-queries``) is solved by both planners under the same rule:
8-connected, cardinal cost 1, diagonal sqrt(2), no corner cutting, octile heuristic.

What is timed, per query, with :func:`time.perf_counter` and the garbage collector off:

* wbc: one call ``astar(grid, start, goal)``: argument checks, the compiled search, path
  extraction, conversion to world coordinates and the result object. The per-grid planner (its
  padded free mask and work arrays) is built once per map before timing, and the JIT is warmed.
* tcod: ``pathfinder.clear()``, ``add_root(start)``, ``path_to(goal)`` on one
  ``tcod.path.Pathfinder`` per map. Its distance/travel arrays hold one search, so independent
  queries need either ``clear()`` or a new ``Pathfinder(graph)``; both reset O(cells) arrays,
  and ``clear()`` was the faster of the two (median 3.6 vs 6.4 ms on random512-10-0), so tcod is
  timed at its best. The ``CustomGraph`` (4 cardinal edges of cost 100000 and 4 diagonal edges
  of cost 141421, each diagonal conditioned on both adjacent cardinal cells being free, and an
  octile heuristic ``set_heuristic(cardinal=100000, diagonal=141421)``) and the Pathfinder are
  built once per map before timing. tcod's cost is computed from its returned path, outside the
  timer. ``--tcod-fresh`` times a new Pathfinder per query instead.

The two planners alternate which runs first on successive queries. A query matches the
optimum when ``|cost - optimal| <= 1e-4 * max(1, optimal)``.
"""

from __future__ import annotations

import argparse
import gc
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from wbc.bench.common import machine_info, write_json
from wbc.planning.astar import astar, planner_for
from wbc.planning.grid import MovingAIProblem, OccupancyGrid, load_movingai_map, load_movingai_scen

__all__ = ["default_maps_dir", "discover", "main", "run_map", "sample_evenly"]

_REL_TOL = 1e-4
_SQRT2 = math.sqrt(2.0)
#: Packages whose versions go into the JSON's machine entry.
_PACKAGES = ("numpy", "scipy", "numba", "tcod")


def default_maps_dir() -> Path:
    """The shared MovingAI folder next to the repository: ``<repo>/../shared/bench/movingai``."""
    return Path(__file__).resolve().parents[2].parent / "shared" / "bench" / "movingai"


def _map_for_scen(scen: Path, problems: list[MovingAIProblem], root: Path) -> Path | None:
    names = []
    if problems:
        names.append(problems[0].map_name)
    stem = scen.name[: -len(".scen")]
    names.append(
        stem if stem.endswith(".map") else re.sub(r"-(even|random)-\d+$", "", stem) + ".map"
    )
    for name in names:
        if (scen.parent / name).is_file():
            return scen.parent / name
        hits = sorted(root.rglob(name))
        if hits:
            return hits[0]
    return None


def discover(
    maps_dir: Path,
) -> tuple[dict[Path, list[tuple[Path, list[MovingAIProblem]]]], list[str]]:
    """Pair every ``.scen`` under ``maps_dir`` (recursively) with its ``.map``.

    Returns:
        ``{map_path: [(scen_path, problems), ...]}`` in sorted order, and notes about scenario
        files whose map was not found (they are skipped).
    """
    out: dict[Path, list[tuple[Path, list[MovingAIProblem]]]] = {}
    notes = []
    for scen in sorted(maps_dir.rglob("*.scen")):
        problems = load_movingai_scen(scen)
        map_path = _map_for_scen(scen, problems, maps_dir)
        if map_path is None:
            notes.append(
                f"skipped {scen}: map {problems[0].map_name if problems else '?'} not found"
            )
            continue
        out.setdefault(map_path, []).append((scen, problems))
    return dict(sorted(out.items())), notes


def sample_evenly(problems: list[MovingAIProblem], n: int | None) -> list[MovingAIProblem]:
    """At most ``n`` problems spread evenly over the buckets (all when ``n`` is None or larger).

    Problems are sorted by bucket (stable, file order within a bucket) and ``n`` indices are
    taken evenly spaced along that list, so each bucket keeps its share.
    """
    if n is None or n >= len(problems):
        return list(problems)
    ordered = sorted(problems, key=lambda p: p.bucket)
    idx = np.unique(np.round(np.linspace(0, len(ordered) - 1, max(n, 1))).astype(int))
    return [ordered[i] for i in idx]


def _matches(cost: float, optimal: float) -> bool:
    return abs(cost - optimal) <= _REL_TOL * max(1.0, optimal)


class _TcodPlanner:
    """tcod's Pathfinder on a CustomGraph with the no-corner-cutting 8-connected rule."""

    CARD = 100000
    DIAG = 141421

    def __init__(self, grid: OccupancyGrid, fresh: bool = False):
        import tcod.path

        self._tp = tcod.path
        free = ~grid.occupied  # (ny, nx), [iy, ix]: tcod "C" order (i, j) = (iy, ix)
        cost = free.astype(np.int8)
        ny, nx = free.shape
        graph = tcod.path.CustomGraph((ny, nx))
        for di, dj in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            graph.add_edge((di, dj), self.CARD, cost=cost)
        padded = np.zeros((ny + 2, nx + 2), dtype=bool)
        padded[1:-1, 1:-1] = free
        for di, dj in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            # condition[i, j]: both free[i + di, j] and free[i, j + dj] (outside = blocked).
            side_i = padded[1 + di : 1 + di + ny, 1 : 1 + nx]
            side_j = padded[1 : 1 + ny, 1 + dj : 1 + dj + nx]
            cond = (side_i & side_j).astype(np.int8)
            graph.add_edge((di, dj), self.DIAG, cost=cost, condition=cond)
        graph.set_heuristic(cardinal=self.CARD, diagonal=self.DIAG)
        self.graph = graph
        self.fresh = fresh
        self._pf = tcod.path.Pathfinder(graph)

    def query(self, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
        """One independent query; tcod's (i, j) order is (iy, ix). Returns (L, 2) (iy, ix)."""
        if self.fresh:
            pf = self._tp.Pathfinder(self.graph)
        else:
            pf = self._pf
            pf.clear()
        pf.add_root((start[1], start[0]))
        return pf.path_to((goal[1], goal[0]))

    @staticmethod
    def cost(path: np.ndarray, resolution: float) -> float:
        if len(path) < 2:
            return 0.0
        steps = np.abs(np.diff(path.astype(np.int64), axis=0))
        diag = int(np.count_nonzero((steps[:, 0] == 1) & (steps[:, 1] == 1)))
        return ((len(steps) - diag) + diag * _SQRT2) * resolution


def run_map(
    grid: OccupancyGrid,
    problems: list[MovingAIProblem],
    with_tcod: bool,
    warmup: int = 5,
    tcod_fresh: bool = False,
) -> dict:
    """Solve every problem with wbc (and tcod) and return the statistics of the JSON entry."""
    tc = _TcodPlanner(grid, fresh=tcod_fresh) if with_tcod else None
    planner_for(grid)
    for p in problems[:warmup]:
        astar(grid, p.start, p.goal)
        if tc is not None:
            tc.query(p.start, p.goal)
    ours_t, ours_ok, nodes, tc_t, tc_ok = [], [], [], [], []
    perf = time.perf_counter
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for i, p in enumerate(problems):
            for side in (0, 1) if i % 2 == 0 else (1, 0):
                if side == 0:
                    t0 = perf()
                    res = astar(grid, p.start, p.goal)
                    ours_t.append(perf() - t0)
                    ours_ok.append(_matches(res.cost_m, p.optimal))
                    nodes.append(res.nodes_expanded)
                elif tc is not None:
                    t0 = perf()
                    path = tc.query(p.start, p.goal)
                    tc_t.append(perf() - t0)
                    tc_ok.append(_matches(tc.cost(path, grid.resolution), p.optimal))
    finally:
        if gc_was:
            gc.enable()
    entry: dict[str, Any] = {
        "queries": len(problems),
        "optimal_match_pct": 100.0 * float(np.mean(ours_ok)),
        "mean_ms": 1e3 * float(np.mean(ours_t)),
        "median_ms": 1e3 * float(np.median(ours_t)),
        "nodes_expanded_mean": float(np.mean(nodes)),
    }
    if tc is not None:
        entry["tcod"] = {
            "mean_ms": 1e3 * float(np.mean(tc_t)),
            "median_ms": 1e3 * float(np.median(tc_t)),
            "optimal_match_pct": 100.0 * float(np.mean(tc_ok)),
        }
        entry["median_ratio"] = entry["median_ms"] / entry["tcod"]["median_ms"]
    return entry


def _table(maps: dict, with_tcod: bool) -> str:
    head = f"{'map':<34} {'queries':>7} {'opt%':>6} {'mean ms':>8} {'med ms':>8} {'nodes':>9}"
    if with_tcod:
        head += f" {'tcod mean':>9} {'tcod med':>8} {'tcod opt%':>9} {'ratio':>6}"
    lines = [head, "-" * len(head)]
    for name, e in maps.items():
        line = (
            f"{name:<34} {e['queries']:>7d} {e['optimal_match_pct']:>6.1f} {e['mean_ms']:>8.3f}"
            f" {e['median_ms']:>8.3f} {e['nodes_expanded_mean']:>9.0f}"
        )
        if with_tcod:
            t = e["tcod"]
            line += (
                f" {t['mean_ms']:>9.3f} {t['median_ms']:>8.3f} {t['optimal_match_pct']:>9.1f}"
                f" {e['median_ratio']:>6.2f}"
            )
        lines.append(line)
    if with_tcod:
        lines.append("ratio = wbc median_ms / tcod median_ms (<= 1.0: wbc is at least as fast)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the table, optionally write JSON. Exit 0, or 2 on bad input."""
    parser = argparse.ArgumentParser(
        prog="wbc bench astar",
        description="Time wbc's A* against libtcod on MovingAI maps (8-connected, no corner "
        "cutting) and check path costs against the benchmark's optimal lengths.",
    )
    parser.add_argument(
        "--maps",
        type=Path,
        default=None,
        help=f"folder of .map + .scen files, searched recursively (default: {default_maps_dir()})",
    )
    parser.add_argument("--json", type=Path, default=None, help="write the results to this file")
    parser.add_argument(
        "--max-queries",
        type=int,
        default=None,
        help="at most N problems per map, sampled evenly across buckets (default: all)",
    )
    parser.add_argument("--no-tcod", action="store_true", help="skip the tcod side")
    parser.add_argument(
        "--tcod-fresh",
        action="store_true",
        help="time tcod with a new Pathfinder per query instead of clear() on a reused one",
    )
    args = parser.parse_args(argv)
    maps_dir = args.maps or default_maps_dir()
    if not maps_dir.is_dir():
        print(f"error: maps folder not found: {maps_dir}", file=sys.stderr)
        return 2
    if args.max_queries is not None and args.max_queries < 1:
        print("error: --max-queries must be >= 1", file=sys.stderr)
        return 2
    with_tcod = not args.no_tcod
    if with_tcod:
        try:
            import tcod.path  # noqa: F401
        except ImportError:
            print("note: tcod is not installed; its columns are skipped", file=sys.stderr)
            with_tcod = False
    pairs, notes = discover(maps_dir)
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    if not pairs:
        print(f"error: no .scen files with their .map under {maps_dir}", file=sys.stderr)
        return 2
    results: dict[str, dict] = {}
    t_start = time.perf_counter()
    for k, (map_path, scens) in enumerate(pairs.items(), 1):
        grid = load_movingai_map(map_path)
        problems = [p for _, probs in scens for p in probs]
        problems = sample_evenly(problems, args.max_queries)
        print(
            f"[{k}/{len(pairs)}] {map_path.name}: {len(problems)} queries "
            f"({grid.nx}x{grid.ny}) ...",
            file=sys.stderr,
            flush=True,
        )
        entry = run_map(grid, problems, with_tcod, tcod_fresh=args.tcod_fresh)
        entry["size_xy"] = [grid.nx, grid.ny]
        entry["scen_files"] = [s.name for s, _ in scens]
        results[map_path.name] = entry
    print(_table(results, with_tcod))
    print(f"total wall time {time.perf_counter() - t_start:.1f} s")
    if args.json is not None:
        payload = {
            "machine": machine_info(_PACKAGES),
            "settings": {
                "connectivity": 8,
                "heuristic": "octile",
                "corner_cutting": False,
                "max_queries": args.max_queries,
                "tcod_per_query": "new Pathfinder" if args.tcod_fresh else "Pathfinder.clear()",
                "maps_dir": str(maps_dir),
            },
            "maps": results,
        }
        write_json(args.json, payload)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
