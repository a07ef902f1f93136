"""A* on occupancy grids: known answers, move rules, errors, warnings, determinism, optimality."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from wbc.errors import InvalidInputError, UnknownNameError, WbcError
from wbc.planning.astar import (
    HEURISTICS,
    AStarPlanner,
    InadmissibleHeuristicWarning,
    InvalidEndpointError,
    NoPathError,
    astar,
    compare_heuristics,
    plan_world,
    plot_comparison,
)
from wbc.planning.grid import OccupancyGrid, load_movingai_map, load_movingai_scen

SQ2 = math.sqrt(2.0)
MOVINGAI = Path(__file__).resolve().parents[2].parent / "shared" / "bench" / "movingai"


def _grid(rows: list[str], resolution: float = 1.0) -> OccupancyGrid:
    """Grid from strings: rows[0] is iy = 0, '#' is occupied."""
    return OccupancyGrid(np.array([[c == "#" for c in r] for r in rows]), resolution)


def _check_path(grid: OccupancyGrid, res, start, goal, connectivity=8, corner_cutting=False):
    """The path is a legal walk from start to goal whose length is cost_m."""
    cells = res.cells
    assert tuple(cells[0]) == tuple(start) and tuple(cells[-1]) == tuple(goal)
    length = 0.0
    for (x0, y0), (x1, y1) in zip(cells[:-1], cells[1:], strict=True):
        dx, dy = int(x1 - x0), int(y1 - y0)
        assert grid.is_free_cell(int(x1), int(y1))
        assert max(abs(dx), abs(dy)) == 1
        if dx and dy:
            assert connectivity == 8
            if not corner_cutting:
                assert grid.is_free_cell(int(x0 + dx), int(y0)) and grid.is_free_cell(
                    int(x0), int(y0 + dy)
                )
            length += SQ2
        else:
            length += 1.0
    assert res.cost_m == pytest.approx(length * grid.resolution, rel=1e-12)
    np.testing.assert_allclose(res.path_world, grid.cells_to_world(cells))


# ---------------------------------------------------------------------- known answers


def test_open_grid_costs_in_metres():
    grid = OccupancyGrid.empty((2.0, 1.0), 0.1)  # 20 x 10 cells
    res = astar(grid, (0, 0), (7, 3))
    assert res.cost_m == pytest.approx((4 + 3 * SQ2) * 0.1, rel=1e-12)
    _check_path(grid, res, (0, 0), (7, 3))
    res4 = astar(grid, (0, 0), (7, 3), connectivity=4, heuristic="manhattan")
    assert res4.cost_m == pytest.approx(1.0, rel=1e-12)
    _check_path(grid, res4, (0, 0), (7, 3), connectivity=4)
    # With an exact heuristic on an open grid, only the path's interior nodes are expanded.
    assert res.nodes_expanded == len(res.cells) - 1
    assert res4.nodes_expanded == len(res4.cells) - 1


def test_start_equals_goal():
    grid = OccupancyGrid.empty((1.0, 1.0), 0.25)
    res = astar(grid, (2, 1), (2, 1), record_explored=True)
    assert res.cost_m == 0.0 and res.nodes_expanded == 0
    np.testing.assert_array_equal(res.cells, [[2, 1]])
    assert res.explored.shape == (0, 2)


def test_wall_detour_known_answer():
    rows = [
        ".....",
        ".###.",
        ".#...",
        ".#.#.",
        ".....",
    ]
    grid = _grid(rows)
    # From (2, 2) inside the pocket to (0, 2) outside: out through (3..4, 2) or down.
    res = astar(grid, (2, 2), (0, 2))
    # Best: (2,2)->(2,3)->(2,4) down, then (1,4), (0,3)? (1,4)->(0,3) needs (0,4),(1,3) free:
    # (1,3) is '#', so no; (1,4)->(0,4)->(0,3)->(0,2): 2 + 1 + 1 + 1 + 1 = 6.
    assert res.cost_m == pytest.approx(6.0)
    _check_path(grid, res, (2, 2), (0, 2))
    cut = astar(grid, (2, 2), (0, 2), corner_cutting=True)
    # With cutting: (2,2)->(2,3)->(1,4) diag past (1,3)->(0,3) diag past (1,3)... -> (0,2).
    assert cut.cost_m == pytest.approx(1 + 2 * SQ2 + 1)
    _check_path(grid, cut, (2, 2), (0, 2), corner_cutting=True)


def test_corner_cutting_rule():
    one = _grid(["..", "#."])  # (0, 1) blocked
    assert astar(one, (0, 0), (1, 1)).cost_m == pytest.approx(2.0)  # around via (1, 0)
    assert astar(one, (0, 0), (1, 1), corner_cutting=True).cost_m == pytest.approx(SQ2)
    both = _grid([".#", "#."])  # only a diagonal joins the two free cells
    with pytest.raises(NoPathError):
        astar(both, (0, 0), (1, 1))
    assert astar(both, (0, 0), (1, 1), corner_cutting=True).cost_m == pytest.approx(SQ2)
    with pytest.raises(NoPathError):
        astar(both, (0, 0), (1, 1), connectivity=4, corner_cutting=True)


@pytest.mark.parametrize("heuristic", sorted(HEURISTICS))
def test_every_heuristic_finds_the_optimum_on_a_maze(heuristic):
    rng = np.random.default_rng(1)
    occ = rng.random((40, 50)) < 0.25
    occ[0, 0] = occ[-1, -1] = False
    grid = OccupancyGrid(occ, 0.5)
    ref = _reference_costs(grid, (0, 0), 8, False)
    goal = (49, 39)
    assert np.isfinite(ref[39, 49]), "the seeded map must connect the corners"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InadmissibleHeuristicWarning)
        res = astar(grid, (0, 0), goal, heuristic=heuristic)
    _check_path(grid, res, (0, 0), goal)
    if heuristic == "manhattan":  # inadmissible with 8 moves: not shorter than the optimum
        assert res.cost_m >= ref[39, 49] - 1e-9
    else:
        assert res.cost_m == pytest.approx(ref[39, 49], rel=1e-12)
        zero = astar(grid, (0, 0), goal, heuristic="zero")
        assert res.nodes_expanded <= zero.nodes_expanded


# ---------------------------------------------------------------------- reference check


def _reference_costs(grid: OccupancyGrid, start, connectivity, corner_cutting) -> np.ndarray:
    """Dijkstra (scipy.sparse.csgraph) on an explicitly built move graph: costs [m] (ny, nx)."""
    ny, nx = grid.shape
    free = ~grid.occupied
    rows, cols, w = [], [], []
    moves = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    if connectivity == 8:
        moves += [(1, 1), (-1, 1), (-1, -1), (1, -1)]
    for iy in range(ny):
        for ix in range(nx):
            if not free[iy, ix]:
                continue
            for dx, dy in moves:
                x, y = ix + dx, iy + dy
                if not (0 <= x < nx and 0 <= y < ny and free[y, x]):
                    continue
                if dx and dy and not corner_cutting and not (free[iy, x] and free[y, ix]):
                    continue
                rows.append(iy * nx + ix)
                cols.append(y * nx + x)
                w.append(math.hypot(dx, dy) * grid.resolution)
    graph = coo_matrix((w, (rows, cols)), shape=(nx * ny, nx * ny)).tocsr()
    d = dijkstra(graph, directed=True, indices=start[1] * nx + start[0])
    return d.reshape(ny, nx)


@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("corner_cutting", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_agrees_with_reference_dijkstra(connectivity, corner_cutting, seed):
    rng = np.random.default_rng(seed)
    ny, nx = int(rng.integers(8, 16)), int(rng.integers(8, 16))
    grid = OccupancyGrid(rng.random((ny, nx)) < 0.3, float(rng.uniform(0.05, 2.0)))
    free_cells = np.argwhere(~grid.occupied)[:, ::-1]
    heuristics = ["octile", "euclidean", "chebyshev", "zero"]
    if connectivity == 4:
        heuristics.append("manhattan")
    for q in range(6):
        start = tuple(int(v) for v in free_cells[rng.integers(len(free_cells))])
        ref = _reference_costs(grid, start, connectivity, corner_cutting)
        for goal in free_cells[rng.choice(len(free_cells), size=5)]:
            goal = (int(goal[0]), int(goal[1]))
            h = heuristics[q % len(heuristics)]
            kw = dict(connectivity=connectivity, corner_cutting=corner_cutting, heuristic=h)
            if np.isinf(ref[goal[1], goal[0]]):
                with pytest.raises(NoPathError):
                    astar(grid, start, goal, **kw)
                continue
            res = astar(grid, start, goal, **kw)
            assert res.cost_m == pytest.approx(ref[goal[1], goal[0]], rel=1e-12, abs=1e-12)
            _check_path(grid, res, start, goal, connectivity, corner_cutting)


def test_heap_growth_keeps_the_answer():
    rng = np.random.default_rng(5)
    grid = OccupancyGrid(rng.random((60, 60)) < 0.2, 1.0)
    grid = grid.with_occupied(grid.occupied & ~np.eye(60, dtype=bool))  # keep a corridor
    planner = AStarPlanner(grid)
    expected = planner.plan((0, 0), (59, 59), heuristic="zero")
    small = AStarPlanner(grid)
    small._alloc_heap(2)  # force several regrowths
    res = small.plan((0, 0), (59, 59), heuristic="zero")
    assert res.cost_m == expected.cost_m
    np.testing.assert_array_equal(res.cells, expected.cells)
    assert small._hf.shape[0] > 2


# ---------------------------------------------------------------------- errors and warnings


def test_endpoint_errors_name_which_and_cell():
    grid = _grid(["...", ".#.", "..."])
    with pytest.raises(InvalidEndpointError, match=r"start cell \(3, 0\) is outside") as info:
        astar(grid, (3, 0), (0, 0))
    assert info.value.which == "start" and info.value.reason == "outside"
    assert isinstance(info.value, InvalidInputError)
    with pytest.raises(InvalidEndpointError, match=r"goal cell \(1, 1\) is on an occupied"):
        astar(grid, (0, 0), (1, 1))
    with pytest.raises(InvalidEndpointError, match="goal cell"):
        astar(grid, (0, 0), (0, -1))
    with pytest.raises(InvalidInputError, match="cell"):
        astar(grid, "ab", (0, 0))
    with pytest.raises(InvalidInputError, match="ints"):
        astar(grid, (0.5, 0), (0, 0))
    assert astar(grid, np.array([0.0, 0.0]), (np.int64(2), 2)).cost_m == pytest.approx(4.0)


def test_no_path_error_names_start_and_goal():
    grid = _grid(["..#..", "..#..", "..#.."])
    with pytest.raises(NoPathError, match=r"start cell \(0, 1\) to goal cell \(4, 2\)") as info:
        astar(grid, (0, 1), (4, 2))
    assert isinstance(info.value, WbcError)
    assert info.value.start == (0, 1) and info.value.goal == (4, 2)
    assert info.value.nodes_expanded == 6  # the whole left region


def test_bad_options():
    grid = OccupancyGrid.empty((1.0, 1.0), 0.5)
    with pytest.raises(UnknownNameError, match="octile"):
        astar(grid, (0, 0), (1, 1), heuristic="diagonal")
    with pytest.raises(InvalidInputError, match="4 or 8"):
        astar(grid, (0, 0), (1, 1), connectivity=6)


def test_inadmissible_heuristic_warns():
    grid = OccupancyGrid.empty((5.0, 5.0), 1.0)
    with pytest.warns(InadmissibleHeuristicWarning, match="manhattan"):
        astar(grid, (0, 0), (4, 3), heuristic="manhattan")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for h in HEURISTICS:
            astar(grid, (0, 0), (4, 3), connectivity=4, heuristic=h)
        for h in ("euclidean", "octile", "chebyshev", "zero"):
            astar(grid, (0, 0), (4, 3), connectivity=8, heuristic=h)


# ---------------------------------------------------------------------- determinism, extras


def test_deterministic_paths_and_explored_cells():
    rng = np.random.default_rng(11)
    grid = OccupancyGrid(rng.random((30, 30)) < 0.25, 1.0)
    grid = grid.with_occupied(grid.occupied & ~np.eye(30, dtype=bool))
    a = astar(grid, (0, 0), (29, 29), record_explored=True)
    b = astar(grid, (0, 0), (29, 29), record_explored=True)
    c = AStarPlanner(OccupancyGrid(grid.occupied, 1.0)).plan((0, 0), (29, 29), record_explored=True)
    for other in (b, c):
        np.testing.assert_array_equal(a.cells, other.cells)
        np.testing.assert_array_equal(a.explored, other.explored)
        assert a.nodes_expanded == other.nodes_expanded
    assert a.explored.shape == (a.nodes_expanded, 2)
    assert tuple(a.explored[0]) == (0, 0)
    assert len({tuple(e) for e in a.explored}) == a.nodes_expanded
    assert not grid.occupied[a.explored[:, 1], a.explored[:, 0]].any()
    assert astar(grid, (0, 0), (29, 29)).explored is None


def test_tie_breaking_prefers_deeper_nodes():
    # On an open grid with the exact heuristic every node on a shortest path ties in f; preferring
    # higher g walks straight to the goal and expands only the path.
    grid = OccupancyGrid.empty((30.0, 30.0), 1.0)
    res = astar(grid, (0, 0), (29, 0), connectivity=4, heuristic="manhattan")
    assert res.nodes_expanded == 29
    np.testing.assert_array_equal(res.cells[:, 1], 0)


def test_plan_world():
    grid = OccupancyGrid.empty((2.0, 2.0), 0.1, origin_xy=(-1.0, -1.0)).with_rectangle(
        (0.0, 0.0), (0.2, 1.6)
    )
    res = plan_world(grid, (-0.5, 0.03), (0.52, 0.0))
    assert tuple(res.cells[0]) == grid.world_to_cell((-0.5, 0.03))
    assert tuple(res.cells[-1]) == grid.world_to_cell((0.52, 0.0))
    _check_path(grid, res, res.cells[0], res.cells[-1])
    assert res.cost_m > 1.5  # must go around the wall (|y| <= 0.8)
    with pytest.raises(InvalidEndpointError, match="goal") as info:
        plan_world(grid, (-0.5, 0.0), (1.5, 0.0))
    assert info.value.which == "goal"
    with pytest.raises(InvalidEndpointError, match="start.*occupied"):
        plan_world(grid, (0.05, 0.0), (0.5, 0.0))


def test_compare_heuristics_and_plot(tmp_path):
    grid = _grid(
        [
            "..........",
            "..######..",
            "........#.",
            ".#####..#.",
            "..........",
        ]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the helper must not warn
        rows = compare_heuristics(grid, (0, 2), (9, 0))
    assert [(r.connectivity, r.heuristic) for r in rows] == [
        (c, h) for c in (4, 8) for h in ("manhattan", "euclidean", "octile", "zero")
    ]
    by = {(r.connectivity, r.heuristic): r for r in rows}
    assert not by[8, "manhattan"].admissible and by[4, "manhattan"].admissible
    for conn in (4, 8):
        ref = _reference_costs(grid, (0, 2), conn, False)[0, 9]
        for h in ("euclidean", "octile", "zero"):
            assert by[conn, h].cost_m == pytest.approx(ref, rel=1e-12)
            assert by[conn, h].nodes_expanded <= by[conn, "zero"].nodes_expanded
    assert by[4, "manhattan"].cost_m == pytest.approx(
        _reference_costs(grid, (0, 2), 4, False)[0, 9]
    )
    for r in rows:
        assert r.result.explored is not None and r.nodes_expanded == len(r.result.explored)
    out = tmp_path / "cmp.png"
    plot_comparison(grid, rows, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------- MovingAI optimality


def _scen_files():
    return sorted(MOVINGAI.rglob("*.scen")) if MOVINGAI.is_dir() else []


@pytest.mark.skipif(not MOVINGAI.is_dir(), reason="shared MovingAI benchmark data not present")
@pytest.mark.parametrize("scen", _scen_files(), ids=lambda p: p.name)
def test_movingai_sample_is_optimal(scen):
    problems = load_movingai_scen(scen)
    grid = load_movingai_map(scen.parent / problems[0].map_name)
    assert (grid.nx, grid.ny) == (problems[0].width, problems[0].height)
    rng = np.random.default_rng(2024)
    # 30 problems across buckets: one bucket-sorted stratum each.
    order = sorted(range(len(problems)), key=lambda i: problems[i].bucket)
    strata = np.array_split(np.array(order), 30)
    picks = [int(rng.choice(s)) for s in strata if len(s)]
    bad = []
    for i in picks:
        p = problems[i]
        res = astar(grid, p.start, p.goal)
        if abs(res.cost_m - p.optimal) > 1e-4 * max(1.0, p.optimal):
            bad.append((i, p.start, p.goal, res.cost_m, p.optimal))
    assert not bad
