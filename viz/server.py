"""A meshcat server that listens on 127.0.0.1 only, run as a child process.

meshcat 0.3.2's ``ZMQWebSocketBridge(host=...)`` uses ``host`` for the ZeroMQ socket and for the
URL it prints, but its web server (tornado's ``Application.listen(port)``) binds every interface
(0.0.0.0 and ::). :class:`LoopbackBridge` binds the web server to 127.0.0.1 as well, so nothing
of the viewer is reachable from another machine.

Run as ``python -m wbc.viz.server``: prints ``zmq_url=...`` and ``web_url=...`` (one line
each), then serves until killed, until its stdin reaches end-of-file or until its parent
process is gone (so a killed parent does not leave the server holding its ports).

:class:`MeshcatServer` starts that process and reads the two URLs with a timeout::

    with MeshcatServer() as server:
        print(server.web_url)     # http://127.0.0.1:7000/static/
"""

from __future__ import annotations

import argparse
import os
import queue
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import IO

from wbc.errors import WbcError

LOOPBACK = "127.0.0.1"
PARENT_POLL_S = 0.5  # [s] how often the server checks that its parent is alive


class ViewerServerError(WbcError, RuntimeError):
    """The meshcat server could not be started, or stopped answering."""


# --------------------------------------------------------------------------- in the child
def _make_bridge():
    """A meshcat ZMQWebSocketBridge with both of its sockets on the loopback interface."""
    import tornado.web
    from meshcat.servers import zmqserver

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port, address=None, **kwargs):  # the address is always loopback
            return super().listen(port, address=LOOPBACK, **kwargs)

    class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self):
            return LoopbackApplication([
                (r"/static/(.*)", zmqserver.StaticFileHandlerNoCache,
                 {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}),
                (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
            ])

    return LoopbackBridge(host=LOOPBACK)


def _exit_with_parent(parent_pid: int) -> None:
    """Exit the process when stdin closes (the parent's end of the pipe went away) or the
    parent process is no longer our parent."""

    def watch_stdin() -> None:
        try:
            while sys.stdin.buffer.read(1024):
                pass
        except (OSError, ValueError):
            pass
        os._exit(0)

    def watch_parent() -> None:
        while True:
            if os.getppid() != parent_pid:
                os._exit(0)
            time.sleep(PARENT_POLL_S)

    threading.Thread(target=watch_stdin, daemon=True).start()
    if parent_pid > 0:
        threading.Thread(target=watch_parent, daemon=True).start()


def serve(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m wbc.viz.server``."""
    parser = argparse.ArgumentParser(description="meshcat server on 127.0.0.1 only")
    parser.add_argument("--parent-pid", type=int, default=0,
                        help="exit when this process is no longer the parent")
    args = parser.parse_args(argv)
    _exit_with_parent(args.parent_pid)
    bridge = _make_bridge()
    sys.stdout.write(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}\n")
    sys.stdout.flush()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


# --------------------------------------------------------------------------- in the parent
def _port(url: str) -> int:
    m = re.search(r":(\d+)(/|$)", url)
    if not m:
        raise ViewerServerError(f"no port in meshcat server URL {url!r}")
    return int(m.group(1))


class MeshcatServer:
    """The meshcat server as a child process bound to 127.0.0.1.

    The child runs in its own session (a Ctrl-C meant for the simulation does not reach it
    first), is stopped by :meth:`close` (also at interpreter exit via ``__del__``/context
    manager) and stops by itself if this process dies.

    Args:
        timeout: [s] to wait for the server to report its URLs.

    Attributes:
        zmq_url: ``tcp://127.0.0.1:PORT`` for commands.
        web_url: ``http://127.0.0.1:PORT/static/`` for the browser.
        zmq_port, web_port: The two ports.
        pid: The child's process id.
    """

    def __init__(self, timeout: float = 10.0):
        self.timeout = float(timeout)
        self._proc: subprocess.Popen | None = None
        self._stderr: IO[bytes] | None = None  # the child's stderr, kept for error messages
        self.zmq_url = ""
        self.web_url = ""
        self.zmq_port = 0
        self.web_port = 0
        self.pid = 0

    def start(self) -> MeshcatServer:
        """Start the child and wait for its URLs.

        Raises:
            ViewerServerError: It exited or did not answer within ``timeout``.
        """
        if self._proc is not None:
            return self
        self._stderr = tempfile.TemporaryFile()
        root = str(Path(__file__).resolve().parents[1])
        env = dict(os.environ)
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH")
                                    else "")
        self._proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "wbc.viz.server", "--parent-pid", str(os.getpid())],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr, env=env,
            start_new_session=True)
        self.pid = self._proc.pid
        lines: queue.Queue = queue.Queue()

        def read_urls(stream) -> None:
            for _ in range(2):
                lines.put(stream.readline().decode("utf-8", "replace").strip())

        threading.Thread(target=read_urls, args=(self._proc.stdout,), daemon=True).start()
        deadline = time.monotonic() + self.timeout
        urls: dict[str, str] = {}
        while len(urls) < 2:
            remaining = deadline - time.monotonic()
            try:
                line = lines.get(timeout=max(0.0, min(remaining, 0.2)))
            except queue.Empty:
                if self._proc.poll() is not None or remaining <= 0:
                    reason = (f"exited with code {self._proc.returncode}"
                              if self._proc.poll() is not None
                              else f"did not report its URLs within {self.timeout:g} s")
                    err = self._stderr_text()
                    self.close()
                    raise ViewerServerError(f"meshcat server {reason}"
                                            + (f": {err}" if err else "")) from None
                continue
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url") and value:
                urls[key] = value
            elif not line and self._proc.poll() is not None:
                continue
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]
        self.zmq_port, self.web_port = _port(self.zmq_url), _port(self.web_url)
        return self

    def _stderr_text(self) -> str:
        if self._stderr is None:
            return ""
        self._stderr.seek(0)
        return self._stderr.read().decode("utf-8", "replace").strip()[-2000:]

    @property
    def browser_connected(self) -> bool:
        """True once a browser has opened the viewer's websocket (the bridge logs each
        connection as an ``opened:`` line on its stderr)."""
        return "opened:" in self._stderr_text()

    def wait_for_browser(self, timeout: float, poll: float = 0.2) -> bool:
        """Wait at most ``timeout`` [s] for a browser to connect; True if one did."""
        deadline = time.monotonic() + float(timeout)
        while not self.browser_connected:
            if time.monotonic() >= deadline or not self.running:
                return False
            time.sleep(poll)
        return True

    @property
    def running(self) -> bool:
        """True while the server's child process is alive."""
        return self._proc is not None and self._proc.poll() is None

    def close(self, timeout: float = 5.0) -> None:
        """Stop the child (SIGTERM, then SIGKILL after ``timeout``) and reap it."""
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=timeout)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(timeout=timeout)
            for stream in (proc.stdin, proc.stdout):
                if stream is not None:
                    stream.close()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close(timeout=1.0)
        except Exception:  # never raise from a finaliser
            pass


if __name__ == "__main__":
    sys.exit(serve())
