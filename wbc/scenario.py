"""Scenario files: one YAML describes a whole run (robot, world, task, planner, control, sim).

Loading validates everything before anything runs: types, ranges and sizes, unknown keys
(typos), names that steps refer to, the controller gains, and physical sanity (objects resting on
a surface and inside no solid, zones and poses inside the map and out of occupied space, the
start pose free). Every error is a :class:`ScenarioError` whose message names the file, the field
path (or the line) and what was expected, e.g.::

    scenarios/x.yaml: world.objects[0].size: expected 3 positive numbers, got [0.1, -0.2]

The file is read by :func:`wbc.yaml_io.load_mapping` (strict UTF-8, safe schema, no duplicate
keys, bounded aliases and nesting). Every size is bounded (the ``MAX_*`` constants below) so a
valid scenario cannot exhaust memory or run unbounded. Relative paths (``robot.name`` as a
robot.yaml, ``world.map.file``) resolve against the scenario file's folder. The schema, field by
field, with its limits, is the commented ``scenarios/warehouse_pick.yaml``. All lengths in
metres, angles in radians, masses in kg, times in seconds.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from wbc.errors import InvalidInputError
from wbc.wholebody.options import WholeBodyOptions
from wbc.world import BOARD_THICKNESS, DropZone, Obstacle, Shelf, World, WorldObject
from wbc.yaml_io import FieldReader, load_mapping, show

SURFACE_TOLERANCE = 0.005  # [m] an object "rests on" a surface when its bottom is this close

# Bounds on everything a scenario can size (stated in scenarios/warehouse_pick.yaml's comments).
MAX_COORD = 1.0e4  # [m] |coordinate| of any point, and any extent
MAX_MAP_CELLS = 4_000_000  # cells of the planning grid (e.g. 100 m x 100 m at 5 cm)
MAX_OBSTACLES = 1_000
MAX_SHELVES = 200
MAX_BOARDS = 20  # per shelf
MAX_OBJECTS = 10_000
MAX_ZONES = 1_000
MAX_STEPS = 100
MAX_OBJECT_SIZE = 5.0  # [m] any dimension of an object
MAX_HEIGHT = 20.0  # [m] obstacles, shelves, zone floors, reach targets
MAX_MASS = 1_000.0  # [kg]
MAX_TIME_LIMIT = 3_600.0  # [s] of simulated time
MAX_SIM_STEPS = 20_000_000  # time_limit / dt
MAX_LOG_VALUES = 64_000_000  # logged numbers: time_limit * log_rate_hz * (100 + 7 objects)
MAX_GAIN = 1.0e6  # any controller gain
MAX_FORCE = 1.0e4  # [N] any effort at parse time (a grasp's: at most the gripper's max_effort)
MAX_NAME_CHARS = 64  # scenario, shelf, object and zone names
MAX_DESCRIPTION_CHARS = 2_000
MAX_PATH_CHARS = 1_024  # robot.name, world.map.file
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")  # scenario name: a safe folder name under runs/
_ANGLE = 2.0 * math.pi  # [rad] |yaw| bound

class ScenarioError(InvalidInputError):
    """A scenario file is invalid. ``path`` is the file, ``field`` the dotted field path."""

    def __init__(self, path: str, field_path: str, message: str):
        self.path = path
        self.field = field_path
        where = f"{path}: {field_path}: " if field_path else f"{path}: "
        super().__init__(where + message)


# ------------------------------------------------------------------------------ sections
@dataclass(frozen=True)
class RobotSpec:
    """The scenario's ``robot`` section: which robot, where it starts and in which pose."""

    name: str  # robot name or robot.yaml path
    start: tuple[float, float, float]  # (x, y, yaw) of base_link in the world
    pose: str  # initial named pose


@dataclass(frozen=True)
class MapSpec:
    """The ``world.map`` section: the planning grid's extent and resolution, or a ROS map file."""

    size: tuple[float, float]  # [m]
    resolution: float  # [m/cell]
    origin: tuple[float, float]  # world xy of the map's lower-left corner
    file: Path | None  # a ROS map.yaml (then size, resolution and origin come from it)


@dataclass(frozen=True)
class Step:
    """One task step: ``kind`` is pick | place | go_to | reach; ``args`` its fields."""

    kind: str
    args: Mapping[str, Any]


@dataclass(frozen=True)
class PlannerSpec:
    """The ``planner`` section: A*'s neighbourhood (4 or 8), heuristic and the base's inflation."""

    connectivity: int = 8
    heuristic: str = "octile"
    inflation: float = 0.05  # [m] margin added to the base's footprint radius
    corner_cutting: bool = False


@dataclass(frozen=True)
class ControlSpec:
    """The ``control`` section: the arm's and base's controllers, their streaming rate [Hz], gain
    overrides and the grasp effort."""

    arm: str = "computed_torque"  # pid | computed_torque | whole_body
    base: str = "kanayama"  # pid | kanayama
    rate_hz: float = 200.0  # trajectory streaming rate
    gains: Mapping[str, Any] = field(default_factory=dict)  # overrides of robot.yaml gains
    grasp_effort: float | None = None  # [N] per finger when grasping; None: the gripper's max
    whole_body: WholeBodyOptions = field(default_factory=WholeBodyOptions)  # arm: whole_body


@dataclass(frozen=True)
class SimSpec:
    """The ``sim`` section: the simulator's step, the run's time limit, the seed of every random
    draw and the log's sampling rate."""

    dt: float = 0.001  # [s] simulator step
    time_limit: float = 300.0  # [s] simulated time after which the run fails
    seed: int = 0
    log_rate_hz: float = 100.0  # [Hz] rate of the logged samples


CAMERA_MODES = ("chase", "follow", "fixed", "top")  # the playback's cameras (wbc.viz.camera)


@dataclass(frozen=True)
class OutputSpec:
    """The ``output`` section: which artefacts a run writes besides its log and report."""

    plots: bool = True
    playback: bool = True
    csv: bool = False
    camera: str = "chase"  # the playback's first camera, one of CAMERA_MODES (wbc.viz.camera)


@dataclass(frozen=True)
class WeakMotor:
    """A joint whose motor delivers only ``effort_scale`` of its effort limit."""

    joint: str  # a joint of the robot with an actuator
    effort_scale: float  # its effort limit is multiplied by this (0..1)


