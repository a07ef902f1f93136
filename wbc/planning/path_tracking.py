"""A task-space gripper path turned into a smooth joint trajectory by differential IK.

For a controller that tracks joint references (the composite controller), a
:class:`~wbc.planning.cartesian.GripperPath` is followed by the joints of a chain with everything
else (the base, the torso) held. At sample times ``t_k`` (every ``dt``, and the path's end):

* positions: ``q_k`` solves ``T_world_frame(q_k) = T_ref(t_k)`` by Gauss-Newton from
  ``q_{k-1}`` (``dq = J^+ log6(T(q)^-1 T_ref)``, J in the frame's LOCAL axes, a few steps);
* the redundancy: the next sample's Gauss-Newton starts from ``q_k + v_k dt`` with
  ``v_k = J^+ twist_ref(t_k) + sigma (I - J^+ J) c(q_k)``, the reference twist (world axes at
  the frame, J = J_lwa in LOCAL_WORLD_ALIGNED) plus, in the chain's null space, a joint-range
  centring ``c_j = -K r_j^3 h_j`` (r_j = (q_j - mid_j) / h_j, h_j the half range,
  K = ``CENTRING_GAIN``) that keeps a redundant arm off its limits, scaled by
  sigma = |v_ref| / max |v_ref|;
* velocities and accelerations: those of the quintic spline through the q_k with v = a = 0 at
  both ends (so they agree with the positions: no wiggle between samples);

then the piecewise quintic Hermite through the spline's (q, v, a) at the samples
(:meth:`~wbc.planning.quintic.JointTrajectory.from_samples`): continuous positions, velocities and
accelerations, so a straight motion's joint accelerations follow the path's quintic time scaling
instead of stopping at via points.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.interpolate import make_interp_spline

from wbc.angles import wrap_angle
from wbc.configuration import Configuration
from wbc.planning.cartesian import GripperPath
from wbc.planning.quintic import JointTrajectory
from wbc.robot import Robot

__all__ = ["PathTrackingError", "joint_trajectory_along"]

NEWTON_STEPS = 10  # per sample, at most
POSE_TOLERANCE = 1e-7  # [m | rad] of the log6 error at which a sample is solved
DAMPING = 1e-6  # of the damped least-squares steps (dimensionless, J J^T + DAMPING I)
CENTRING_GAIN = 2.0  # [1/s] of the joint-range centring in the chain's null space


class PathTrackingError(ValueError):
    """The chain cannot follow the path: it leaves the joint limits or no step converges.

    Attributes:
        s: Fraction of the path's duration where it failed, in [0, 1].
    """

    def __init__(self, message: str, s: float):
        super().__init__(message)
        self.s = s


def _dls(J: np.ndarray, e: np.ndarray) -> np.ndarray:
    return J.T @ np.linalg.solve(J @ J.T + DAMPING * np.eye(J.shape[0]), e)


def joint_trajectory_along(robot: Robot, q: np.ndarray, tracked: tuple[str, ...],
                           chain: tuple[str, ...], frame: str, path: GripperPath,
                           dt: float = 0.02, q_tracked: np.ndarray | None = None
                           ) -> JointTrajectory:
    """The joint trajectory of ``tracked`` that moves ``frame`` along ``path`` (module
    docstring), moving only the ``chain`` joints (a subset of ``tracked``; the others keep
    their value in q).

    Args:
        robot: The robot.
        q: Full configuration at the path's start (the frame at ``path``'s start pose).
        tracked: The joints of the returned trajectory, in its column order.
        chain: The joints that move (revolute or prismatic, one q entry each).
        frame: The frame that follows the path (e.g. the gripper).
        path: The task-space path, from ``path.t0`` to ``path.t_end``.
        dt: Sample spacing [s].
        q_tracked: The tracked joints' start values (continuous joints unwrapped, e.g. a joint
            reference's end); default: read from q. The trajectory starts exactly there and
            continuous joints stay unwrapped along it.

    Raises:
        PathTrackingError: A sample leaves the joint limits or does not converge.
    """
    conf = Configuration(robot, q)
    iq = np.array([robot.joint_q(j).start for j in chain])
    iv = np.array([robot.joint_v(j).start for j in chain])
    lo, hi = robot.position_limits
    n = max(1, int(np.ceil(path.duration / dt - 1e-9)))
    times = np.minimum(path.t0 + dt * np.arange(n + 1), path.t_end)
    q_full = np.array(q, dtype=float)
    continuous = np.array([robot.is_continuous(j) for j in tracked])
    q_prev = (np.array([robot.get_joint(q_full, j) for j in tracked]) if q_tracked is None
              else np.array(q_tracked, dtype=float))
    finite = np.isfinite(lo[iq]) & np.isfinite(hi[iq])
    lo_c, hi_c = np.where(finite, lo[iq], -1.0), np.where(finite, hi[iq], 1.0)
    mid, half = 0.5 * (lo_c + hi_c), 0.5 * (hi_c - lo_c)
    v_peak = max(float(np.max(np.linalg.norm(path.velocity(times), axis=1))), 1e-12)
    Q = []
    v_chain = np.zeros(len(chain))
    for k, t in enumerate(times):
        T_ref, twist = path.sample(t)
        if k > 0:  # predict with the last velocity, then correct
            dv = np.zeros(robot.nv)
            dv[iv] = v_chain * (t - times[k - 1])
            q_full = pin.integrate(robot.model, q_full, dv)
        for _ in range(NEWTON_STEPS):
            conf.update(q_full)
            e = pin.log6(conf.frame_placement(frame).actInv(T_ref)).vector
            if np.linalg.norm(e) < POSE_TOLERANCE:
                break
            J = conf.frame_jacobian(frame, pin.LOCAL)[:, iv]
            dv = np.zeros(robot.nv)
            dv[iv] = _dls(J, e)
            q_full = pin.integrate(robot.model, q_full, dv)  # continuous joints: (cos, sin)
        else:
            conf.update(q_full)
            e = pin.log6(conf.frame_placement(frame).actInv(T_ref)).vector
            if np.linalg.norm(e) > 1e3 * POSE_TOLERANCE:
                raise PathTrackingError(
                    f"no IK solution along the path at s = {k / n:.2f} (pose error "
                    f"{np.linalg.norm(e):.2e})", k / n)
        outside = (q_full[iq] < lo[iq]) | (q_full[iq] > hi[iq])
        if np.any(outside):
            j = chain[int(np.flatnonzero(outside)[0])]
            i = iq[int(np.flatnonzero(outside)[0])]
            raise PathTrackingError(f"the path leaves {j}'s limits at s = {k / n:.2f} "
                                    f"({q_full[i]:.4f} not in [{lo[i]:.4f}, {hi[i]:.4f}])",
                                    k / n)
        J_lwa = conf.frame_jacobian(frame)[:, iv]
        J_pinv = J_lwa.T @ np.linalg.inv(J_lwa @ J_lwa.T + DAMPING * np.eye(6))
        r = np.where(finite, (q_full[iq] - mid) / half, 0.0)
        centring = -CENTRING_GAIN * r ** 3 * half  # [rad/s], grows steeply near a limit
        speed = float(np.linalg.norm(twist[:3])) / v_peak  # 0 at rest: the ends stay at rest
        v_chain = J_pinv @ twist + speed * (centring - J_pinv @ (J_lwa @ centring))
        d = np.array([robot.get_joint(q_full, j) for j in tracked]) - q_prev
        q_prev = q_prev + np.where(continuous, wrap_angle(d), d)
        Q.append(q_prev)
    # The quintic spline through the q_k, at rest (v = a = 0) at both ends: its velocities
    # and accelerations agree with the positions (its quintic Hermite is the spline itself).
    Qa = np.array(Q)
    if len(times) < 4:  # too few samples for the spline's end conditions: one rest-to-rest
        times, Qa = times[[0, -1]], Qa[[0, -1]]  # quintic between the ends
        return JointTrajectory.from_samples(tracked, times, Qa, np.zeros_like(Qa),
                                            np.zeros_like(Qa))
    rest = [(1, np.zeros(len(tracked))), (2, np.zeros(len(tracked)))]
    spline = make_interp_spline(times, Qa, k=5, bc_type=(rest, rest), axis=0)
    return JointTrajectory.from_samples(tracked, times, spline(times), spline(times, 1),
                                        spline(times, 2))
