"""A* on an :class:`~wbc.planning.grid.OccupancyGrid`, with a compiled (numba) core.

Graph: the free cells of the grid. Moves go to the 4 (``connectivity=4``) or 8
(``connectivity=8``) neighbouring cells; a cardinal step costs ``resolution`` [m] and a diagonal
step ``sqrt(2) * resolution`` [m]. Without corner cutting (the default, and the rule of the
MovingAI benchmark) a diagonal move from (x, y) to (x+dx, y+dy) is legal only when the target
and BOTH (x+dx, y) and (x, y+dy) are free; with ``corner_cutting=True`` only the target must be
free (the move may then pass between two blocked cells that touch at a corner).

Search: textbook A* (Hart, Nilsson & Raphael 1968) with f = g + h, a binary heap with lazy
deletion and a closed set; a node is counted in ``nodes_expanded`` when it is popped and
closed (the goal, whose pop ends the search, is not counted). Closed nodes are never reopened,
so with an inadmissible heuristic the path can be longer than optimal. Heuristics, for
|dx|, |dy| in cells to the goal, times ``resolution``:

* ``"manhattan"``: |dx| + |dy| (exact on an empty 4-connected grid; NOT admissible with 8)
* ``"euclidean"``: sqrt(dx^2 + dy^2)
* ``"octile"``: max + (sqrt(2) - 1) * min (exact on an empty 8-connected grid)
* ``"chebyshev"``: max(|dx|, |dy|)
* ``"zero"``: 0 (Dijkstra)

All but ``manhattan`` are admissible and consistent for both connectivities (they never
exceed the octile distance, which never exceeds the 4-connected Manhattan distance).

Deterministic tie-breaking: among open entries the heap pops the lowest f, then the highest g
(deeper nodes first), then the earliest pushed. Neighbours are generated in the fixed order
+x, +y, -x, -y, then (+x,+y), (-x,+y), (-x,-y), (+x,-y). The same inputs give the same path.

Speed: the per-grid :class:`AStarPlanner` keeps a padded copy of the free mask and work arrays
(g, parent, per-cell state stamped with a query counter, so starting a query costs O(1) rather
than O(cells)) and reuses them across queries; :func:`astar` keeps one planner per grid. A
planner is not thread-safe: use one per thread.
"""

from __future__ import annotations

import math
import time
import warnings
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from wbc.errors import InvalidInputError, UnknownNameError, WbcError
from wbc.planning.grid import CellOutsideGridError, OccupancyGrid

__all__ = [
    "HEURISTICS",
    "AStarPlanner",
    "HeuristicComparison",
    "InadmissibleHeuristicWarning",
    "InvalidEndpointError",
    "NoPathError",
    "PlanResult",
    "astar",
    "compare_heuristics",
    "plan_world",
    "planner_for",
    "plot_comparison",
]

#: Heuristic names and the integer codes the compiled core uses.
HEURISTICS: dict[str, int] = {
    "zero": 0,
    "manhattan": 1,
    "euclidean": 2,
    "octile": 3,
    "chebyshev": 4,
}

_SQRT2 = math.sqrt(2.0)  # diagonal step [cells]
_NODE_BITS = 31  # heap keys are (insertion sequence << _NODE_BITS) | node: FIFO among equal f, g
_NODE_MASK = (1 << _NODE_BITS) - 1
_FOUND, _NO_PATH, _HEAP_FULL = 0, 1, 2


class InvalidEndpointError(InvalidInputError):
    """The start or the goal is outside the grid or on an occupied cell.

    Attributes:
        which: ``"start"`` or ``"goal"``.
        cell: The cell (ix, iy) asked for.
        reason: ``"outside"`` or ``"occupied"``.
    """

    def __init__(self, which: str, cell: tuple[int, int], reason: str, detail: str):
        super().__init__(f"{which} cell {cell} is {detail}")
        self.which = which
        self.cell = cell
        self.reason = reason


class NoPathError(WbcError):
    """No path joins the start and the goal (they lie in different free regions).

    Attributes:
        start: Start cell (ix, iy).
        goal: Goal cell (ix, iy).
        nodes_expanded: Nodes closed before the search ran out of open nodes.
    """

    def __init__(
        self, start: tuple[int, int], goal: tuple[int, int], nodes_expanded: int, how: str
    ):
        super().__init__(
            f"no path from start cell {start} to goal cell {goal} ({how}; "
            f"{nodes_expanded} cells reachable from the start were expanded)"
        )
        self.start = start
        self.goal = goal
        self.nodes_expanded = nodes_expanded


