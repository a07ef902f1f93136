# The standard arm reach: Fetch stands still in front of a shelf, raises its torso and moves the
# arm from tuck to a pre-grasp pose in front of the middle board (IK, then a time-optimal
# quintic), holds it, and tucks again. Reports the joints' tracking errors.
version: 1
name: arm_reach
description: Tuck -> shelf pre-grasp pose -> hold -> tuck, base parked.

robot:
  name: fetch
  start: {x: 2.0, y: 2.0, yaw: 0.0}
  pose: tuck

world:
  map: {size: [5.0, 4.0], resolution: 0.05}
  shelves:
    - {name: shelf, center: [3.05, 2.0], yaw: 3.141592653589793, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}

task:
  # A world pose for the gripper: x, y, z [m], roll, pitch, yaw [rad] (gripper x forward).
  - reach: {pose: [2.65, 2.0, 0.95, 0.0, 0.0, 0.0], torso: 0.3}   # torso: lift height [m]
  - reach: {named: tuck}

control: {arm: computed_torque, base: kanayama}
sim: {dt: 0.001, time_limit: 60.0, seed: 0}
output: {plots: true, playback: true}
