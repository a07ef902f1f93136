# Whole-body control on a task-space path: Fetch's gripper follows a line 3 m along a shelf face
# at constant height and orientation at 0.2 m/s (far beyond the arm's reach: the base must drive
# while the arm holds the gripper on the line), then 1 m sideways to the base's heading (the base
# must turn toward it), then a quarter arc of radius 0.5 m. One QP per control tick in the
# reduced velocities nu = (v, omega, torso and arm rates) moves base and arm together; the base
# enters only through its admissible directions, so it never slides sideways.
#
# Frames and units: the world frame is REP-103 (x east, y north, z up), the floor is z = 0;
# lengths in metres, angles in radians, times in seconds. See warehouse_pick.yaml for every
# field's range; the fields used only here are commented.
version: 1
name: drive_and_reach
description: The gripper follows a line, a sideways line and an arc; the base drives and turns
  under it (whole-body control).

robot:
  name: fetch
  start: {x: 1.5, y: 3.0, yaw: 0.0}
  pose: ready                   # arm out in front: the path starts at the gripper's pose

world:
  map: {size: [8.0, 7.0], resolution: 0.05, origin: [0.0, 0.0]}
  shelves:                      # a row of shelves along the first line, open side facing -y
    - {name: shelf_a, center: [2.5, 4.4], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
    - {name: shelf_b, center: [3.7, 4.4], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
    - {name: shelf_c, center: [4.9, 4.4], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}

task:
  - gripper_path:               # segments in the base frame at the step's start [m], relative
      segments:                 # to the gripper (each from the end of the previous one)
        - line: [3.0, 0.0, 0.0]   # 3 m ahead, along the shelves
        - line: [0.0, -1.0, 0.0]  # 1 m to the right of the base's heading: the base turns
        - arc: {center: [-0.5, 0.0], angle: -1.5707963267948966}  # quarter arc, r = 0.5 m
      speed: 0.2                # [m/s] cruise speed of every segment
      ramp: 1.0                 # [s] smooth start and stop of each segment (continuous accel.)

control:
  arm: whole_body               # one QP moves base and arm (a gripper_path needs it)
  whole_body:
    level: velocity             # velocity | torque (inverse dynamics on the reduced model)
    ee_gain: 20.0               # [1/s] gripper pose task
    posture_weight: 0.01        # the arm's start pose as a regulariser: the base carries the rest
    # collision_avoidance: true  # velocity dampers keep every link (and a held object) >=
    #                           # collision_safety (0.01 m) off the world; see warehouse_pick.yaml
  rate_hz: 200                  # one QP per 5 ms tick; the joint and wheel loops run at 1 kHz

sim:
  dt: 0.001
  time_limit: 60.0
  seed: 0
  log_rate_hz: 100.0

output:
  plots: true
  playback: true
