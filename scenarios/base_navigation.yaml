# The standard base route: Fetch drives an A*-planned, time-parameterised route with two turns
# around a wall, arm tucked. Reports cross-track, along-track and final pose errors.
version: 1
name: base_navigation
description: An 8 m route with two turns, planned by A* and tracked by the Kanayama law.

robot:
  name: fetch
  start: {x: 1.0, y: 1.0, yaw: 0.0}
  pose: tuck

world:
  map: {size: [8.0, 6.0], resolution: 0.05}
  obstacles:
    - rectangle: {center: [3.5, 2.6], size: [0.4, 3.8]}   # a wall the route must go around
    - rectangle: {center: [6.2, 3.4], size: [3.6, 0.4]}

task:
  - go_to: {pose: {x: 6.5, y: 4.8, yaw: 1.5707963267948966}}

planner: {connectivity: 8, heuristic: octile, inflation: 0.1}
control: {base: kanayama}
sim: {dt: 0.001, time_limit: 60.0, seed: 0}
output: {plots: true, playback: true}
