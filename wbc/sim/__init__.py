"""The simulator: the whole robot's forward dynamics with rolling wheels, and the world's objects
that the gripper carries and releases."""
