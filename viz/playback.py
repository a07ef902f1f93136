"""A recorded run as one self-contained ``playback.html`` that plays, pauses and scrubs offline.

Pipeline: RunLog -> :func:`resample` (frames at ``fps``) -> :func:`build_animation` (one track per
moving scene node) -> keyframe reduction -> meshcat commands -> HTML.

Resampling: frame k is at t_k = t_0 + k / fps for k = 0 .. floor((t_end - t_0) fps), so a run of
duration D has floor(D fps) + 1 frames. The configuration at t_k is interpolated on the
configuration manifold between the two log samples around it, q_k = pin.interpolate(model, q_i,
q_{i+1}, a) with a = (t_k - t_i) / (t_{i+1} - t_i): the planar base moves along the SE(2)
geodesic (constant twist between the samples) and continuous joints along their circle, never
through the chord (a yaw going from 179 deg to -179 deg passes 180 deg, not 0). Object poses
("object/<name>" channels, xyz + quaternion xyzw in the world frame) interpolate linearly in
position and by slerp in rotation. A held object needs no special case: the log records its
pose at every sample.

Animation: the robot is drawn as nested joint nodes (see :mod:`wbc.viz.scene`), so a frame is, per
joint, data.liMi[j]: revolute joints animate only their node's rotation, prismatic joints only
its position. Tracks whose value never changes are dropped; the others are thinned by keyframe
reduction: a key is dropped when linear interpolation (slerp for rotations, as THREE.js does)
between the kept neighbours reproduces it within ``KeyframeTolerance`` (default 0.5 mm, 1 mrad).
First and last frames are always kept, so every track spans the whole run. By default the scene
root is animated as a chase camera (:mod:`wbc.viz.camera`): the view follows the base and turns with
its smoothed heading, so the orbit camera stays on the robot and on what its arm does. Keys are
float32 typed arrays (msgpack ext 0x17) instead of meshcat.animation's per-key float64 dicts.

The HTML inlines meshcat's viewer JavaScript and the scene as base64 msgpack commands that are
replayed synchronously on load, the same as ``meshcat.Visualizer.static_html()`` but without a
server: no network access is needed to write or to open it. ``window.viewer`` is the meshcat
viewer; ``window.wbcPlayback`` holds {fps, frames, duration, t0, robot, states} where states
lists the task state machine's [t_start, name] changes (from the log's ``state_index`` channel and
``meta["states"]``; empty without them), shown next to the clock.
"""

from __future__ import annotations

import base64
import json
import os
import re
import sys
import webbrowser
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import numpy as np
import pinocchio as pin
import umsgpack

from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.viz import camera as cam
from wbc.viz import scene as sc
from wbc.viz.keyframes import reduce_keys, slerp
from wbc.world import World

PLAYBACK_FILE = "playback.html"
OBJECT_CHANNEL_PREFIX = "object/"
FLOAT32_EXT = 0x17  # msgpack-lite's ext code for a Float32Array (meshcat uses the same)
MAX_EXECUTED_PATH_POINTS = 600


@dataclass(frozen=True)
class KeyframeTolerance:
    """Largest error keyframe reduction may introduce.

    Attributes:
        position: [m] on a node's translation.
        angle: [rad] on a node's rotation.
    """

    position: float = 5e-4
    angle: float = 1e-3


# --------------------------------------------------------------------------- frames
@dataclass(frozen=True)
class Frames:
    """A log resampled at a fixed rate.

    Attributes:
        fps: Frames per second.
        t: (K,) simulation time of each frame [s], t[k] = t[0] + k / fps.
        q: (K, nq) configurations.
        objects: Name -> (K, 7) world pose (xyz [m], quaternion xyzw) of each logged object.
    """

    fps: float
    t: np.ndarray
    q: np.ndarray
    objects: dict[str, np.ndarray]

    @property
    def n_frames(self) -> int:
        """Number K of frames."""
        return len(self.t)


def frame_count(duration: float, fps: float) -> int:
    """floor(duration * fps) + 1 (a tiny tolerance absorbs float error in duration)."""
    return int(np.floor(duration * fps + 1e-9)) + 1