@dataclass(frozen=True)
class FaultSpec:
    """Injected faults (all off by default); see :mod:`wbc.sim.faults` for how each is drawn."""

    object_pose_sigma: tuple[float, float] = (0.0, 0.0)  # perception error [m, rad]
    mass_error: float = 0.0  # true mass = declared * (1 + U(-e, e))
    wheel_slip: float = 0.0  # fraction U(0, s) of each commanded wheel speed lost per tick
    joint_noise: float = 0.0  # [rad | m] encoder noise (std) on every measured joint position
    odometry_noise: float = 0.0  # [m] std of the measured base position (yaw: / half track)
    weak_motor: WeakMotor | None = None

    @property
    def any(self) -> bool:
        """True when at least one fault is on."""
        return self != FaultSpec()


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``world()`` builds a fresh mutable :class:`World` each call."""

    path: Path
    name: str
    description: str
    robot: RobotSpec
    map: MapSpec
    obstacles: tuple[Obstacle, ...]
    shelves: tuple[Shelf, ...]
    objects: tuple[WorldObject, ...]
    zones: tuple[DropZone, ...]
    task: tuple[Step, ...]
    planner: PlannerSpec
    control: ControlSpec
    sim: SimSpec
    output: OutputSpec
    faults: FaultSpec = field(default_factory=FaultSpec)
    raw: Mapping[str, Any] = field(repr=False, default_factory=dict)

    def world(self) -> World:
        """A fresh mutable :class:`World` of the scenario's map, obstacles, shelves, objects
        and zones."""
        return World(size_xy=self.map.size, origin_xy=self.map.origin,
                     obstacles=list(self.obstacles),
                     shelves={s.name: s for s in self.shelves},
                     objects={o.name: o for o in self.objects},
                     zones={z.name: z for z in self.zones})

    def movable_objects(self) -> list[str]:
        """The objects that can move: those the task picks (nothing else is ever grasped, so
        the others stay where the scenario puts them). Only these are logged and reported, so
        a world of many stored objects costs no more per tick than one with a few."""
        return sorted({str(step.args["object"]) for step in self.task if step.kind == "pick"})

    def with_seed(self, seed: int) -> Scenario:
        """This scenario with ``sim.seed`` replaced by ``seed``."""
        return replace(self, sim=replace(self.sim, seed=int(seed)))


# ------------------------------------------------------------------------------ load
def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: With the file, the field path (or line) and what was expected.
    """
    p = Path(path)
    shown = str(path)
    raw = load_mapping(p, lambda message: ScenarioError(shown, "", message))
    return parse(raw, shown, base_dir=p.parent)


def parse(raw: Any, path: str = "<scenario>", base_dir: Path | None = None) -> Scenario:
    """Validate an already-parsed YAML document (see :func:`load`); relative paths resolve
    against ``base_dir`` (default: the working directory)."""
    r = FieldReader(lambda field_path, message: ScenarioError(path, field_path, message))
    top = r.mapping(raw, "", {"version", "name", "description", "robot", "world", "task",
                              "planner", "control", "sim", "output", "faults"},
                    {"version", "robot", "world", "task"})
    version = top["version"]
    if isinstance(version, bool) or version != 1 or not isinstance(version, int):
        raise r.fail("version", f"expected 1, got {show(version)}")
    base_dir = base_dir or Path.cwd()
    name = _name(r, top.get("name"), Path(path).stem)
    description = top.get("description")
    description = "" if description is None else r.string(description, "description",
                                                           max_len=MAX_DESCRIPTION_CHARS)

    robot = _robot(r, top["robot"], base_dir)
    world = r.mapping(top["world"], "world",
                      {"map", "obstacles", "shelves", "objects", "zones"}, {"map"})
    map_spec, map_grid = _map(r, world["map"], base_dir)

    def section(key: str, build: Callable, limit: int) -> tuple:
        items = r.items(world.get(key), f"world.{key}", limit)
        return tuple(build(r, x, f"world.{key}[{i}]") for i, x in enumerate(items))

    obstacles = section("obstacles", _obstacle, MAX_OBSTACLES)
    shelves = section("shelves", _shelf, MAX_SHELVES)
    zones = section("zones", _zone, MAX_ZONES)
    objects = section("objects", _object, MAX_OBJECTS)
    for kind, items in (("shelves", shelves), ("zones", zones), ("objects", objects)):
        _unique(r, [x.name for x in items], f"world.{kind}")

    steps = tuple(_step(r, s, f"task[{i}]")
                  for i, s in enumerate(r.items(top["task"], "task", MAX_STEPS)))
    if not steps:
        raise r.fail("task", "expected at least one step")

    scenario = Scenario(
        path=Path(path), name=name, description=description, robot=robot, map=map_spec,
        obstacles=obstacles, shelves=shelves, objects=objects, zones=zones, task=steps,
        planner=_planner(r, top.get("planner")), control=_control(r, top.get("control")),
        sim=_sim(r, top.get("sim")), output=_output(r, top.get("output")), raw=top)
    _check_budget(r, scenario)
    for i, step in enumerate(steps):
        if (step.kind == "pick" and "on_the_move" in step.args
                and scenario.control.arm != "whole_body"):
            raise r.fail(f"task[{i}].pick.on_the_move", "a pick on the move needs the "
                         f"whole-body controller (control.arm: whole_body), got "
                         f"{scenario.control.arm!r}")
        if step.kind == "gripper_path" and scenario.control.arm != "whole_body":
            raise r.fail(f"task[{i}].gripper_path", "a task-space path needs the whole-body "
                         f"controller (control.arm: whole_body), got {scenario.control.arm!r}")
    facts = _robot_facts(r, robot.name)
    _check_references(r, scenario, facts)
    _check_gains(r, scenario, facts)
    _check_physics(r, scenario, facts, map_grid)
    if top.get("faults") is not None:
        from dataclasses import replace

        scenario = replace(scenario, faults=_faults(r, top["faults"], scenario.robot.name))
    return scenario


def _name(r: FieldReader, raw: Any, stem: str) -> str:
    """The scenario's name, also its run folder ``runs/<name>``: letters, digits, ``_.-``."""
    if raw is None:  # from the file name, made safe
        safe = re.sub(r"[^A-Za-z0-9_.-]", "_", stem).lstrip("._-")[:MAX_NAME_CHARS]
        return safe or "scenario"
    name = r.string(raw, "name", max_len=MAX_NAME_CHARS)
    if not _NAME.fullmatch(name):
        raise r.fail("name", f"expected letters, digits, '_', '.' or '-' (starting with a letter "
                             f"or digit; it names the run folder runs/<name>), got {show(name)}")
    return name


