"""The answer of an IK solve."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class IKResult:
    """Outcome of one inverse-kinematics solve.

    A solve that does not reach the target (unreachable pose, time budget spent) is not an
    error: it returns ``success=False`` with the best iterate found (lowest error), which lies
    within the joint limits.

    Attributes:
        success: True if ``q`` passed the final check: forward kinematics on the full model puts
            the tip within ``eps`` of the target on every axis of the error twist (after the
            per-axis tolerances), and q is within the joint limits.
        q: Chain joint vector, base to tip (read-only array); continuous joints in [-pi, pi).
        error_pos_m: |translational part| of the error twist after tolerances [m] (with no
            tolerances: |p_tip - p_target|), by full-model forward kinematics.
        error_rot_rad: |rotational part| of the error twist after tolerances [rad] (with no
            tolerances: the angle of R_target^T R_tip).
        iterations: Iterations of all solvers taken together.
        restarts: Random restarts of all solvers taken together.
        solve_time_s: Wall-clock time of the whole call [s].
        solver: Name of the solver that produced ``q`` ("pseudoinverse" or "sqp").
    """

    success: bool
    q: np.ndarray
    error_pos_m: float
    error_rot_rad: float
    iterations: int
    restarts: int
    solve_time_s: float
    solver: str
