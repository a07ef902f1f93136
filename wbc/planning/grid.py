"""2-D occupancy grids for planning the base: construction, obstacles, inflation and map files.

Conventions (used by every function here and by :mod:`wbc.planning.astar`):

* ``occupied`` is a boolean array of shape ``(ny, nx)`` indexed ``occupied[iy, ix]``;
  ``True`` means the cell may not be entered.
* The grid lies in the ``world`` frame (REP-103: x forward, y left). ``origin_xy`` is the
  world (x, y) of the outer corner of cell (0, 0) and ``resolution`` the side of a square cell
  in [m]. Cell (ix, iy) covers ``origin + [ix, ix+1) x [iy, iy+1) * resolution`` and its centre
  is ``origin + (ix + 0.5, iy + 0.5) * resolution``, so ix grows with world x and iy with world y.
* Grids are immutable: the array is copied and made read-only on construction, and every
  modifier (``with_rectangle``, ``with_circle``, ``inflate``) returns a new grid.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy import ndimage

from wbc.checks import finite_scalar, finite_vector
from wbc.errors import InvalidInputError, WbcError

__all__ = [
    "CellOutsideGridError",
    "MapFormatWarning",
    "MovingAIProblem",
    "OccupancyGrid",
    "cells_to_polyline",
    "load_movingai_map",
    "load_movingai_scen",
    "load_ros_map",
    "segment_is_free",
]

# Relative slack [cells] in geometric tests so that shapes lying exactly on cell borders
# rasterise the same way regardless of floating-point rounding.
_EPS_CELLS = 1e-9


class CellOutsideGridError(InvalidInputError):
    """A world point or a cell index lies outside the grid.

    Attributes:
        cell: The offending cell ``(ix, iy)`` (possibly outside the index range).
        shape_xy: ``(nx, ny)`` of the grid.
    """

    def __init__(self, message: str, cell: tuple[int, int], shape_xy: tuple[int, int]):
        super().__init__(message)
        self.cell = cell
        self.shape_xy = shape_xy


class MapFormatWarning(UserWarning):
    """A map file holds something the grid cannot represent and was ignored (e.g. origin yaw)."""


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An immutable, axis-aligned 2-D occupancy grid in the world frame.

    Args:
        occupied: Boolean array ``(ny, nx)``, ``occupied[iy, ix]`` is ``True`` for blocked cells.
            It is copied and stored read-only.
        resolution: Side of a square cell in [m], > 0.
        origin_xy: World (x, y) in [m] of the corner of cell (0, 0) (its lowest x and y).

    Equality is identity (``eq=False``), so grids can be used as dictionary keys; compare
    ``occupied`` arrays explicitly when you need value equality.
    """

    occupied: np.ndarray
    resolution: float
    origin_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self) -> None:
        occ = np.asarray(self.occupied)
        if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
            raise InvalidInputError(
                f"occupied must be a non-empty 2-D array (ny, nx), got shape {occ.shape}"
            )
        if occ.dtype != np.bool_:
            if not (np.issubdtype(occ.dtype, np.integer) or occ.dtype == np.bool_):
                raise InvalidInputError(f"occupied must be boolean, got dtype {occ.dtype}")
            occ = occ != 0
        occ = np.array(occ, dtype=bool, copy=True, order="C")
        occ.setflags(write=False)
        res = finite_scalar("resolution [m]", self.resolution)
        if not res > 0.0:
            raise InvalidInputError(f"resolution must be a finite number > 0 [m], got {res}")
        origin = finite_vector("origin_xy (x, y) [m]", self.origin_xy, 2)
        origin.setflags(write=False)
        object.__setattr__(self, "occupied", occ)
        object.__setattr__(self, "resolution", res)
        object.__setattr__(self, "origin_xy", origin)

    # ------------------------------------------------------------------ construction
    @classmethod
    def empty(
        cls,
        size_xy_m: tuple[float, float],
        resolution: float,
        origin_xy: tuple[float, float] = (0.0, 0.0),
    ) -> OccupancyGrid:
        """An all-free grid covering at least ``size_xy_m``.

        Args:
            size_xy_m: Extent (x, y) in [m]; ``nx = ceil(size_x / resolution)`` (a size that is
                a whole number of cells up to 1e-9 cell gives exactly that many cells).
            resolution: Cell side in [m].
            origin_xy: World (x, y) in [m] of the corner of cell (0, 0).
        """
        sx, sy = finite_vector("size_xy_m (x, y) [m]", size_xy_m, 2)
        res = finite_scalar("resolution [m]", resolution)
        if not res > 0.0:
            raise InvalidInputError(f"resolution must be a finite number > 0 [m], got {res}")
        if not (sx > 0.0 and sy > 0.0):
            raise InvalidInputError(f"size_xy_m must be two finite sizes > 0 [m], got {size_xy_m}")
        nx = max(1, math.ceil(sx / res - _EPS_CELLS))
        ny = max(1, math.ceil(sy / res - _EPS_CELLS))
        if nx * ny > MAX_MAP_CELLS:
            raise InvalidInputError(f"size_xy_m {sx:g} x {sy:g} m at resolution {res:g} m is "
                                    f"{nx * ny:,} cells; at most {MAX_MAP_CELLS:,}")
        origin = finite_vector("origin_xy (x, y) [m]", origin_xy, 2)
        return cls(np.zeros((ny, nx), dtype=bool), res, origin)

    def with_occupied(self, occupied: np.ndarray) -> OccupancyGrid:
        """A grid with the same geometry (resolution, origin) and another ``occupied`` array."""
        occupied = np.asarray(occupied)
        if occupied.shape != self.shape:
            raise InvalidInputError(
                f"occupied must have the grid's shape {self.shape}, got {occupied.shape}"
            )
        return OccupancyGrid(occupied, self.resolution, self.origin_xy)

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``, the shape of ``occupied``."""
        return self.occupied.shape

    @property
    def nx(self) -> int:
        """Number of cells along world x."""
        return self.occupied.shape[1]

    @property
    def ny(self) -> int:
        """Number of cells along world y."""
        return self.occupied.shape[0]

    @property
    def size_xy_m(self) -> np.ndarray:
        """Extent (x, y) of the grid in [m]: ``(nx, ny) * resolution``."""
        return np.array([self.nx, self.ny], dtype=float) * self.resolution

    def contains_cell(self, ix: int, iy: int) -> bool:
        """``True`` when ``0 <= ix < nx`` and ``0 <= iy < ny``."""
        if not all(isinstance(i, (int, np.integer)) and not isinstance(i, bool)
                   for i in (ix, iy)):
            raise InvalidInputError(f"a cell (ix, iy) must be two integers, got ({ix!r}, {iy!r})")
        return 0 <= ix < self.nx and 0 <= iy < self.ny

    def contains_world(self, p_world_xy) -> bool:
        """``True`` when the world point (x, y) [m] lies in a cell of the grid."""
        ix, iy = self._cell_of(p_world_xy)
        return self.contains_cell(ix, iy)

    def _cell_of(self, p_world_xy) -> tuple[int, int]:
        try:
            p = np.asarray(p_world_xy, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            p = np.zeros(0)
        if p.shape[0] < 2 or not np.all(np.isfinite(p[:2])):
            raise InvalidInputError(f"a world point must be finite (x, y) [m], got {p_world_xy!r}")
        c = np.floor((p[:2] - self.origin_xy) / self.resolution)
        return int(c[0]), int(c[1])

    def world_to_cell(self, p_world_xy) -> tuple[int, int]:
        """The cell ``(ix, iy)`` containing a world point.

        ``ix = floor((x - origin_x) / resolution)``, likewise for iy. Points on a border between
        cells belong to the cell with the higher index.

        Args:
            p_world_xy: (x, y) in [m] in the world frame (extra trailing entries, e.g. z or yaw,
                are ignored).

        Raises:
            CellOutsideGridError: The point lies outside the grid (use :meth:`contains_world`
                to test first).
        """
        ix, iy = self._cell_of(p_world_xy)
        if not self.contains_cell(ix, iy):
            lo = self.origin_xy
            hi = self.origin_xy + self.size_xy_m
            raise CellOutsideGridError(
                f"world point {tuple(np.asarray(p_world_xy, float)[:2].tolist())} [m] is outside"
                f" the grid, which spans x in [{lo[0]:g}, {hi[0]:g}) and y in"
                f" [{lo[1]:g}, {hi[1]:g}) [m]",
                (ix, iy),
                (self.nx, self.ny),
            )
        return ix, iy

    def cell_to_world(self, ix: int, iy: int) -> np.ndarray:
        """World (x, y) [m] of the centre of cell (ix, iy): ``origin + (i + 0.5) * resolution``.

        This is the affine map of the grid; it is defined (and not checked) for indices outside
        the grid too.
        """
        cell = finite_vector("cell (ix, iy)", (ix, iy), 2)
        return self.origin_xy + (cell + 0.5) * self.resolution

    def cells_to_world(self, cells_xy: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`cell_to_world`: ``(N, 2)`` int cells (ix, iy) -> ``(N, 2)`` [m]."""
        cells = np.asarray(cells_xy)
        return self.origin_xy + (cells.astype(float) + 0.5) * self.resolution

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """World x and y [m] of every cell centre, two ``(ny, nx)`` arrays."""
        x = self.origin_xy[0] + (np.arange(self.nx) + 0.5) * self.resolution
        y = self.origin_xy[1] + (np.arange(self.ny) + 0.5) * self.resolution
        return np.meshgrid(x, y)

    def is_free_cell(self, ix: int, iy: int) -> bool:
        """``True`` when the cell is inside the grid and not occupied (outside is blocked)."""
        return self.contains_cell(ix, iy) and not bool(self.occupied[iy, ix])

    def is_free_world(self, p_world_xy) -> bool:
        """``True`` when the world point (x, y) [m] lies in a free cell of the grid."""
        ix, iy = self._cell_of(p_world_xy)
        return self.is_free_cell(ix, iy)

    # ------------------------------------------------------------------ obstacles
    def with_rectangle(self, center_xy, size_xy, yaw: float = 0.0) -> OccupancyGrid:
        """A new grid with a (possibly rotated) rectangle marked occupied.

        A cell becomes occupied when its square and the rectangle overlap with positive area
        (separating-axis test on the two convex polygons; touching along an edge or at a corner
        does not count). This is conservative: an obstacle smaller than a cell still blocks the
        cells it overlaps.

        Args:
            center_xy: World (x, y) [m] of the rectangle's centre.
            size_xy: Side lengths (along the rectangle's own x and y axes) [m], >= 0.
            yaw: Rotation of the rectangle about world z [rad] (counter-clockwise).
        """
        c = finite_vector("with_rectangle: center_xy (x, y) [m]", center_xy, 2)
        half = 0.5 * finite_vector("with_rectangle: size_xy [m]", size_xy, 2)
        if np.any(half < 0):
            raise InvalidInputError(f"with_rectangle: size_xy must be >= 0 [m], got {size_xy!r}")
        yaw = finite_scalar("with_rectangle: yaw [rad]", yaw)
        ca, sa = math.cos(yaw), math.sin(yaw)
        # Circumscribed radius bounds the cells to test.
        reach = float(np.hypot(*half))
        sub, ys, xs = self._window(c, reach)
        if sub is None:
            return self
        hr = 0.5 * self.resolution
        eps = _EPS_CELLS * self.resolution
        dx = xs - c[0]
        dy = ys - c[1]
        # Axes of the cell (world x, y): the rectangle's projection half-extent on world x is
        # |ca|*hx + |sa|*hy, on world y |sa|*hx + |ca|*hy.
        ext_x = abs(ca) * half[0] + abs(sa) * half[1]
        ext_y = abs(sa) * half[0] + abs(ca) * half[1]
        overlap = (np.abs(dx) < ext_x + hr - eps) & (np.abs(dy) < ext_y + hr - eps)
        # Axes of the rectangle: the cell's projection half-extent is hr*(|ca| + |sa|).
        cell_ext = hr * (abs(ca) + abs(sa))
        u = ca * dx + sa * dy
        v = -sa * dx + ca * dy
        overlap &= (np.abs(u) < half[0] + cell_ext - eps) & (np.abs(v) < half[1] + cell_ext - eps)
        return self._with_marked(sub, overlap)

    def with_circle(self, center_xy, radius: float) -> OccupancyGrid:
        """A new grid with a disc marked occupied.

        A cell becomes occupied when the distance from the disc's centre to the cell's square is
        smaller than ``radius`` (positive-area overlap, as in :meth:`with_rectangle`).

        Args:
            center_xy: World (x, y) [m] of the centre.
            radius: Radius in [m], >= 0.
        """
        c = finite_vector("with_circle: center_xy (x, y) [m]", center_xy, 2)
        r = finite_scalar("with_circle: radius [m]", radius)
        if r < 0.0:
            raise InvalidInputError(f"with_circle: radius must be >= 0 [m], got {radius!r}")
        sub, ys, xs = self._window(c, r)
        if sub is None:
            return self
        hr = 0.5 * self.resolution
        qx = np.maximum(np.abs(xs - c[0]) - hr, 0.0)
        qy = np.maximum(np.abs(ys - c[1]) - hr, 0.0)
        overlap = np.hypot(qx, qy) < r - _EPS_CELLS * self.resolution
        return self._with_marked(sub, overlap)

    # The names; grids are immutable, so these also return a NEW grid.
    def add_rectangle(self, center_xy, size_xy, yaw: float = 0.0) -> OccupancyGrid:
        """Alias of :meth:`with_rectangle`; returns a new grid (this one is not changed)."""
        return self.with_rectangle(center_xy, size_xy, yaw)

    def add_circle(self, center_xy, radius: float) -> OccupancyGrid:
        """Alias of :meth:`with_circle`; returns a new grid (this one is not changed)."""
        return self.with_circle(center_xy, radius)

    def _window(self, c: np.ndarray, reach: float):
        """Cells whose square may lie within ``reach`` [m] of ``c``: slices and centre coords."""
        lo = np.floor((c - reach - self.origin_xy) / self.resolution).astype(int) - 1
        hi = np.floor((c + reach - self.origin_xy) / self.resolution).astype(int) + 2
        ix0, iy0 = max(lo[0], 0), max(lo[1], 0)
        ix1, iy1 = min(hi[0], self.nx), min(hi[1], self.ny)
        if ix0 >= ix1 or iy0 >= iy1:
            return None, None, None
        xs = self.origin_xy[0] + (np.arange(ix0, ix1) + 0.5) * self.resolution
        ys = self.origin_xy[1] + (np.arange(iy0, iy1) + 0.5) * self.resolution
        return (slice(iy0, iy1), slice(ix0, ix1)), ys[:, None], xs[None, :]

    def _with_marked(self, sub, mask: np.ndarray) -> OccupancyGrid:
        if not mask.any():
            return self
        occ = self.occupied.copy()
        occ[sub] |= mask
        return OccupancyGrid(occ, self.resolution, self.origin_xy)

    # ------------------------------------------------------------------ distances
    @cached_property
    def _distance_field(self) -> np.ndarray:
        if not self.occupied.any():
            d = np.full(self.shape, np.inf)
        else:
            d = ndimage.distance_transform_edt(~self.occupied, sampling=self.resolution)
            d = np.asarray(d, dtype=float)
        d.setflags(write=False)
        return d

    def distance_field(self) -> np.ndarray:
        """Distance [m] from each cell centre to the centre of the nearest occupied cell.

        Exact Euclidean distance transform (``scipy.ndimage.distance_transform_edt``) on the
        cell centres: 0 on occupied cells, ``+inf`` everywhere when no cell is occupied. Space
        outside the grid is not treated as an obstacle. The ``(ny, nx)`` array is computed once
        per grid and returned read-only.
        """
        return self._distance_field

    def inflate(self, radius_m: float) -> OccupancyGrid:
        """A new grid with every obstacle grown by ``radius_m``.

        Rule: a cell is occupied in the result when it is occupied here, or when its centre is
        within ``radius_m`` (``<=``, with a 1e-9-cell slack) of the centre of an occupied cell,
        i.e. ``distance_field() <= radius_m``. Inflating by the robot's radius turns planning for
        a disc robot into planning for a point on cell centres. Space outside the grid is not an
        obstacle.

        Args:
            radius_m: Inflation radius in [m], >= 0 (0 returns an equal grid).
        """
        r = finite_scalar("inflate: radius_m", radius_m)
        if r < 0.0:
            raise InvalidInputError(f"inflation radius must be finite and >= 0 [m], got {radius_m}")
        grown = self.distance_field() <= r + _EPS_CELLS * self.resolution
        return OccupancyGrid(grown | self.occupied, self.resolution, self.origin_xy)