def _log_arrays(log, robot: Robot) -> tuple[np.ndarray, np.ndarray, Mapping[str, np.ndarray]]:
    t = np.asarray(log.t, dtype=float).reshape(-1)
    q = np.asarray(log.q, dtype=float)
    channels = getattr(log, "channels", None) or {}
    meta = getattr(log, "meta", None) or {}
    if len(t) == 0:
        raise InvalidInputError("log: no samples to play back")
    if q.ndim != 2 or q.shape != (len(t), robot.nq):
        raise InvalidInputError(
            f"log.q: expected shape ({len(t)}, {robot.nq}) for robot {robot.name!r}, got "
            f"{q.shape} (the log's robot: {meta.get('robot', 'not recorded')!r})")
    bad = ~np.all(np.isfinite(q), axis=1)
    if bad.any():  # a diverged run: play it up to its last finite configuration
        n = int(np.argmax(bad))
        if n == 0:
            raise InvalidInputError("log.q: the first configuration is not finite")
        t, q = t[:n], q[:n]
        channels = {name: np.asarray(values)[:n] for name, values in channels.items()}
    dt = np.diff(t)
    if np.any(dt < 0) or not np.all(np.isfinite(t)):
        raise InvalidInputError("log.t: sample times must be finite and never decrease")
    if np.any(dt == 0):  # a repeated time stamp: keep the last sample recorded at it
        keep = np.r_[dt > 0, True]
        t, q = t[keep], q[keep]
        channels = {name: np.asarray(values)[keep] for name, values in channels.items()
                    if np.shape(values)[:1] == keep.shape}
    return t, q, channels