class InadmissibleHeuristicWarning(UserWarning):
    """The heuristic can overestimate for this connectivity, so A* may return a longer path."""


@dataclass(frozen=True)
class PlanResult:
    """The answer of one A* query.

    Attributes:
        cells: ``(N, 2)`` int array of cells (ix, iy) from start to goal, both included.
        path_world: ``(N, 2)`` world (x, y) [m] of those cell centres.
        cost_m: Path length [m]: cardinal steps * resolution + diagonal steps * sqrt(2) * res.
        nodes_expanded: Nodes popped and closed (the goal is not counted).
        time_s: Wall time of the search and path extraction [s].
        explored: ``(M, 2)`` int cells (ix, iy) in the order they were closed, when the query
            asked for ``record_explored=True``; otherwise ``None``.
    """

    cells: np.ndarray
    path_world: np.ndarray
    cost_m: float
    nodes_expanded: int
    time_s: float
    explored: np.ndarray | None = None


# ---------------------------------------------------------------------- compiled core

# Direction tables: 4 cardinals then 4 diagonals (see the module docstring for the order).
_DX = np.array([1, 0, -1, 0, 1, -1, -1, 1], dtype=np.int64)
_DY = np.array([0, 1, 0, -1, 1, 1, -1, -1], dtype=np.int64)


@numba.njit(cache=True, inline="always")
def _h(kind, dx, dy):
    """Heuristic in cells for |dx|, |dy| (ints >= 0)."""
    if kind == 3:
        if dx > dy:
            return dx + (_SQRT2 - 1.0) * dy
        return dy + (_SQRT2 - 1.0) * dx
    if kind == 1:
        return float(dx + dy)
    if kind == 2:
        return math.sqrt(float(dx * dx + dy * dy))
    if kind == 4:
        return float(max(dx, dy))
    return 0.0


@numba.njit(cache=True, inline="always")
def _less(fa, ga, ka, fb, gb, kb):
    """Heap order: lower f, then higher g, then lower key (earlier push)."""
    if fa != fb:
        return fa < fb
    if ga != gb:
        return ga > gb
    return ka < kb


@numba.njit(cache=True, inline="always")
def _heap_set(hf, hg, hk, i, f, g, k):
    """Heap entry i = (f, g, k)."""
    hf[i] = f
    hg[i] = g
    hk[i] = k


