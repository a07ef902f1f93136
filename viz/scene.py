"""The Meshcat scene of a wbc run: the robot from its primitive geometry and the warehouse.

Scene tree (paths under meshcat's ``/meshcat`` root)::

    wbc                          T_view_world: shifts the world so the robot's base (at the
                                 start, or at every frame when following the robot),
                                 LOOK_HEIGHT above the floor, sits at the viewer's origin (and,
                                 for the playback's chase camera, turns it: wbc.viz.camera)
    wbc/floor/...                floor, 1 m grid lines, occupancy-grid texture (obstacle cells
                                 dark, the planner's inflation margin tinted)
    wbc/shelves/<name>/<k>       the solid parts of each shelf (Shelf.boxes())
    wbc/zones/<name>/...         drop zones: flat coloured rectangle (+ walls; a raised zone
                                 stands on a solid stand from the floor up to its floor)
    wbc/obstacles/<k>            static obstacles: footprints extruded to their height
    wbc/objects/<name>           T_world_object (animated); child "shape" holds the geometry
    wbc/path/planned, executed   base paths as lines
    wbc/targets/<k>              end-effector targets as triads
    wbc/robot/<j1>/<j2>/...      one node per Pinocchio joint, nested like the kinematic tree;
                                 node transform = data.liMi[j] (joint j in its parent joint's
                                 frame); each geometry hangs below its parent joint's node with
                                 its constant placement (geom.placement)

Nesting the robot by joints means a frame of motion is one transform per moving joint, and a
revolute joint only changes its node's rotation: the playback file stays small. The viewer's
origin is the robot's start because meshcat's orbit camera always looks at the origin.

Everything here talks to a ``meshcat.Visualizer``; whether that visualizer streams to a server
(:mod:`wbc.viz.live`) or records commands for a static page (:mod:`wbc.viz.playback`) is the
caller's choice. Transforms are float64 4x4 homogeneous matrices (meshcat.transformations
wants float64 arrays with numpy 2).
"""

from __future__ import annotations

import re
import struct
import zlib
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as g
import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.viz.keyframes import reduce_keys
from wbc.world import World, WorldObject

ROOT = "wbc"
STORED_PATH = f"{ROOT}/stored"  # the objects that never move, merged (:func:`add_objects`)
ROBOT_ROOT = f"{ROOT}/robot"
LOOK_HEIGHT = 0.6  # [m] height above the floor the camera looks at (the robot's middle)
CAMERA_OFFSET_BASE = (-1.75, 3.0, 1.75)  # [m] camera position relative to the look point, in the
#                           start base frame: 60 deg to the left of straight behind the robot,
#                           3.9 m away, 27 deg above the horizon: the arm working in front of the
#                           base (into a shelf's open side, over a bin) is not hidden by the torso
CAMERA_FOV = 50.0  # [deg] vertical field of view (meshcat's 75 distorts the edges of the view)
FLOOR_Z = -0.004  # [m] the floor plane sits a little below z=0, the grid lines above it
OCCUPANCY_Z = -0.002
GRID_LINES_Z = 0.001

BACKGROUND_TOP = [0.93, 0.94, 0.95]  # RGB in [0, 1] (the viewer scales them by 255)
BACKGROUND_BOTTOM = [0.66, 0.68, 0.71]
FLOOR_COLOUR = (0.80, 0.80, 0.78)
GRID_LINE_COLOUR = (0.55, 0.55, 0.55)
SHELF_BOARD_COLOUR = (0.76, 0.60, 0.42)
SHELF_FRAME_COLOUR = (0.93, 0.47, 0.10)
OBSTACLE_COLOUR = (0.45, 0.42, 0.40)
ZONE_COLOUR = (0.20, 0.70, 0.30)
STAND_COLOUR = (0.55, 0.57, 0.60)  # what a raised drop zone (a bin on a stand) stands on
PLANNED_PATH_COLOUR = (0.95, 0.75, 0.05)
EXECUTED_PATH_COLOUR = (0.85, 0.15, 0.55)
OBJECT_PALETTE = ((0.85, 0.20, 0.18), (0.98, 0.78, 0.10), (0.35, 0.70, 0.25),
                  (0.60, 0.35, 0.75), (0.95, 0.50, 0.70), (0.40, 0.80, 0.80))
FREE_CELL_RGBA = (205, 205, 200, 255)
OCCUPIED_CELL_RGBA = (70, 72, 82, 255)
INFLATED_CELL_RGBA = (222, 208, 165, 255)  # free, but inside the planner's inflation margin
PLANNED_PATH_WIDTH = 0.05  # [m] paths are flat ribbons on the floor (WebGL lines are 1 px)
EXECUTED_PATH_WIDTH = 0.02
PATH_TOLERANCE = 0.002  # [m] a drawn path's vertices are thinned to within this of the path
TARGET_TRIAD_SCALE = 0.06  # [m]

