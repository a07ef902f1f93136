"""Stream a running simulation to a local meshcat viewer, at real time or a set factor.

    viewer = LiveViewer(robot, world, realtime_factor=1.0)
    # tell the user viewer.url (this module prints nothing)
    for each simulation step:
        viewer.update(state.t, state.q, world)   # sleeps to keep pace, redraws at <= 30 Hz
    viewer.close()

The server is :class:`wbc.viz.server.MeshcatServer` (127.0.0.1 only). Commands go over a ZeroMQ REQ
socket with send/receive timeouts, so a dead server raises :class:`ViewerServerError` instead of
hanging (meshcat's own ``Visualizer(zmq_url=...)`` blocks forever without a server).

Pacing: the first update anchors simulated time t_0 to wall time w_0; update(t) then sleeps
until w_0 + (t - t_0) / realtime_factor. A simulation slower than that is never slowed further
(``lag`` tells by how much it is behind). Redraws happen at most ``max_rate_hz`` per wall
second: one transform per moving joint plus one per object that moved.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import meshcat
import numpy as np
import umsgpack
import zmq

from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.viz import scene as sc
from wbc.viz.server import MeshcatServer, ViewerServerError
from wbc.world import World

STATUS_PATH = "status"  # outside the moving scene root: the label stays above the robot


class ZmqWindow:
    """A meshcat ViewerWindow stand-in: a REQ socket with timeouts that prints nothing.

    Args:
        zmq_url: The server's command socket.
        web_url: What :attr:`web_url` reports.
        timeout: [s] per command (send and reply).
    """

    def __init__(self, zmq_url: str, web_url: str, timeout: float = 5.0):
        self.zmq_url = zmq_url
        self.web_url = web_url
        self.timeout_ms = int(1000 * timeout)
        self._context: zmq.Context = zmq.Context.instance()
        self._socket = None
        self._connect()

    def _connect(self) -> None:
        sock = self._context.socket(zmq.REQ)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, self.timeout_ms)
        sock.setsockopt(zmq.SNDTIMEO, self.timeout_ms)
        sock.connect(self.zmq_url)
        self._socket = sock

    def request(self, frames: list[bytes]) -> bytes:
        """Send one multipart request and return the reply.

        Raises:
            ViewerServerError: No reply within the timeout (the socket is rebuilt).
        """
        if self._socket is None:
            raise ViewerServerError("the viewer connection is closed")
        try:
            self._socket.send_multipart(frames)
            return self._socket.recv()
        except zmq.Again as exc:
            self._socket.close(linger=0)
            self._connect()  # a REQ socket that missed its reply cannot send again
            raise ViewerServerError(f"meshcat server at {self.zmq_url} did not answer within "
                                    f"{self.timeout_ms / 1000:g} s") from exc

    def send(self, command) -> None:
        """Send one meshcat command (its ``lower()`` packed with msgpack) and wait for the
        reply."""
        data = command.lower()
        self.request([data["type"].encode("utf-8"), data["path"].encode("utf-8"),
                      umsgpack.packb(data)])

    def get_scene(self) -> str:
        """The server's current scene as a static HTML page."""
        return self.request([b"get_scene"]).decode("utf-8")

    def close(self) -> None:
        """Close the socket at once (pending messages are dropped)."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None


class RealTimePacer:
    """Keeps simulated time in step with wall time and decides when to redraw.

    Args:
        realtime_factor: Simulated seconds per wall second; None or inf: never sleep.
        max_rate_hz: Most redraws per wall second.
        clock: Wall clock [s] (monotonic). sleep: Sleeps [s]. (Injectable for tests.)
    """

    def __init__(self, realtime_factor: float | None = 1.0, max_rate_hz: float = 30.0,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        if realtime_factor is not None and not (realtime_factor > 0):
            raise InvalidInputError(f"realtime_factor: expected a positive number or None, got "
                                    f"{realtime_factor!r}")
        if not (max_rate_hz > 0):
            raise InvalidInputError(f"max_rate_hz: expected a positive number, got "
                                    f"{max_rate_hz!r}")
        self.realtime_factor = realtime_factor
        self.min_interval = 1.0 / float(max_rate_hz)
        self._clock, self._sleep = clock, sleep
        self._t0: float | None = None
        self._w0 = 0.0
        self._last_t = -math.inf
        self._last_draw = -math.inf
        self.lag = 0.0  # [s] wall time the simulation is behind its schedule (>= 0)

    def wait(self, t: float) -> bool:
        """Sleep until simulated time t is due; True when a redraw is due now."""
        if self._t0 is None or t < self._last_t:  # first call, or time went back: re-anchor
            self._t0, self._w0 = float(t), self._clock()
            self._last_draw = -math.inf
        self._last_t = float(t)
        factor = self.realtime_factor
        if factor is not None and math.isfinite(factor):
            due = self._w0 + (t - self._t0) / factor
            ahead = due - self._clock()
            if ahead > 0:
                self._sleep(ahead)
            self.lag = max(0.0, -ahead)
        now = self._clock()
        if now - self._last_draw >= self.min_interval - 1e-9:
            self._last_draw = now
            return True
        return False


class LiveViewer:
    """A local meshcat viewer following the simulation.

    Args:
        robot: The robot being simulated.
        world: The world (drawn when the viewer starts; objects follow it in :meth:`update`).
        realtime_factor: Simulated seconds per wall second (1: real time; None: as fast as
            the simulation runs).
        max_rate_hz: Redraw limit [1/s].
        q0: Configuration the scene is centred on; default: the first update's q.
        grid, base_path, targets: Drawn like in :func:`wbc.viz.scene.build_scene`.
        follow_robot: Keep the base in the middle of the view (the world slides under it).
        timeout: [s] for the server to start and for each command.

    Attributes:
        url: The page to open (http://127.0.0.1:PORT/static/).
        server: The :class:`MeshcatServer`.
        vis: The meshcat Visualizer (for extra drawing).

    Raises:
        ViewerServerError: The server did not start.
    """

    def __init__(self, robot: Robot, world: World, realtime_factor: float | None = 1.0,
                 max_rate_hz: float = 30.0, q0: np.ndarray | None = None, grid=None,
                 base_path=None, targets=None, follow_robot: bool = True, timeout: float = 10.0,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        self.robot = robot
        self.pacer = RealTimePacer(realtime_factor, max_rate_hz, clock, sleep)
        self._extras = {"grid": grid, "base_path": base_path, "targets": targets}
        self.follow_robot = follow_robot
        self.server = MeshcatServer(timeout=timeout).start()
        try:
            self._window = ZmqWindow(self.server.zmq_url, self.server.web_url, timeout)
        except Exception:
            self.server.close()
            raise
        self.vis = meshcat.Visualizer(window=self._window)
        self._world = world
        self._scene: sc.RobotScene | None = None
        self._object_poses: dict[str, np.ndarray] = {}
        self.frames_drawn = 0
        self._status = ""
        if q0 is not None:
            self._build(np.asarray(q0, dtype=float))

    @property
    def url(self) -> str:
        """Address of the viewer page (http://127.0.0.1:PORT/static/)."""
        return self.server.web_url

    @property
    def lag(self) -> float:
        """[s] how far the simulation is behind real time (times the factor)."""
        return self.pacer.lag

    def _build(self, q0: np.ndarray) -> sc.RobotScene:
        self._scene = scene = sc.build_scene(self.vis, self.robot, self._world, q0,
                                             **self._extras)
        self._camera = sc.camera_position(self.robot, q0)
        self._object_poses = {name: sc.se3_matrix(obj.T_world_object)
                              for name, obj in self._world.objects.items()}
        return scene

    def update(self, t: float, q: np.ndarray, world: World | None = None) -> bool:
        """Pace to simulated time t [s] and, when a redraw is due, show q and the objects.

        Returns:
            True if the frame was drawn.
        """
        q = np.asarray(q, dtype=float)
        scene = self._scene
        if scene is None:
            if world is not None:
                self._world = world
            scene = self._build(q)
        if not self.pacer.wait(float(t)):
            return False
        scene.set_configuration(self.vis, q)
        if self.follow_robot:
            self.vis[sc.ROOT].set_transform(sc.view_offset(self.robot, q))
        for name, obj in (world or self._world).objects.items():
            T = sc.se3_matrix(obj.T_world_object)
            if name in self._object_poses and not np.array_equal(T, self._object_poses[name]):
                self.vis[sc.object_path(name)].set_transform(T)
                self._object_poses[name] = T
        self.frames_drawn += 1
        return True

    def wait_for_browser(self, timeout: float) -> bool:
        """Wait at most ``timeout`` [s] for a browser to open :attr:`url`; True if one did."""
        return self.server.wait_for_browser(timeout)

    def show_status(self, t: float, state: str | None) -> None:
        """Show the simulated time t [s] and the task's state as a label floating above the
        robot, facing the camera (redrawn only when its text changes)."""
        text = f"t = {t:5.1f} s   {state or ''}".rstrip()
        if text == self._status:
            return
        self._status = text
        if self._scene is not None:
            sc.set_label(self.vis, STATUS_PATH, text, self._camera)

    def show_path(self, base_path, name: str = "planned") -> None:
        """Draw (or replace) a base path, (N, 2|3) world x, y[, yaw]."""
        sc.add_path(self.vis, name, base_path, sc.PLANNED_PATH_COLOUR)

    def show_targets(self, targets) -> None:
        """Draw end-effector targets (T_world_target) as triads."""
        self.vis[f"{sc.ROOT}/targets"].delete()
        sc.add_targets(self.vis, targets)

    def scene_html(self) -> str:
        """The server's current scene as a static page (e.g. to save a snapshot)."""
        return self._window.get_scene()

    def close(self) -> None:
        """Disconnect and stop the server (idempotent)."""
        window = getattr(self, "_window", None)
        if window is not None:
            window.close()
        server = getattr(self, "server", None)
        if server is not None:
            server.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