def _interval(t: np.ndarray, tk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each tk, i with t[i] <= tk <= t[i+1] and a = (tk - t[i]) / (t[i+1] - t[i])."""
    if len(t) == 1:
        return np.zeros(len(tk), dtype=int), np.zeros(len(tk))
    i = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, len(t) - 2)
    a = np.clip((tk - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
    return i, a


def _fill_missing(pose: np.ndarray) -> bool:
    """Rows of a channel that were not recorded (NaN in a RunLog) take the nearest earlier
    recorded row (the first recorded one before it started), in place. False if none was."""
    ok = np.all(np.isfinite(pose), axis=1)
    if not ok.any():
        return False
    if not ok.all():
        idx = np.where(ok, np.arange(len(pose)), 0)
        np.maximum.accumulate(idx, out=idx)
        idx[: int(np.argmax(ok))] = int(np.argmax(ok))
        pose[:] = pose[idx]
    return True


def resample(log, robot: Robot, fps: float = 30.0) -> Frames:
    """Frames at t_k = t_0 + k / fps from a RunLog-like object (``t``, ``q``, ``channels``,
    ``meta``); q by pin.interpolate between the neighbouring samples, object poses by lerp /
    slerp (see the module docstring).

    Raises:
        InvalidInputError: Empty log, q of the wrong size, times not increasing, bad fps or a
            malformed object channel.
    """
    if not (np.isfinite(fps) and fps > 0):
        raise InvalidInputError(f"fps: expected a positive number, got {fps!r}")
    t, q, channels = _log_arrays(log, robot)
    n = frame_count(t[-1] - t[0], fps)
    tk = t[0] + np.arange(n) / fps
    i, a = _interval(t, tk)
    model = robot.model
    if len(t) == 1:
        qk = np.repeat(q[:1], n, axis=0)
    else:
        qk = np.array([pin.interpolate(model, q[ii], q[ii + 1], float(aa))
                       for ii, aa in zip(i, a, strict=True)])
    objects = {}
    for name, values in channels.items():
        if not name.startswith(OBJECT_CHANNEL_PREFIX):
            continue
        pose = np.array(values, dtype=float)
        if pose.shape != (len(t), 7):
            raise InvalidInputError(f"log channel {name!r}: expected shape ({len(t)}, 7) "
                                    f"(xyz, quaternion xyzw), got {pose.shape}")
        if not _fill_missing(pose):
            continue  # never recorded: the object stays where the world has it
        if len(t) == 1:
            objects[name[len(OBJECT_CHANNEL_PREFIX):]] = np.repeat(pose, n, axis=0)
            continue
        j = np.minimum(i + 1, len(t) - 1)
        p = (1.0 - a)[:, None] * pose[i, :3] + a[:, None] * pose[j, :3]
        quat = slerp(pose[i, 3:], pose[j, 3:], a)
        objects[name[len(OBJECT_CHANNEL_PREFIX):]] = np.hstack([p, quat])
    return Frames(fps=float(fps), t=tk, q=qk, objects=objects)


# --------------------------------------------------------------------------- animation
@dataclass(frozen=True)
class NodeTrack:
    """Animated transform of one scene node, per frame.

    Attributes:
        position: (K, 3) translation in the parent node's frame, or None when constant.
        quaternion: (K, 4) rotation xyzw (sign-continuous), or None when constant.
        static: The node's transform at frame 0 (4x4), which holds what is not animated.
    """

    position: np.ndarray | None
    quaternion: np.ndarray | None
    static: np.ndarray

    def transform(self, k: int) -> np.ndarray:
        """The node's transform (4x4) at frame k."""
        T = self.static.copy()
        if self.quaternion is not None:
            x, y, z, w = self.quaternion[k]
            T[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        if self.position is not None:
            T[:3, 3] = self.position[k]
        return T


@dataclass(frozen=True)
class PlaybackAnimation:
    """The animation of a run: frame times and one track per moving node.

    Attributes:
        fps: Frames per second.
        t: (K,) simulation time of each frame [s].
        tracks: Scene path (as in :mod:`wbc.viz.scene`, without the /meshcat prefix) -> track.
    """

    fps: float
    t: np.ndarray
    tracks: dict[str, NodeTrack] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        """Number K of frames."""
        return len(self.t)

    @property
    def duration(self) -> float:
        """Clip length [s] = (n_frames - 1) / fps."""
        return (self.n_frames - 1) / self.fps


def _matrices_to_tracks(Ts: np.ndarray) -> NodeTrack:
    """(K, 4, 4) transforms -> NodeTrack keeping only the parts that change."""
    p = Ts[:, :3, 3]
    quat = np.array([pin.Quaternion(R).normalized().coeffs() for R in Ts[:, :3, :3]])  # xyzw
    for k in range(1, len(quat)):  # sign continuity, so interpolation takes the short way
        if np.dot(quat[k], quat[k - 1]) < 0:
            quat[k] *= -1.0
    moves = np.max(np.abs(p - p[0])) > 1e-9
    turns = np.max(np.abs(quat - quat[0])) > 1e-9
    return NodeTrack(position=p if moves else None, quaternion=quat if turns else None,
                     static=Ts[0].copy())


def _pose_matrices(pose: np.ndarray) -> np.ndarray:
    """(K, 7) xyz + quaternion xyzw -> (K, 4, 4)."""
    Ts = np.tile(np.eye(4), (len(pose), 1, 1))
    Ts[:, :3, 3] = pose[:, :3]
    for k, (x, y, z, w) in enumerate(pose[:, 3:]):
        Ts[k, :3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    return Ts


def build_animation(frames: Frames, robot_scene: sc.RobotScene, world: World,
                    camera: str = "chase",
                    chase: cam.ChaseOptions | None = None) -> PlaybackAnimation:
    """One NodeTrack per joint node (data.liMi[j] per frame) and per logged object that is in
    the world (T_world_object per frame); nodes that never move get no track. The scene root
    gets T_view_world per frame for the ``camera`` mode (:func:`wbc.viz.camera.view_transforms`):
    "chase" (default) follows the base and turns with its smoothed heading, "follow" only
    translates with it, "fixed" keeps the start's view."""
    n_joints = len(robot_scene.moving_joints)
    Ts = np.empty((frames.n_frames, n_joints, 4, 4))
    for k, q in enumerate(frames.q):
        Ts[k] = robot_scene.joint_transforms(q)
    tracks = {}
    views = cam.view_transforms(robot_scene.robot, frames.q, frames.fps, camera, chase)
    track = _matrices_to_tracks(views)
    if track.position is not None or track.quaternion is not None:
        tracks[sc.ROOT] = track
    for col, j in enumerate(robot_scene.moving_joints):
        track = _matrices_to_tracks(Ts[:, col])
        if track.position is not None or track.quaternion is not None:
            tracks[robot_scene.joint_paths[j]] = track
    for name, pose in frames.objects.items():
        if name not in world.objects:
            continue
        track = _matrices_to_tracks(_pose_matrices(pose))
        if track.position is not None or track.quaternion is not None:
            tracks[sc.object_path(name)] = track
    return PlaybackAnimation(fps=frames.fps, t=frames.t, tracks=tracks)


def _float32_ext(x: np.ndarray) -> umsgpack.Ext:
    return umsgpack.Ext(FLOAT32_EXT, np.ascontiguousarray(x, dtype="<f4").tobytes())


def animation_command(anim: PlaybackAnimation, tolerance: KeyframeTolerance | None,
                      play: bool = True) -> dict:
    """The meshcat ``set_animation`` command (a dict for msgpack): one clip per node, tracks
    with typed-array ``times`` (frame numbers; the clip's fps scales them to seconds) and
    ``values``, thinned to within ``tolerance`` (None: every frame)."""
    frames_all = np.arange(anim.n_frames, dtype=float)
    animations = []
    for path, track in anim.tracks.items():
        tracks = []
        for prop, kind, values in (("position", "vector3", track.position),
                                   ("quaternion", "quaternion", track.quaternion)):
            if values is None:
                continue
            if tolerance is None:
                idx = np.arange(anim.n_frames)
            else:
                tol = tolerance.angle if kind == "quaternion" else tolerance.position
                idx = reduce_keys(values, tol, rotation=kind == "quaternion")
            tracks.append({"name": f".{prop}", "type": kind,
                           "times": _float32_ext(frames_all[idx]),
                           "values": _float32_ext(values[idx].reshape(-1))})
        animations.append({"path": f"/meshcat/{path}",
                           "clip": {"fps": anim.fps, "name": "default", "tracks": tracks}})
    return {"type": "set_animation", "animations": animations,
            "options": {"play": bool(play), "repetitions": 1}, "path": ""}


# --------------------------------------------------------------------------- html
class RecordingWindow:
    """Stands in for meshcat's ViewerWindow: packs every command (msgpack) in order instead
    of sending it to a server, so ``meshcat.Visualizer(window=RecordingWindow())`` records a
    scene for a static page."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        """Record one meshcat command (its ``lower()`` form)."""
        self.send_data(command.lower())

    def send_data(self, data: dict) -> None:
        """Record one lowered command, packed with msgpack."""
        self.commands.append(umsgpack.packb(data))


def viewer_js() -> str:
    """Meshcat's bundled viewer (main.min.js), inlined into the page."""
    root = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return root.read_text(encoding="utf-8")


_HTML = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#wbc-clock {{ position: absolute; left: 10px; bottom: 10px; padding: 4px 8px;
  font: 14px monospace; color: #222; background: rgba(255, 255, 255, 0.7); border-radius: 3px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="wbc-clock"></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
window.viewer = viewer;
window.wbcPlayback = {info};
(function () {{
  var commands = [
{commands}
  ];
  for (var c = 0; c < commands.length; c++) {{
    var bin = atob(commands[c]);
    var bytes = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  }}
  viewer.gui.open();
  // keep the controls panel short (play / pause / time); the scene tree opens on a click
  var sceneFolder = viewer.gui.__folders && viewer.gui.__folders["Scene"];
  if (sceneFolder) sceneFolder.close();
  var clock = document.getElementById("wbc-clock");
  var label = {label};
  var states = window.wbcPlayback.states || [];
  function stateAt(t) {{
    var name = "";
    for (var s = 0; s < states.length && states[s][0] <= t + 1e-6; s++) name = states[s][1];
    return name;
  }}
  function tick() {{
    var t = window.wbcPlayback.t0 + (viewer.animator ? viewer.animator.time : 0);
    var state = stateAt(t);
    clock.textContent = label + "  t = " + t.toFixed(2) + " s" + (state ? "  " + state : "");
    requestAnimationFrame(tick);
  }}
  tick();
  window.wbcPlayback.ready = true;
}})();
</script>
</body>
</html>
"""


def render_html(commands: Iterable[bytes], info: Mapping, title: str = "wbc playback") -> str:
    """A self-contained page replaying packed meshcat commands in order on load."""
    lines = ",\n".join(f'    "{base64.b64encode(c).decode("ascii")}"' for c in commands)
    escaped = title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return _HTML.format(title=escaped, viewer_js=viewer_js(), info=json.dumps(dict(info)),
                        commands=lines, label=json.dumps(title).replace("<", "\\u003c"))


_COMMAND_LINE = re.compile(r'^    "([A-Za-z0-9+/=]+)",?$', re.MULTILINE)


def read_commands(page: str) -> list[dict]:
    """The meshcat commands embedded in a page written by :func:`render_html`, decoded (typed
    arrays stay ``umsgpack.Ext``; ``np.frombuffer(ext.data, "<f4")`` reads a Float32Array)."""
    return [umsgpack.unpackb(base64.b64decode(m)) for m in _COMMAND_LINE.findall(page)]


def state_changes(log) -> list[list]:
    """[[t_start, name], ...] of the task state machine from a log's ``state_index`` channel
    (index into ``meta["states"]``; -1 after the last state: "done", or "failed" when
    ``meta["success"]`` is False). Empty when the log has neither."""
    meta = getattr(log, "meta", None) or {}
    names = list(meta.get("states") or [])
    values = (getattr(log, "channels", None) or {}).get("state_index")
    t = np.asarray(log.t, dtype=float).reshape(-1)
    if not names or values is None or np.shape(values)[:1] != t.shape or len(t) == 0:
        return []
    index = np.asarray(values, dtype=float).reshape(len(t), -1)[:, 0]
    ok = np.isfinite(index) & np.isfinite(t)
    t, index = t[ok], np.round(index[ok]).astype(int)
    changes, last = [], None
    for tk, i in zip(t, index, strict=True):
        if 0 <= i < len(names):
            name = str(names[i])
        elif i == -1 and changes:
            name = "failed" if meta.get("success") is False else "done"
        else:
            name = ""
        if name != last:
            changes.append([round(float(tk), 4), name])
            last = name
    return changes


def _executed_path(frames: Frames, robot: Robot) -> np.ndarray:
    step = max(1, frames.n_frames // MAX_EXECUTED_PATH_POINTS)
    idx = np.unique(np.r_[np.arange(0, frames.n_frames, step), frames.n_frames - 1])
    return np.array([robot.base_pose(q)[:2] for q in frames.q[idx]])


@dataclass(frozen=True)
class Playback:
    """What :func:`build_playback` made: the page and what it holds.

    Attributes:
        html: The page.
        animation: The (unreduced) animation, for inspection.
        frames: The resampled log.
    """

    html: str
    animation: PlaybackAnimation
    frames: Frames


def build_playback(log, robot: Robot, world: World, fps: float = 30.0, grid=None,
                   base_path=None, targets=None, base_paths=None,
                   tolerance: KeyframeTolerance | None = KeyframeTolerance(),  # noqa: B008
                   show_executed_path: bool = True, camera: str = "chase",
                   title: str | None = None, inflated_grid=None,
                   chase: cam.ChaseOptions | None = None) -> Playback:
    """The playback page of a run (see :func:`write_playback`) without writing it."""
    frames = resample(log, robot, fps)
    rec = RecordingWindow()
    vis = meshcat.Visualizer(window=rec)
    executed = _executed_path(frames, robot) if show_executed_path else None
    robot_scene = sc.build_scene(vis, robot, world, frames.q[0], grid=grid, base_path=base_path,
                                 targets=targets, executed_path=executed, base_paths=base_paths,
                                 inflated_grid=inflated_grid)
    for name, pose in frames.objects.items():  # the logged start pose wins over the world's
        if name in world.objects:
            vis[sc.object_path(name)].set_transform(_pose_matrices(pose[:1])[0])
    anim = build_animation(frames, robot_scene, world, camera=camera, chase=chase)
    if sc.ROOT in anim.tracks:  # the view before the animation starts: its first frame
        vis[sc.ROOT].set_transform(anim.tracks[sc.ROOT].transform(0))
    if anim.tracks:
        rec.send_data(animation_command(anim, tolerance))
    info = {"fps": frames.fps, "frames": frames.n_frames, "duration": anim.duration,
            "t0": float(frames.t[0]), "robot": robot.name, "states": state_changes(log)}
    html = render_html(rec.commands, info, title or f"wbc playback: {robot.name}")
    return Playback(html=html, animation=anim, frames=frames)


def write_playback(log, robot: Robot, world: World, path, fps: float = 30.0, grid=None,
                   base_path=None, targets=None, base_paths=None,
                   tolerance: KeyframeTolerance | None = KeyframeTolerance(),  # noqa: B008
                   show_executed_path: bool = True, camera: str = "chase",
                   inflated_grid=None, chase: cam.ChaseOptions | None = None) -> Path:
    """Write a run's animation as one self-contained HTML file.

    Args:
        log: A :class:`wbc.log.RunLog` (or any object with ``t`` (N,), ``q`` (N, nq),
            ``channels`` {name: (N, k)} and ``meta``); objects move by their
            ``"object/<name>"`` channels (xyz + quaternion xyzw, world frame).
        robot: The robot the log was recorded with.
        world: The world at the start of the run (shelves, zones, objects' shapes).
        path: Output file (``.../playback.html``); a directory gets ``playback.html`` inside.
        fps: Frame rate of the animation [1/s]; the log is resampled to it.
        grid: Optional occupancy grid of the real footprints (not inflated), drawn as the
            floor texture: occupied cells dark, under the obstacles that occupy them.
        inflated_grid: Optional inflated copy of ``grid`` (what the base planner searched):
            the cells it adds are tinted, showing the margin the base's centre keeps.
        base_path: Optional planned base path (N, 2|3), world x, y[, yaw] [m].
        base_paths: Optional sequence of such paths (one per planned leg; None entries
            skipped), drawn like ``base_path``.
        targets: Optional end-effector targets, T_world_target (pin.SE3 or 4x4), as a mapping
            name -> pose or a sequence.
        tolerance: Keyframe reduction tolerance; None keeps every frame (larger file).
        show_executed_path: Also draw the base path the log followed.
        camera: "chase" (default): keep the robot's base (a little ahead of it) in the
            middle of the view and turn the view with its smoothed heading, so the camera
            stays behind-left of the robot and sees what the arm does; "follow": only slide
            the world under the camera (the view's direction stays the start's); "fixed": a
            fixed world, the view centred on the start pose. The camera still orbits and
            zooms freely in every mode.
        chase: Parameters of the chase camera (:class:`wbc.viz.camera.ChaseOptions`).

    Returns:
        The file written.
    """
    out = Path(path)
    if out.is_dir():
        out = out / PLAYBACK_FILE
    playback = build_playback(log, robot, world, fps=fps, grid=grid, base_path=base_path,
                              targets=targets, base_paths=base_paths, tolerance=tolerance,
                              show_executed_path=show_executed_path, camera=camera,
                              inflated_grid=inflated_grid, chase=chase)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(playback.html, encoding="utf-8")
    return out


# --------------------------------------------------------------------------- wbc view
def has_display() -> bool:
    """True when a graphical browser can plausibly be opened (not CI, and on Linux/BSD a
    DISPLAY or WAYLAND_DISPLAY is set)."""
    if os.environ.get("CI"):
        return False
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def playback_file(run_dir) -> Path:
    """The playback page of a run directory (or the page itself if given a file).

    Raises:
        InvalidInputError: No such directory or no playback.html in it.
    """
    p = Path(run_dir)
    if p.is_file() and p.suffix.lower() in (".html", ".htm"):
        return p
    if not p.is_dir():
        raise InvalidInputError(f"{p}: not a run directory (it does not exist)")
    page = p / PLAYBACK_FILE
    if not page.is_file():
        raise InvalidInputError(f"{p}: no {PLAYBACK_FILE} in this run directory (was the run "
                                f"made with output.playback: false?)")
    return page


def view(run_dir, open_browser: bool | None = None, camera: str | None = None) -> Path:
    """Open a run's playback.html in the default browser when there is a display.

    Args:
        run_dir: The run directory (or the html file).
        open_browser: True/False to force; None: only when :func:`has_display`.
        camera: A mode of :data:`wbc.viz.camera.CAMERA_MODES` to start with (the page reads
            it from the URL's ``#camera=MODE``); None: the page's default.

    Returns:
        The playback file (for the caller to print). Nothing is printed here.

    Raises:
        InvalidInputError: No playback in ``run_dir``, or an unknown camera mode.
    """
    page = playback_file(run_dir)
    if camera is not None and camera not in cam.CAMERA_MODES:
        raise InvalidInputError(f"camera {camera!r}: expected one of "
                                f"{', '.join(cam.CAMERA_MODES)}")
    if open_browser if open_browser is not None else has_display():
        uri = page.resolve().as_uri() + (f"#camera={camera}" if camera else "")
        webbrowser.open(uri, new=2)
    return page
