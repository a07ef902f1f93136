"""Occupancy grids: geometry, obstacles, inflation, distance field and map-file loaders."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from wbc.errors import InvalidInputError
from wbc.planning.grid import (
    CellOutsideGridError,
    MapFormatWarning,
    OccupancyGrid,
    load_movingai_map,
    load_movingai_scen,
    load_ros_map,
)

# ---------------------------------------------------------------------- geometry


def test_empty_grid_size_and_shape():
    grid = OccupancyGrid.empty((10.0, 5.0), 0.05, origin_xy=(-2.0, 1.0))
    assert grid.shape == (100, 200)
    assert (grid.nx, grid.ny) == (200, 100)
    assert not grid.occupied.any()
    np.testing.assert_allclose(grid.size_xy_m, [10.0, 5.0])
    # A size that is not a whole number of cells rounds up.
    assert OccupancyGrid.empty((1.01, 1.0), 0.1).nx == 11


def test_world_cell_round_trip():
    grid = OccupancyGrid.empty((4.0, 3.0), 0.25, origin_xy=(-1.5, 2.0))
    rng = np.random.default_rng(3)
    for _ in range(200):
        ix, iy = int(rng.integers(grid.nx)), int(rng.integers(grid.ny))
        p = grid.cell_to_world(ix, iy)
        np.testing.assert_allclose(p, [-1.5 + (ix + 0.5) * 0.25, 2.0 + (iy + 0.5) * 0.25])
        assert grid.world_to_cell(p) == (ix, iy)
        # Any point strictly inside the cell maps back to it.
        q = p + rng.uniform(-0.1249, 0.1249, size=2)
        assert grid.world_to_cell(q) == (ix, iy)
    # The corner of cell (0, 0) is the origin; a border point belongs to the higher index.
    assert grid.world_to_cell((-1.5, 2.0)) == (0, 0)
    assert grid.world_to_cell((-1.25, 2.25)) == (1, 1)
    cells = np.array([[0, 0], [3, 5]])
    np.testing.assert_allclose(
        grid.cells_to_world(cells), [grid.cell_to_world(0, 0), grid.cell_to_world(3, 5)]
    )


def test_world_to_cell_outside_raises():
    grid = OccupancyGrid.empty((2.0, 1.0), 0.5)
    assert grid.contains_world((1.99, 0.99))
    for p in [(2.0, 0.5), (-0.01, 0.5), (0.5, 1.0), (0.5, -1e-9)]:
        assert not grid.contains_world(p)
        assert not grid.is_free_world(p)
        with pytest.raises(CellOutsideGridError, match="outside the grid") as info:
            grid.world_to_cell(p)
        assert isinstance(info.value, InvalidInputError)
    with pytest.raises(InvalidInputError):
        grid.world_to_cell((np.nan, 0.0))


def test_free_queries_and_immutability():
    occ = np.zeros((3, 4), dtype=bool)
    occ[1, 2] = True  # iy = 1, ix = 2
    grid = OccupancyGrid(occ, 1.0)
    occ[0, 0] = True  # the grid keeps its own copy
    assert grid.is_free_cell(0, 0)
    assert not grid.is_free_cell(2, 1)
    assert grid.is_free_cell(1, 2)
    assert not grid.is_free_cell(4, 0) and not grid.is_free_cell(0, -1)
    assert grid.contains_cell(3, 2) and not grid.contains_cell(3, 3)
    assert not grid.is_free_world((2.5, 1.5))
    with pytest.raises(ValueError):
        grid.occupied[0, 0] = True
    with pytest.raises(InvalidInputError):
        OccupancyGrid(np.zeros((2, 2), bool), 0.0)
    with pytest.raises(InvalidInputError):
        OccupancyGrid(np.zeros(4, bool), 1.0)


# ---------------------------------------------------------------------- obstacles


def _clip_area(poly: np.ndarray, xmin, xmax, ymin, ymax) -> float:
    """Area of a convex polygon clipped to an axis-aligned box (Sutherland-Hodgman)."""
    pts = [tuple(p) for p in poly]
    for axis, bound, keep_less in (
        (0, xmax, True),
        (0, xmin, False),
        (1, ymax, True),
        (1, ymin, False),
    ):
        out = []
        for i in range(len(pts)):
            a, b = pts[i], pts[(i + 1) % len(pts)]
            ina = a[axis] <= bound if keep_less else a[axis] >= bound
            inb = b[axis] <= bound if keep_less else b[axis] >= bound
            if ina:
                out.append(a)
            if ina != inb:
                t = (bound - a[axis]) / (b[axis] - a[axis])
                out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
        pts = out
        if not pts:
            return 0.0
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    return 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))


def test_axis_aligned_rectangle_marks_exact_cells():
    grid = OccupancyGrid.empty((3.0, 3.0), 0.5)
    new = grid.with_rectangle((1.0, 1.5), (1.0, 0.5))  # x in [0.5, 1.5], y in [1.25, 1.75]
    assert not grid.occupied.any(), "the original grid must not change"
    expected = np.zeros(grid.shape, bool)
    expected[2:4, 1:3] = True  # iy 2..3 (y 1.0..2.0), ix 1..2 (x 0.5..1.5); edges don't count
    np.testing.assert_array_equal(new.occupied, expected)
    assert new.add_rectangle((1.0, 1.5), (1.0, 0.5)).occupied.sum() == expected.sum()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rotated_rectangle_matches_exact_overlap(seed):
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid.empty((4.0, 3.0), 0.2, origin_xy=(-1.0, -0.5))
    for _ in range(4):
        c = rng.uniform([-0.5, 0.0], [2.5, 2.0])
        size = rng.uniform(0.05, 1.5, size=2)
        yaw = float(rng.uniform(-math.pi, math.pi))
        new = grid.with_rectangle(c, size, yaw)
        ca, sa = math.cos(yaw), math.sin(yaw)
        corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * size / 2
        poly = c + corners @ np.array([[ca, sa], [-sa, ca]])
        for iy in range(grid.ny):
            for ix in range(grid.nx):
                x0, y0 = grid.origin_xy + np.array([ix, iy]) * grid.resolution
                area = _clip_area(poly, x0, x0 + 0.2, y0, y0 + 0.2)
                assert new.occupied[iy, ix] == (area > 1e-9), (ix, iy, area)


def test_circle_matches_distance_to_cell_square():
    grid = OccupancyGrid.empty((3.0, 3.0), 0.1)
    c, r = np.array([1.23, 1.71]), 0.47
    new = grid.add_circle(c, r)
    xs, ys = grid.cell_centres()
    qx = np.maximum(np.abs(xs - c[0]) - 0.05, 0.0)
    qy = np.maximum(np.abs(ys - c[1]) - 0.05, 0.0)
    np.testing.assert_array_equal(new.occupied, np.hypot(qx, qy) < r)
    # Every cell whose centre is in the disc is marked; a tiny disc still blocks its cell.
    assert new.occupied[np.hypot(xs - c[0], ys - c[1]) <= r].all()
    tiny = grid.with_circle((0.55, 0.55), 0.01)
    assert tiny.occupied.sum() == 1 and tiny.occupied[5, 5]
    # Shapes fully outside the grid change nothing.
    assert grid.with_circle((10.0, 10.0), 1.0) is grid


# ---------------------------------------------------------------------- inflation


def _brute_distance(grid: OccupancyGrid) -> np.ndarray:
    xs, ys = grid.cell_centres()
    occ = np.argwhere(grid.occupied)
    if len(occ) == 0:
        return np.full(grid.shape, np.inf)
    ox = xs[occ[:, 0], occ[:, 1]]
    oy = ys[occ[:, 0], occ[:, 1]]
    d = np.hypot(xs[..., None] - ox, ys[..., None] - oy)
    return d.min(axis=-1)


def test_inflation_rule_single_cell():
    occ = np.zeros((9, 9), bool)
    occ[4, 4] = True
    grid = OccupancyGrid(occ, 0.1)
    # radius = 1 cell: the 4 edge neighbours; sqrt(2) cells: the full 3x3 block (<= is inclusive).
    assert grid.inflate(0.1).occupied.sum() == 5
    assert grid.inflate(0.1 * math.sqrt(2)).occupied.sum() == 9
    assert grid.inflate(0.0999).occupied.sum() == 1
    assert grid.inflate(0.2).occupied.sum() == 13  # + the 4 cells two steps away
    np.testing.assert_array_equal(grid.inflate(0.0).occupied, occ)
    with pytest.raises(InvalidInputError):
        grid.inflate(-0.1)


@pytest.mark.parametrize("seed", [0, 1])
def test_distance_field_and_inflation_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid(rng.random((13, 17)) < 0.08, 0.05, origin_xy=(1.0, -2.0))
    d = grid.distance_field()
    np.testing.assert_allclose(d, _brute_distance(grid), atol=1e-12)
    assert np.all(d[grid.occupied] == 0.0)
    for r in (0.05, 0.07, 0.1, 0.23):
        np.testing.assert_array_equal(grid.inflate(r).occupied, _brute_distance(grid) <= r + 1e-12)


def test_distance_field_of_empty_grid_is_infinite():
    assert np.all(np.isinf(OccupancyGrid.empty((1.0, 1.0), 0.1).distance_field()))
    assert not OccupancyGrid.empty((1.0, 1.0), 0.1).inflate(0.5).occupied.any()


# ---------------------------------------------------------------------- ROS map_server


# A 3 (wide) x 2 (high) image. Row 0 (top): black, white, mid-grey; row 1: white, white, black.
_PIXELS = np.array([[0, 255, 128], [255, 254, 0]])


def _write_pgm(path, pixels, binary=True, maxval=255, comment=True):
    h, w = pixels.shape
    head = f"P{5 if binary else 2}\n" + ("# made by a test\n" if comment else "")
    head += f"{w} {h}\n{maxval}\n"
    if binary:
        dtype = ">u2" if maxval > 255 else np.uint8
        path.write_bytes(head.encode() + pixels.astype(dtype).tobytes())
    else:
        body = "\n".join(" ".join(str(v) for v in row) for row in pixels)
        path.write_text(head + body + "\n")


def _write_yaml(path, image, negate=0, occ=0.65, free=0.196, origin=(-1.0, 2.0, 0.0)):
    path.write_text(
        f"image: {image}\nresolution: 0.05\norigin: [{origin[0]}, {origin[1]}, {origin[2]}]\n"
        f"negate: {negate}\noccupied_thresh: {occ}\nfree_thresh: {free}\n"
    )


@pytest.mark.parametrize("binary", [True, False])
def test_ros_map_thresholds_and_flip(tmp_path, binary):
    _write_pgm(tmp_path / "m.pgm", _PIXELS, binary=binary)
    _write_yaml(tmp_path / "map.yaml", "m.pgm")
    grid = load_ros_map(tmp_path / "map.yaml")
    assert grid.shape == (2, 3)
    assert grid.resolution == 0.05
    np.testing.assert_allclose(grid.origin_xy, [-1.0, 2.0])
    # p = (255 - v) / 255: black -> 1 (occupied), white -> 0 (free), 128 -> 0.498 (unknown).
    # Image row 0 is the top, i.e. iy = 1.
    top = [True, False, True]  # black occupied, white free, grey unknown -> occupied
    bottom = [False, False, True]
    np.testing.assert_array_equal(grid.occupied, [bottom, top])
    assert not grid.is_free_world((-1.0 + 0.025, 2.0 + 0.075))  # top-left pixel: black
    # Unknown as free on request.
    grid2 = load_ros_map(tmp_path / "map.yaml", unknown_is_occupied=False)
    np.testing.assert_array_equal(grid2.occupied, [bottom, [True, False, False]])


def test_ros_map_negate_and_custom_thresholds(tmp_path):
    _write_pgm(tmp_path / "m.pgm", _PIXELS)
    _write_yaml(tmp_path / "neg.yaml", "m.pgm", negate=1)
    # negate: p = v / 255, so white is occupied and black free; grey (0.502) unknown.
    np.testing.assert_array_equal(
        load_ros_map(tmp_path / "neg.yaml").occupied,
        [[True, True, False], [False, True, True]],
    )
    # Thresholds decide grey: occupied_thresh 0.45 makes p = 0.498 occupied; 0.55 leaves it unknown.
    _write_yaml(tmp_path / "t1.yaml", "m.pgm", occ=0.45, free=0.3)
    _write_yaml(tmp_path / "t2.yaml", "m.pgm", occ=0.55, free=0.51)
    assert load_ros_map(tmp_path / "t1.yaml").occupied[1, 2]
    g2 = load_ros_map(tmp_path / "t2.yaml", unknown_is_occupied=False)
    assert not g2.occupied[1, 2]  # p = 0.498 < free_thresh 0.51 -> free


def test_ros_map_16_bit_and_errors(tmp_path):
    _write_pgm(tmp_path / "m16.pgm", _PIXELS * 257, maxval=65535, comment=False)
    _write_yaml(tmp_path / "m16.yaml", "m16.pgm")
    _write_pgm(tmp_path / "m.pgm", _PIXELS)
    _write_yaml(tmp_path / "m.yaml", "m.pgm")
    np.testing.assert_array_equal(
        load_ros_map(tmp_path / "m16.yaml").occupied, load_ros_map(tmp_path / "m.yaml").occupied
    )
    _write_yaml(tmp_path / "yaw.yaml", "m.pgm", origin=(0.0, 0.0, 0.3))
    with pytest.warns(MapFormatWarning, match="yaw"):
        load_ros_map(tmp_path / "yaw.yaml")
    (tmp_path / "bad.yaml").write_text("image: m.pgm\nresolution: 0.05\n")
    with pytest.raises(InvalidInputError, match="origin"):
        load_ros_map(tmp_path / "bad.yaml")
    _write_yaml(tmp_path / "missing.yaml", "nope.pgm")
    with pytest.raises(InvalidInputError, match="image not found"):
        load_ros_map(tmp_path / "missing.yaml")
    (tmp_path / "x.pgm").write_bytes(b"P6\n1 1\n255\n\x00\x00\x00")
    _write_yaml(tmp_path / "p6.yaml", "x.pgm")
    with pytest.raises(InvalidInputError, match="P2, P5"):
        load_ros_map(tmp_path / "p6.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_ros_map(tmp_path / "m.yaml")


# ---------------------------------------------------------------------- MovingAI


def test_movingai_map_crlf_and_terrain(tmp_path):
    text = "type octile\r\nheight 3\r\nwidth 4\r\nmap\r\n.@T.\r\nGSW.\r\n..O.\r\n"
    (tmp_path / "m.map").write_bytes(text.encode())
    grid = load_movingai_map(tmp_path / "m.map")
    assert grid.shape == (3, 4) and grid.resolution == 1.0
    np.testing.assert_allclose(grid.origin_xy, [0.0, 0.0])
    # x = column, y = row (row 0 first).
    expected = [
        [False, True, True, False],
        [False, False, True, False],
        [False, False, True, False],
    ]
    np.testing.assert_array_equal(grid.occupied, expected)
    assert grid.is_free_cell(0, 1) and not grid.is_free_cell(1, 0)
    # Same content with LF gives the same grid.
    (tmp_path / "lf.map").write_text(text.replace("\r\n", "\n"))
    np.testing.assert_array_equal(load_movingai_map(tmp_path / "lf.map").occupied, expected)


def test_movingai_map_errors(tmp_path):
    (tmp_path / "short.map").write_text("type octile\nheight 3\nwidth 2\nmap\n..\n..\n")
    with pytest.raises(InvalidInputError, match="expected 3 map rows"):
        load_movingai_map(tmp_path / "short.map")
    (tmp_path / "narrow.map").write_text("type octile\nheight 1\nwidth 3\nmap\n..\n")
    with pytest.raises(InvalidInputError, match="width 3"):
        load_movingai_map(tmp_path / "narrow.map")
    with pytest.raises(InvalidInputError, match="not found"):
        load_movingai_map(tmp_path / "none.map")


def test_movingai_scen_versions_and_old_format(tmp_path):
    new = "version 1\n3\tden.map\t65\t81\t1\t2\t3\t4\t12.48528137\n"
    (tmp_path / "a.scen").write_text(new)
    (tmp_path / "b.scen").write_bytes(
        new.replace("version 1", "version 1.0").replace("\n", "\r\n").encode()
    )
    old = "version 1\n1\tmaps/random/random512-10-0.map\t512\t512\t299\t465\t305\t461\t7.65685\n"
    (tmp_path / "c.scen").write_text(old)
    for name in ("a.scen", "b.scen"):
        (p,) = load_movingai_scen(tmp_path / name)
        assert (p.bucket, p.map_name, p.width, p.height) == (3, "den.map", 65, 81)
        assert p.start == (1, 2) and p.goal == (3, 4)
        assert p.optimal == pytest.approx(12.48528137, abs=0)
    (p,) = load_movingai_scen(tmp_path / "c.scen")
    assert p.map_name == "random512-10-0.map"
    assert (p.sx, p.sy, p.gx, p.gy, p.optimal) == (299, 465, 305, 461, 7.65685)
    (tmp_path / "v2.scen").write_text("version 2\n")
    with pytest.raises(InvalidInputError, match="valid: 1, 1.0"):
        load_movingai_scen(tmp_path / "v2.scen")
    (tmp_path / "bad.scen").write_text("version 1\n1\tm.map\t5\t5\t1\t1\n")
    with pytest.raises(InvalidInputError, match="9 fields"):
        load_movingai_scen(tmp_path / "bad.scen")