# THREE.js cylinders have their axis along local y; URDF / coal / wbc cylinders along z.
T_Z_CYLINDER_Y_CYLINDER = np.array([[1.0, 0.0, 0.0, 0.0],
                                    [0.0, 0.0, -1.0, 0.0],
                                    [0.0, 1.0, 0.0, 0.0],
                                    [0.0, 0.0, 0.0, 1.0]])


# --------------------------------------------------------------------------- small helpers
def node_name(name: str) -> str:
    """A name usable as one meshcat path element (no '/', no spaces)."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", name) or "_"


def colour_int(rgb: Sequence[float] | np.ndarray) -> int:
    """0xRRGGBB from components in [0, 1]."""
    r, gr, b = (int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgb[:3])
    return (r << 16) | (gr << 8) | b


def material(rgb: Sequence[float] | np.ndarray, opacity: float = 1.0) -> g.MeshLambertMaterial:
    """A Lambert (matte) material of colour ``rgb`` (components in [0, 1]) and opacity."""
    return g.MeshLambertMaterial(color=colour_int(rgb), opacity=float(opacity))


def homogeneous(R: np.ndarray | None = None,
                p: Sequence[float] | np.ndarray | None = None) -> np.ndarray:
    """4x4 float64 transform from a rotation and a translation."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, dtype=float)
    if p is not None:
        T[:3, 3] = np.asarray(p, dtype=float)
    return T


def se3_matrix(T: pin.SE3 | np.ndarray) -> np.ndarray:
    """A pin.SE3 or a 4x4 array as a float64 4x4 array."""
    M = T.homogeneous if isinstance(T, pin.SE3) else np.asarray(T, dtype=float)
    if M.shape != (4, 4):
        raise InvalidInputError(f"expected a pin.SE3 or a 4x4 transform, got shape {M.shape}")
    return np.array(M, dtype=float)


