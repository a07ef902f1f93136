# A ROS map_server map (map.yaml + PGM) for examples/astar_on_ros_map.py: a 12 m x 8 m
# warehouse with walls, three racks and a pillar; the grey top-right corner is unmapped.
image: warehouse_map.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
