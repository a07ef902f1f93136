# The planner experiment: a cluttered warehouse floor, one long query. `wbc plan
# scenarios/astar_heuristics.yaml --compare` prints nodes expanded and path cost for 4- vs
# 8-connected moves with Manhattan, Euclidean, octile and zero (Dijkstra) heuristics, and saves a
# figure of each path over the explored cells. `wbc run` drives the route.
version: 1
name: astar_heuristics
description: 4- vs 8-connected A* with several heuristics on a cluttered floor.

robot:
  name: fetch
  start: {x: 1.0, y: 1.0, yaw: 0.0}
  pose: tuck

world:
  map: {size: [20.0, 14.0], resolution: 0.1}
  obstacles:
    - rectangle: {center: [5.0, 5.0], size: [0.6, 8.0]}
    - rectangle: {center: [10.0, 9.0], size: [0.6, 8.0]}
    - rectangle: {center: [15.0, 5.0], size: [0.6, 8.0]}
    - rectangle: {center: [7.5, 11.5], size: [3.0, 0.6]}
    - circle: {center: [12.5, 3.0], radius: 1.0}
    - circle: {center: [2.5, 9.0], radius: 0.8}
    - rectangle: {center: [17.5, 10.0], size: [2.0, 2.0], yaw: 0.5}

task:
  - go_to: {pose: {x: 18.5, y: 12.5, yaw: 0.0}}

planner: {connectivity: 8, heuristic: octile, inflation: 0.05}
control: {base: kanayama}
sim: {dt: 0.001, time_limit: 120.0, seed: 0}
output: {plots: true, playback: false}
