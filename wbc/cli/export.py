"""``wbc export RUN_DIR --rosbag2 OUT``: a run in another tool's format."""

from __future__ import annotations

import argparse


def _export(args: argparse.Namespace) -> int:
    from wbc.rosbag2 import export_run

    out = export_run(args.run_dir, args.rosbag2)
    print(f"ROS 2 bag: {out}  (ros2 bag play {out})")
    return 0


def add_parsers(sub) -> None:
    """Add the ``export`` subcommand to the CLI's subparsers ``sub``."""
    p = sub.add_parser("export", help="write a run as a ROS 2 bag",
                       description="Write a run's log as a ROS 2 bag (sqlite3, offline): "
                                   "/joint_states, /tf, /odom, /cmd_vel, /gripper, stamped in "
                                   "simulated time.")
    p.add_argument("run_dir", help="run directory (with log.npz)")
    p.add_argument("--rosbag2", required=True, metavar="OUT",
                   help="the bag folder to create (must not exist)")
    p.set_defaults(func=_export)