def png_bytes(rgba: np.ndarray) -> bytes:
    """Encode an (h, w, 4) uint8 RGBA image as PNG (row 0 is the top of the image)."""
    img = np.ascontiguousarray(rgba, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 4:
        raise InvalidInputError(f"expected an (h, w, 4) RGBA image, got shape {img.shape}")
    h, w = img.shape[:2]

    def chunk(tag: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))

    raw = b"".join(b"\x00" + img[row].tobytes() for row in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


class Plane(g.Geometry):
    """THREE.PlaneGeometry: a width x height rectangle in the local xy plane, normal +z
    (meshcat 0.3.2 has no plane type)."""

    def __init__(self, width: float, height: float):
        super().__init__()
        self.width = float(width)
        self.height = float(height)

    def lower(self, object_data):
        """The geometry as THREE.js JSON (one segment each way)."""
        return {"uuid": self.uuid, "type": "PlaneGeometry", "width": self.width,
                "height": self.height, "widthSegments": 1, "heightSegments": 1}


# --------------------------------------------------------------------------- geometry
def shape_geometry(shape) -> tuple[g.Geometry, np.ndarray]:
    """A coal (hpp-fcl) shape as meshcat geometry and the constant transform
    T_shape_meshcat from the shape's frame to the meshcat geometry's frame.

    Boxes, spheres, ellipsoids map directly; cylinders (axis z) get a rotation to THREE's
    axis y; capsules are drawn as cylinders of the same total length.

    Raises:
        InvalidInputError: An unsupported shape type (meshes go through :func:`mesh_geometry`).
    """
    kind = type(shape).__name__
    if kind == "Box":
        return g.Box(2.0 * np.asarray(shape.halfSide, dtype=float)), np.eye(4)
    if kind == "Cylinder":
        return (g.Cylinder(2.0 * float(shape.halfLength), float(shape.radius)),
                T_Z_CYLINDER_Y_CYLINDER.copy())
    if kind == "Capsule":
        length = 2.0 * (float(shape.halfLength) + float(shape.radius))
        return g.Cylinder(length, float(shape.radius)), T_Z_CYLINDER_Y_CYLINDER.copy()
    if kind == "Sphere":
        return g.Sphere(float(shape.radius)), np.eye(4)
    if kind == "Ellipsoid":
        return g.Ellipsoid(np.asarray(shape.radii, dtype=float)), np.eye(4)
    raise InvalidInputError(f"cannot draw a {kind} shape; supported: Box, Cylinder, Capsule, "
                            f"Sphere, Ellipsoid and stl/obj/dae meshes")


def mesh_geometry(mesh_path: str, scale: np.ndarray) -> tuple[g.Geometry, np.ndarray]:
    """A mesh file (stl, obj, dae) as meshcat geometry, scaled by ``scale``."""
    path = Path(mesh_path)
    loaders = {".stl": g.StlMeshGeometry, ".obj": g.ObjMeshGeometry, ".dae": g.DaeMeshGeometry}
    if path.suffix.lower() not in loaders or not path.is_file():
        raise InvalidInputError(f"cannot draw mesh {mesh_path!r}: expected an existing "
                                f".stl, .obj or .dae file")
    return (loaders[path.suffix.lower()].from_file(str(path)),
            np.diag([*np.asarray(scale, dtype=float), 1.0]))


def geometry_object_geometry(geom: pin.GeometryObject) -> tuple[g.Geometry, np.ndarray]:
    """Meshcat geometry of a Pinocchio GeometryObject and its T_geom_meshcat."""
    if type(geom.geometry).__name__ in ("BVHModelOBBRSS", "BVHModelOBB", "Convex",
                                        "ConvexBase"):
        return mesh_geometry(geom.meshPath, geom.meshScale)
    return shape_geometry(geom.geometry)


def object_geometry(obj: WorldObject) -> tuple[g.Geometry, np.ndarray]:
    """Meshcat geometry of a world object (box or cylinder along its local z)."""
    if obj.shape == "box":
        return g.Box(np.asarray(obj.size, dtype=float)), np.eye(4)
    if obj.shape == "cylinder":
        radius, length = obj.size
        return g.Cylinder(float(length), float(radius)), T_Z_CYLINDER_Y_CYLINDER.copy()
    raise InvalidInputError(f"object {obj.name!r}: cannot draw shape {obj.shape!r}; "
                            f"supported: box, cylinder")


# --------------------------------------------------------------------------- the robot
@dataclass(frozen=True)
class GeometryNode:
    """One drawn robot geometry: its meshcat path, parent joint and constant transforms."""

    path: str
    name: str
    parent_joint: int
    T_joint_geom: np.ndarray  # geom.placement, the geometry frame in its joint's frame
    T_geom_meshcat: np.ndarray  # shape correction (cylinder axis, mesh scale)


class RobotScene:
    """The robot's layout in the scene tree and its per-configuration transforms.

    Args:
        robot: The wbc robot (its visual GeometryModel comes from ``robot.geometry``).
        root: Path of the robot's root node.

    Attributes:
        joint_paths: For each Pinocchio joint id (0 = universe), its node's path.
        moving_joints: Joint ids with at least one DOF (all but the universe).
        geometries: The drawn geometries.
    """

    def __init__(self, robot: Robot, root: str = ROBOT_ROOT):
        self.robot = robot
        self.model = robot.model
        self.visual = robot.geometry[0]
        self._data = self.model.createData()
        self._geom_data = pin.GeometryData(self.visual)
        paths = [root]
        for j in range(1, self.model.njoints):
            paths.append(f"{paths[self.model.parents[j]]}/{node_name(self.model.names[j])}")
        self.joint_paths: tuple[str, ...] = tuple(paths)
        self.moving_joints: tuple[int, ...] = tuple(range(1, self.model.njoints))
        nodes, self._shapes = [], []
        for geom in self.visual.geometryObjects:
            shape, T_corr = geometry_object_geometry(geom)
            self._shapes.append(shape)
            nodes.append(GeometryNode(
                path=f"{self.joint_paths[geom.parentJoint]}/{node_name(geom.name)}",
                name=geom.name, parent_joint=int(geom.parentJoint),
                T_joint_geom=se3_matrix(geom.placement), T_geom_meshcat=T_corr))
        self.geometries: tuple[GeometryNode, ...] = tuple(nodes)

    def add_to(self, vis: meshcat.Visualizer) -> None:
        """Create every geometry (colour and opacity from the URDF's meshColor) and its
        constant placement below its joint's node."""
        for node, geom, shape in zip(self.geometries, self.visual.geometryObjects, self._shapes,
                                     strict=True):
            rgba = np.asarray(geom.meshColor, dtype=float)
            vis[node.path].set_object(shape, material(rgba[:3], float(rgba[3])))
            vis[node.path].set_transform(node.T_joint_geom @ node.T_geom_meshcat)

    def joint_transforms(self, q: np.ndarray) -> list[np.ndarray]:
        """For each joint id in :attr:`moving_joints`, T_parent_joint = data.liMi[j] at q
        (4x4, the joint's frame in its parent joint's frame)."""
        q = self._check_q(q)
        pin.forwardKinematics(self.model, self._data, q)
        return [np.array(self._data.liMi[j].homogeneous) for j in self.moving_joints]

    def set_configuration(self, vis: meshcat.Visualizer, q: np.ndarray) -> None:
        """Move the drawn robot to configuration q (one set_transform per joint)."""
        for j, T in zip(self.moving_joints, self.joint_transforms(q), strict=True):
            vis[self.joint_paths[j]].set_transform(T)

    def geometry_placements(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """T_world_geom (4x4) of every geometry at q, by path, from
        pin.updateGeometryPlacements: what the nested joint nodes must compose to."""
        q = self._check_q(q)
        pin.updateGeometryPlacements(self.model, self._data, self.visual, self._geom_data, q)
        return {node.path: np.array(self._geom_data.oMg[k].homogeneous)
                for k, node in enumerate(self.geometries)}

    def _check_q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.model.nq,):
            raise InvalidInputError(f"q: expected shape ({self.model.nq},) for robot "
                                    f"{self.robot.name!r}, got {q.shape}")
        return q


# --------------------------------------------------------------------------- the world
def view_offset(robot: Robot, q0: np.ndarray) -> np.ndarray:
    """T_view_world: translation putting the start base pose, LOOK_HEIGHT up, at the origin."""
    x, y, _ = robot.base_pose(q0)
    return homogeneous(p=(-x, -y, -LOOK_HEIGHT))


def camera_position(robot: Robot, q0: np.ndarray,
                    offset_base: Sequence[float] = CAMERA_OFFSET_BASE) -> np.ndarray:
    """p_view_camera [m]: the camera's position in the view frame (the look point at the
    origin, z up), ``offset_base`` expressed in the start base frame rotated by its yaw."""
    _, _, yaw = robot.base_pose(q0)
    c, s = np.cos(yaw), np.sin(yaw)
    ox, oy, oz = (float(v) for v in offset_base)
    return np.array([c * ox - s * oy, s * ox + c * oy, oz])


def set_camera(vis: meshcat.Visualizer, p_view_camera: Sequence[float] | np.ndarray) -> None:
    """Put meshcat's orbit camera at p_view_camera [m] (view frame, z up), looking at the
    origin with a CAMERA_FOV field of view. The camera node lives in meshcat's "rotated"
    frame (x, z, -y of the view frame)."""
    x, y, z = (float(v) for v in p_view_camera)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])
    vis["/Cameras/default/rotated/<object>"].set_property("fov", CAMERA_FOV)


