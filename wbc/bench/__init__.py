"""Benchmarks behind ``wbc bench``: IK against TRAC-IK, A* against libtcod, simulation and
control against MuJoCo; each writes a table and a JSON file."""
