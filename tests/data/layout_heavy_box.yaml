# An ordinary layout nobody tuned (issue 13): the demo's warehouse with a 1.5 kg box on the middle
# board of the left shelf, 0.25 m left of its centre.
version: 1
name: layout_heavy_box
description: Pick a 1.5 kg box off a shelf, drop it in a bin.
robot: {name: fetch, start: {x: 1.5, y: 1.5, yaw: 0.0}, pose: tuck}
world:
  map: {size: [12.0, 9.0], resolution: 0.05, origin: [0.0, 0.0]}
  obstacles:
    - rectangle: {center: [6.0, 4.5], size: [6.0, 0.8], yaw: 0.0, height: 2.2}
    - rectangle: {center: [10.5, 2.0], size: [1.2, 1.2], height: 1.0}
  shelves:
    - {name: shelf_a, center: [9.0, 7.6], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
    - {name: shelf_b, center: [7.6, 7.6], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
  objects:
    - {name: box_1, shape: box, size: [0.07, 0.07, 0.14], mass: 1.5, friction: 0.6,
       pose: [7.35, 7.45, 0.82, 0.0]}
  zones:
    - {name: bin_1, center: [2.0, 7.0, 0.45], size: [0.4, 0.4], wall_height: 0.15}
task:
  - pick: {object: box_1}
  - place: {zone: bin_1}
control: {arm: computed_torque, base: kanayama, rate_hz: 200, grasp_effort: 60.0}
sim: {dt: 0.001, time_limit: 180.0, seed: 0, log_rate_hz: 100.0}
output: {plots: false, playback: false}