def setup_viewer(vis: meshcat.Visualizer, robot: Robot, q0: np.ndarray) -> None:
    """Background, default grid and axes hidden, world shifted to the robot's start, camera
    behind-left of the robot (CAMERA_OFFSET_BASE in the start base frame) looking at it with a
    CAMERA_FOV field of view."""
    vis["/Background"].set_property("top_color", BACKGROUND_TOP)
    vis["/Background"].set_property("bottom_color", BACKGROUND_BOTTOM)
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis[ROOT].set_transform(view_offset(robot, q0))
    set_camera(vis, camera_position(robot, q0))


def text_image(text: str, font_px: int = 40) -> np.ndarray:
    """``text`` drawn dark on a light rounded box, as an (h, w, 4) uint8 RGBA image
    (matplotlib's Agg renderer, transparent around the box)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h_px = int(1.8 * font_px)
    w_px = int(0.62 * font_px * max(len(text), 1) + font_px)
    fig = Figure(figsize=(w_px / 100.0, h_px / 100.0), dpi=100)
    fig.patch.set_alpha(0.0)
    fig.text(0.5, 0.5, text, ha="center", va="center", family="monospace",
             fontsize=0.72 * font_px, color="#222222",
             bbox={"boxstyle": "round,pad=0.3", "facecolor": "white", "alpha": 0.85,
                   "edgecolor": "#888888"})
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.array(canvas.buffer_rgba(), dtype=np.uint8)


LABEL_HEIGHT = 0.95  # [m] above the look point: a label floats over the robot's head
LABEL_PIXELS_PER_M = 160.0


def set_label(vis: meshcat.Visualizer, path: str, text: str,
              p_view_camera: Sequence[float] = CAMERA_OFFSET_BASE) -> None:
    """A text label (a textured plane) LABEL_HEIGHT above the view's origin, turned about z
    to face a camera at p_view_camera [m] and tilted up towards it."""
    img = text_image(text)
    h, w = img.shape[:2]
    texture = g.ImageTexture(g.PngImage(png_bytes(img)), wrap=[1001, 1001], repeat=[1, 1])
    mat = g.MeshBasicMaterial(color=0xFFFFFF, map=texture, transparent=True)
    vis[path].set_object(Plane(w / LABEL_PIXELS_PER_M, h / LABEL_PIXELS_PER_M), mat)
    d = np.asarray(p_view_camera, dtype=float) - np.array([0.0, 0.0, LABEL_HEIGHT])
    yaw = np.arctan2(d[1], d[0])
    pitch = np.arctan2(d[2], np.hypot(d[0], d[1]))
    # Rx turns the plane's normal (+z) to (0, -cos pitch, sin pitch), Rz then to the camera's
    # azimuth; the text's x axis ends up pointing to the camera's right.
    R = pin.utils.rpyToMatrix(0.0, 0.0, yaw + np.pi / 2) @ pin.utils.rpyToMatrix(
        np.pi / 2 - pitch, 0.0, 0.0)
    vis[path].set_transform(homogeneous(R, (0.0, 0.0, LABEL_HEIGHT)))


def add_floor(vis: meshcat.Visualizer, world: World, grid=None, inflated_grid=None) -> None:
    """Floor plane over the world's extent, 1 m grid lines, and the occupancy grid (if given)
    as a floor texture (see :func:`add_occupancy`). A world without an extent takes the grid's;
    with neither, meshcat's own 20 m grid is shown instead."""
    sx, sy = (float(v) for v in world.size_xy)
    ox, oy = (float(v) for v in world.origin_xy)
    if not (sx > 0 and sy > 0) and grid is not None:
        ny, nx = np.shape(grid.occupied)
        sx, sy = nx * float(grid.resolution), ny * float(grid.resolution)
        ox, oy = (float(v) for v in np.asarray(grid.origin_xy, dtype=float))
    if grid is not None:
        add_occupancy(vis, grid, inflated_grid)
    if not (sx > 0 and sy > 0):
        vis["/Grid"].set_property("visible", True)
        return
    vis[f"{ROOT}/floor/plane"].set_object(Plane(sx, sy), material(FLOOR_COLOUR))
    vis[f"{ROOT}/floor/plane"].set_transform(homogeneous(p=(ox + sx / 2, oy + sy / 2, FLOOR_Z)))
    xs = np.arange(np.ceil(ox), ox + sx + 1e-9)
    ys = np.arange(np.ceil(oy), oy + sy + 1e-9)
    segs = [((x, oy), (x, oy + sy)) for x in xs] + [((ox, y), (ox + sx, y)) for y in ys]
    if segs:
        pts = np.array([[*a, GRID_LINES_Z] for seg in segs for a in seg], dtype=np.float32).T
        vis[f"{ROOT}/floor/lines"].set_object(g.LineSegments(
            g.PointsGeometry(pts), g.LineBasicMaterial(color=colour_int(GRID_LINE_COLOUR))))


