"""wbc.viz.server / viz.live: the meshcat server listens on 127.0.0.1 only, takes frames, frees its
ports when closed or when its parent dies; commands time out instead of hanging; the pacer keeps
simulated time in step with a (fake) wall clock."""

from __future__ import annotations

import base64
import re
import shutil
import socket
import subprocess
import sys
import textwrap
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from wbc.viz.live import STATUS_PATH, LiveViewer, RealTimePacer, ZmqWindow
from wbc.viz.server import MeshcatServer, ViewerServerError

WAIT_S = 10.0  # [s] upper bound for anything to happen before a test gives up


def listening(port: int) -> list[str]:
    """Local addresses with a TCP socket listening on ``port`` (``ss -ltnH``, or /proc)."""
    if shutil.which("ss"):
        out = subprocess.run(["ss", "-ltnH"], capture_output=True, text=True, timeout=WAIT_S,
                             check=True).stdout
        addrs = []
        for line in out.splitlines():
            fields = line.split()
            if len(fields) >= 4 and fields[3].rsplit(":", 1)[-1] == str(port):
                addrs.append(fields[3].rsplit(":", 1)[0])
        return addrs
    addrs = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            host, hexport = local.split(":")
            if state == "0A" and int(hexport, 16) == port:  # 0A = LISTEN
                addrs.append("127.0.0.1" if host == "0100007F" else host)
    return addrs


def wait_until(condition, timeout: float = WAIT_S) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def loopback_only(port: int) -> bool:
    addrs = listening(port)
    return bool(addrs) and all(a in ("127.0.0.1", "[::ffff:127.0.0.1]") for a in addrs)


