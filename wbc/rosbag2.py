"""A run as a ROS 2 bag (``wbc export RUN_DIR --rosbag2 OUT``), written offline with the pure
Python ``rosbags`` package, so ``ros2 bag play`` drives RViz and Foxglove opens it.

One message per log sample (100 Hz by default), stamped in simulated time: the header stamps
and the bag's receive times are t [s] of the log as nanoseconds (the run starts at t = 0, so a
bag starts at the epoch; ``ros2 bag play`` re-times it to now). Frames follow REP-105: the
world frame of the run is ``odom`` (the base is simulated without drift, so map = odom).

Topics:
    /joint_states  sensor_msgs/msg/JointState  every joint but the planar base (wheels and
                   fingers included): position [rad | m] (continuous joints as angles in
                   (-pi, pi]), velocity [rad/s | m/s], effort [N m | N] (the applied efforts)
    /tf            tf2_msgs/msg/TFMessage     odom -> base_link (the planar base) and
                   odom -> <object> for every logged object
    /odom          nav_msgs/msg/Odometry      pose of base_link in odom, twist in base_link:
                   (vx, vy, omega) of the planar joint (vy = 0: no lateral slip)
    /cmd_vel       geometry_msgs/msg/Twist    the base twist (v, omega) the controller commanded
                   [m/s, rad/s] (the log's ``base_cmd``; a log without it: the base
                   reference's twist)
    /gripper       sensor_msgs/msg/JointState one entry "gripper": position = the pad gap [m],
                   velocity = its rate [m/s], effort = the squeeze force [N]
    /gripper/held  std_msgs/msg/Bool          whether an object is held
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError
from wbc.log import RunLog
from wbc.robot import BASE_JOINT, Robot, load_robot

WORLD_FRAME = "odom"
BASE_FRAME = "base_link"
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/tf": "tf2_msgs/msg/TFMessage",
          "/odom": "nav_msgs/msg/Odometry", "/cmd_vel": "geometry_msgs/msg/Twist",
          "/gripper": "sensor_msgs/msg/JointState", "/gripper/held": "std_msgs/msg/Bool"}
OBJECT_PREFIX = "object/"


def _typestore():
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:  # an optional dependency
        raise InvalidInputError("wbc export --rosbag2 needs the rosbags package: "
                                "pip install 'wbc[ros]'") from exc
    return get_typestore(Stores.ROS2_HUMBLE)


def joint_names(robot: Robot) -> list[str]:
    """The joints /joint_states carries: every joint of the model but the planar base."""
    return [name for name in robot.joint_names if name not in ("universe", BASE_JOINT)]


def write_rosbag2(log: RunLog, robot: Robot, out: str | Path) -> Path:
    """Write ``log`` (recorded with ``robot``) as a ROS 2 bag folder ``out``.

    Raises:
        InvalidInputError: ``out`` exists, the log is empty or is of another robot.
    """
    from rosbags.rosbag2 import Writer

    ts = _typestore()
    out = Path(out)
    if out.exists():
        raise InvalidInputError(f"--rosbag2 {out}: already exists (a bag is a new folder)")
    t, q, v, tau = log.t, log.q, log.v, log.tau
    if len(t) == 0:
        raise InvalidInputError("log: no samples to export")
    if q.shape[1] != robot.nq:
        raise InvalidInputError(f"log.q: {q.shape[1]} entries, robot {robot.name!r} has "
                                f"nq = {robot.nq}")
    T = ts.types
    names = joint_names(robot)
    vi = [robot.joint_v(j).start for j in names]
    channels = log.channels
    objects = sorted(k[len(OBJECT_PREFIX):] for k in channels if k.startswith(OBJECT_PREFIX))
    fingers = [robot.joint_q(f).start for f in robot.gripper.fingers] if robot.gripper else []
    finger_v = [robot.joint_v(f).start for f in robot.gripper.fingers] if robot.gripper else []
    base_v = robot.joint_v(BASE_JOINT)

    def header(stamp, frame: str):
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def transform(stamp, child: str, p, quat_xyzw):
        return T["geometry_msgs/msg/TransformStamped"](
            header=header(stamp, WORLD_FRAME), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=float(p[0]), y=float(p[1]),
                                                           z=float(p[2])),
                rotation=T["geometry_msgs/msg/Quaternion"](
                    x=float(quat_xyzw[0]), y=float(quat_xyzw[1]), z=float(quat_xyzw[2]),
                    w=float(quat_xyzw[3]))))

    def vec3(x=0.0, y=0.0, z=0.0):
        return T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    with Writer(out, version=8) as writer:
        conns = {topic: writer.add_connection(topic, kind, typestore=ts)
                 for topic, kind in TOPICS.items()
                 if robot.gripper is not None or not topic.startswith("/gripper")}

        def write(topic: str, ns: int, msg) -> None:
            writer.write(conns[topic], ns, ts.serialize_cdr(msg, TOPICS[topic]))

        for k in range(len(t)):
            ns = int(round(float(t[k]) * 1e9))
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000,
                                                     nanosec=ns % 1_000_000_000)
            qk = q[k]
            positions = np.array([robot.get_joint(qk, j) for j in names], dtype=np.float64)
            write("/joint_states", ns, T["sensor_msgs/msg/JointState"](
                header=header(stamp, BASE_FRAME), name=names, position=positions,
                velocity=np.asarray(v[k, vi], dtype=np.float64),
                effort=np.asarray(tau[k, vi], dtype=np.float64)))
            x, y, yaw = robot.base_pose(qk)
            quat_base = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, yaw)).coeffs()
            tfs = [transform(stamp, BASE_FRAME, (x, y, 0.0), quat_base)]
            for name in objects:
                pose = channels[OBJECT_PREFIX + name][k]
                if np.all(np.isfinite(pose)):
                    tfs.append(transform(stamp, name, pose[:3], pose[3:]))
            write("/tf", ns, T["tf2_msgs/msg/TFMessage"](transforms=tfs))
            vx, vy, wz = v[k, base_v]
            pose_msg = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](
                    x=float(quat_base[0]), y=float(quat_base[1]), z=float(quat_base[2]),
                    w=float(quat_base[3])))
            write("/odom", ns, T["nav_msgs/msg/Odometry"](
                header=header(stamp, WORLD_FRAME), child_frame_id=BASE_FRAME,
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=pose_msg, covariance=np.zeros(36, dtype=np.float64)),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=vec3(vx, vy), angular=vec3(z=wz)),
                    covariance=np.zeros(36, dtype=np.float64))))
            if "base_cmd" in channels:
                v_cmd, w_cmd = channels["base_cmd"][k]
            elif "base_ref" in channels:
                _, _, _, v_cmd, w_cmd = channels["base_ref"][k]
            if "base_cmd" in channels or "base_ref" in channels:
                write("/cmd_vel", ns, T["geometry_msgs/msg/Twist"](linear=vec3(v_cmd),
                                                                    angular=vec3(z=w_cmd)))
            if robot.gripper is not None:
                force = channels["gripper_force"][k, 0] if "gripper_force" in channels else 0.0
                write("/gripper", ns, T["sensor_msgs/msg/JointState"](
                    header=header(stamp, BASE_FRAME), name=["gripper"],
                    position=np.array([np.sum(qk[fingers])], dtype=np.float64),
                    velocity=np.array([np.sum(v[k, finger_v])], dtype=np.float64),
                    effort=np.array([force], dtype=np.float64)))
                held = bool(channels["held"][k, 0] > 0.5) if "held" in channels else False
                write("/gripper/held", ns, T["std_msgs/msg/Bool"](data=held))
    return out


def export_run(run_dir: str | Path, out: str | Path) -> Path:
    """Export a run directory's ``log.npz`` as a ROS 2 bag (the robot from the log's meta).

    Raises:
        InvalidInputError: No log in ``run_dir``, or see :func:`write_rosbag2`.
    """
    path = Path(run_dir) / "log.npz"
    if not path.is_file():
        raise InvalidInputError(f"{run_dir}: no log.npz (not a run directory?)")
    log = RunLog.load(path)
    robot_name = (log.meta or {}).get("robot")
    if not robot_name:
        raise InvalidInputError(f"{path}: the log does not name its robot (meta.robot)")
    return write_rosbag2(log, load_robot(robot_name), out)
