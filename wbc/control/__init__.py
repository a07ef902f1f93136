"""Joint-space controllers (PID, computed torque, base trajectory tracking, gripper) and the
whole robot's controller built from them."""
