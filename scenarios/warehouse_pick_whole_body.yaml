# The demo's job (warehouse_pick.yaml: drive around a rack to a row of shelves, pick a box off the
# middle one's middle board, drive to a bin on the far side and drop it in) with the whole-body
# controller: one QP per control tick moves the base and the arm together, so the arm moves
# while the base still drives. On the way to the shelf the torso rises and the arm unfolds to
# the pre-grasp, timed to arrive with the base; the straight gripper motions (approach, lift,
# retreat, place, retreat after the release) are task-space lines with a quintic time scaling
# the QP tracks; on the way to the bin the arm stows as the base sets off and reaches the
# pre-place as it arrives. Every arm motion while the base drives is checked for collisions with
# the base where its trajectory has it at each instant. The time saved over the demo (about
# 57 s of simulated time there) is the point of whole-body control.
#
# Frames and units: the world frame is REP-103 (x east, y north, z up), the floor is z = 0;
# lengths in metres, angles in radians, masses in kg, times in seconds. See warehouse_pick.yaml
# for every field's range; the fields that differ from it are commented here.
version: 1                      # the schema version: the integer 1
name: warehouse_pick_whole_body
description: The demo with whole-body control, the arm moving while the base drives.

robot:
  name: fetch                   # a robot under robots/ (fetch, tiago) or a robot.yaml path
  start: {x: 1.5, y: 1.5, yaw: 0.0}   # base_link in the world; must be free of obstacles
  pose: tuck                    # initial named pose from robots/fetch/robot.yaml