def add_occupancy(vis: meshcat.Visualizer, grid, inflated_grid=None) -> None:
    """The occupancy grid (``occupied[iy, ix]``, ``resolution``, ``origin_xy``) as a textured
    plane: free cells light, occupied cells dark and, given the planner's inflated copy of the
    same grid, cells only it marks (the margin the base's centre keeps from obstacles) tinted.
    Pass the grid of the real footprints here: an inflated grid as ``grid`` draws dark
    regions larger than the obstacles standing on them. Image rows are flipped so +y is up in
    the texture.

    Raises:
        InvalidInputError: ``inflated_grid`` does not have the grid's shape.
    """
    occ = np.asarray(grid.occupied, dtype=bool)
    res = float(grid.resolution)
    ox, oy = (float(v) for v in np.asarray(grid.origin_xy, dtype=float))
    ny, nx = occ.shape
    img = np.empty((ny, nx, 4), dtype=np.uint8)
    img[:] = FREE_CELL_RGBA
    if inflated_grid is not None:
        inflated = np.asarray(inflated_grid.occupied, dtype=bool)
        if inflated.shape != occ.shape:
            raise InvalidInputError(f"inflated_grid: expected the grid's shape {occ.shape}, "
                                    f"got {inflated.shape}")
        img[inflated] = INFLATED_CELL_RGBA
    img[occ] = OCCUPIED_CELL_RGBA
    texture = g.ImageTexture(g.PngImage(png_bytes(img[::-1])), wrap=[1001, 1001], repeat=[1, 1],
                             magFilter=1003, minFilter=1003)  # THREE.NearestFilter
    mat = g.MeshLambertMaterial(color=0xFFFFFF, map=texture)
    path = f"{ROOT}/floor/occupancy"
    vis[path].set_object(Plane(nx * res, ny * res), mat)
    vis[path].set_transform(homogeneous(p=(ox + nx * res / 2, oy + ny * res / 2, OCCUPANCY_Z)))


def add_shelves(vis: meshcat.Visualizer, world: World) -> None:
    """Each shelf's boards (wood) and side/back panels (orange frame)."""
    for shelf in world.shelves.values():
        n_boards = len(shelf.boards)
        for k, (centre, size, R) in enumerate(shelf.boxes()):
            colour = SHELF_BOARD_COLOUR if k < n_boards else SHELF_FRAME_COLOUR
            path = f"{ROOT}/shelves/{node_name(shelf.name)}/{k}"
            vis[path].set_object(g.Box(np.asarray(size, dtype=float)), material(colour))
            vis[path].set_transform(homogeneous(R, centre))


def add_zones(vis: meshcat.Visualizer, world: World) -> None:
    """Drop zones: a flat translucent green rectangle at the zone's floor (z = center[2]),
    four walls if wall_height > 0 and, for a raised zone (a bin on a stand, whose footprint the
    planner treats as occupied), a solid stand from the floor up to the zone's floor."""
    t = 0.01  # [m] wall and mat thickness
    for zone in world.zones.values():
        cx, cy, cz = (float(v) for v in zone.center)
        sx, sy = (float(v) for v in zone.size)
        base = f"{ROOT}/zones/{node_name(zone.name)}"
        if cz - t > 0.005:
            vis[f"{base}/stand"].set_object(g.Box(np.array([sx + 2 * t, sy + 2 * t, cz - t])),
                                            material(STAND_COLOUR))
            vis[f"{base}/stand"].set_transform(homogeneous(p=(cx, cy, (cz - t) / 2)))
        vis[f"{base}/mat"].set_object(g.Box(np.array([sx, sy, t])), material(ZONE_COLOUR, 0.8))
        vis[f"{base}/mat"].set_transform(homogeneous(p=(cx, cy, cz - t / 2 + 0.002)))
        h = float(zone.wall_height)
        if h > 0:
            walls = [((cx + sign * (sx + t) / 2, cy), (t, sy + 2 * t)) for sign in (-1, 1)]
            walls += [((cx, cy + sign * (sy + t) / 2), (sx, t)) for sign in (-1, 1)]
            for k, ((wx, wy), (lx, ly)) in enumerate(walls):
                vis[f"{base}/wall{k}"].set_object(g.Box(np.array([lx, ly, h])),
                                                  material(ZONE_COLOUR, 0.55))
                vis[f"{base}/wall{k}"].set_transform(homogeneous(p=(wx, wy, cz + h / 2)))