# ---------------------------------------------------------------------- ROS map_server


MAX_MAP_FILE_BYTES = 64 << 20  # [bytes] a map image (a 4000 x 4000 P5 PGM is 16 MB)
MAX_MAP_CELLS = 16_000_000  # pixels of a map image, unless the caller gives a lower bound


def _read_pgm(path: Path, max_cells: int) -> tuple[np.ndarray, int]:
    """Read a P2 (ASCII) or P5 (binary) PGM: pixel values (rows, cols), row 0 = top, and maxval."""
    with path.open("rb") as fh:
        data = fh.read(MAX_MAP_FILE_BYTES + 1)
    if len(data) > MAX_MAP_FILE_BYTES:
        raise InvalidInputError(f"{path}: larger than {MAX_MAP_FILE_BYTES} bytes")
    tokens: list[bytes] = []
    pos = 0
    n = len(data)
    # Header: magic, width, height, maxval, separated by whitespace, '#' comments to line end.
    while len(tokens) < 4:
        while pos < n and data[pos : pos + 1].isspace():
            pos += 1
        if pos >= n:
            raise InvalidInputError(f"{path}: truncated PGM header")
        if data[pos : pos + 1] == b"#":
            while pos < n and data[pos : pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < n and not data[pos : pos + 1].isspace() and data[pos : pos + 1] != b"#":
            pos += 1
        tokens.append(data[start:pos][:32])
    magic = tokens[0]
    if magic not in (b"P2", b"P5"):
        raise InvalidInputError(f"{path}: not a P2/P5 PGM (magic {magic!r}); valid: P2, P5")
    if not all(t.isdigit() for t in tokens[1:4]):
        raise InvalidInputError(f"{path}: bad PGM header {tokens!r}: expected width, height "
                                f"and maxval as integers")
    width, height, maxval = (int(t) for t in tokens[1:4])
    if width < 1 or height < 1 or not 0 < maxval < 65536:
        raise InvalidInputError(f"{path}: bad PGM size/maxval {width}x{height}, {maxval}")
    count = width * height
    if count > max_cells:
        raise InvalidInputError(f"{path}: {width}x{height} pixels; at most {max_cells:,}")
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte after maxval
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        usable = max(0, (n - pos) // dtype.itemsize) * dtype.itemsize
        raw = np.frombuffer(data, dtype=dtype, count=usable // dtype.itemsize, offset=min(pos, n))
        if raw.size < count:
            raise InvalidInputError(f"{path}: PGM has {raw.size} pixels, expected {count}")
        values = raw[:count].astype(float)
    else:
        body = b" ".join(ln.split(b"#")[0] for ln in data[pos:].splitlines()).split()
        if not all(t.isdigit() for t in body[:count]):
            raise InvalidInputError(f"{path}: P2 pixels must be non-negative integers")
        values = np.array([int(t) for t in body[:count]], dtype=float)
        if values.size < count:
            raise InvalidInputError(f"{path}: PGM has {values.size} pixels, expected {count}")
    if np.any(values > maxval):
        raise InvalidInputError(f"{path}: pixel values above the PGM's maxval {maxval}")
    return values.reshape(height, width), maxval


def _read_image(path: Path, max_cells: int) -> tuple[np.ndarray, int]:
    """Grey values (rows, cols) of a map image, row 0 = top, and their maximum value."""
    if path.suffix.lower() == ".pgm":
        return _read_pgm(path, max_cells)
    try:
        from PIL import Image, UnidentifiedImageError
    except ImportError as exc:  # pragma: no cover - pillow comes with matplotlib
        raise InvalidInputError(f"{path}: only PGM maps can be read without Pillow") from exc
    if path.stat().st_size > MAX_MAP_FILE_BYTES:
        raise InvalidInputError(f"{path}: larger than {MAX_MAP_FILE_BYTES} bytes")
    try:
        with Image.open(path) as img:
            if img.width * img.height > max_cells:
                raise InvalidInputError(f"{path}: {img.width}x{img.height} pixels; at most "
                                        f"{max_cells:,}")
            arr = np.asarray(img.convert("L"), dtype=float)
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError) as exc:
        if isinstance(exc, InvalidInputError):
            raise
        raise InvalidInputError(f"{path}: not a readable image: {exc}") from exc
    return arr, 255


def load_ros_map(map_yaml_path: str | os.PathLike, *, unknown_is_occupied: bool = True,
                 max_cells: int = MAX_MAP_CELLS):
    """Load a ROS ``map_server`` map (``map.yaml`` + image) as an :class:`OccupancyGrid`.

    The yaml keys used are ``image`` (path relative to the yaml file; PGM P2/P5 read natively,
    other formats via Pillow), ``resolution`` [m/cell], ``origin`` ``[x, y, yaw]`` (world pose of
    the lower-left pixel's outer corner), ``occupied_thresh``, ``free_thresh``, ``negate`` and
    ``mode`` (``trinary`` (default) and ``scale`` classify alike here; ``raw`` reads the pixel
    value v as an occupancy in percent, p = v / 100, v > 100 unknown). Otherwise, for a pixel of
    value v in an image of maxval M, as in map_server:

        p = (M - v) / M  if negate == 0  else  v / M       (so black = occupied by default)
        occupied  if p > occupied_thresh,  free  if p < free_thresh,  else unknown.

    Unknown cells are treated as occupied (``unknown_is_occupied=True``, the safe choice for
    planning). Image row 0 is the top of the map (highest y), so rows are flipped to make iy grow
    with world y. A non-zero origin yaw cannot be represented by an axis-aligned grid; it is
    ignored with a :class:`MapFormatWarning` (as much of the ROS stack does).

    Args:
        map_yaml_path: The map.yaml (read by :func:`wbc.yaml_io.load_mapping`).
        unknown_is_occupied: Whether unknown pixels block.
        max_cells: Largest accepted image [pixels].

    Raises:
        InvalidInputError: Missing or malformed file, missing key, or a value out of range.
    """
    from wbc.yaml_io import FieldReader, load_mapping

    yaml_path = Path(map_yaml_path)
    meta = load_mapping(yaml_path, lambda message: InvalidInputError(f"{yaml_path}: {message}"),
                        max_bytes=64 << 10)
    r = FieldReader(lambda where, message: InvalidInputError(f"{yaml_path}: {where}: {message}"))
    r.mapping(meta, "", {"image", "resolution", "origin", "occupied_thresh", "free_thresh",
                         "negate", "mode"}, {"image", "resolution", "origin"})
    occ_th = r.number(meta.get("occupied_thresh", 0.65), "occupied_thresh", 0.0, 1.0)
    free_th = r.number(meta.get("free_thresh", 0.196), "free_thresh", 0.0, 1.0)
    negate = meta.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise r.fail("negate", f"expected 0 or 1, got {negate!r}")
    mode = r.string(meta.get("mode", "trinary"), "mode").lower()
    if mode not in ("trinary", "scale", "raw"):
        raise r.fail("mode", f"unknown mode {mode!r}; valid: trinary, scale, raw")
    if not free_th <= occ_th:
        raise r.fail("free_thresh", f"need free_thresh ({free_th}) <= occupied_thresh ({occ_th})")
    resolution = r.positive(meta["resolution"], "resolution", 1.0e3)
    raw_origin = meta["origin"]
    if not isinstance(raw_origin, list) or len(raw_origin) not in (2, 3):
        raise r.fail("origin", f"expected [x, y, yaw], got {raw_origin!r}")
    origin = r.vector(raw_origin, "origin", len(raw_origin), bound=1.0e6)
    if len(origin) == 3 and abs(origin[2]) > 1e-9:
        warnings.warn(
            f"{yaml_path}: origin yaw {origin[2]} rad ignored (the grid is axis-aligned)",
            MapFormatWarning,
            stacklevel=2,
        )
    image_path = Path(r.string(meta["image"], "image", max_len=1024))
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    if not image_path.is_file():
        raise r.fail("image", f"image not found: {image_path}")
    values, maxval = _read_image(image_path, max_cells)  # row 0 = top
    if mode == "raw":
        p = values / 100.0
        unknown_raw = values > 100
    else:
        shade = values / float(maxval)
        p = shade if negate else 1.0 - shade
        unknown_raw = np.zeros(p.shape, dtype=bool)
    occupied = (p > occ_th) & ~unknown_raw
    free = (p < free_th) & ~unknown_raw
    unknown = ~(occupied | free)
    blocked = occupied | (unknown if unknown_is_occupied else np.zeros_like(unknown))
    return OccupancyGrid(np.flipud(blocked), resolution, np.asarray(origin[:2]))


# ---------------------------------------------------------------------- MovingAI benchmark

_MOVINGAI_PASSABLE = frozenset(".GS")


def load_movingai_map(path: str | os.PathLike) -> OccupancyGrid:
    """Load a MovingAI ``.map`` file (``type octile``) as an :class:`OccupancyGrid`.

    Format: header lines ``type octile``, ``height H``, ``width W``, then ``map`` and H rows of
    W characters. ``.``, ``G`` and ``S`` are passable, every other character blocked. LF and
    CRLF line endings are accepted.

    Indexing: x = column and y = row with row 0 the FIRST row of the file, used directly as
    (ix, iy), with resolution 1 and origin (0, 0), so benchmark scenario coordinates map 1:1 to
    cells and path costs equal the benchmark's lengths. (Plotted with y up, the map therefore
    appears mirrored top-to-bottom relative to the file.)

    Raises:
        InvalidInputError: Missing file, bad header, or rows of the wrong number or length.
    """
    p = Path(path)
    if not p.is_file():
        raise InvalidInputError(f"MovingAI map not found: {p}")
    lines = p.read_text(encoding="ascii", errors="replace").splitlines()
    header: dict[str, str] = {}
    i = 0
    while i < len(lines):
        line = lines[i].strip()
        i += 1
        if not line:
            continue
        if line.lower() == "map":
            break
        key, _, value = line.partition(" ")
        header[key.lower()] = value.strip()
    else:
        raise InvalidInputError(f"{p}: no 'map' line; expected type/height/width/map header")
    try:
        height = int(header["height"])
        width = int(header["width"])
    except (KeyError, ValueError) as exc:
        raise InvalidInputError(
            f"{p}: header needs integer 'height' and 'width', got {header}"
        ) from exc
    rows = [ln.rstrip("\r\n") for ln in lines[i : i + height]]
    if len(rows) != height:
        raise InvalidInputError(f"{p}: expected {height} map rows, found {len(rows)}")
    occupied = np.empty((height, width), dtype=bool)
    for r, row in enumerate(rows):
        if len(row) < width:
            raise InvalidInputError(
                f"{p}: map row {r} has {len(row)} characters, expected width {width}"
            )
        chars = np.frombuffer(row[:width].encode("ascii", "replace"), dtype=np.uint8)
        occupied[r] = ~np.isin(chars, [ord(c) for c in _MOVINGAI_PASSABLE])
    return OccupancyGrid(occupied, 1.0, np.zeros(2))


@dataclass(frozen=True)
class MovingAIProblem:
    """One line of a MovingAI ``.scen`` file.

    Attributes:
        bucket: Difficulty bucket (groups problems of similar optimal length).
        map_name: Base name of the map file (``maps/random/x.map`` in old files -> ``x.map``).
        width: Map width stated in the scenario [cells].
        height: Map height stated in the scenario [cells].
        sx: Start column (= ix).
        sy: Start row (= iy).
        gx: Goal column.
        gy: Goal row.
        optimal: Optimal 8-connected, no-corner-cutting length [cells].
    """

    bucket: int
    map_name: str
    width: int
    height: int
    sx: int
    sy: int
    gx: int
    gy: int
    optimal: float

    @property
    def start(self) -> tuple[int, int]:
        """Start cell (ix, iy)."""
        return self.sx, self.sy

    @property
    def goal(self) -> tuple[int, int]:
        """Goal cell (ix, iy)."""
        return self.gx, self.gy


def load_movingai_scen(path: str | os.PathLike) -> list[MovingAIProblem]:
    """Read a MovingAI scenario file into a list of :class:`MovingAIProblem`, in file order.

    Accepts a ``version 1`` or ``version 1.0`` first line (or none), tab- or space-separated
    lines of 9 fields ``bucket map width height sx sy gx gy optimal``, LF or CRLF, and the old
    format whose map column is a path such as ``maps/random/x.map`` (kept by its base name).

    Raises:
        InvalidInputError: Missing file, an unsupported version or a malformed line.
    """
    p = Path(path)
    if not p.is_file():
        raise InvalidInputError(f"MovingAI scenario not found: {p}")
    problems: list[MovingAIProblem] = []
    for lineno, raw in enumerate(p.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        line = raw.strip()
        if not line:
            continue
        if line.lower().startswith("version"):
            if lineno != 1:
                raise InvalidInputError(f"{p}:{lineno}: 'version' must be the first line")
            ver = line.split()[1] if len(line.split()) > 1 else ""
            try:
                ok = float(ver) == 1.0
            except ValueError:
                ok = False
            if not ok:
                raise InvalidInputError(f"{p}: unsupported scenario version {ver!r}; valid: 1, 1.0")
            continue
        fields = raw.rstrip("\r\n").split("\t") if "\t" in raw else line.split()
        fields = [f.strip() for f in fields if f.strip() != ""]
        if len(fields) != 9:
            raise InvalidInputError(
                f"{p}:{lineno}: expected 9 fields (bucket map width height sx sy gx gy optimal),"
                f" got {len(fields)}"
            )
        try:
            problems.append(
                MovingAIProblem(
                    bucket=int(fields[0]),
                    map_name=os.path.basename(fields[1].replace("\\", "/")),
                    width=int(fields[2]),
                    height=int(fields[3]),
                    sx=int(fields[4]),
                    sy=int(fields[5]),
                    gx=int(fields[6]),
                    gy=int(fields[7]),
                    optimal=float(fields[8]),
                )
            )
        except ValueError as exc:
            raise InvalidInputError(f"{p}:{lineno}: bad number in {fields}: {exc}") from exc
    return problems


# ---------------------------------------------------------------------------- rasterisation
# Which cells a segment or polyline in the world touches: the free-space tests of the base
# path planner (wbc.planning.base_path).


def _grid_frame(grid):
    occ = np.asarray(grid.occupied, dtype=bool)
    if occ.ndim != 2:
        raise InvalidInputError(f"grid.occupied must be a 2-D (ny, nx) array, got {occ.shape}")
    res = finite_scalar("grid.resolution", grid.resolution)
    if res <= 0:
        raise InvalidInputError(f"grid.resolution: expected a positive cell size [m], got {res}")
    origin = np.asarray(grid.origin_xy, dtype=float).reshape(2)
    return occ, res, origin


def _sweep(M: np.ndarray, u0, u1, w0, w1, eps) -> bool:
    """Closed-square supercover along the loop axis u of M[u_index, w_index] (grid units)."""
    nu, nw = M.shape
    umin, umax = min(u0, u1), max(u0, u1)
    lo, hi = math.floor(umin - eps), math.floor(umax + eps)
    if lo < 0 or hi >= nu:
        return False
    du, dw = u1 - u0, w1 - w0
    for k in range(lo, hi + 1):
        if du == 0.0:
            wa, wb = w0, w1
        else:
            ua = min(max(k - eps, umin), umax)
            ub = min(max(k + 1 + eps, umin), umax)
            wa = w0 + (ua - u0) / du * dw
            wb = w0 + (ub - u0) / du * dw
        j_lo = math.floor(min(wa, wb) - eps)
        j_hi = math.floor(max(wa, wb) + eps)
        if j_lo < 0 or j_hi >= nw:
            return False
        if M[k, j_lo : j_hi + 1].any():
            return False
    return True


def _segment_free(occ, res, origin, p0, p1, eps=_EPS_CELLS) -> bool:
    gx0, gy0 = (np.asarray(p0, dtype=float) - origin) / res
    gx1, gy1 = (np.asarray(p1, dtype=float) - origin) / res
    if abs(gx1 - gx0) <= abs(gy1 - gy0):
        return _sweep(occ.T, gx0, gx1, gy0, gy1, eps)  # loop over columns ix
    return _sweep(occ, gy0, gy1, gx0, gx1, eps)  # loop over rows iy


def segment_is_free(grid, p0_world, p1_world) -> bool:
    """Whether the straight segment between two world points (x, y) [m] is in free space.

    True when every cell whose closed square the segment touches is free and inside the grid.
    """
    occ, res, origin = _grid_frame(grid)
    return _segment_free(occ, res, origin, p0_world, p1_world)


def _chords_free(occ, res, origin, P: np.ndarray, eps_cells: float) -> bool:
    """Every chord of a dense polyline P (N, 2) [m], each shorter than a cell, is free.

    Checks the cells meeting each chord's bounding box grown by ``eps_cells``: at most 2 x 2
    cells since chords are shorter than a cell (conservative by at most the chord length).
    """
    G = (P - origin) / res
    lo = np.floor(np.minimum(G[:-1], G[1:]) - eps_cells).astype(np.int64)
    hi = np.floor(np.maximum(G[:-1], G[1:]) + eps_cells).astype(np.int64)
    ny, nx = occ.shape
    if np.any(lo < 0) or np.any(hi[:, 0] >= nx) or np.any(hi[:, 1] >= ny):
        return False
    if np.any(hi - lo > 1):
        raise WbcError("internal: chord longer than a cell in the free-space check")
    return not (
        occ[lo[:, 1], lo[:, 0]].any()
        or occ[lo[:, 1], hi[:, 0]].any()
        or occ[hi[:, 1], lo[:, 0]].any()
        or occ[hi[:, 1], hi[:, 0]].any()
    )


def _point_free(occ, res, origin, p) -> bool:
    return _segment_free(occ, res, origin, p, p)


def cells_to_polyline(grid, cells) -> np.ndarray:
    """World centres ``origin + (cell + 0.5) * res`` [m] of cells ``(N, 2)`` given as (ix, iy)."""
    _, res, origin = _grid_frame(grid)
    C = np.asarray(cells)
    if C.ndim != 2 or C.shape[1] != 2 or not np.issubdtype(C.dtype, np.integer):
        raise InvalidInputError(f"cells must be an (N, 2) integer array of (ix, iy), got {C!r}")
    return origin + (C + 0.5) * res
