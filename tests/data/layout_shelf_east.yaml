# An ordinary layout nobody tuned (issue 13): one shelf whose open side faces east (+x), the box
# on its middle board 0.1 m behind the front, turned by 0.1 rad, the bin north-west of it.
version: 1
name: layout_shelf_east
description: Pick a box off an east-facing shelf, drop it in a bin.
robot: {name: fetch, start: {x: 1.5, y: 1.5, yaw: 0.0}, pose: tuck}
world:
  map: {size: [12.0, 9.0], resolution: 0.05, origin: [0.0, 0.0]}
  obstacles:
    - rectangle: {center: [6.0, 4.5], size: [6.0, 0.8], yaw: 0.0, height: 2.2}
  shelves:
    - {name: shelf_e, center: [9.0, 2.0], yaw: 0.0, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
  objects:
    - {name: box_1, shape: box, size: [0.06, 0.06, 0.16], mass: 0.5, friction: 0.6,
       pose: [9.1, 2.1, 0.83, 0.1]}
  zones:
    - {name: bin_1, center: [2.0, 7.0, 0.45], size: [0.4, 0.4], wall_height: 0.15}
task:
  - pick: {object: box_1}
  - place: {zone: bin_1}
control: {arm: computed_torque, base: kanayama, rate_hz: 200, grasp_effort: 60.0}
sim: {dt: 0.001, time_limit: 180.0, seed: 0, log_rate_hz: 100.0}
output: {plots: false, playback: false}