def _robot(r: FieldReader, raw: Any, base_dir: Path) -> RobotSpec:
    d = r.mapping(raw, "robot", {"name", "start", "pose"}, {"name", "start"})
    name = r.string(d["name"], "robot.name", max_len=MAX_PATH_CHARS)
    from wbc.robot import available_robots

    if name.endswith((".yaml", ".yml")):
        path = base_dir / name
        if not path.is_file():
            raise r.fail("robot.name", f"robot description not found: {path} (a relative path "
                                       f"resolves against the scenario's folder)")
        name = str(path)
    elif name not in available_robots():
        raise r.fail("robot.name", f"expected one of {', '.join(available_robots())} or a "
                                   f"robot.yaml path, got {show(name)}")
    start = _pose2d(r, d["start"], "robot.start")
    return RobotSpec(name=name, start=start,
                     pose=r.string(d.get("pose", "tuck"), "robot.pose", max_len=MAX_NAME_CHARS))


def _xy(r: FieldReader, raw: Any, where: str) -> tuple[float, float]:
    return r.vector(raw, where, 2, bound=MAX_COORD)


def _yaw(r: FieldReader, raw: Any, where: str) -> float:
    return r.number(raw, where, -_ANGLE, _ANGLE)


def _pose2d(r: FieldReader, raw: Any, where: str) -> tuple[float, float, float]:
    if isinstance(raw, Mapping):
        d = r.mapping(raw, where, {"x", "y", "yaw"}, {"x", "y"})
        return (r.number(d["x"], f"{where}.x", -MAX_COORD, MAX_COORD),
                r.number(d["y"], f"{where}.y", -MAX_COORD, MAX_COORD),
                _yaw(r, d.get("yaw", 0.0), f"{where}.yaw"))
    x, y, yaw = r.vector(raw, where, 3, bound=MAX_COORD)
    return x, y, _yaw(r, yaw, f"{where}[2]")


def _map(r: FieldReader, raw: Any, base_dir: Path) -> tuple[MapSpec, Any]:
    """The map's spec and, for a ROS map file, its occupancy grid (else None)."""
    d = r.mapping(raw, "world.map", {"size", "resolution", "origin", "file"})
    if "file" in d:
        file = base_dir / r.string(d["file"], "world.map.file", max_len=MAX_PATH_CHARS)
        if not file.is_file():
            raise r.fail("world.map.file", f"file not found: {file} (a relative path resolves "
                                           f"against the scenario's folder)")
        if "size" in d or "origin" in d or "resolution" in d:
            raise r.fail("world.map", "give either file or size/resolution/origin, not both")
        from wbc.planning.grid import load_ros_map

        try:
            grid = load_ros_map(file, max_cells=MAX_MAP_CELLS)
        except InvalidInputError as exc:
            raise r.fail("world.map.file", f"not a valid ROS map: {exc}") from exc
        if np.any(np.abs(grid.origin_xy) > MAX_COORD):
            raise r.fail("world.map.file", f"the map's origin {grid.origin_xy.tolist()} is "
                                           f"beyond {MAX_COORD:g} m")
        (sx, sy), (ox, oy) = grid.size_xy_m, grid.origin_xy
        return MapSpec(size=(float(sx), float(sy)), resolution=grid.resolution,
                       origin=(float(ox), float(oy)), file=file), grid
    if "size" not in d:
        raise r.fail("world.map.size", "missing (required unless world.map.file is given)")
    size = r.vector(d["size"], "world.map.size", 2, positive=True, bound=MAX_COORD)
    resolution = r.number(d.get("resolution", 0.05), "world.map.resolution", 0.005, 1.0)
    cells = math.ceil(size[0] / resolution) * math.ceil(size[1] / resolution)
    if cells > MAX_MAP_CELLS:
        raise r.fail("world.map", f"{size[0]:g} m x {size[1]:g} m at {resolution:g} m is "
                                  f"{cells:,} cells; at most {MAX_MAP_CELLS:,} (coarser "
                                  f"resolution or a smaller map)")
    return MapSpec(size=size, resolution=resolution,
                   origin=_xy(r, d.get("origin", [0.0, 0.0]), "world.map.origin"),
                   file=None), None


def _obstacle(r: FieldReader, raw: Any, where: str) -> Obstacle:
    d = r.mapping(raw, where, {"rectangle", "circle"})
    if len(d) != 1:
        raise r.fail(where, "expected exactly one of rectangle, circle")
    if "rectangle" in d:
        w = f"{where}.rectangle"
        e = r.mapping(d["rectangle"], w, {"center", "size", "yaw", "height"}, {"center", "size"})
        return Obstacle("rectangle", _xy(r, e["center"], f"{w}.center"),
                        size_xy=r.vector(e["size"], f"{w}.size", 2, positive=True,
                                         bound=MAX_COORD),
                        yaw=_yaw(r, e.get("yaw", 0.0), f"{w}.yaw"),
                        height=r.positive(e.get("height", 1.0), f"{w}.height", MAX_HEIGHT))
    w = f"{where}.circle"
    e = r.mapping(d["circle"], w, {"center", "radius", "height"}, {"center", "radius"})
    return Obstacle("circle", _xy(r, e["center"], f"{w}.center"),
                    radius=r.positive(e["radius"], f"{w}.radius", MAX_COORD),
                    height=r.positive(e.get("height", 1.0), f"{w}.height", MAX_HEIGHT))


def _shelf(r: FieldReader, raw: Any, where: str) -> Shelf:
    d = r.mapping(raw, where, {"name", "center", "yaw", "size", "boards"},
                  {"name", "center", "size", "boards"})
    size = r.vector(d["size"], f"{where}.size", 3, positive=True, bound=MAX_HEIGHT)
    if min(size) < 2.0 * BOARD_THICKNESS:
        raise r.fail(f"{where}.size", f"expected every side >= {2 * BOARD_THICKNESS:g} m (two "
                                      f"panel thicknesses), got {show(list(size))}")
    boards = r.items(d["boards"], f"{where}.boards", MAX_BOARDS)
    heights = tuple(r.number(b, f"{where}.boards[{i}]", BOARD_THICKNESS, size[2])
                    for i, b in enumerate(boards))
    if not heights:
        raise r.fail(f"{where}.boards", "expected at least one board height")
    return Shelf(name=r.string(d["name"], f"{where}.name", max_len=MAX_NAME_CHARS),
                 center_xy=_xy(r, d["center"], f"{where}.center"),
                 yaw=_yaw(r, d.get("yaw", 0.0), f"{where}.yaw"), size=size,
                 boards=tuple(sorted(heights)))


