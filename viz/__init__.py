"""Browser views of wbc runs (meshcat), installed as ``wbc.viz``.

From Python: ``wbc.viz.show(robot, q)`` draws a configuration, ``wbc.viz.show_log(log, robot,
world)`` plays a run (:mod:`wbc.viz.display`; ``WBC_HEADLESS=1`` writes the page without opening
a browser), :class:`~wbc.viz.live.LiveViewer` follows a running loop.

Modules: :mod:`wbc.viz.scene` (the robot and the warehouse in a meshcat scene tree),
:mod:`wbc.viz.playback` (RunLog -> ``playback.html``; ``wbc view``), :mod:`wbc.viz.camera`
(the playback's chase camera), :mod:`wbc.viz.keyframes` (keyframe reduction),
:mod:`wbc.viz.live` (stream a running simulation to a local meshcat server),
:mod:`wbc.viz.server` (that server, bound to 127.0.0.1 only), :mod:`wbc.viz.report_html`
(``report.html``). Controllers and solvers never import this package; it only reads logs and
models.
"""

from __future__ import annotations

from importlib import import_module

__all__ = ["LiveViewer", "show", "show_log", "view", "write_playback", "write_report_html"]

_WHERE = {"LiveViewer": "wbc.viz.live", "view": "wbc.viz.playback",
          "write_playback": "wbc.viz.playback", "write_report_html": "wbc.viz.report_html",
          "show": "wbc.viz.display", "show_log": "wbc.viz.display"}


def __getattr__(name: str):
    """Import on first use: ``import wbc.viz`` stays cheap (meshcat loads only when needed)."""
    if name in _WHERE:
        return getattr(import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'wbc.viz' has no attribute {name!r}")
