"""wbc.viz.scene: the robot's nested joint nodes reproduce Pinocchio's geometry placements, shapes
and colours come from the URDF, the occupancy texture is oriented with +y up."""

from __future__ import annotations

import base64
import io

import meshcat
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from PIL import Image

from wbc.errors import InvalidInputError
from wbc.viz import scene as sc
from wbc.viz.playback import RecordingWindow

FETCH_BLUE = (0.086, 0.506, 0.767)


def compose(robot_scene: sc.RobotScene, q: np.ndarray) -> dict[str, np.ndarray]:
    """T_world_geom of every geometry by walking the joint nodes like the viewer does."""
    local = dict(zip(robot_scene.moving_joints, robot_scene.joint_transforms(q), strict=True))
    model = robot_scene.model
    world = {0: np.eye(4)}
    for j in range(1, model.njoints):
        world[j] = world[model.parents[j]] @ local[j]
    return {node.path: world[node.parent_joint] @ node.T_joint_geom
            for node in robot_scene.geometries}


def random_q(robot, rng) -> np.ndarray:
    q = robot.with_base_pose(robot.pose("ready"), *rng.uniform(-3, 3, 2), rng.uniform(-np.pi,
                                                                                     np.pi))
    lo, hi = robot.position_limits
    for name in robot.joint_names[1:]:
        if robot.is_continuous(name):
            robot.set_joint(q, name, rng.uniform(-np.pi, np.pi))
        else:
            sl = robot.joint_q(name)
            robot.set_joint(q, name, rng.uniform(lo[sl.start], hi[sl.start]))
    return q


def test_nested_joint_nodes_compose_to_pinocchio_geometry_placements(robot):
    robot_scene = sc.RobotScene(robot)
    rng = np.random.default_rng(3)
    assert len(robot_scene.geometries) == len(robot.geometry[0].geometryObjects)
    for _ in range(5):
        q = random_q(robot, rng)
        expected = robot_scene.geometry_placements(q)
        got = compose(robot_scene, q)
        assert expected.keys() == got.keys()
        for path, T in expected.items():
            np.testing.assert_allclose(got[path], T, atol=1e-12, err_msg=path)


def test_geometry_paths_follow_the_kinematic_tree(robot):
    robot_scene = sc.RobotScene(robot)
    paths = {node.name: node.path for node in robot_scene.geometries}
    assert paths["base_link_0"] == "wbc/robot/base/base_link_0"
    assert paths["gripper_link_0"].startswith("wbc/robot/base/torso_lift_joint/shoulder_pan_joint/")
    assert "/wrist_roll_joint/gripper_link_0" in paths["gripper_link_0"]


def test_shapes_sizes_and_colours_come_from_the_urdf(robot):
    rec = RecordingWindow()
    robot_scene = sc.RobotScene(robot)
    robot_scene.add_to(meshcat.Visualizer(window=rec))

    objects = {}
    for raw in rec.commands:
        cmd = umsgpack.unpackb(raw)
        if cmd["type"] == "set_object":
            objects[cmd["path"]] = cmd["object"]
    base = objects["/meshcat/wbc/robot/base/base_link_0"]
    geom, mat = base["geometries"][0], base["materials"][0]
    assert geom["type"] == "CylinderGeometry"
    assert geom["radiusTop"] == pytest.approx(0.28) and geom["height"] == pytest.approx(0.34)
    wheel = next(v for k, v in objects.items() if k.endswith("/r_wheel_link_0"))
    assert wheel["materials"][0]["color"] == sc.colour_int(FETCH_BLUE)
    assert mat["color"] == sc.colour_int((0.356, 0.361, 0.376))
    column = next(v for k, v in objects.items() if k.endswith("/torso_lift_link_0"))
    assert column["geometries"][0]["type"] == "BoxGeometry"
    assert [column["geometries"][0][k] for k in ("width", "height", "depth")] == pytest.approx(
        [0.21, 0.29, 0.64])