world:
  map: {size: [12.0, 9.0], resolution: 0.05, origin: [0.0, 0.0]}   # floor extent [m], [m/cell]
  # resolution in [0.005, 1] m; at most 4,000,000 cells (e.g. 100 m x 100 m at 0.05 m).
  # Or `map: {file: map.yaml}`: a ROS map_server map (extent, resolution, origin from it).
  obstacles:                    # <= 1,000; static footprints that go into the occupancy grid
    - rectangle: {center: [6.0, 4.5], size: [6.0, 0.8], yaw: 0.0, height: 2.2}  # pallet rack
    - rectangle: {center: [10.5, 2.0], size: [1.2, 1.2], height: 1.0}  # stacked pallets
    - circle: {center: [4.0, 7.8], radius: 0.25, height: 4.0}          # a column
    # (height [m] is drawn only; planning uses the footprints)
  shelves:                      # <= 200, <= 20 boards each; open on their local +x side
                                # (yaw = that side's heading); names unique, <= 64 characters
    - name: shelf_a
      center: [9.0, 7.6]
      yaw: -1.5707963267948966  # open side faces -y, the aisle
      size: [0.5, 1.2, 1.6]     # depth, width, height
      boards: [0.35, 0.75, 1.15]  # heights of the boards' top surfaces
    - {name: shelf_b, center: [7.6, 7.6], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
    - {name: shelf_c, center: [10.4, 7.6], yaw: -1.5707963267948966, size: [0.5, 1.2, 1.6],
       boards: [0.35, 0.75, 1.15]}
  objects:                      # <= 10,000; each rests on a board, a zone or the floor and lies
                                # inside no solid (obstacle, shelf board or panel, other object)
    - name: box_1
      shape: box                # box: size [x, y, z]; cylinder: size [radius, length]
      size: [0.06, 0.06, 0.16]  # each <= 5 m
      mass: 0.5                 # (0, 1000] kg
      friction: 0.6             # finger-object Coulomb coefficient, (0, 2]
      pose: [9.0, 7.45, 0.83, 0.0]   # x, y, z of its centre, yaw; rests on the 0.75 m board
  zones:                        # <= 1,000 drop zones: a bin's inside, centre at its floor (z >= 0);
                                # inside the map and clear of obstacles and shelves
    - name: bin_1
      center: [2.0, 7.0, 0.45]
      size: [0.4, 0.4]
      wall_height: 0.15

task:                           # <= 100 steps, executed in order by the pick-and-place machine
  - pick: {object: box_1, base_placement: standoff}   # optional: effort (0, gripper max_effort] N per finger; and
  # (control.arm: whole_body only) on_the_move: {speed: (0, 0.5] m/s, past: [0.2, 10] m (0.8)}:
  # the base rolls past the shelf while the gripper grasps (see pick_on_the_move.yaml)
  # also: go_to: {pose: {x, y, yaw}} (inside the map, the robot's footprint clear of obstacles,
  # shelves and zones) and reach: {pose: [x, y, z, roll, pitch, yaw]} (not inside a solid) or
  # reach: {named: tuck}, with an optional torso: [0, 1] m, and (control.arm: whole_body only)
  # gripper_path: {segments: [{line: [dx, dy, dz]} | {arc: {center: [dx, dy], angle: a}}],
  # speed: (0, 1] m/s (0.2), ramp: [0.05, 10] s (1.0)}: the gripper along lines and arcs at
  # constant orientation, in the base frame at the step's start, relative to the gripper
  - place: {zone: bin_1, base_placement: standoff}   # base_placement: auto (the default, see
  # warehouse_pick.yaml) | standoff; here the fixed standoffs: from the automatic placements
  # the tuck after the release needs a planned detour (54.6 s instead of <= 43 s) and the torso
  # overshoots its speed limit by 11 % under the whole-body QP

planner:
  connectivity: 8               # 4 or 8
  heuristic: octile             # octile | euclidean | manhattan | chebyshev | zero (Dijkstra)
  inflation: 0.05               # [m] margin on top of the base's footprint radius, [0, 2]
  corner_cutting: false

control:
  arm: whole_body               # one QP moves base and arm (see wbc/wholebody/controller.py)
  whole_body:
    level: velocity             # QP in nu -> wheel velocity PI + computed torque on the joints
    ee_gain: 20.0               # [1/s] gripper pose task during the straight motions
    posture_weight: 0.01        # the joint reference as a regulariser while the gripper leads
    tracking_weight: 1.0        # joint and base plans followed when the gripper has no path
    collision_avoidance: true   # velocity dampers keep every link and the held object >= 0.01 m
                                # off the world in the QP (see warehouse_pick.yaml)
  base: kanayama
  rate_hz: 200                  # one QP per 5 ms tick; joint and wheel loops at 1 kHz
  grasp_effort: 60.0

sim:
  dt: 0.001                     # [s] 1 kHz; [1e-5, 0.01] (1e-3 is accepted too)
  time_limit: 180.0             # [s] of simulated time before the run is called failed,
                                # (0, 3600], and time_limit / dt <= 20,000,000 steps
  seed: 0                       # every random draw (IK restarts) derives from it; [0, 2**32 - 1]
  log_rate_hz: 100.0            # [1, 1000] Hz; the log (time_limit x log_rate_hz x (100 + 7 per
                                # object) numbers) must stay <= 64,000,000 numbers

output:
  plots: true
  playback: true                # playback.html, a self-contained Meshcat animation
  camera: chase                 # the playback's first camera (its buttons switch it): chase
  #                               (follows and orbits to the side nothing blocks), follow
  #                               (slides with the base, fixed direction), fixed, top (from above)

# faults:                       # optional, all off by default; every draw is seeded from the
#                               # run's seed (a sweep's run i: from (sim.seed, i)), see wbc.sim.faults
#   object_pose_sigma: [0.01, 0.02]  # perception error: std of each seen object position [m]
#                               # (x, y, z) and yaw [rad], a fresh draw at every look; <= [0.1, 0.5].
#                               # The task plans from what it sees, the world keeps the truth.
#   mass_error: 0.10            # true mass = declared * (1 + U(-e, e)) per object, e in [0, 0.9];
#                               # the simulator carries the true mass, the controllers the declared
#   wheel_slip: 0.05            # each wheel loses a fraction U(0, s) of its commanded speed at
#                               # every control tick, s in [0, 0.9]
#   joint_noise: 0.001          # encoder noise: std [rad | m] of every measured joint position,
#                               # <= 0.05, at every simulation step
#   odometry_noise: 0.002       # std [m] of the measured base x and y (yaw: std / half the wheel
#                               # separation), <= 0.1
#   weak_motor: {joint: shoulder_lift_joint, effort_scale: 0.5}   # an actuated joint's effort
#                               # limit times effort_scale in [0, 1]
