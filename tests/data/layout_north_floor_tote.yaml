# An ordinary layout nobody tuned (issue 13): a shelf whose open side faces north (+y), a can on
# its middle board, dropped into a tote standing on the floor (0.3 m walls).
version: 1
name: layout_north_floor_tote
description: Pick a can off a north-facing shelf, drop it in a floor tote.
robot: {name: fetch, start: {x: 1.5, y: 6.5, yaw: 0.0}, pose: tuck}
world:
  map: {size: [12.0, 9.0], resolution: 0.05, origin: [0.0, 0.0]}
  obstacles:
    - rectangle: {center: [6.0, 4.5], size: [6.0, 0.8], yaw: 0.0, height: 2.2}
  shelves:
    - {name: shelf_n, center: [8.0, 1.0], yaw: 1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
  objects:
    - {name: can_1, shape: cylinder, size: [0.03, 0.12], mass: 0.4, friction: 0.6,
       pose: [7.9, 1.12, 0.81, 0.0]}
  zones:
    - {name: tote_1, center: [3.0, 2.5, 0.0], size: [0.4, 0.5], wall_height: 0.3}
task:
  - pick: {object: can_1}
  - place: {zone: tote_1}
control: {arm: computed_torque, base: kanayama, rate_hz: 200, grasp_effort: 60.0}
sim: {dt: 0.001, time_limit: 180.0, seed: 0, log_rate_hz: 100.0}
output: {plots: false, playback: false}