def _zone(r: FieldReader, raw: Any, where: str) -> DropZone:
    d = r.mapping(raw, where, {"name", "center", "size", "wall_height"},
                  {"name", "center", "size"})
    center = r.vector(d["center"], f"{where}.center", 3, bound=MAX_COORD)
    if not 0.0 <= center[2] <= MAX_HEIGHT:
        raise r.fail(f"{where}.center", f"its floor z = {center[2]:g} m: expected in "
                                        f"[0, {MAX_HEIGHT:g}] m (not below the floor)")
    return DropZone(name=r.string(d["name"], f"{where}.name", max_len=MAX_NAME_CHARS),
                    center=center,
                    size=r.vector(d["size"], f"{where}.size", 2, positive=True, bound=MAX_COORD),
                    wall_height=r.number(d.get("wall_height", 0.0), f"{where}.wall_height", 0.0,
                                         MAX_HEIGHT))


def _object(r: FieldReader, raw: Any, where: str) -> WorldObject:
    d = r.mapping(raw, where, {"name", "shape", "size", "mass", "friction", "pose"},
                  {"name", "shape", "size", "mass", "pose"})
    shape = r.string(d["shape"], f"{where}.shape", ("box", "cylinder"))
    size = r.vector(d["size"], f"{where}.size", 3 if shape == "box" else 2, positive=True,
                    bound=MAX_OBJECT_SIZE)
    pose = r.vector(d["pose"], f"{where}.pose", 4, bound=MAX_COORD)  # x, y, z, yaw
    yaw = _yaw(r, pose[3], f"{where}.pose[3]")
    T = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array(pose[:3]))
    return WorldObject(name=r.string(d["name"], f"{where}.name", max_len=MAX_NAME_CHARS),
                       shape=shape, size=size,
                       mass=r.positive(d["mass"], f"{where}.mass", MAX_MASS),
                       friction=r.number(d.get("friction", 0.5), f"{where}.friction", 0.0, 2.0,
                                         lo_open=True), T_world_object=T)


BASE_PLACEMENTS = ("auto", "standoff")  # a pick's or a place's base_placement
_STEP_FIELDS: dict[str, tuple[set[str], set[str]]] = {
    "pick": ({"object", "effort", "on_the_move", "base_placement"}, {"object"}),
    "place": ({"zone", "base_placement"}, {"zone"}),
    "go_to": ({"pose"}, {"pose"}),
    "reach": ({"pose", "named", "torso"}, set()),
    "gripper_path": ({"segments", "speed", "ramp"}, {"segments"}),
}


def _step(r: FieldReader, raw: Any, where: str) -> Step:
    d = r.mapping(raw, where, set(_STEP_FIELDS))
    if len(d) != 1:
        raise r.fail(where, f"expected exactly one of {', '.join(_STEP_FIELDS)}")
    kind, args = next(iter(d.items()))
    allowed, required = _STEP_FIELDS[kind]
    args = dict(r.mapping(args, f"{where}.{kind}", allowed, required))
    w = f"{where}.{kind}"
    if kind == "pick":
        r.string(args["object"], f"{w}.object", max_len=MAX_NAME_CHARS)
        if "effort" in args:
            # bounded by the robot's gripper (its max_effort) once the robot is known
            args["effort"] = r.number(args["effort"], f"{w}.effort", 0.0, MAX_FORCE,
                                      lo_open=True)
        if "on_the_move" in args:  # the base rolls past the shelf during the grasp
            m = r.mapping(args["on_the_move"], f"{w}.on_the_move", {"speed", "past"},
                          {"speed"})
            args["on_the_move"] = {
                "speed": r.number(m["speed"], f"{w}.on_the_move.speed", 0.0, 0.5, lo_open=True),
                "past": r.number(m.get("past", 0.8), f"{w}.on_the_move.past", 0.2, 10.0)}
    elif kind == "place":
        r.string(args["zone"], f"{w}.zone", max_len=MAX_NAME_CHARS)
    elif kind == "go_to":
        args["pose"] = _pose2d(r, args["pose"], f"{w}.pose")
    elif kind == "gripper_path":
        args.update(_gripper_path(r, args, w))
    else:
        if ("pose" in args) == ("named" in args):
            raise r.fail(w, "expected exactly one of pose (x, y, z, roll, pitch, yaw in the "
                            "world) or named (a pose of the robot)")
        if "pose" in args:
            pose = r.vector(args["pose"], f"{w}.pose", 6, bound=MAX_COORD)
            for k, axis in ((3, "roll"), (4, "pitch"), (5, "yaw")):
                _yaw(r, pose[k], f"{w}.pose[{k}] ({axis})")
            if not 0.0 <= pose[2] <= MAX_HEIGHT:
                raise r.fail(f"{w}.pose[2]", f"expected a height in [0, {MAX_HEIGHT:g}] m, got "
                                             f"{pose[2]:g}")
            args["pose"] = pose
        else:
            r.string(args["named"], f"{w}.named", max_len=MAX_NAME_CHARS)
        if "torso" in args:
            args["torso"] = r.number(args["torso"], f"{w}.torso", 0.0, 1.0)
    if kind in ("pick", "place"):
        # auto: wbc.planning.placement chooses the base pose and the torso with the arm's IK;
        # standoff: the fixed standoff of wbc.task.targets
        args["base_placement"] = r.string(args.get("base_placement", "auto"),
                                          f"{w}.base_placement", choices=BASE_PLACEMENTS)
    return Step(kind=kind, args=args)


def _gripper_path(r: FieldReader, args: Mapping[str, Any], w: str) -> dict[str, Any]:
    """``gripper_path: {segments: [{line: [dx, dy, dz]} | {arc: {center: [dx, dy], angle}}],
    speed, ramp}`` (base frame at the step's start, see :mod:`wbc.task.gripper_path`)."""
    segs = args["segments"]
    if not isinstance(segs, list) or not 1 <= len(segs) <= 100:
        raise r.fail(f"{w}.segments", f"expected a list of 1 to 100 segments, got {show(segs)}")
    out: list[dict[str, Any]] = []
    for k, seg in enumerate(segs):
        ws = f"{w}.segments[{k}]"
        d = r.mapping(seg, ws, {"line", "arc"})
        if len(d) != 1:
            raise r.fail(ws, "expected exactly one of line, arc")
        if "line" in d:
            out.append({"line": tuple(r.vector(d["line"], f"{ws}.line", 3, bound=MAX_COORD))})
        else:
            a = r.mapping(d["arc"], f"{ws}.arc", {"center", "angle"}, {"center", "angle"})
            center = tuple(r.vector(a["center"], f"{ws}.arc.center", 2, bound=MAX_COORD))
            angle = r.number(a["angle"], f"{ws}.arc.angle", -2 * math.pi, 2 * math.pi)
            if math.hypot(*center) < 1e-6:
                raise r.fail(f"{ws}.arc.center", "the centre is the arc's start point")
            out.append({"arc": {"center": center, "angle": angle}})
    res: dict[str, Any] = {"segments": out}
    if "speed" in args:
        res["speed"] = r.number(args["speed"], f"{w}.speed", 0.0, 1.0, lo_open=True)
    if "ramp" in args:
        res["ramp"] = r.number(args["ramp"], f"{w}.ramp", 0.05, 10.0)
    return res


