# A pick on the move: Fetch rolls along a row of shelves and takes a box off the middle one's
# middle board without stopping. Beside the shelf, before the box, the torso rises and the arm
# reaches out to the left; then the base sets off along the shelves' open face at 0.1 m/s while
# the gripper rides along to the pre-grasp, comes to rest there in the world and goes in, the
# fingers close, the gripper lifts the box and backs out of the shelf, and the arm stows, all
# while the base rolls past the shelf under it (one whole-body QP per tick: the gripper's pose
# task leads, the base follows its pass). report.json's base_speed_at_grasp_mps is the base's
# speed when the grasp closed.
#
# Frames and units: the world frame is REP-103 (x east, y north, z up), the floor is z = 0;
# lengths in metres, angles in radians, masses in kg, times in seconds. See warehouse_pick.yaml
# for every field's range; the fields used only here are commented.
version: 1
name: pick_on_the_move
description: Fetch takes a box off a shelf while its base keeps rolling past the shelf.

robot:
  name: fetch
  start: {x: 2.6, y: 3.53, yaw: 0.0}   # beside the shelves' open face, heading along it (+x)
  pose: ready                   # arm out in front, ready to reach to the side

world:
  map: {size: [8.0, 7.0], resolution: 0.05, origin: [0.0, 0.0]}
  shelves:                      # a row of shelves along the pass, open side facing -y
    - {name: shelf_a, center: [2.5, 4.4], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
    - {name: shelf_b, center: [3.7, 4.4], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
    - {name: shelf_c, center: [4.9, 4.4], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
  objects:
    - {name: box_1, shape: box, size: [0.06, 0.06, 0.16], mass: 0.5, friction: 0.6,
       pose: [3.7, 4.25, 0.83, 0.0]}   # on shelf_b's 0.75 m board, 1.1 m ahead of the base

task:
  - pick:
      object: box_1
      on_the_move:              # (control.arm: whole_body only) the base does not stop
        speed: 0.1              # [m/s] of the base along its heading, (0, 0.5]
        past: 0.8               # [m] beyond the object where the base stops, [0.2, 10] (0.8)

control:
  arm: whole_body
  whole_body:
    level: velocity
    ee_gain: 20.0               # [1/s] gripper pose task
    base_position_weight: 1.0   # the base follows its pass while the gripper leads (0: the
    base_heading_weight: 1.0    # base would go wherever the gripper needs it)
    posture_weight: 0.01
    collision_avoidance: true   # velocity dampers keep every link and the held object >= 0.01 m
                                # off the world in the QP (see warehouse_pick.yaml)
  rate_hz: 200

sim:
  dt: 0.001
  time_limit: 60.0
  seed: 0
  log_rate_hz: 100.0

output:
  plots: true
  playback: true