def test_cylinder_correction_turns_threejs_y_axis_into_z():
    T = sc.T_Z_CYLINDER_Y_CYLINDER
    np.testing.assert_allclose(T[:3, :3] @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)


def test_png_round_trip_and_occupancy_orientation():
    rgba = np.zeros((2, 3, 4), np.uint8)
    rgba[..., 3] = 255
    rgba[0, 2] = (255, 0, 0, 255)
    img = np.asarray(Image.open(io.BytesIO(sc.png_bytes(rgba))).convert("RGBA"))
    np.testing.assert_array_equal(img, rgba)

    class Grid:
        occupied = np.zeros((2, 3), bool)  # occupied[iy, ix]
        resolution = 0.5
        origin_xy = np.array([1.0, 2.0])

    Grid.occupied[0, 1] = True  # ix = 1, iy = 0: low y, so the bottom row of the image
    rec = RecordingWindow()
    sc.add_occupancy(meshcat.Visualizer(window=rec), Grid())

    cmds = [umsgpack.unpackb(c) for c in rec.commands]
    obj = next(c for c in cmds if c["type"] == "set_object")["object"]
    url = obj["images"][0]["url"]
    png = base64.b64decode(url.split(",", 1)[1])
    tex = np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))
    assert tex.shape == (2, 3, 4)
    assert tuple(tex[1, 1]) == sc.OCCUPIED_CELL_RGBA
    assert (tex[0] == sc.FREE_CELL_RGBA).all() and tuple(tex[1, 0]) == sc.FREE_CELL_RGBA
    plane = obj["geometries"][0]
    assert (plane["width"], plane["height"]) == (1.5, 1.0)
    T = np.array(next(c for c in cmds if c["type"] == "set_transform")["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(T[:2, 3], [1.75, 2.5])


def test_unsupported_inputs_are_rejected_with_the_valid_choices(robot):
    import coal

    with pytest.raises(InvalidInputError, match="supported: Box, Cylinder"):
        sc.shape_geometry(coal.Cone(0.1, 0.2))
    with pytest.raises(InvalidInputError, match="expected an existing"):
        sc.mesh_geometry("/nonexistent/part.ply", np.ones(3))
    with pytest.raises(InvalidInputError, match=r"\(N, 2\)"):
        sc.path_points(np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"expected shape \(23,\)"):
        sc.RobotScene(robot).joint_transforms(np.zeros(3))


def test_view_is_centred_on_the_start_pose(robot):
    q0 = robot.with_base_pose(robot.pose("tuck"), 4.0, -2.0, 0.5)
    T = sc.view_offset(robot, q0)
    np.testing.assert_allclose(T @ [4.0, -2.0, sc.LOOK_HEIGHT, 1.0], [0, 0, 0, 1], atol=1e-12)
    assert isinstance(sc.se3_matrix(pin.SE3.Identity()), np.ndarray)


def test_a_world_without_extent_still_gets_a_floor(robot):
    from wbc.world import World

    rec = RecordingWindow()
    sc.add_floor(meshcat.Visualizer(window=rec), World(size_xy=(0.0, 0.0)))
    cmds = [umsgpack.unpackb(c) for c in rec.commands]
    assert [c["path"] for c in cmds] == ["/Grid"] and cmds[0]["value"] is True


def _commands(rec) -> list[dict]:
    return [umsgpack.unpackb(c) for c in rec.commands]


def test_a_raised_bin_stands_on_a_stand_from_the_floor(robot):
    from wbc.world import DropZone, World

    rec = RecordingWindow()
    world = World(size_xy=(4.0, 4.0), zones={
        "bin": DropZone("bin", (2.0, 1.0, 0.45), (0.4, 0.3), wall_height=0.15),
        "mark": DropZone("mark", (1.0, 1.0, 0.0), (0.5, 0.5))})
    sc.add_zones(meshcat.Visualizer(window=rec), world)
    cmds = _commands(rec)
    objects = {c["path"]: c["object"]["geometries"][0] for c in cmds if c["type"] == "set_object"}
    poses = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds
             if c["type"] == "set_transform"}
    stand = objects["/meshcat/wbc/zones/bin/stand"]
    height = stand["depth"]  # THREE BoxGeometry(width=x, height=y, depth=z)
    z = poses["/meshcat/wbc/zones/bin/stand"][2, 3]
    assert z - height / 2 == pytest.approx(0.0, abs=1e-12)  # on the floor
    assert 0.44 <= z + height / 2 <= 0.45  # up to the bin's floor
    assert stand["width"] >= 0.4 and stand["height"] >= 0.3
    walls = [p for p in objects if p.startswith("/meshcat/wbc/zones/bin/wall")]
    assert len(walls) == 4
    for p in walls:  # the walls rise from the bin's floor
        assert poses[p][2, 3] - objects[p]["depth"] / 2 == pytest.approx(0.45)
    assert not any(p.startswith("/meshcat/wbc/zones/mark/stand") for p in objects)


def test_the_inflation_margin_is_tinted_and_must_match_the_grid():
    class Grid:
        def __init__(self, occupied):
            self.occupied, self.resolution, self.origin_xy = occupied, 0.1, np.zeros(2)

    occ = np.zeros((3, 4), bool)
    occ[1, 1] = True
    inflated = occ.copy()
    inflated[0:3, 0:3] = True
    rec = RecordingWindow()
    sc.add_occupancy(meshcat.Visualizer(window=rec), Grid(occ), Grid(inflated))
    obj = next(c for c in _commands(rec) if c["type"] == "set_object")["object"]
    png = base64.b64decode(obj["images"][0]["url"].split(",", 1)[1])
    tex = np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))[::-1]  # row 0 = lowest y
    assert tuple(tex[1, 1]) == sc.OCCUPIED_CELL_RGBA
    assert tuple(tex[0, 0]) == tuple(tex[2, 2]) == sc.INFLATED_CELL_RGBA
    assert tuple(tex[0, 3]) == sc.FREE_CELL_RGBA
    with pytest.raises(InvalidInputError, match=r"grid's shape \(3, 4\)"):
        sc.add_occupancy(meshcat.Visualizer(window=RecordingWindow()), Grid(occ),
                         Grid(np.zeros((2, 2), bool)))