@numba.njit(cache=True, inline="always")
def _heap_push(hf, hg, hk, size, f, g, k):
    """Push (f, g, k) onto the binary heap of ``size`` entries (sift up); returns the size."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if not _less(f, g, k, hf[p], hg[p], hk[p]):
            break
        _heap_set(hf, hg, hk, i, hf[p], hg[p], hk[p])
        i = p
    _heap_set(hf, hg, hk, i, f, g, k)
    return size + 1


@numba.njit(cache=True, inline="always")
def _heap_pop(hf, hg, hk, size):
    """Drop the root of the heap: the last entry moves to the root and sifts down; returns
    the size."""
    size -= 1
    if size == 0:
        return 0
    f, g, k = hf[size], hg[size], hk[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _less(hf[c + 1], hg[c + 1], hk[c + 1], hf[c], hg[c], hk[c]):
            c += 1
        if not _less(hf[c], hg[c], hk[c], f, g, k):
            break
        _heap_set(hf, hg, hk, i, hf[c], hg[c], hk[c])
        i = c
    _heap_set(hf, hg, hk, i, f, g, k)
    return size


@numba.njit(cache=True)
def _search(
    free, stride, start, goal, ndirs, hkind, cut, state, g, parent, base, hf, hg, hk, explored
):  # pragma: no cover - compiled
    """A* over the padded flat free mask; returns (status, nodes_expanded, path (L, 2))."""
    closed = base + 1
    cap = hf.shape[0]
    record = explored.shape[0] > 1
    gx = goal % stride
    gy = goal // stride
    sx = start % stride
    sy = start // stride
    g[start] = 0.0
    parent[start] = start
    state[start] = base
    hf[0] = _h(hkind, abs(sx - gx), abs(sy - gy))
    hg[0] = 0.0
    hk[0] = start
    size = 1
    seq = 1
    nexp = 0
    found = False
    while size > 0:
        gu = hg[0]
        u = hk[0] & _NODE_MASK
        size = _heap_pop(hf, hg, hk, size)
        if state[u] == closed:
            continue  # a stale duplicate
        if u == goal:
            found = True
            break
        state[u] = closed
        if record:
            explored[nexp] = u
        nexp += 1
        ux = u % stride
        uy = u // stride
        for k in range(ndirs):
            dx = _DX[k]
            dy = _DY[k]
            v = u + dy * stride + dx
            if free[v] == 0:
                continue
            if k >= 4:
                if cut == 0 and (free[u + dx] == 0 or free[u + dy * stride] == 0):
                    continue
                ng = gu + _SQRT2
            else:
                ng = gu + 1.0
            sv = state[v]
            if sv == closed:
                continue
            if sv == base and ng >= g[v]:
                continue
            g[v] = ng
            parent[v] = u
            state[v] = base
            if size == cap:
                return _HEAP_FULL, nexp, np.empty((0, 2), dtype=np.int64)
            nf = ng + _h(hkind, abs(ux + dx - gx), abs(uy + dy - gy))
            nk = (seq << _NODE_BITS) | v
            seq += 1
            size = _heap_push(hf, hg, hk, size, nf, ng, nk)
    if not found:
        return _NO_PATH, nexp, np.empty((0, 2), dtype=np.int64)
    n = 1
    v = goal
    while v != start:
        v = parent[v]
        n += 1
    path = np.empty((n, 2), dtype=np.int64)
    v = goal
    for i in range(n - 1, -1, -1):
        path[i, 0] = v % stride - 1
        path[i, 1] = v // stride - 1
        v = parent[v]
    return _FOUND, nexp, path


# ---------------------------------------------------------------------- planner


def _check_options(connectivity: int, heuristic: str) -> int:
    if connectivity not in (4, 8):
        raise InvalidInputError(f"connectivity must be 4 or 8, got {connectivity!r}")
    try:
        hkind = HEURISTICS[heuristic]
    except (KeyError, TypeError):
        raise UnknownNameError("heuristic", str(heuristic), HEURISTICS) from None
    if connectivity == 8 and heuristic == "manhattan":
        warnings.warn(
            "heuristic 'manhattan' is not admissible with 8-connected moves (it overestimates "
            "diagonal steps), so the path may not be the shortest; admissible: octile, "
            "euclidean, chebyshev, zero",
            InadmissibleHeuristicWarning,
            stacklevel=3,
        )
    return hkind


class AStarPlanner:
    """Reusable A* for one grid: preallocated work arrays, O(1) set-up per query.

    Args:
        grid: The occupancy grid to plan on (immutable, so the planner stays valid).
    """

    def __init__(self, grid: OccupancyGrid):
        self.grid = grid
        ny, nx = grid.shape
        self._stride = nx + 2
        free = np.zeros((ny + 2, nx + 2), dtype=np.uint8)
        free[1:-1, 1:-1] = ~grid.occupied
        self._free = free.reshape(-1)
        n = self._free.shape[0]
        self._state = np.zeros(n, dtype=np.int32)
        self._g = np.empty(n, dtype=np.float64)
        self._parent = np.empty(n, dtype=np.int32)
        self._base = 0
        self._alloc_heap(max(1024, int(grid.occupied.size // 4)))
        self._no_explored = np.empty(1, dtype=np.int32)

    def _alloc_heap(self, capacity: int) -> None:
        self._hf = np.empty(capacity, dtype=np.float64)
        self._hg = np.empty(capacity, dtype=np.float64)
        self._hk = np.empty(capacity, dtype=np.int64)

    def _next_base(self) -> int:
        self._base += 2
        if self._base >= 2**31 - 4:  # stamp overflow: clear once every ~1e9 queries
            self._state[:] = 0
            self._base = 2
        return self._base

    def _check_endpoint(self, which: str, cell) -> tuple[int, int]:
        try:
            ix, iy = (int(c) for c in cell)
            if (ix, iy) != tuple(cell):
                raise ValueError
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"{which} must be a cell (ix, iy) of ints, got {cell!r}"
            ) from None
        grid = self.grid
        if not grid.contains_cell(ix, iy):
            raise InvalidEndpointError(
                which,
                (ix, iy),
                "outside",
                f"outside the grid (valid ix 0..{grid.nx - 1}, iy 0..{grid.ny - 1})",
            )
        if grid.occupied[iy, ix]:
            raise InvalidEndpointError(which, (ix, iy), "occupied", "on an occupied cell")
        return ix, iy

    def plan(
        self,
        start,
        goal,
        connectivity: int = 8,
        heuristic: str = "octile",
        corner_cutting: bool = False,
        record_explored: bool = False,
    ) -> PlanResult:
        """Shortest path between two cells; see the module docstring for the exact rules.

        Args:
            start: Start cell (ix, iy).
            goal: Goal cell (ix, iy).
            connectivity: 4 or 8.
            heuristic: One of :data:`HEURISTICS`.
            corner_cutting: Allow a diagonal move when only the target cell is free.
            record_explored: Fill :attr:`PlanResult.explored` with the closed cells.

        Raises:
            InvalidEndpointError: Start or goal outside the grid or occupied.
            NoPathError: The goal cannot be reached from the start.
            UnknownNameError: Unknown heuristic.
            InvalidInputError: Connectivity other than 4 or 8.
        """
        hkind = _check_options(connectivity, heuristic)
        return self._plan(start, goal, connectivity, hkind, corner_cutting, record_explored)

    def _plan(self, start, goal, connectivity, hkind, corner_cutting, record_explored):
        t0 = time.perf_counter()
        sx, sy = self._check_endpoint("start", start)
        gx, gy = self._check_endpoint("goal", goal)
        stride = self._stride
        s = (sy + 1) * stride + sx + 1
        t = (gy + 1) * stride + gx + 1
        explored = (
            np.empty(self.grid.occupied.size + 1, dtype=np.int32)
            if record_explored
            else self._no_explored
        )
        cut = 1 if corner_cutting else 0
        while True:
            status, nexp, cells = _search(
                self._free,
                stride,
                s,
                t,
                connectivity,
                hkind,
                cut,
                self._state,
                self._g,
                self._parent,
                self._next_base(),
                self._hf,
                self._hg,
                self._hk,
                explored,
            )
            if status != _HEAP_FULL:
                break
            self._alloc_heap(2 * self._hf.shape[0])
        if status == _NO_PATH:
            raise NoPathError(
                (sx, sy),
                (gx, gy),
                int(nexp),
                f"{connectivity}-connected, corner cutting {'on' if corner_cutting else 'off'}",
            )
        cost_m = float(self._g[t]) * self.grid.resolution
        grid = self.grid
        path_world = grid.origin_xy + (cells + 0.5) * grid.resolution
        exp_cells = None
        if record_explored:
            flat = explored[:nexp].astype(np.int64)
            exp_cells = np.stack([flat % stride - 1, flat // stride - 1], axis=1)
        return PlanResult(cells, path_world, cost_m, int(nexp), time.perf_counter() - t0, exp_cells)


_PLANNERS: weakref.WeakKeyDictionary[OccupancyGrid, AStarPlanner] = weakref.WeakKeyDictionary()


def planner_for(grid: OccupancyGrid) -> AStarPlanner:
    """The cached :class:`AStarPlanner` of a grid (made on first use, dropped with the grid)."""
    _check_grid(grid)
    planner = _PLANNERS.get(grid)
    if planner is None:
        planner = _PLANNERS[grid] = AStarPlanner(grid)
    return planner


def _check_grid(grid) -> None:
    if not isinstance(grid, OccupancyGrid):
        raise InvalidInputError(
            f"grid must be an OccupancyGrid (e.g. OccupancyGrid(occupied, resolution) for a "
            f"boolean array), got {type(grid).__name__}")


def astar(
    grid: OccupancyGrid,
    start,
    goal,
    connectivity: int = 8,
    heuristic: str = "octile",
    corner_cutting: bool = False,
    record_explored: bool = False,
) -> PlanResult:
    """Shortest path on ``grid`` between cells ``start`` and ``goal`` (each (ix, iy)).

    Costs are in metres (cardinal step ``resolution``, diagonal ``sqrt(2) * resolution``). See
    the module docstring for moves, corner cutting, heuristics and tie-breaking, and
    :meth:`AStarPlanner.plan` for the arguments and errors. The first call compiles the core
    (cached on disk afterwards).

    Warns:
        InadmissibleHeuristicWarning: ``heuristic="manhattan"`` with ``connectivity=8``.
    """
    hkind = _check_options(connectivity, heuristic)
    if not isinstance(corner_cutting, (bool, np.bool_)):
        raise InvalidInputError(f"corner_cutting must be True or False, got {corner_cutting!r}")
    return planner_for(grid)._plan(
        start, goal, connectivity, hkind, corner_cutting, record_explored
    )


def plan_world(grid: OccupancyGrid, p_world_start, p_world_goal, **kwargs) -> PlanResult:
    """:func:`astar` between the cells containing two world points (x, y) [m].

    ``path_world`` holds cell centres, so it starts and ends up to half a cell diagonal away from
    the given points; ``cost_m`` is the length of that centre-to-centre path.

    Raises:
        InvalidEndpointError: A point is outside the grid or in an occupied cell.
    """
    _check_grid(grid)
    cells = []
    for which, p in (("start", p_world_start), ("goal", p_world_goal)):
        try:
            cells.append(grid.world_to_cell(p))
        except CellOutsideGridError as exc:
            raise InvalidEndpointError(
                which, exc.cell, "outside", f"outside the grid: {exc}"
            ) from exc
        except InvalidInputError as exc:
            raise InvalidInputError(f"plan_world: p_world_{which}: {exc}") from None
    return astar(grid, cells[0], cells[1], **kwargs)


# ---------------------------------------------------------------------- heuristic study


@dataclass(frozen=True)
class HeuristicComparison:
    """One row of :func:`compare_heuristics`.

    Attributes:
        connectivity: 4 or 8.
        heuristic: Heuristic name.
        admissible: Whether the heuristic is admissible for this connectivity.
        nodes_expanded: Nodes closed by the search.
        cost_m: Length of the path found [m].
        time_s: Query time [s].
        result: The full :class:`PlanResult` (with ``explored`` filled).
    """

    connectivity: int
    heuristic: str
    admissible: bool
    nodes_expanded: int
    cost_m: float
    time_s: float
    result: PlanResult


def compare_heuristics(
    grid: OccupancyGrid,
    start,
    goal,
    heuristics: Sequence[str] = ("manhattan", "euclidean", "octile", "zero"),
    connectivities: Sequence[int] = (4, 8),
    corner_cutting: bool = False,
) -> list[HeuristicComparison]:
    """Run A* for every connectivity x heuristic pair on one query (no warnings are raised;
    inadmissible pairs are flagged in ``admissible``).

    Returns:
        Rows ordered by connectivity, then heuristic as given.
    """
    planner = planner_for(grid)
    rows = []
    for conn in connectivities:
        for name in heuristics:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", InadmissibleHeuristicWarning)
                hkind = _check_options(conn, name)
            res = planner._plan(start, goal, conn, hkind, corner_cutting, True)
            rows.append(
                HeuristicComparison(
                    conn,
                    name,
                    not (conn == 8 and name == "manhattan"),
                    res.nodes_expanded,
                    res.cost_m,
                    res.time_s,
                    res,
                )
            )
    return rows


def plot_comparison(grid: OccupancyGrid, results: Sequence[HeuristicComparison], path_png) -> None:
    """Draw one panel per row of :func:`compare_heuristics`: the map (obstacles dark), the
    explored cells (shaded) and the path, titled with nodes expanded and cost; saved as PNG.

    Uses matplotlib's Agg backend (no display needed). World axes: x right, y up, in [m].
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(results)
    if not rows:
        raise InvalidInputError("plot_comparison needs at least one result row")
    ncols = min(4, len(rows))
    nrows = math.ceil(len(rows) / ncols)
    x0, y0 = grid.origin_xy
    x1, y1 = grid.origin_xy + grid.size_xy_m
    aspect = (y1 - y0) / (x1 - x0)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(3.2 * ncols, nrows * (3.2 * min(max(aspect, 0.4), 2.5) + 0.5)),
        squeeze=False,
        layout="constrained",  # room for every panel's two-line title
    )
    for ax in axes.flat[len(rows) :]:
        ax.axis("off")
    for ax, row in zip(axes.flat, rows, strict=False):
        img = np.where(grid.occupied, 0.15, 1.0)
        res = row.result
        if res.explored is not None and len(res.explored):
            img = img.copy()
            img[res.explored[:, 1], res.explored[:, 0]] = 0.75
        ax.imshow(
            img,
            cmap="gray",
            vmin=0.0,
            vmax=1.0,
            origin="lower",
            extent=(x0, x1, y0, y1),
            interpolation="nearest",
        )
        ax.plot(res.path_world[:, 0], res.path_world[:, 1], "-", color="tab:red", lw=1.5)
        ax.plot(*res.path_world[0], "o", color="tab:green", ms=4)
        ax.plot(*res.path_world[-1], "*", color="tab:blue", ms=7)
        flag = "" if row.admissible else " (inadmissible)"
        ax.set_title(
            f"{row.connectivity}-conn {row.heuristic}{flag}\n"
            f"{row.nodes_expanded} expanded, {row.cost_m:.3f} m",
            fontsize=8,
        )
        ax.set_xticks([])
        ax.set_yticks([])
    fig.savefig(path_png, dpi=110)
    plt.close(fig)
