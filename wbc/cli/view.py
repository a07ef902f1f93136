"""``wbc view RUN_DIR [--camera MODE] [--no-browser]``: open a run's playback page."""

from __future__ import annotations

import argparse

from wbc.viz.camera import CAMERA_MODES


def _view(args: argparse.Namespace) -> int:
    from wbc.viz.playback import view

    page = view(args.run_dir, open_browser=False if args.no_browser else None,
                camera=args.camera)
    print(page if args.camera is None else f"{page}#camera={args.camera}")
    return 0


def add_parsers(sub) -> None:
    """Add the ``view`` subcommand to the CLI's subparsers ``sub``."""
    p = sub.add_parser("view", help="open a run's playback in the browser",
                       description="Open a run's playback.html in the default browser (when "
                                   "there is a display) and print its path.")
    p.add_argument("run_dir", help="run directory (or a playback .html file)")
    p.add_argument("--camera", choices=CAMERA_MODES, default=None,
                   help="camera to start with (default: the scenario's output.camera); the "
                        "page's camera buttons switch it too")
    p.add_argument("--no-browser", action="store_true",
                   help="do not open a browser, only print the playback file's path")
    p.set_defaults(func=_view)