def _section(r: FieldReader, raw: Any, where: str, spec: dict[str, Callable[[Any, str], Any]],
             cls: type) -> Any:
    d = r.mapping(raw if raw is not None else {}, where, set(spec))
    return cls(**{k: spec[k](v, f"{where}.{k}") for k, v in d.items()})


def _planner(r: FieldReader, raw: Any) -> PlannerSpec:
    def connectivity(v: Any, w: str) -> int:
        if isinstance(v, bool) or v not in (4, 8) or not isinstance(v, int):
            raise r.fail(w, f"expected 4 or 8, got {show(v)}")
        return v

    return _section(r, raw, "planner", {
        "connectivity": connectivity,
        "heuristic": lambda v, w: r.string(v, w, ("octile", "euclidean", "manhattan",
                                                  "chebyshev", "zero")),
        "inflation": lambda v, w: r.number(v, w, 0.0, 2.0),
        "corner_cutting": r.boolean}, PlannerSpec)


_GAIN_SECTIONS = ("pid", "computed_torque", "base", "wheel_velocity")


def _control(r: FieldReader, raw: Any) -> ControlSpec:
    def gains(v: Any, w: str) -> Mapping[str, Any]:
        return dict(r.mapping(v if v is not None else {}, w, set(_GAIN_SECTIONS)))

    def whole_body(v: Any, w: str) -> WholeBodyOptions:
        d = r.mapping(v if v is not None else {}, w,
                      {f.name for f in fields(WholeBodyOptions)})
        for key, value in d.items():  # the options check signs and types; bound sizes here
            if isinstance(value, (int, float)) and not isinstance(value, bool) and not (
                    abs(value) <= MAX_GAIN):
                raise r.fail(f"{w}.{key}", f"expected a number of magnitude <= {MAX_GAIN:g}, "
                                           f"got {show(value)}")
        try:
            return WholeBodyOptions(**d)
        except InvalidInputError as exc:  # "whole_body.<field>: <what was expected>"
            field_name, _, message = str(exc).partition(": ")
            raise r.fail(f"control.{field_name}", message) from None

    spec = _section(r, raw, "control", {
        "arm": lambda v, w: r.string(v, w, ("pid", "computed_torque", "whole_body")),
        "base": lambda v, w: r.string(v, w, ("pid", "kanayama")),
        "rate_hz": lambda v, w: r.number(v, w, 1.0, 1000.0),
        "gains": gains,
        "grasp_effort": lambda v, w: r.number(v, w, 0.0, MAX_FORCE, lo_open=True),
        "whole_body": whole_body}, ControlSpec)
    # A whole_body section alone selects the whole-body controller; with another arm law it
    # would be silently unused.
    given = raw if isinstance(raw, Mapping) else {}
    if "whole_body" in given:
        if "arm" not in given:
            spec = replace(spec, arm="whole_body")
        elif spec.arm != "whole_body":
            raise r.fail("control.whole_body", f"applies to arm: whole_body only, but arm is "
                                               f"{spec.arm!r}; remove one of them")
    return spec


def _sim(r: FieldReader, raw: Any) -> SimSpec:
    return _section(r, raw, "sim", {
        "dt": lambda v, w: r.number(v, w, 1e-5, 0.01),
        "time_limit": lambda v, w: r.positive(v, w, MAX_TIME_LIMIT),
        "seed": lambda v, w: r.integer(v, w, 0, 2**32 - 1),
        "log_rate_hz": lambda v, w: r.number(v, w, 1.0, 1000.0)}, SimSpec)


def _output(r: FieldReader, raw: Any) -> OutputSpec:
    return _section(r, raw, "output", {
        "plots": r.boolean, "playback": r.boolean, "csv": r.boolean,
        "camera": lambda v, w: r.string(v, w, CAMERA_MODES)}, OutputSpec)


def _unique(r: FieldReader, names: list[str], where: str) -> None:
    seen: set[str] = set()
    for i, n in enumerate(names):
        if n in seen:
            raise r.fail(f"{where}[{i}].name", f"duplicate name {n!r}")
        seen.add(n)


def _check_budget(r: FieldReader, s: Scenario) -> None:
    """Bounds on the run's length and its log's size, so a valid scenario ends and fits."""
    steps = s.sim.time_limit / s.sim.dt
    if steps > MAX_SIM_STEPS:
        raise r.fail("sim.time_limit", f"{s.sim.time_limit:g} s at dt = {s.sim.dt:g} s is "
                                       f"{steps:,.0f} steps; at most {MAX_SIM_STEPS:,}")
    moving = len(s.movable_objects())  # the log keeps only the objects the task moves
    values = s.sim.time_limit * s.sim.log_rate_hz * (100 + 7 * moving)
    if values > MAX_LOG_VALUES:
        raise r.fail("sim.log_rate_hz", f"the log of {s.sim.time_limit:g} s at "
                                        f"{s.sim.log_rate_hz:g} Hz with {moving} moving objects "
                                        f"would hold {values:,.0f} numbers; at most "
                                        f"{MAX_LOG_VALUES:,} (lower time_limit or log_rate_hz)")


# ------------------------------------------------------------------------------ robot facts
@dataclass(frozen=True)
class _RobotFacts:
    """What validation needs of the robot (cached: loading a URDF costs tens of ms)."""

    name: str
    poses: frozenset[str]
    joints: frozenset[str]
    has_gripper: bool
    max_effort: float  # [N] per finger (0 without a gripper)
    footprint_radius: float
    gains: Mapping[str, Any]


@lru_cache(maxsize=16)
def _facts_cached(name: str, stamp: int) -> _RobotFacts:
    from wbc.robot import load_robot

    robot = load_robot(name)
    return _RobotFacts(name=robot.name, poses=frozenset(robot.poses),
                       joints=frozenset(robot.joint_names), has_gripper=robot.gripper is not None,
                       max_effort=robot.gripper.max_effort if robot.gripper else 0.0,
                       footprint_radius=robot.base.footprint_radius if robot.base else 0.0,
                       gains=robot.gains)


