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
First and last frames are always kept, so every track spans the whole run. Keys are float32
typed arrays (msgpack ext 0x17) instead of meshcat.animation's per-key float64 dicts.

Camera: the scene root ``wbc`` is not a meshcat track. Each camera mode of
:mod:`wbc.viz.camera` (chase, follow, fixed, top) gives a T_view_world per frame, stored in the
page as float32 (position, quaternion xyzw) per frame; the page applies the chosen mode's
transform right after meshcat's animator advances (so the view and the robot always show the
same instant) and switches modes without reloading. It also fades what stands between the
camera and the robot or the objects: every frame, rays from the camera to each robot and
object mesh are cast against the world's solids (shelves, obstacles, zone stands) and the
solids they hit are drawn translucent, whatever the camera mode or orbit.

The HTML inlines meshcat's viewer JavaScript and the scene as base64 msgpack commands that are
replayed synchronously on load, the same as ``meshcat.Visualizer.static_html()`` but without a
server: no network access is needed to write or to open it. ``window.viewer`` is the meshcat
viewer; ``window.wbcPlayback`` holds {fps, frames, duration, t0, robot, states, camera, cameras,
views} where states lists the task state machine's [t_start, name] changes (from the log's
``state_index`` channel and ``meta["states"]``; empty without them): marked on the full-width
timeline (a click seeks to the state's start) and shown next to the clock; ``camera`` is the
mode shown first (the URL's ``#camera=MODE`` overrides it). ``setCamera(mode)``, ``seek(t)``,
``toggle(name, visible)`` and ``time()`` are the page's API (also used by the tests).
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
from wbc.log import state_changes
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


def build_animation(frames: Frames, robot_scene: sc.RobotScene, world: World
                    ) -> PlaybackAnimation:
    """One NodeTrack per joint node (data.liMi[j] per frame) and per logged object that is in
    the world (T_world_object per frame); nodes that never move get no track. The scene root
    (the camera, :func:`camera_views`) is not among them."""
    n_joints = len(robot_scene.moving_joints)
    Ts = np.empty((frames.n_frames, n_joints, 4, 4))
    for k, q in enumerate(frames.q):
        Ts[k] = robot_scene.joint_transforms(q)
    tracks = {}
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


def camera_views(frames: Frames, robot: Robot, world: World,
                 chase: cam.ChaseOptions | None = None) -> dict[str, np.ndarray]:
    """T_view_world per frame (K, 4, 4) of the distinct camera motions: "chase" (looking past
    the world's solids), "follow" (also the top camera's) and "fixed" (one frame)."""
    return {"chase": cam.view_transforms(robot, frames.q, frames.fps, "chase", chase, world),
            "follow": cam.view_transforms(robot, frames.q, frames.fps, "follow"),
            "fixed": cam.view_transforms(robot, frames.q[:1], frames.fps, "fixed")}


def _css(rgb) -> str:
    return f"#{sc.colour_int(rgb):06x}"


def legend(world: World, grid=None, inflated_grid=None, planned: bool = False,
           executed: bool = False, targets: bool = False,
           clearance: Iterable[str] = ()) -> list[list[str]]:
    """[label, CSS colour] of what the scene shows (only what is in it), for the page's
    legend; ``clearance``: the labels of the closest-approach marks."""
    items = [[label, _css(sc.CLEARANCE_COLOUR)] for label in clearance]
    if planned:
        items.append(["planned base path", _css(sc.PLANNED_PATH_COLOUR)])
    if executed:
        items.append(["driven base path", _css(sc.EXECUTED_PATH_COLOUR)])
    if grid is not None:
        items.append(["occupied cells (A* grid)", _css(np.array(sc.OCCUPIED_CELL_RGBA[:3]) / 255)])
    if inflated_grid is not None:
        items.append(["planner's safety margin",
                      _css(np.array(sc.INFLATED_CELL_RGBA[:3]) / 255)])
    if targets:
        items.append(["gripper targets (x, y, z axes)",
                      "linear-gradient(90deg, #e00 33%, #0c0 33% 66%, #00e 66%)"])
    if world.shelves:
        items.append(["shelf (boards, frame)", _css(sc.SHELF_FRAME_COLOUR)])
    if world.zones:
        items.append(["drop zone", _css(sc.ZONE_COLOUR)])
    if world.obstacles:
        items.append(["obstacle", _css(sc.OBSTACLE_COLOUR)])
    return items


def _views_b64(Ts: np.ndarray) -> str:
    """(K, 4, 4) -> base64 of float32 (K, 7): position, quaternion xyzw (sign-continuous)."""
    track = _matrices_to_tracks(Ts)
    p = Ts[:, :3, 3] if track.position is None else track.position
    quat = track.quaternion
    if quat is None:
        quat = np.repeat(pin.Quaternion(Ts[0, :3, :3]).normalized().coeffs()[None], len(Ts), 0)
    data = np.ascontiguousarray(np.hstack([p, quat]), dtype="<f4")
    return base64.b64encode(data.tobytes()).decode("ascii")


CAMERA_VIEWS = {"chase": "chase", "follow": "follow", "fixed": "fixed", "top": "follow"}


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
body {{ margin: 0; font: 13px system-ui, sans-serif; color: #222; overflow: hidden; }}
#meshcat-pane {{ width: 100vw; height: calc(100vh - 62px); overflow: hidden; }}
#wbc-bar {{ position: absolute; left: 0; right: 0; bottom: 0; height: 62px;
  background: #f4f4f2; border-top: 1px solid #bbb; padding: 4px 10px; box-sizing: border-box; }}
#wbc-row {{ display: flex; align-items: center; gap: 10px; height: 24px; white-space: nowrap; }}
#wbc-clock {{ font: 13px monospace; min-width: 340px; }}
#wbc-bar button {{ font: 12px system-ui, sans-serif; padding: 1px 7px; border: 1px solid #999;
  background: #fff; border-radius: 3px; cursor: pointer; }}
#wbc-bar button.on {{ background: #2a6fb0; color: #fff; border-color: #2a6fb0; }}
#wbc-bar .group {{ display: flex; gap: 3px; align-items: center; }}
#wbc-bar .group b {{ font-weight: 600; margin-right: 2px; }}
#wbc-timeline {{ position: relative; height: 28px; margin-top: 3px; }}
#wbc-marks {{ position: absolute; left: 0; right: 0; top: 0; height: 14px; }}
#wbc-marks div {{ position: absolute; top: 0; height: 14px; overflow: hidden; cursor: pointer;
  font-size: 10px; line-height: 14px; padding-left: 2px; box-sizing: border-box;
  border-left: 1px solid #555; text-overflow: ellipsis; white-space: nowrap; }}
#wbc-slider {{ position: absolute; left: 0; right: 0; top: 12px; width: 100%; margin: 0; }}
#wbc-legend {{ position: absolute; left: 8px; top: 8px; padding: 5px 8px; font-size: 12px;
  background: rgba(255, 255, 255, 0.82); border: 1px solid #bbb; border-radius: 3px; }}
#wbc-legend div {{ display: flex; align-items: center; gap: 6px; line-height: 17px; }}
#wbc-legend span.swatch {{ width: 18px; height: 9px; border: 1px solid #777;
  display: inline-block; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="wbc-legend"></div>
<div id="wbc-bar">
  <div id="wbc-row">
    <button id="wbc-play" title="play / pause (space)">play</button>
    <span id="wbc-clock"></span>
    <span class="group" id="wbc-cameras"><b>camera</b></span>
    <span class="group" id="wbc-toggles"><b>show</b></span>
  </div>
  <div id="wbc-timeline"><div id="wbc-marks"></div>
    <input id="wbc-slider" type="range" min="0" value="0" step="0.001"></div>
</div>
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
  var THREE = MeshCat.THREE;
  var info = window.wbcPlayback;
  var animator = viewer.animator;
  var label = {label};
  var FADE_OPACITY = 0.18;
  viewer.gui.close();  // the page's own bar below has the controls

  function decode(b64) {{
    var bin = atob(b64), buf = new ArrayBuffer(bin.length), u8 = new Uint8Array(buf);
    for (var i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
    return new Float32Array(buf);
  }}
  var views = {{}};
  for (var name in info.views) views[name] = decode(info.views[name]);
  var mode = info.camera;
  var fromUrl = /camera=([a-z]+)/.exec(window.location.hash);
  if (fromUrl && info.cameras[fromUrl[1]]) mode = fromUrl[1];
  function node(path) {{ return viewer.scene_tree.find(["meshcat"].concat(path)).object; }}
  var root = node(["wbc"]);

  // -- time: the animation's own clock (every track spans the run, so all actions agree)
  function animTime() {{
    return animator.actions.length ? animator.actions[0].time : (animator.time || 0);
  }}

  // -- camera: T_view_world of the mode's motion at the animation's time
  var qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
  function applyCamera() {{
    var v = views[info.cameras[mode].views], n = v.length / 7;
    var f = Math.min(Math.max(animTime() * info.fps, 0), n - 1);
    var k = Math.floor(f), a = f - k, k1 = Math.min(k + 1, n - 1);
    root.position.set(v[7 * k] + a * (v[7 * k1] - v[7 * k]),
                      v[7 * k + 1] + a * (v[7 * k1 + 1] - v[7 * k + 1]),
                      v[7 * k + 2] + a * (v[7 * k1 + 2] - v[7 * k + 2]));
    qa.set(v[7 * k + 3], v[7 * k + 4], v[7 * k + 5], v[7 * k + 6]);
    qb.set(v[7 * k1 + 3], v[7 * k1 + 4], v[7 * k1 + 5], v[7 * k1 + 6]);
    root.quaternion.copy(qa).slerp(qb, a);
  }}
  function setCamera(m) {{
    if (!info.cameras[m]) return false;
    mode = m;
    var p = info.cameras[m].position;  // view frame, z up; meshcat's camera frame is x, z, -y
    viewer.set_property(["Cameras", "default", "rotated", "<object>"], "position",
                        [p[0], p[2], -p[1]]);
    var buttons = document.querySelectorAll("#wbc-cameras button");
    for (var b = 0; b < buttons.length; b++)
      buttons[b].className = buttons[b].textContent === m ? "on" : "";
    refresh();
    return true;
  }}

  // -- fading: world solids between the camera and a robot or object mesh turn translucent
  var fadeOn = true, occluders = [], watched = [];
  ["shelves", "obstacles", "zones"].forEach(function (name) {{
    node([ "wbc", name]).traverse(function (o) {{ if (o.isMesh) occluders.push(o); }});
  }});
  ["robot", "objects"].forEach(function (name) {{
    node(["wbc", name]).traverse(function (o) {{ if (o.isMesh) watched.push(o); }});
  }});
  var ray = new THREE.Raycaster(), eye = new THREE.Vector3(), p = new THREE.Vector3();
  var dir = new THREE.Vector3();
  function setFaded(o, on) {{
    if (!!o.userData.wbcFaded === on) return;
    var m = o.material;
    if (o.userData.wbcOpacity === undefined) {{
      o.userData.wbcOpacity = m.opacity;
      o.userData.wbcTransparent = m.transparent;
      o.userData.wbcDepthWrite = m.depthWrite;
    }}
    m.transparent = on ? true : o.userData.wbcTransparent;
    m.opacity = on ? Math.min(FADE_OPACITY, o.userData.wbcOpacity) : o.userData.wbcOpacity;
    m.depthWrite = on ? false : o.userData.wbcDepthWrite;
    m.needsUpdate = true;
    o.userData.wbcFaded = on;
    viewer.set_dirty();
  }}
  function fade() {{
    var hit = new Set();
    if (fadeOn && occluders.length) {{
      viewer.scene.updateMatrixWorld();
      viewer.camera.getWorldPosition(eye);
      for (var w = 0; w < watched.length; w++) {{
        watched[w].getWorldPosition(p);
        dir.subVectors(p, eye);
        var d = dir.length();
        if (d < 1e-6) continue;
        ray.set(eye, dir.multiplyScalar(1 / d));
        ray.far = d;
        var hits = ray.intersectObjects(occluders, false);
        for (var h = 0; h < hits.length; h++) hit.add(hits[h].object);
      }}
    }}
    for (var o = 0; o < occluders.length; o++) setFaded(occluders[o], hit.has(occluders[o]));
    info.faded = hit.size;
  }}

  // -- clock, timeline and its state marks
  var clock = document.getElementById("wbc-clock");
  var slider = document.getElementById("wbc-slider");
  var playButton = document.getElementById("wbc-play");
  var states = info.states || [];
  slider.max = String(info.duration);
  function stateAt(t) {{
    var name = "";
    for (var s = 0; s < states.length && states[s][0] <= t + 1e-6; s++) name = states[s][1];
    return name;
  }}
  var marks = document.getElementById("wbc-marks");
  var palette = ["#dbe7f3", "#f3e5d0", "#dcefd9", "#eedcef", "#f4f0cf", "#d6eeee"];
  states.forEach(function (st, s) {{
    var t0 = st[0] - info.t0;
    var t1 = s + 1 < states.length ? states[s + 1][0] - info.t0 : info.duration;
    var el = document.createElement("div");
    el.style.left = (100 * t0 / Math.max(info.duration, 1e-9)) + "%";
    el.style.width = (100 * Math.max(t1 - t0, 0) / Math.max(info.duration, 1e-9)) + "%";
    el.style.background = palette[s % palette.length];
    el.textContent = st[1];
    el.title = st[1] + "  t = " + st[0].toFixed(2) + " s (click: go there)";
    el.onclick = function () {{ seek(t0); }};
    marks.appendChild(el);
  }});
  var dragging = false;
  slider.addEventListener("input", function () {{ dragging = true; seek(+slider.value); }});
  slider.addEventListener("change", function () {{ dragging = false; }});
  function refresh() {{
    applyCamera();
    fade();
    var t = animTime();
    if (!dragging) slider.value = String(t);
    var st = stateAt(info.t0 + t);
    clock.textContent = label + "  t = " + (info.t0 + t).toFixed(2) + " s" + (st ? "  " + st : "");
    playButton.textContent = animator.playing ? "pause" : "play";
    viewer.set_dirty();
  }}
  function seek(t) {{
    t = Math.min(Math.max(t, 0), info.duration);
    animator.seek(t);
    animator.display_progress(t);
    refresh();
  }}
  var wasPlaying = false, lastTime = 0;
  var update = animator.update.bind(animator);
  animator.update = function () {{
    update();
    if (wasPlaying && !animator.playing && lastTime > info.duration - 0.1) {{
      animator.seek(info.duration);  // meshcat rewinds a finished clip; stay at the end
    }}
    wasPlaying = animator.playing;
    lastTime = animTime();
    applyCamera();
    fade();
    if (wasPlaying || dragging) refresh();
  }};
  function togglePlay() {{
    if (animator.playing) animator.pause();
    else {{
      if (animTime() >= info.duration - 1e-3) seek(0);
      animator.play();
    }}
    refresh();
  }}
  playButton.onclick = togglePlay;
  document.addEventListener("keydown", function (e) {{
    if (e.code === "Space" && e.target.tagName !== "INPUT") {{ e.preventDefault(); togglePlay(); }}
  }});

  // -- camera buttons, toggles, legend
  Object.keys(info.cameras).forEach(function (m) {{
    var b = document.createElement("button");
    b.textContent = m;
    b.onclick = function () {{ setCamera(m); }};
    document.getElementById("wbc-cameras").appendChild(b);
  }});
  var toggles = {{
    paths: [["wbc", "path"]], targets: [["wbc", "targets"]],
    grid: [["wbc", "floor", "occupancy"], ["wbc", "floor", "lines"]],
    axes: (info.axes || []).map(function (a) {{ return a.split("/"); }}),
    fade: null
  }};
  var shown = {{paths: true, targets: true, grid: true, axes: false, fade: true}};
  function toggle(name, visible) {{
    if (!(name in toggles)) return false;
    shown[name] = visible === undefined ? !shown[name] : !!visible;
    if (name === "fade") fadeOn = shown[name];
    else toggles[name].forEach(function (path) {{
      viewer.set_property(["meshcat"].concat(path), "visible", shown[name]);
    }});
    var b = document.getElementById("wbc-toggle-" + name);
    if (b) b.className = shown[name] ? "on" : "";
    refresh();
    return shown[name];
  }}
  Object.keys(toggles).forEach(function (name) {{
    var b = document.createElement("button");
    b.id = "wbc-toggle-" + name;
    b.textContent = name;
    b.className = shown[name] ? "on" : "";
    b.title = name === "fade" ? "fade what hides the robot" : "show / hide the " + name;
    b.onclick = function () {{ toggle(name); }};
    document.getElementById("wbc-toggles").appendChild(b);
  }});
  var legend = document.getElementById("wbc-legend");
  (info.legend || []).forEach(function (item) {{
    var row = document.createElement("div");
    var sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = item[1];
    row.appendChild(sw);
    row.appendChild(document.createTextNode(item[0]));
    legend.appendChild(row);
  }});
  if (!legend.children.length) legend.style.display = "none";

  info.setCamera = setCamera;
  info.seek = seek;
  info.toggle = toggle;
  info.time = animTime;
  info.mode = function () {{ return mode; }};
  setCamera(mode);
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
        views: T_view_world per frame of each camera motion (:func:`camera_views`).
    """

    html: str
    animation: PlaybackAnimation
    frames: Frames
    views: dict[str, np.ndarray] = field(default_factory=dict)


def build_playback(log, robot: Robot, world: World, fps: float = 30.0, grid=None,
                   base_path=None, targets=None, base_paths=None,
                   tolerance: KeyframeTolerance | None = KeyframeTolerance(),  # noqa: B008
                   show_executed_path: bool = True, camera: str = "chase",
                   title: str | None = None, inflated_grid=None,
                   chase: cam.ChaseOptions | None = None,
                   clearance: Mapping[str, tuple] | None = None) -> Playback:
    """The playback page of a run (see :func:`write_playback`) without writing it."""
    frames = resample(log, robot, fps)
    rec = RecordingWindow()
    vis = meshcat.Visualizer(window=rec)
    executed = _executed_path(frames, robot) if show_executed_path else None
    robot_scene = sc.build_scene(vis, robot, world, frames.q[0], grid=grid, base_path=base_path,
                                 targets=targets, executed_path=executed, base_paths=base_paths,
                                 inflated_grid=inflated_grid, moving=set(frames.objects))
    for name, pose in frames.objects.items():  # the logged start pose wins over the world's
        if name in world.objects:
            vis[sc.object_path(name)].set_transform(_pose_matrices(pose[:1])[0])
    if camera not in cam.CAMERA_MODES:
        raise InvalidInputError(f"camera {camera!r}: expected one of "
                                f"{', '.join(cam.CAMERA_MODES)}")
    if clearance:
        sc.add_clearance_marks(vis, {label: pts for label, pts in clearance.items()})
    axes = sc.add_frame_axes(vis, robot_scene, ("base_link", robot.end_effector))
    anim = build_animation(frames, robot_scene, world)
    views = camera_views(frames, robot, world, chase)
    vis[sc.ROOT].set_transform(views[CAMERA_VIEWS[camera]][0])  # before the page applies it
    sc.set_camera(vis, sc.camera_position(robot, frames.q[0], cam.camera_offset(camera)))
    if anim.tracks:
        rec.send_data(animation_command(anim, tolerance))
    cameras = {mode: {"views": CAMERA_VIEWS[mode],
                      "position": [round(float(v), 4) for v in sc.camera_position(
                          robot, frames.q[0], cam.camera_offset(mode))]}
               for mode in cam.CAMERA_MODES}
    info = {"fps": frames.fps, "frames": frames.n_frames, "duration": anim.duration,
            "t0": float(frames.t[0]), "robot": robot.name, "states": state_changes(log),
            "camera": camera, "cameras": cameras, "axes": axes,
            "legend": legend(world, grid=grid, inflated_grid=inflated_grid,
                             planned=base_path is not None or bool(base_paths),
                             executed=executed is not None, targets=bool(targets),
                             clearance=list(clearance or ())),
            "views": {name: _views_b64(Ts) for name, Ts in views.items()}}
    html = render_html(rec.commands, info, title or f"wbc playback: {robot.name}")
    return Playback(html=html, animation=anim, frames=frames, views=views)


def write_playback(log, robot: Robot, world: World, path, fps: float = 30.0, grid=None,
                   base_path=None, targets=None, base_paths=None,
                   tolerance: KeyframeTolerance | None = KeyframeTolerance(),  # noqa: B008
                   show_executed_path: bool = True, camera: str = "chase",
                   inflated_grid=None, chase: cam.ChaseOptions | None = None,
                   clearance: Mapping[str, tuple] | None = None) -> Path:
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
        camera: The mode the page starts with (its buttons switch it): "chase" (default):
            keep the robot's base (a little ahead of it) in the middle of the view, turn the
            view with its smoothed heading and orbit to whichever side the world's solids do
            not block; "follow": only slide the world under the camera (the view's
            direction stays the start's); "fixed": a fixed world, the view centred on the
            start pose; "top": follow from 8 m above. The camera still orbits and zooms
            freely in every mode, and occluders are faded in every mode.
        chase: Parameters of the chase camera (:class:`wbc.viz.camera.ChaseOptions`).
        clearance: Optional closest approaches to mark: label (e.g. "min clearance 43 mm,
            wrist_roll_link - shelf_a board@0.75, t = 28.02 s") -> the pair's two closest
            points (p_a, p_b) in the world [m], drawn as red spheres and named in the legend.

    Returns:
        The file written.
    """
    out = Path(path)
    if out.is_dir():
        out = out / PLAYBACK_FILE
    playback = build_playback(log, robot, world, fps=fps, grid=grid, base_path=base_path,
                              targets=targets, base_paths=base_paths, tolerance=tolerance,
                              show_executed_path=show_executed_path, camera=camera,
                              inflated_grid=inflated_grid, chase=chase, clearance=clearance)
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