def test_paths_are_flat_ribbons_of_their_width_along_the_path():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 2.0]])  # a repeated vertex
    vertices, faces = sc.ribbon_mesh(xy, 0.1, 0.006)
    assert vertices.dtype == np.float32 and faces.dtype == np.uint32
    assert len(faces) == 4 and len(vertices) == 8  # two segments of non-zero length
    np.testing.assert_allclose(vertices[:, 2], 0.006)
    np.testing.assert_allclose(vertices[:4, :2], [[0, -0.05], [1, -0.05], [1, 0.05], [0, 0.05]],
                               atol=1e-7)
    np.testing.assert_allclose(vertices[4:, :2], [[1.05, 0], [1.05, 2], [0.95, 2], [0.95, 0]],
                               atol=1e-7)
    for a, b, c in vertices[faces.astype(int)][..., :2]:  # counter-clockwise from above
        (ux, uy), (vx, vy) = b - a, c - a
        assert ux * vy - uy * vx > 0
    rec = RecordingWindow()
    sc.add_path(meshcat.Visualizer(window=rec), "planned", xy, sc.PLANNED_PATH_COLOUR)
    obj = next(c for c in _commands(rec) if c["type"] == "set_object")
    assert obj["path"] == "/meshcat/wbc/path/planned/ribbon"
    assert obj["object"]["materials"][0]["color"] == sc.colour_int(sc.PLANNED_PATH_COLOUR)