def _robot_facts(r: FieldReader, name: str) -> _RobotFacts:
    from wbc.robot import robot_description_path

    try:
        path = robot_description_path(name)
        return _facts_cached(str(path), os.stat(path).st_mtime_ns)
    except (InvalidInputError, OSError) as exc:
        raise r.fail("robot.name", f"{name}: {exc}") from exc


def _check_references(r: FieldReader, s: Scenario, robot: _RobotFacts) -> None:
    objects = {o.name for o in s.objects}
    zones = {z.name for z in s.zones}
    if s.robot.pose not in robot.poses:
        raise r.fail("robot.pose", f"expected one of {', '.join(sorted(robot.poses))}, "
                                   f"got {s.robot.pose!r}")
    for i, step in enumerate(s.task):
        w = f"task[{i}].{step.kind}"
        if step.kind in ("pick", "place") and not robot.has_gripper:
            raise r.fail(w, f"robot {robot.name!r} has no gripper described in its robot.yaml")
        if step.kind == "pick" and step.args.get("effort", 0.0) > robot.max_effort:
            raise r.fail(f"{w}.effort", f"expected (0, {robot.max_effort:g}] N (robot "
                                        f"{robot.name!r}'s gripper max_effort), got "
                                        f"{step.args['effort']:g}")
        if step.kind == "pick" and step.args["object"] not in objects:
            raise r.fail(f"{w}.object", f"expected one of the world's objects "
                                        f"({_names(objects)}), got {step.args['object']!r}")
        if step.kind == "place" and step.args["zone"] not in zones:
            raise r.fail(f"{w}.zone", f"expected one of the world's zones "
                                      f"({_names(zones)}), got {step.args['zone']!r}")
        if step.kind == "reach" and "named" in step.args and step.args["named"] not in robot.poses:
            raise r.fail(f"{w}.named", f"expected one of {', '.join(sorted(robot.poses))}, "
                                       f"got {step.args['named']!r}")
    effort = s.control.grasp_effort
    if effort is not None and robot.has_gripper and effort > robot.max_effort:
        raise r.fail("control.grasp_effort", f"expected (0, {robot.max_effort:g}] N (robot "
                                             f"{robot.name!r}'s gripper max_effort), got "
                                             f"{effort:g}")
    held = False
    for i, step in enumerate(s.task):
        if step.kind == "pick":
            if held:
                raise r.fail(f"task[{i}].pick", "the gripper already holds an object: place it "
                                                "first")
            held = True
        elif step.kind == "place":
            if not held:
                raise r.fail(f"task[{i}].place", "nothing is held: a place needs a pick before it")
            held = False


def _names(names: set[str], limit: int = 10) -> str:
    shown = sorted(names)
    return (", ".join(shown[:limit]) + (" ..." if len(shown) > limit else "")) or "none"


def _check_gains(r: FieldReader, s: Scenario, robot: _RobotFacts) -> None:
    """``control.gains`` overrides robot.yaml's ``gains``: each section's keys and ranges.

    pid: {joint: {kp, ki, kd}}; computed_torque: {kp, kd, ki} with ki < kd kp (combined with the
    robot's defaults); base: the fields of the chosen law (kanayama: kx, ky, ktheta; pid: the
    heading PID's, its ``near`` [m] > 0); wheel_velocity: {kp, ki}. Every gain is a number in
    [0, MAX_GAIN].
    """
    from wbc.control.base_tracking import HeadingPIDGains, KanayamaGains, WheelPIGains

    gains = s.control.gains
    w = "control.gains"

    def numbers(raw: Any, where: str, keys: set[str],
                required: set[str] | frozenset[str] = frozenset()) -> dict[str, float]:
        d = r.mapping(raw, where, keys, required)
        return {k: r.number(v, f"{where}.{k}", 0.0, MAX_GAIN, lo_open=k == "near")
                for k, v in d.items()}

    if "pid" in gains:
        d = r.mapping(gains["pid"], f"{w}.pid", robot.joints - {"base"})
        for joint, g in d.items():
            numbers(g, f"{w}.pid.{joint}", {"kp", "ki", "kd"}, {"kp", "ki", "kd"})
    if "computed_torque" in gains:
        ct = numbers(gains["computed_torque"], f"{w}.computed_torque", {"kp", "kd", "ki"})
        merged = {**dict(robot.gains.get("computed_torque") or {}), **ct}
        ki, kd, kp = (float(merged.get(k, 0.0)) for k in ("ki", "kd", "kp"))
        if ki > 0 and ki >= kd * kp:
            raise r.fail(f"{w}.computed_torque", f"expected ki < kd kp (stability), got ki = "
                                                 f"{ki:g}, kd kp = {kd * kp:g}")
    if "base" in gains:
        law = KanayamaGains if s.control.base == "kanayama" else HeadingPIDGains
        numbers(gains["base"], f"{w}.base", {f.name for f in fields(law)})
    if "wheel_velocity" in gains:
        numbers(gains["wheel_velocity"], f"{w}.wheel_velocity",
                {f.name for f in fields(WheelPIGains)})


# ------------------------------------------------------------------------------ physics
class _Solid:
    """A prism standing on z in [z0, z1] over a footprint: a rectangle (centre, half sizes, yaw)
    or a disc (centre, radius); ``label`` names it in messages."""

    def __init__(self, label: str, center: npt.ArrayLike, z0: float, z1: float, *,
                 half: np.ndarray | None = None, yaw: float = 0.0, radius: float = 0.0):
        self.label, self.center, self.z0, self.z1 = label, np.asarray(center, float), z0, z1
        self.half, self.yaw, self.radius = half, yaw, radius
        if half is not None:
            c, s = math.cos(yaw), math.sin(yaw)
            self.axes = np.array([[c, s], [-s, c]])  # rows: the rectangle's x and y axes
            self.reach = np.abs(self.axes.T) @ half  # half extents of its world AABB
        else:
            self.reach = np.array([radius, radius])

    def corners(self) -> np.ndarray:
        """The rectangle's four corners (4, 2) [m] in the world."""
        h = self.half
        if h is None:
            raise ValueError(f"{self.label}: a disc has no corners")
        local = np.array([[h[0], h[1]], [-h[0], h[1]], [-h[0], -h[1]], [h[0], -h[1]]])
        return self.center + local @ self.axes