def add_obstacles(vis: meshcat.Visualizer, world: World) -> None:
    """Static obstacles as boxes / cylinders of their footprint and height."""
    for k, obstacle in enumerate(world.obstacles):
        path = f"{ROOT}/obstacles/{k}"
        h = float(obstacle.height)
        centre = obstacle.center_xy
        if obstacle.shape == "rectangle":
            vis[path].set_object(g.Box(np.array([*obstacle.size_xy, h], dtype=float)),
                                 material(OBSTACLE_COLOUR))
            vis[path].set_transform(homogeneous(pin.utils.rpyToMatrix(0.0, 0.0, obstacle.yaw),
                                                (*centre, h / 2)))
        elif obstacle.shape == "circle":
            vis[path].set_object(g.Cylinder(h, float(obstacle.radius)),
                                 material(OBSTACLE_COLOUR))
            vis[path].set_transform(homogeneous(p=(*centre, h / 2)) @ T_Z_CYLINDER_Y_CYLINDER)
        else:
            raise InvalidInputError(f"world.obstacles[{k}]: unknown shape {obstacle.shape!r}; "
                                    f"valid shapes: circle, rectangle")


def object_path(name: str) -> str:
    """The scene path of a world object's node."""
    return f"{ROOT}/objects/{node_name(name)}"


def add_objects(vis: meshcat.Visualizer, world: World,
                moving: Collection[str] | None = None) -> None:
    """Each object that may move (named in ``moving``; default: every object) as its own node
    at its current pose (node transform = T_world_object); the others, which stay where the
    scenario puts them, as one flat-shaded mesh per palette colour under ``STORED_PATH``
    (:func:`still_objects_mesh`): a hall of 10,000 stored boxes is a few meshes, not 10,000
    nodes, to write and to draw. An object's colour is the palette's at its index either way."""
    still: dict[int, list[WorldObject]] = {}
    for k, obj in enumerate(world.objects.values()):
        colour = k % len(OBJECT_PALETTE)
        if moving is not None and obj.name not in moving:
            still.setdefault(colour, []).append(obj)
            continue
        shape, T_corr = object_geometry(obj)
        vis[f"{object_path(obj.name)}/shape"].set_object(
            shape, material(OBJECT_PALETTE[colour]))
        vis[f"{object_path(obj.name)}/shape"].set_transform(T_corr)
        vis[object_path(obj.name)].set_transform(se3_matrix(obj.T_world_object))
    for colour, objects in sorted(still.items()):
        vertices, faces = still_objects_mesh(objects)
        vis[f"{STORED_PATH}/{colour}"].set_object(
            g.TriangularMeshGeometry(vertices, faces),
            g.MeshPhongMaterial(color=colour_int(OBJECT_PALETTE[colour]), flatShading=True))


def still_objects_mesh(objects: Iterable[WorldObject]) -> tuple[np.ndarray, np.ndarray]:
    """The objects as one triangle mesh in the world frame: a box's 8 corners and 12
    triangles, a cylinder (axis along its local z) as a prism of ``CYLINDER_SIDES`` sides.
    Flat shading needs no normals (the page derives each triangle's from its vertices).

    Returns:
        (V, 3) float32 vertices [m] and (F, 3) uint32 faces, counter-clockwise seen from
        outside.
    """
    vertices, faces, n = [], [], 0
    for obj in objects:
        T = obj.T_world_object
        if obj.shape == "box":
            local, tris = UNIT_BOX * np.asarray(obj.size, dtype=float), BOX_FACES
        else:
            radius, length = (float(v) for v in obj.size)
            local, tris = UNIT_PRISM * np.array([radius, radius, length]), PRISM_FACES
        vertices.append(local @ T.rotation.T + T.translation)
        faces.append(tris + n)
        n += len(local)
    if not vertices:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    return (np.vstack(vertices).astype(np.float32), np.vstack(faces).astype(np.uint32))


def _outward(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The faces of a convex solid about the origin, each reordered counter-clockwise seen
    from outside (its normal (b - a) x (c - a) points away from the origin)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) < 0.0
    faces = faces.copy()
    faces[inward] = faces[inward][:, [0, 2, 1]]
    return faces


