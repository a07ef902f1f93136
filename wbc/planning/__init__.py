"""Motion planning: occupancy grids, A* on them, drivable base paths with time-optimal profiles,
and quintic joint trajectories."""