def scene_commands(html: str) -> list[dict]:
    """Decode the commands in a meshcat server's static page."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_server_binds_loopback_only_and_frees_its_ports():
    server = MeshcatServer(timeout=WAIT_S).start()
    try:
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        assert server.web_url.startswith("http://127.0.0.1:")
        for port in (server.zmq_port, server.web_port):
            assert loopback_only(port), (port, listening(port))
        with urllib.request.urlopen(server.web_url, timeout=WAIT_S) as reply:
            assert b"MeshCat" in reply.read()
    finally:
        server.close()
    assert not server.running
    for port in (server.zmq_port, server.web_port):
        assert wait_until(lambda p=port: not listening(p)), listening(port)


def test_live_viewer_streams_frames_to_its_server(robot, run):
    log, world, _ = run
    with LiveViewer(robot, world, realtime_factor=None, timeout=WAIT_S) as viewer:
        assert viewer.url == viewer.server.web_url
        ports = (viewer.server.zmq_port, viewer.server.web_port)
        for port in ports:
            assert loopback_only(port), listening(port)
        wall = [100.0]  # a fake wall clock [s]: the second update comes 10 ms after the first
        viewer.pacer._clock = lambda: wall[0]
        assert viewer.update(log.t[0], log.q[0], world)
        wall[0] += 0.01
        assert not viewer.update(log.t[1], log.q[1], world)  # within 1/30 s: no redraw
        viewer.pacer._clock = time.monotonic
        q = robot.with_base_pose(log.q[-1], 2.5, 1.0, 0.3)
        viewer.pacer._last_draw = -np.inf  # force the next redraw
        assert viewer.update(log.t[-1], q, world)
        cmds = scene_commands(viewer.scene_html())
        base = [c for c in cmds if c["type"] == "set_transform"
                and c["path"] == "/meshcat/wbc/robot/base"]
        assert base, "the robot's base node was drawn"
        T = np.array(base[-1]["matrix"]).reshape(4, 4).T
        np.testing.assert_allclose(T[:3, 3], [2.5, 1.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(np.arctan2(T[1, 0], T[0, 0]), 0.3, atol=1e-12)
        assert any(c["type"] == "set_object" and c["path"].startswith("/meshcat/wbc/shelves")
                   for c in cmds)
        assert viewer.frames_drawn == 2
        # the clock and the task's state float above the robot as a label
        assert not viewer.wait_for_browser(0.3)  # no browser opened the page
        viewer.show_status(12.34, "pick/approach")
        viewer.show_status(12.34, "pick/approach")
        labels = [c for c in scene_commands(viewer.scene_html())
                  if c["type"] == "set_object" and c["path"] == f"/meshcat/{STATUS_PATH}"]
        assert len(labels) == 1 and viewer._status == "t =  12.3 s   pick/approach"
        viewer.show_status(13.0, "pick/grasp")
        assert viewer._status.endswith("pick/grasp")
    assert not viewer.server.running
    for port in ports:
        assert wait_until(lambda p=port: not listening(p))


def test_server_exits_when_its_parent_is_killed(tmp_path):
    parent_code = textwrap.dedent("""
        import sys, time
        from wbc.viz.server import MeshcatServer
        s = MeshcatServer(timeout=10).start()
        print(s.pid, s.zmq_port, s.web_port, flush=True)
        time.sleep(60)
    """)
    parent = subprocess.Popen([sys.executable, "-c", parent_code], stdout=subprocess.PIPE,
                              text=True, cwd=tmp_path)
    try:
        line = _readline(parent, WAIT_S)
        server_pid, zmq_port, web_port = (int(x) for x in line.split())
        assert listening(web_port)
    finally:
        parent.kill()  # SIGKILL: no atexit, no cleanup in the parent
        parent.wait(timeout=WAIT_S)
        parent.stdout.close()
    assert wait_until(lambda: not _alive(server_pid)), f"server {server_pid} outlived its parent"
    for port in (zmq_port, web_port):
        assert wait_until(lambda p=port: not listening(p))


def _readline(proc: subprocess.Popen, timeout: float) -> str:
    import selectors

    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    if not sel.select(timeout):
        raise AssertionError(f"no output within {timeout} s")
    return proc.stdout.readline()


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has exited


def test_commands_to_a_missing_server_time_out_instead_of_hanging():
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    window = ZmqWindow(f"tcp://127.0.0.1:{port}", "", timeout=0.2)
    try:
        with pytest.raises(ViewerServerError, match="did not answer"):
            window.request([b"url"])
        with pytest.raises(ViewerServerError):  # the socket was rebuilt and still works
            window.request([b"url"])
    finally:
        window.close()


class FakeClock:
    def __init__(self):
        self.now = 100.0
        self.slept = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, dt: float) -> None:
        self.slept.append(dt)
        self.now += dt


@pytest.mark.parametrize("factor", [1.0, 2.0, 0.5])
def test_pacer_keeps_simulated_time_in_step_with_the_wall_clock(factor):
    clock = FakeClock()
    pacer = RealTimePacer(factor, max_rate_hz=30.0, clock=clock, sleep=clock.sleep)
    draws = 0
    for k in range(1001):  # 1 s of simulation at 1 kHz, each step costing 0.1 ms of compute
        t = 0.001 * k
        draws += pacer.wait(t)
        assert clock.now - 100.0 >= t / factor - 1e-9  # never ahead of schedule
        clock.now += 1e-4
    assert clock.now - 100.0 == pytest.approx(1.0 / factor + 1e-4, abs=1e-6)
    wall = 1.0 / factor
    assert draws == pytest.approx(30.0 * wall + 1, abs=2)
    assert pacer.lag == 0.0


def test_pacer_never_sleeps_for_a_slow_simulation_or_without_a_factor():
    clock = FakeClock()
    pacer = RealTimePacer(1.0, clock=clock, sleep=clock.sleep)
    for k in range(100):
        pacer.wait(0.001 * k)
        clock.now += 0.002  # each step takes twice its simulated time
    assert clock.slept == [] and pacer.lag == pytest.approx(0.099, abs=1e-9)
    fast = RealTimePacer(None, clock=clock, sleep=clock.sleep)
    draws = sum(fast.wait(0.01 * k) for k in range(100))  # no wall time passes at all
    assert clock.slept == [] and draws == 1
    pacer.wait(0.0)  # time went back (a new run): re-anchored, no sleep, redraw due
    assert clock.slept == []
    with pytest.raises(ValueError, match="realtime_factor"):
        RealTimePacer(0.0)