def _penetrates(a: _Solid, b: _Solid, tol: float) -> bool:
    """True when the two prisms overlap by more than ``tol`` [m] in z and in the plane."""
    if min(a.z1, b.z1) - max(a.z0, b.z0) <= tol:
        return False
    if a.half is None and b.half is None:
        return float(np.linalg.norm(a.center - b.center)) < a.radius + b.radius - tol
    if a.half is None or b.half is None:
        disc, rect = (a, b) if a.half is None else (b, a)
        half = rect.half
        assert half is not None  # two discs were handled above
        local = rect.axes @ (disc.center - rect.center)
        inside = np.all(np.abs(local) < half)
        nearest = np.clip(local, -half, half)
        return bool(inside) or float(np.linalg.norm(local - nearest)) < disc.radius - tol
    ca, cb = a.corners(), b.corners()
    for axis in (*a.axes, *b.axes):  # separating-axis test: overlap on every axis
        pa, pb = ca @ axis, cb @ axis
        if min(pa.max(), pb.max()) - max(pa.min(), pb.min()) <= tol:
            return False
    return True


def _object_solid(label: str, obj: WorldObject) -> _Solid:
    p = obj.T_world_object.translation
    yaw = math.atan2(obj.T_world_object.rotation[1, 0], obj.T_world_object.rotation[0, 0])
    z0, z1 = p[2] - obj.half_height, p[2] + obj.half_height
    if obj.shape == "box":
        return _Solid(label, p[:2], z0, z1, half=0.5 * np.asarray(obj.size[:2]), yaw=yaw)
    return _Solid(label, p[:2], z0, z1, radius=obj.size[0])


def _static_solids(s: Scenario) -> list[_Solid]:
    """Obstacles and every shelf part (boards, side panels, back) as prisms."""
    solids = []
    for i, obs in enumerate(s.obstacles):
        label = f"world.obstacles[{i}]"
        if obs.shape == "circle":
            solids.append(_Solid(label, obs.center_xy, 0.0, obs.height, radius=obs.radius))
        else:
            solids.append(_Solid(label, obs.center_xy, 0.0, obs.height,
                                 half=0.5 * np.asarray(obs.size_xy), yaw=obs.yaw))
    for i, shelf in enumerate(s.shelves):
        parts = shelf.boxes()
        kinds = [f"board at {h:g} m" for h in shelf.boards] + ["side panel", "side panel",
                                                              "back panel"]
        for (centre, size, _), kind in zip(parts, kinds, strict=True):
            solids.append(_Solid(f"world.shelves[{i}] ({shelf.name}) {kind}", centre[:2],
                                 centre[2] - 0.5 * size[2], centre[2] + 0.5 * size[2],
                                 half=0.5 * np.asarray(size[:2]), yaw=shelf.yaw))
    return solids


def _candidates(solid: _Solid, centers: np.ndarray, reaches: np.ndarray) -> np.ndarray:
    """Indices of the prisms whose world AABB overlaps the solid's (a cheap pre-filter)."""
    gap = np.abs(centers - solid.center) - reaches - solid.reach
    return np.flatnonzero(np.all(gap < 0.0, axis=1))


def _check_physics(r: FieldReader, s: Scenario, robot: _RobotFacts, map_grid: Any) -> None:
    (x0, y0), (sx, sy) = s.map.origin, s.map.size

    def inside(x: float, y: float, margin: float = 0.0) -> bool:
        return (x0 + margin <= x <= x0 + sx - margin) and (y0 + margin <= y <= y0 + sy - margin)

    for i, shelf in enumerate(s.shelves):
        if not inside(*shelf.center_xy):
            raise r.fail(f"world.shelves[{i}].center", "outside the map")
    world = s.world()
    for i, obj in enumerate(s.objects):
        p = obj.T_world_object.translation
        if not inside(p[0], p[1]):
            raise r.fail(f"world.objects[{i}].pose", f"({p[0]:g}, {p[1]:g}) is outside the map")
        bottom = p[2] - obj.half_height
        surface = world.surface_below(np.array([p[0], p[1], bottom + SURFACE_TOLERANCE]))
        if abs(bottom - surface) > SURFACE_TOLERANCE:
            raise r.fail(f"world.objects[{i}].pose",
                         f"the object's bottom is at z = {bottom:.3f} m but the surface below it "
                         f"is at z = {surface:.3f} m: objects must rest on a shelf board, a zone "
                         f"or the floor (z = bottom + half height)")
    statics = _static_solids(s)
    _check_objects_free(r, s, statics)
    for i, zone in enumerate(s.zones):
        w = f"world.zones[{i}]"
        hx, hy = 0.5 * zone.size[0], 0.5 * zone.size[1]
        cx, cy = zone.center[:2]
        if not (inside(cx - hx, cy - hy) and inside(cx + hx, cy + hy)):
            raise r.fail(w, f"its area ({cx - hx:g}..{cx + hx:g}, {cy - hy:g}..{cy + hy:g}) is "
                            f"not inside the map")
        area = _Solid(w, (cx, cy), 0.0, zone.center[2] + zone.wall_height + SURFACE_TOLERANCE,
                      half=np.array([hx, hy]))
        for solid in statics:
            if _penetrates(area, solid, SURFACE_TOLERANCE):
                raise r.fail(w, f"the zone overlaps {solid.label}: zones must lie in free space")
    # The robot's footprint disc at the start and at every go_to must be in the map and free.
    radius = robot.footprint_radius
    footprints = _footprints(s)
    poses = [("robot.start", s.robot.start)] + [
        (f"task[{i}].go_to.pose", st.args["pose"]) for i, st in enumerate(s.task)
        if st.kind == "go_to"]
    for where, (x, y, _) in poses:
        if not inside(x, y):
            raise r.fail(where, f"({x:g}, {y:g}) is outside the map")
        disc = _Solid(where, (x, y), 0.0, MAX_HEIGHT, radius=radius)
        for solid in footprints:
            if _penetrates(disc, solid, 0.0):
                raise r.fail(where, f"the robot's footprint (radius {radius:g} m) at "
                                    f"({x:g}, {y:g}) overlaps {solid.label}")
        if map_grid is not None and _disc_blocked(map_grid, (x, y), radius):
            raise r.fail(where, f"the robot's footprint (radius {radius:g} m) at ({x:g}, {y:g}) "
                                f"covers occupied or unknown cells of world.map.file")
    for i, st in enumerate(s.task):
        if st.kind == "reach" and "pose" in st.args:
            x, y, z = st.args["pose"][:3]
            where = f"task[{i}].reach.pose"
            if not inside(x, y):
                raise r.fail(where, f"({x:g}, {y:g}) is outside the map")
            for solid in statics:
                if _contains(solid, (x, y), z):
                    raise r.fail(where, f"({x:g}, {y:g}, {z:g}) is inside {solid.label}")


def _contains(solid: _Solid, xy: tuple[float, float], z: float) -> bool:
    """True when the point lies strictly inside the prism."""
    if not solid.z0 < z < solid.z1:
        return False
    d = np.asarray(xy, dtype=float) - solid.center
    if solid.half is None:
        return float(np.linalg.norm(d)) < solid.radius
    return bool(np.all(np.abs(solid.axes @ d) < solid.half))


