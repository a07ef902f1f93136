"""Robot descriptions shipped with wbc (installed as the package ``wbc.robots``).

Each folder holds a ``robot.yaml`` (and, for Fetch, the project's own URDF).
"""