def test_the_camera_looks_from_behind_left_with_a_narrow_field_of_view(robot):
    rec = RecordingWindow()
    sc.setup_viewer(meshcat.Visualizer(window=rec), robot,
                    robot.with_base_pose(robot.pose("tuck"), 1.0, 1.0, np.pi / 2))
    props = {c["property"]: c["value"] for c in _commands(rec)
             if c["type"] == "set_property" and c["path"].startswith("/Cameras/default")}
    assert props["fov"] == sc.CAMERA_FOV < 75
    dx, dz, minus_dy = props["position"]  # meshcat's rotated camera frame: (x, z, -y)
    # robot facing +y: behind is -y, its left is -x
    assert dx < -1.0 and -minus_dy < -1.0 and dz > 1.0


def test_a_densely_sampled_path_is_drawn_with_few_vertices_and_stays_on_it():
    s = np.linspace(0.0, 1.0, 401)
    xy = np.column_stack([4.0 * s, np.where(s < 0.5, 0.0, 4.0 * (s - 0.5))])  # an L, 1 cm apart
    rec = RecordingWindow()
    sc.add_path(meshcat.Visualizer(window=rec), "planned", xy, sc.PLANNED_PATH_COLOUR,
                width=0.05)
    geometry = next(c for c in _commands(rec) if c["type"] == "set_object")["object"][
        "geometries"][0]
    ext = geometry["data"]["attributes"]["position"]["array"]
    vertices = np.frombuffer(ext.data, "<f4").reshape(-1, 3)
    assert len(vertices) == 8  # two straight legs: two rectangles
    centre = 0.5 * (vertices[0::4, :2] + vertices[3::4, :2])  # segment starts
    np.testing.assert_allclose(centre, [[0, 0], [2, 0]], atol=1e-6)


def test_objects_that_never_move_are_one_closed_mesh_per_colour():
    """A world of stored objects: only the moving one is a node; the others are a mesh per
    palette colour whose solids are the objects (a box's corners where the world has them,
    every solid closed and facing outwards: its signed volume is the object's)."""
    from wbc.world import World, WorldObject

    rng = np.random.default_rng(4)
    objects = {}
    for k in range(30):
        R = pin.utils.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3))
        T = pin.SE3(R, rng.uniform(-2.0, 2.0, 3))
        shape, size = ("cylinder", (0.04, 0.15)) if k % 5 == 4 else ("box", (0.06, 0.1, 0.2))
        objects[f"o{k}"] = WorldObject(f"o{k}", shape, size, 0.3, 0.8, T)
    world = World(size_xy=(4.0, 4.0), origin_xy=(-2.0, -2.0), objects=objects)
    rec = RecordingWindow()
    sc.add_objects(meshcat.Visualizer(window=rec), world, moving={"o3"})
    meshes = [c["path"] for c in _commands(rec) if c["type"] == "set_object"]
    assert "/meshcat/wbc/objects/o3/shape" in meshes
    stored = [p for p in meshes if p.startswith("/meshcat/" + sc.STORED_PATH)]
    assert len(stored) == len(meshes) - 1 == len(sc.OBJECT_PALETTE)

    for obj in objects.values():
        vertices, faces = sc.still_objects_mesh([obj])
        a, b, c = (vertices[faces[:, i]].astype(float) for i in range(3))
        volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
        if obj.shape == "box":
            assert np.allclose(sorted(map(tuple, vertices)), sorted(map(tuple, obj.corners())),
                               atol=1e-6)
            assert volume == pytest.approx(np.prod(obj.size), rel=1e-4)
        else:
            r, h = obj.size
            n = sc.CYLINDER_SIDES
            assert volume == pytest.approx(0.5 * n * np.sin(2 * np.pi / n) * r * r * h, rel=1e-4)
            local = (vertices - obj.T_world_object.translation) @ obj.T_world_object.rotation
            assert np.allclose(np.hypot(local[:, 0], local[:, 1]), r, atol=1e-6)
            assert np.allclose(np.abs(local[:, 2]), h / 2, atol=1e-6)
    vertices, faces = sc.still_objects_mesh(objects.values())
    assert len(faces) == 24 * 12 + 6 * len(sc.PRISM_FACES) and faces.max() == len(vertices) - 1
