"""Browser views of wbc runs (meshcat): a self-contained playback page and a live viewer.

Modules: :mod:`viz.scene` (the robot and the warehouse in a meshcat scene tree),
:mod:`viz.playback` (RunLog -> ``playback.html``; ``wbc view``), :mod:`viz.camera` (the
playback's chase camera), :mod:`viz.keyframes` (keyframe reduction), :mod:`viz.live` (stream a
running simulation to a local meshcat server), :mod:`viz.server` (that server, bound to
127.0.0.1 only), :mod:`viz.report_html` (``report.html``). Controllers and solvers never import
this package; it only reads logs and models.
"""

from __future__ import annotations

from importlib import import_module

__all__ = ["LiveViewer", "view", "write_playback", "write_report_html"]

_WHERE = {"LiveViewer": "viz.live", "view": "viz.playback", "write_playback": "viz.playback",
          "write_report_html": "viz.report_html"}


def __getattr__(name: str):
    """Import on first use: ``import viz`` stays cheap (meshcat loads only when needed)."""
    if name in _WHERE:
        return getattr(import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'viz' has no attribute {name!r}")
