"""Scenario files: one YAML describes a whole run (robot, world, task, planner, control, sim).

Loading validates everything before anything runs: types, ranges, unknown keys (typos), names
that steps refer to, and physical sanity (objects resting on a surface, poses inside the map, the
start pose free). Every error is a :class:`ScenarioError` whose message names the file, the field
path and what was expected, e.g.::

    scenarios/x.yaml: world.objects[0].size: expected 3 positive numbers, got [0.1, -0.2]

Only ``yaml.safe_load`` is used. The schema, field by field, is the commented
``scenarios/warehouse_pick.yaml``. All lengths in metres, angles in radians, masses in kg,
times in seconds.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np
import pinocchio as pin
import yaml

from wbc.errors import InvalidInputError
from wbc.wholebody.options import WholeBodyOptions
from wbc.world import DropZone, Obstacle, Shelf, World, WorldObject

SURFACE_TOLERANCE = 0.005  # [m] an object "rests on" a surface when its bottom is this close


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
    grasp_effort: float = 60.0  # [N] max effort per finger when grasping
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
    raw: Mapping[str, Any] = field(repr=False, default_factory=dict)

    def world(self) -> World:
        """A fresh mutable :class:`World` of the scenario's map, obstacles, shelves, objects
        and zones."""
        return World(size_xy=self.map.size, origin_xy=self.map.origin,
                     obstacles=list(self.obstacles),
                     shelves={s.name: s for s in self.shelves},
                     objects={o.name: o for o in self.objects},
                     zones={z.name: z for z in self.zones})

    def with_seed(self, seed: int) -> Scenario:
        """This scenario with ``sim.seed`` replaced by ``seed``."""
        from dataclasses import replace

        return replace(self, sim=replace(self.sim, seed=int(seed)))


# ------------------------------------------------------------------------------ reader
class _Reader:
    """Typed access to a YAML mapping that remembers field paths and rejects unknown keys."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, field_path: str, message: str) -> ScenarioError:
        return ScenarioError(self.path, field_path, message)

    def mapping(self, value: Any, where: str, allowed: set[str],
                required: frozenset[str] | set[str] = frozenset()) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(where, f"expected a mapping, got {_show(value)}")
        for key in value:
            if key not in allowed:
                hint = _closest(str(key), allowed)
                raise self.fail(_join(where, str(key)),
                                f"unknown key{hint}; expected one of: {', '.join(sorted(allowed))}")
        for key in sorted(required):
            if key not in value:
                raise self.fail(_join(where, key), "missing (required)")
        return value

    def number(self, value: Any, where: str, lo: float = -math.inf, hi: float = math.inf,
               lo_open: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                value):
            raise self.fail(where, f"expected a number, got {_show(value)}")
        if value < lo or value > hi or (lo_open and value <= lo):
            rng = f"{'>' if lo_open else '>='} {lo:g}" if hi == math.inf else f"in [{lo:g}, {hi:g}]"
            raise self.fail(where, f"expected a number {rng}, got {_show(value)}")
        return float(value)

    def positive(self, value: Any, where: str) -> float:
        return self.number(value, where, 0.0, lo_open=True)

    @overload
    def vector(self, value: Any, where: str, n: Literal[2],
               positive: bool = False) -> tuple[float, float]: ...

    @overload
    def vector(self, value: Any, where: str, n: Literal[3],
               positive: bool = False) -> tuple[float, float, float]: ...

    @overload
    def vector(self, value: Any, where: str, n: int,
               positive: bool = False) -> tuple[float, ...]: ...

    def vector(self, value: Any, where: str, n: int, positive: bool = False) -> tuple[float, ...]:
        """``n`` finite numbers (positive ones if ``positive``) as floats."""
        kind = "positive numbers" if positive else "numbers"
        ok = (isinstance(value, (list, tuple)) and len(value) == n
              and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                      and math.isfinite(x) and (x > 0 or not positive) for x in value))
        if not ok:
            raise self.fail(where, f"expected {n} {kind}, got {_show(value)}")
        return tuple(float(x) for x in value)

    def string(self, value: Any, where: str, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(where, f"expected a non-empty string, got {_show(value)}")
        if choices is not None and value not in choices:
            raise self.fail(where, f"expected one of {', '.join(choices)}, got {value!r}")
        return value

    def boolean(self, value: Any, where: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(where, f"expected true or false, got {_show(value)}")
        return value

    def items(self, value: Any, where: str) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(where, f"expected a list, got {_show(value)}")
        return value


def _join(a: str, b: str) -> str:
    return f"{a}.{b}" if a else b


def _show(value: Any) -> str:
    text = repr(value) if isinstance(value, str) else yaml.safe_dump(
        value, default_flow_style=True, width=10_000).strip()
    if text.endswith("..."):
        text = text[:-3].strip()
    return text if len(text) <= 80 else text[:77] + "..."


def _closest(key: str, allowed: set[str]) -> str:
    import difflib

    match = difflib.get_close_matches(key, sorted(allowed), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


# ------------------------------------------------------------------------------ load
def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: With the file, the field path and what was expected.
    """
    p = Path(path)
    shown = str(path)
    if not p.is_file():
        raise ScenarioError(shown, "", "file not found")
    try:
        raw = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ScenarioError(shown, "", f"not valid YAML: {where}"
                            f"{getattr(exc, 'problem', None) or exc}") from exc
    return parse(raw, shown, base_dir=p.parent)


def parse(raw: Any, path: str = "<scenario>", base_dir: Path | None = None) -> Scenario:
    """Validate an already-parsed YAML document (see :func:`load`)."""
    r = _Reader(path)
    top = r.mapping(raw, "", {"version", "name", "description", "robot", "world", "task",
                              "planner", "control", "sim", "output"},
                    {"version", "robot", "world", "task"})
    if top["version"] != 1:
        raise r.fail("version", f"expected 1, got {_show(top['version'])}")
    base_dir = base_dir or Path.cwd()

    robot = _robot(r, top["robot"])
    world = r.mapping(top["world"], "world",
                      {"map", "obstacles", "shelves", "objects", "zones"}, {"map"})
    map_spec = _map(r, world["map"], base_dir)
    obstacles = tuple(_obstacle(r, o, f"world.obstacles[{i}]")
                      for i, o in enumerate(r.items(world.get("obstacles"), "world.obstacles")))
    shelves = tuple(_shelf(r, s, f"world.shelves[{i}]")
                    for i, s in enumerate(r.items(world.get("shelves"), "world.shelves")))
    zones = tuple(_zone(r, z, f"world.zones[{i}]")
                  for i, z in enumerate(r.items(world.get("zones"), "world.zones")))
    objects = tuple(_object(r, o, f"world.objects[{i}]")
                    for i, o in enumerate(r.items(world.get("objects"), "world.objects")))
    for kind, items in (("shelves", shelves), ("zones", zones), ("objects", objects)):
        _unique(r, [x.name for x in items], f"world.{kind}")

    steps = tuple(_step(r, s, f"task[{i}]") for i, s in enumerate(r.items(top["task"], "task")))
    if not steps:
        raise r.fail("task", "expected at least one step")

    scenario = Scenario(
        path=Path(path), name=str(top.get("name", Path(path).stem)),
        description=str(top.get("description", "")), robot=robot, map=map_spec,
        obstacles=obstacles, shelves=shelves, objects=objects, zones=zones, task=steps,
        planner=_planner(r, top.get("planner", {})), control=_control(r, top.get("control", {})),
        sim=_sim(r, top.get("sim", {})), output=_output(r, top.get("output", {})), raw=top)
    _check_references(r, scenario)
    _check_physics(r, scenario)
    return scenario


def _robot(r: _Reader, raw: Any) -> RobotSpec:
    d = r.mapping(raw, "robot", {"name", "start", "pose"}, {"name", "start"})
    name = r.string(d["name"], "robot.name")
    from wbc.robot import available_robots

    if not name.endswith((".yaml", ".yml")) and name not in available_robots():
        raise r.fail("robot.name", f"expected one of {', '.join(available_robots())} or a "
                                   f"robot.yaml path, got {name!r}")
    start = _pose2d(r, d["start"], "robot.start")
    return RobotSpec(name=name, start=start, pose=r.string(d.get("pose", "tuck"), "robot.pose"))


def _pose2d(r: _Reader, raw: Any, where: str) -> tuple[float, float, float]:
    if isinstance(raw, Mapping):
        d = r.mapping(raw, where, {"x", "y", "yaw"}, {"x", "y"})
        return (r.number(d["x"], f"{where}.x"), r.number(d["y"], f"{where}.y"),
                r.number(d.get("yaw", 0.0), f"{where}.yaw"))
    return r.vector(raw, where, 3)


def _map(r: _Reader, raw: Any, base_dir: Path) -> MapSpec:
    d = r.mapping(raw, "world.map", {"size", "resolution", "origin", "file"})
    if "file" in d:
        file = base_dir / r.string(d["file"], "world.map.file")
        if not file.is_file():
            raise r.fail("world.map.file", f"file not found: {file}")
        if "size" in d or "origin" in d or "resolution" in d:
            raise r.fail("world.map", "give either file or size/resolution/origin, not both")
        from wbc.planning.grid import load_ros_map

        try:
            grid = load_ros_map(file)
        except InvalidInputError as exc:
            raise r.fail("world.map.file", f"not a valid ROS map: {exc}") from exc
        (sx, sy), (ox, oy) = grid.size_xy_m, grid.origin_xy
        return MapSpec(size=(float(sx), float(sy)), resolution=grid.resolution,
                       origin=(float(ox), float(oy)), file=file)
    if "size" not in d:
        raise r.fail("world.map.size", "missing (required unless world.map.file is given)")
    return MapSpec(size=r.vector(d["size"], "world.map.size", 2, positive=True),
                   resolution=r.number(d.get("resolution", 0.05), "world.map.resolution",
                                       0.005, 1.0),
                   origin=r.vector(d.get("origin", [0.0, 0.0]), "world.map.origin", 2), file=None)


def _obstacle(r: _Reader, raw: Any, where: str) -> Obstacle:
    d = r.mapping(raw, where, {"rectangle", "circle"})
    if len(d) != 1:
        raise r.fail(where, "expected exactly one of rectangle, circle")
    if "rectangle" in d:
        w = f"{where}.rectangle"
        e = r.mapping(d["rectangle"], w, {"center", "size", "yaw", "height"}, {"center", "size"})
        return Obstacle("rectangle", r.vector(e["center"], f"{w}.center", 2),
                        size_xy=r.vector(e["size"], f"{w}.size", 2, positive=True),
                        yaw=r.number(e.get("yaw", 0.0), f"{w}.yaw"),
                        height=r.positive(e.get("height", 1.0), f"{w}.height"))
    w = f"{where}.circle"
    e = r.mapping(d["circle"], w, {"center", "radius", "height"}, {"center", "radius"})
    return Obstacle("circle", r.vector(e["center"], f"{w}.center", 2),
                    radius=r.positive(e["radius"], f"{w}.radius"),
                    height=r.positive(e.get("height", 1.0), f"{w}.height"))


def _shelf(r: _Reader, raw: Any, where: str) -> Shelf:
    d = r.mapping(raw, where, {"name", "center", "yaw", "size", "boards"},
                  {"name", "center", "size", "boards"})
    size = r.vector(d["size"], f"{where}.size", 3, positive=True)
    boards = r.items(d["boards"], f"{where}.boards")
    heights = tuple(r.number(b, f"{where}.boards[{i}]", 0.0, size[2], lo_open=True)
                    for i, b in enumerate(boards))
    if not heights:
        raise r.fail(f"{where}.boards", "expected at least one board height")
    return Shelf(name=r.string(d["name"], f"{where}.name"),
                 center_xy=r.vector(d["center"], f"{where}.center", 2),
                 yaw=r.number(d.get("yaw", 0.0), f"{where}.yaw"), size=size,
                 boards=tuple(sorted(heights)))


def _zone(r: _Reader, raw: Any, where: str) -> DropZone:
    d = r.mapping(raw, where, {"name", "center", "size", "wall_height"},
                  {"name", "center", "size"})
    return DropZone(name=r.string(d["name"], f"{where}.name"),
                    center=r.vector(d["center"], f"{where}.center", 3),
                    size=r.vector(d["size"], f"{where}.size", 2, positive=True),
                    wall_height=r.number(d.get("wall_height", 0.0), f"{where}.wall_height", 0.0))


def _object(r: _Reader, raw: Any, where: str) -> WorldObject:
    d = r.mapping(raw, where, {"name", "shape", "size", "mass", "friction", "pose"},
                  {"name", "shape", "size", "mass", "pose"})
    shape = r.string(d["shape"], f"{where}.shape", ("box", "cylinder"))
    size = r.vector(d["size"], f"{where}.size", 3 if shape == "box" else 2, positive=True)
    pose = r.vector(d["pose"], f"{where}.pose", 4)  # x, y, z, yaw
    T = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, pose[3]), np.array(pose[:3]))
    return WorldObject(name=r.string(d["name"], f"{where}.name"), shape=shape, size=size,
                       mass=r.positive(d["mass"], f"{where}.mass"),
                       friction=r.number(d.get("friction", 0.5), f"{where}.friction", 0.0, 2.0,
                                         lo_open=True), T_world_object=T)


_STEP_FIELDS: dict[str, tuple[set[str], set[str]]] = {
    "pick": ({"object", "effort"}, {"object"}),
    "place": ({"zone"}, {"zone"}),
    "go_to": ({"pose"}, {"pose"}),
    "reach": ({"pose", "named", "torso"}, set()),
}


def _step(r: _Reader, raw: Any, where: str) -> Step:
    d = r.mapping(raw, where, set(_STEP_FIELDS))
    if len(d) != 1:
        raise r.fail(where, f"expected exactly one of {', '.join(_STEP_FIELDS)}")
    kind, args = next(iter(d.items()))
    allowed, required = _STEP_FIELDS[kind]
    args = dict(r.mapping(args, f"{where}.{kind}", allowed, required))
    w = f"{where}.{kind}"
    if kind == "pick":
        r.string(args["object"], f"{w}.object")
        if "effort" in args:
            args["effort"] = r.number(args["effort"], f"{w}.effort", 0.0, 60.0, lo_open=True)
    elif kind == "place":
        r.string(args["zone"], f"{w}.zone")
    elif kind == "go_to":
        args["pose"] = _pose2d(r, args["pose"], f"{w}.pose")
    else:
        if ("pose" in args) == ("named" in args):
            raise r.fail(w, "expected exactly one of pose (x, y, z, roll, pitch, yaw in the "
                            "world) or named (a pose of the robot)")
        if "pose" in args:
            args["pose"] = r.vector(args["pose"], f"{w}.pose", 6)
        else:
            r.string(args["named"], f"{w}.named")
        if "torso" in args:
            args["torso"] = r.number(args["torso"], f"{w}.torso", 0.0, 1.0)
    return Step(kind=kind, args=args)


def _section(r: _Reader, raw: Any, where: str, spec: dict[str, Callable[[Any, str], Any]],
             cls: type) -> Any:
    d = r.mapping(raw if raw is not None else {}, where, set(spec))
    return cls(**{k: spec[k](v, f"{where}.{k}") for k, v in d.items()})


def _planner(r: _Reader, raw: Any) -> PlannerSpec:
    return _section(r, raw, "planner", {
        "connectivity": lambda v, w: int(r.string(str(v), w, ("4", "8"))),
        "heuristic": lambda v, w: r.string(v, w, ("octile", "euclidean", "manhattan",
                                                  "chebyshev", "zero")),
        "inflation": lambda v, w: r.number(v, w, 0.0, 2.0),
        "corner_cutting": r.boolean}, PlannerSpec)


def _control(r: _Reader, raw: Any) -> ControlSpec:
    def gains(v: Any, w: str) -> Mapping[str, Any]:
        return dict(r.mapping(v, w, {"pid", "computed_torque", "base", "wheel_velocity"}))

    def whole_body(v: Any, w: str) -> WholeBodyOptions:
        d = r.mapping(v if v is not None else {}, w,
                      {f.name for f in dataclasses.fields(WholeBodyOptions)})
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
        "grasp_effort": lambda v, w: r.number(v, w, 0.0, 60.0, lo_open=True),
        "whole_body": whole_body}, ControlSpec)
    # A whole_body section alone selects the whole-body controller; with another arm law it
    # would be silently unused.
    given = raw if isinstance(raw, Mapping) else {}
    if "whole_body" in given:
        if "arm" not in given:
            spec = dataclasses.replace(spec, arm="whole_body")
        elif spec.arm != "whole_body":
            raise r.fail("control.whole_body", f"applies to arm: whole_body only, but arm is "
                                               f"{spec.arm!r}; remove one of them")
    return spec


def _sim(r: _Reader, raw: Any) -> SimSpec:
    def seed(v: Any, w: str) -> int:
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise r.fail(w, f"expected a non-negative integer, got {_show(v)}")
        return v

    return _section(r, raw, "sim", {
        "dt": lambda v, w: r.number(v, w, 1e-5, 0.01),
        "time_limit": r.positive, "seed": seed,
        "log_rate_hz": lambda v, w: r.number(v, w, 1.0, 1000.0)}, SimSpec)


def _output(r: _Reader, raw: Any) -> OutputSpec:
    return _section(r, raw, "output", {
        "plots": r.boolean, "playback": r.boolean, "csv": r.boolean,
        "camera": lambda v, w: r.string(v, w, CAMERA_MODES)}, OutputSpec)


def _unique(r: _Reader, names: list[str], where: str) -> None:
    seen: set[str] = set()
    for i, n in enumerate(names):
        if n in seen:
            raise r.fail(f"{where}[{i}].name", f"duplicate name {n!r}")
        seen.add(n)


def _check_references(r: _Reader, s: Scenario) -> None:
    objects = {o.name for o in s.objects}
    zones = {z.name for z in s.zones}
    from wbc.robot import load_robot

    robot = load_robot(s.robot.name)
    if s.robot.pose not in robot.poses:
        raise r.fail("robot.pose", f"expected one of {', '.join(sorted(robot.poses))}, "
                                   f"got {s.robot.pose!r}")
    for i, step in enumerate(s.task):
        w = f"task[{i}].{step.kind}"
        if step.kind in ("pick", "place") and robot.gripper is None:
            raise r.fail(w, f"robot {robot.name!r} has no gripper described in its robot.yaml")
        if step.kind == "pick" and step.args["object"] not in objects:
            raise r.fail(f"{w}.object", f"expected one of the world's objects "
                                        f"({', '.join(sorted(objects)) or 'none'}), "
                                        f"got {step.args['object']!r}")
        if step.kind == "place" and step.args["zone"] not in zones:
            raise r.fail(f"{w}.zone", f"expected one of the world's zones "
                                      f"({', '.join(sorted(zones)) or 'none'}), "
                                      f"got {step.args['zone']!r}")
        if step.kind == "reach" and "named" in step.args and step.args["named"] not in robot.poses:
            raise r.fail(f"{w}.named", f"expected one of {', '.join(sorted(robot.poses))}, "
                                       f"got {step.args['named']!r}")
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


def _check_physics(r: _Reader, s: Scenario) -> None:
    (x0, y0), (sx, sy) = s.map.origin, s.map.size

    def inside(x: float, y: float) -> bool:
        return x0 <= x <= x0 + sx and y0 <= y <= y0 + sy

    sx0, sy0, _ = s.robot.start
    if not inside(sx0, sy0):
        raise r.fail("robot.start", f"({sx0:g}, {sy0:g}) is outside the map")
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
    for i, step in enumerate(s.task):
        if step.kind == "go_to":
            x, y, _ = step.args["pose"]
            if not inside(x, y):
                raise r.fail(f"task[{i}].go_to.pose", f"({x:g}, {y:g}) is outside the map")
    # The start pose must be free of obstacles and shelves (footprint disc of the robot).
    from wbc.robot import load_robot

    radius = load_robot(s.robot.name).mobile_base().footprint_radius
    start = np.array([sx0, sy0])
    for i, obs in enumerate(s.obstacles):
        if _disc_hits_obstacle(start, radius, obs):
            raise r.fail("robot.start", f"the robot's footprint (radius {radius:g} m) overlaps "
                                        f"world.obstacles[{i}]")
    for i, shelf in enumerate(s.shelves):
        if shelf.contains_xy(start, margin=radius):
            raise r.fail("robot.start", f"the robot's footprint (radius {radius:g} m) overlaps "
                                        f"world.shelves[{i}] ({shelf.name})")


def _disc_hits_obstacle(c: np.ndarray, radius: float, obs: Obstacle) -> bool:
    d = c - np.asarray(obs.center_xy)
    if obs.shape == "circle":
        return float(np.linalg.norm(d)) < radius + obs.radius
    cs, sn = math.cos(obs.yaw), math.sin(obs.yaw)
    local = np.array([cs * d[0] + sn * d[1], -sn * d[0] + cs * d[1]])
    nearest = np.clip(local, -0.5 * np.asarray(obs.size_xy), 0.5 * np.asarray(obs.size_xy))
    return float(np.linalg.norm(local - nearest)) < radius