def _footprints(s: Scenario) -> list[_Solid]:
    """What the base may not drive into, as in the planning grid: obstacles, shelves' and
    zones' footprints."""
    out = [x for x in _static_solids(s) if x.label.startswith("world.obstacles")]
    out += [_Solid(f"world.shelves[{i}] ({sh.name})", sh.center_xy, 0.0, sh.size[2],
                   half=0.5 * np.asarray(sh.size[:2]), yaw=sh.yaw)
            for i, sh in enumerate(s.shelves)]
    out += [_Solid(f"world.zones[{i}] ({z.name})", z.center[:2], 0.0, MAX_HEIGHT,
                   half=0.5 * np.asarray(z.size)) for i, z in enumerate(s.zones)]
    return out


def _check_objects_free(r: FieldReader, s: Scenario, statics: list[_Solid]) -> None:
    """No object inside a static solid or another object (overlap deeper than the tolerance)."""
    solids = [_object_solid(f"world.objects[{i}] ({o.name})", o) for i, o in enumerate(s.objects)]
    if not solids:
        return
    centers = np.array([x.center for x in solids])
    reaches = np.array([x.reach for x in solids])
    for solid in statics:
        for k in _candidates(solid, centers, reaches):
            if _penetrates(solids[k], solid, SURFACE_TOLERANCE):
                raise r.fail(f"world.objects[{k}].pose", f"the object is inside {solid.label}")
    # Object pairs: sweep along x (objects sorted by their AABB's lowest x), so each object is
    # compared only with those whose x-interval starts before its own ends.
    lo_x = centers[:, 0] - reaches[:, 0]
    order = np.argsort(lo_x, kind="stable")
    lo_sorted = lo_x[order]
    hi_x = centers[:, 0] + reaches[:, 0]
    for p, i in enumerate(order):
        end = int(np.searchsorted(lo_sorted, hi_x[i], side="left"))
        if end <= p + 1:
            continue
        window = order[p + 1:end]
        for j in window[_candidates(solids[i], centers[window], reaches[window])]:
            if _penetrates(solids[i], solids[j], SURFACE_TOLERANCE):
                first, second = sorted((int(i), int(j)))
                raise r.fail(f"world.objects[{second}].pose",
                             f"the object overlaps {solids[first].label}")


def _disc_blocked(grid: Any, center_xy: tuple[float, float], radius: float) -> bool:
    """True when the point's cell, or a cell whose centre lies within ``radius`` [m] of the
    point, is occupied in the grid."""
    if not grid.is_free_world(center_xy):
        return True
    c = np.asarray(center_xy, dtype=float)
    lo = np.floor((c - radius - grid.origin_xy) / grid.resolution).astype(int)
    hi = np.floor((c + radius - grid.origin_xy) / grid.resolution).astype(int) + 1
    ix0, iy0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
    ix1, iy1 = min(int(hi[0]), grid.nx), min(int(hi[1]), grid.ny)
    if ix0 >= ix1 or iy0 >= iy1:
        return False
    xs = grid.origin_xy[0] + (np.arange(ix0, ix1) + 0.5) * grid.resolution
    ys = grid.origin_xy[1] + (np.arange(iy0, iy1) + 0.5) * grid.resolution
    near = (xs[None, :] - c[0]) ** 2 + (ys[:, None] - c[1]) ** 2 <= radius * radius
    return bool(np.any(grid.occupied[iy0:iy1, ix0:ix1] & near))
def _disc_hits_obstacle(c: np.ndarray, radius: float, obs: Obstacle) -> bool:
    d = c - np.asarray(obs.center_xy)
    if obs.shape == "circle":
        return float(np.linalg.norm(d)) < radius + obs.radius
    cs, sn = math.cos(obs.yaw), math.sin(obs.yaw)
    local = np.array([cs * d[0] + sn * d[1], -sn * d[0] + cs * d[1]])
    nearest = np.clip(local, -0.5 * np.asarray(obs.size_xy), 0.5 * np.asarray(obs.size_xy))
    return float(np.linalg.norm(local - nearest)) < radius


# ------------------------------------------------------------------------------ faults
FAULT_LIMITS = {"position_sigma": 0.1, "yaw_sigma": 0.5, "mass_error": 0.9, "wheel_slip": 0.9,
                "joint_noise": 0.05, "odometry_noise": 0.1}  # what validation accepts


def _faults(r: FieldReader, raw: Any, robot_name: str) -> FaultSpec:
    """The ``faults`` section: every level a bounded non-negative number; a weak motor names an
    actuated joint of the robot (see the demo scenario's comments)."""
    d = r.mapping(raw, "faults", {"object_pose_sigma", "mass_error", "wheel_slip",
                                  "joint_noise", "odometry_noise", "weak_motor"})
    lim = FAULT_LIMITS
    sigma = (0.0, 0.0)
    if "object_pose_sigma" in d:
        w = "faults.object_pose_sigma"
        v = d["object_pose_sigma"]
        if not (isinstance(v, (list, tuple)) and len(v) == 2):
            raise r.fail(w, f"expected [position std (m), yaw std (rad)], got {show(v)}")
        sigma = (r.number(v[0], f"{w}[0]", 0.0, lim["position_sigma"]),
                 r.number(v[1], f"{w}[1]", 0.0, lim["yaw_sigma"]))
    levels = {k: r.number(d[k], f"faults.{k}", 0.0, lim[k]) for k in
              ("mass_error", "wheel_slip", "joint_noise", "odometry_noise") if k in d}
    weak = None
    if d.get("weak_motor") is not None:
        w = "faults.weak_motor"
        m = r.mapping(d["weak_motor"], w, {"joint", "effort_scale"}, {"joint", "effort_scale"})
        joint = r.string(m["joint"], f"{w}.joint")
        from wbc.robot import BASE_JOINT, load_robot

        robot = load_robot(robot_name)
        actuated = [j for j in robot.joint_names if j != BASE_JOINT
                    and float(np.max(np.asarray(robot.effort_limit)[robot.joint_v(j)])) > 0]
        if joint not in actuated:
            raise r.fail(f"{w}.joint", f"expected an actuated joint of {robot.name!r} "
                                       f"({', '.join(actuated)}), got {joint!r}")
        weak = WeakMotor(joint, r.number(m["effort_scale"], f"{w}.effort_scale", 0.0, 1.0))
    return FaultSpec(object_pose_sigma=sigma, weak_motor=weak, **levels)