def _box_faces() -> np.ndarray:
    """Triangles of UNIT_BOX (corner 4 ix + 2 iy + iz): two per face."""
    tris = []
    for axis in range(3):
        u, v = [k for k in range(3) if k != axis]
        for side in (-0.5, 0.5):
            quad = []
            for du, dv in ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)):
                corner = np.zeros(3)
                corner[axis], corner[u], corner[v] = side, du, dv
                quad.append(int(np.flatnonzero(np.all(UNIT_BOX == corner, axis=1))[0]))
            tris += [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
    return _outward(UNIT_BOX, np.array(tris))


def _unit_prism(sides: int) -> np.ndarray:
    """A prism of radius 1 and height 1 about the origin: its bottom ring's vertices, then its
    top ring's."""
    a = 2 * np.pi * np.arange(sides) / sides
    ring = np.column_stack([np.cos(a), np.sin(a)])
    return np.vstack([np.column_stack([ring, np.full(sides, z)]) for z in (-0.5, 0.5)])


def _prism_faces(sides: int) -> np.ndarray:
    """Triangles of :func:`_unit_prism`: its walls, a fan on each end."""
    k = np.arange(sides)
    k1 = (k + 1) % sides
    walls = np.concatenate([np.column_stack([k, k1, k1 + sides]),
                            np.column_stack([k, k1 + sides, k + sides])])
    fan = np.arange(1, sides - 1)
    bottom = np.column_stack([np.zeros_like(fan), fan, fan + 1])
    top = np.column_stack([np.full_like(fan, sides), fan + sides, fan + 1 + sides])
    return _outward(_unit_prism(sides), np.vstack([walls, bottom, top]))


UNIT_BOX = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
BOX_FACES = _box_faces()
CYLINDER_SIDES = 16  # a stored cylinder's prism
UNIT_PRISM = _unit_prism(CYLINDER_SIDES)
PRISM_FACES = _prism_faces(CYLINDER_SIDES)


def set_objects(vis: meshcat.Visualizer, world: World) -> None:
    """Move every object's node to its current T_world_object."""
    for obj in world.objects.values():
        vis[object_path(obj.name)].set_transform(se3_matrix(obj.T_world_object))


def path_points(base_path) -> np.ndarray:
    """A base path as (N, 2) world xy [m] from an (N, >=2) array (x, y[, yaw...])."""
    pts = np.asarray(base_path, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 2 or pts.shape[0] < 1:
        raise InvalidInputError(f"base_path: expected an (N, 2) or (N, 3) array of world "
                                f"x, y[, yaw], got shape {pts.shape}")
    return pts[:, :2]


def ribbon_mesh(xy: np.ndarray, width: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """A polyline (N, 2) as a flat strip ``width`` [m] wide at height ``z``: one rectangle
    (two triangles, counter-clockwise seen from above) per segment of non-zero length.

    Returns:
        (V, 3) float32 vertices and (F, 3) uint32 faces (V = F = 0 rows for a single point).
    """
    p0, p1 = xy[:-1], xy[1:]
    d = p1 - p0
    length = np.linalg.norm(d, axis=1)
    keep = length > 1e-9
    p0, p1, d, length = p0[keep], p1[keep], d[keep], length[keep]
    n = 0.5 * width * np.column_stack([-d[:, 1], d[:, 0]]) / length[:, None]  # to the left
    quads = np.stack([p0 - n, p1 - n, p1 + n, p0 + n], axis=1).reshape(-1, 2)
    vertices = np.column_stack([quads, np.full(len(quads), z)]).astype(np.float32)
    k = 4 * np.arange(len(p0), dtype=np.uint32)[:, None]
    faces = np.concatenate([k + [0, 1, 2], k + [0, 2, 3]]).astype(np.uint32)
    return vertices, faces


def add_path(vis: meshcat.Visualizer, name: str, base_path, rgb: Sequence[float],
             z: float = 0.01, width: float = PLANNED_PATH_WIDTH) -> None:
    """A base path as a flat ribbon ``width`` [m] wide, ``z`` [m] above the floor (unlit, so
    its colour reads the same everywhere). Its vertices are thinned first (planners sample
    paths every few cm): every dropped vertex lies within PATH_TOLERANCE of the ribbon's
    centre line."""
    xy = path_points(base_path)
    if len(xy) > 2:
        xy = xy[reduce_keys(xy, PATH_TOLERANCE)]
    vertices, faces = ribbon_mesh(xy, width, z)
    path = f"{ROOT}/path/{name}/ribbon"
    if len(faces) == 0:
        vis[path].delete()
        return
    vis[path].set_object(g.TriangularMeshGeometry(vertices, faces),
                         g.MeshBasicMaterial(color=colour_int(rgb)))


def add_targets(vis: meshcat.Visualizer, targets, scale: float = TARGET_TRIAD_SCALE) -> None:
    """End-effector targets (T_world_target: pin.SE3 or 4x4; a mapping name -> pose or a
    sequence) as triads (x red, y green, z blue) of length ``scale`` [m]."""
    items = targets.items() if isinstance(targets, Mapping) else enumerate(targets)
    for key, T in items:
        path = f"{ROOT}/targets/{node_name(str(key))}"
        vis[path].set_object(g.triad(scale))
        vis[path].set_transform(se3_matrix(T))


CLEARANCE_COLOUR = (0.9, 0.1, 0.1)  # the closest approach of a run
CLEARANCE_MARK_RADIUS = 0.015  # [m]


def add_clearance_marks(vis: meshcat.Visualizer, marks: Mapping[str, tuple]) -> None:
    """Closest approaches: for each name, the two closest points (p_a, p_b) of the pair as
    small red spheres, at ``wbc/clearance/<name>/a`` and ``.../b``."""
    for name, (p_a, p_b) in marks.items():
        for key, p in (("a", p_a), ("b", p_b)):
            path = f"{ROOT}/clearance/{node_name(str(name))}/{key}"
            vis[path].set_object(g.Sphere(CLEARANCE_MARK_RADIUS), material(CLEARANCE_COLOUR))
            vis[path].set_transform(homogeneous(p=tuple(float(v) for v in p)))


AXES_PATH = "axes"  # child name of every frame-axes node (hidden until the page shows them)
FRAME_AXES_SCALE = 0.25  # [m]
WORLD_AXES_SCALE = 1.0  # [m]


def add_frame_axes(vis: meshcat.Visualizer, robot_scene: RobotScene,
                   frames: Iterable[str]) -> list[str]:
    """Hidden triads (x red, y green, z blue) at the world origin (WORLD_AXES_SCALE) and at
    each named robot frame (FRAME_AXES_SCALE), the latter hung below the frame's parent joint
    node with the frame's constant placement so they move with the robot. Frames the model
    does not have are skipped.

    Returns:
        The meshcat paths of the triads made.
    """
    model = robot_scene.model
    paths = [f"{ROOT}/{AXES_PATH}/world"]
    vis[paths[0]].set_object(g.triad(WORLD_AXES_SCALE))
    for name in frames:
        if not model.existFrame(name):
            continue
        frame = model.frames[model.getFrameId(name)]
        path = f"{robot_scene.joint_paths[frame.parentJoint]}/{AXES_PATH}_{node_name(name)}"
        vis[path].set_object(g.triad(FRAME_AXES_SCALE))
        vis[path].set_transform(se3_matrix(frame.placement))
        paths.append(path)
    for path in paths:
        vis[path].set_property("visible", False)
    return paths


def build_scene(vis: meshcat.Visualizer, robot: Robot, world: World, q0: np.ndarray,
                grid=None, base_path=None, targets: Mapping | Iterable | None = None,
                executed_path=None, base_paths: Iterable | None = None,
                inflated_grid=None, moving: Collection[str] | None = None) -> RobotScene:
    """Draw everything: viewer setup, floor (+ occupancy grid), shelves, zones, obstacles,
    objects, paths, targets and the robot at q0.

    Args:
        vis: A meshcat visualizer (server-backed or recording).
        robot: The robot.
        world: The world at the start of the run.
        q0: Start configuration (the view is centred on its base pose).
        grid: Optional occupancy grid (``occupied``, ``resolution``, ``origin_xy``) of the
            real footprints, drawn as the floor texture.
        base_path: Optional planned base path, (N, 2|3) world x, y[, yaw].
        targets: Optional end-effector target poses (T_world_target).
        executed_path: Optional executed base path, (N, 2|3).
        base_paths: Optional further planned paths (one per planned leg); None or empty
            entries are skipped.
        inflated_grid: Optional inflated copy of ``grid`` (what the planner searched); its
            extra cells are tinted on the floor.
        moving: The objects that may move, each its own node (default: every object); the
            others are merged (:func:`add_objects`).

    Returns:
        The robot's :class:`RobotScene` (to move it later).
    """
    setup_viewer(vis, robot, q0)
    add_floor(vis, world, grid, inflated_grid)
    add_shelves(vis, world)
    add_zones(vis, world)
    add_obstacles(vis, world)
    add_objects(vis, world, moving)
    planned = [p for p in [base_path, *(base_paths or [])]
               if p is not None and len(np.asarray(p)) > 0]
    for k, path in enumerate(planned):
        add_path(vis, "planned" if k == 0 else f"planned{k}", path, PLANNED_PATH_COLOUR,
                 z=0.006, width=PLANNED_PATH_WIDTH)
    if executed_path is not None:
        add_path(vis, "executed", executed_path, EXECUTED_PATH_COLOUR, z=0.009,
                 width=EXECUTED_PATH_WIDTH)
    if targets is not None:
        add_targets(vis, targets)
    scene = RobotScene(robot)
    scene.add_to(vis)
    scene.set_configuration(vis, q0)
    return scene
