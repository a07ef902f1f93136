"""Independent-joint PID control with gravity feed-forward.

For each controlled joint i, with ``e = q_ref - q`` (wrapped for continuous joints)::

    tau_i = Kp e + Ki I - Kd (v_f - v_ref) [+ g_i(q)]                     [N m | N]
    I     = integral of e dt  (anti-windup: conditional integration and |Ki I| <= I_max)
    v_f   = first-order low-pass of the measured joint rate, time constant T_f:
            v_f <- v_f + dt / (T_f + dt) (v - v_f)

The derivative acts on the MEASUREMENT (the filtered joint rate), never on a differentiated
reference, so a step or a held (200 Hz) reference causes no derivative kick; ``v_ref`` is the
reference's own rate (a feed-forward), 0 for a held position. ``g(q)`` is the gravity torque of
the controller's model (``pin.computeGeneralizedGravity``; the seed's eq. 12 PD plus gravity
compensation), optional. The output saturates at the URDF effort limits.

Anti-windup (clamping): the integral is frozen while the output is saturated and the error would
push it further into saturation, and ``|Ki I|`` never exceeds ``I_max`` (default: the joint's
effort limit).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numba
import numpy as np
import pinocchio as pin

from wbc.control._joints import JointController, joint_error
from wbc.control.rate_limited import RateLimited
from wbc.errors import InvalidInputError
from wbc.references import Hold
from wbc.robot import Robot
from wbc.state import State

__all__ = ["JointPID"]


def _pid_gains(gains: Mapping, joints: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    missing = [j for j in joints if j not in gains]
    if missing:
        raise InvalidInputError(f"JointPID: no gains for joints {missing}; gains are given for "
                                f"{sorted(gains)}")
    out = []
    for key in ("kp", "ki", "kd"):
        vals = []
        for j in joints:
            g = gains[j]
            if not isinstance(g, Mapping) or key not in g:
                raise InvalidInputError(f"JointPID: gains[{j!r}] must be a mapping with kp, ki, "
                                        f"kd; got {g!r}")
            x = float(g[key])
            if not (np.isfinite(x) and x >= 0):
                raise InvalidInputError(f"JointPID: gains[{j!r}].{key} must be finite and >= 0, "
                                        f"got {x}")
            vals.append(x)
        out.append(np.array(vals))
    return tuple(out)


class JointPID(JointController):
    """PID tracking of a joint reference (see the module docstring).

    Args:
        robot: The robot (its model is copied for the gravity feed-forward).
        joints: Controlled joints: names, a group or ``"g1+g2"``.
        reference: ``sample(t) -> (q, v, a)`` in the order of ``joints``; None holds the
            positions of the first state seen.
        gains: {joint: {kp, ki, kd}}; default ``robot.gains["pid"]``. Units: kp [N m/rad],
            ki [N m/(rad s)], kd [N m s/rad] (N/m... for prismatic joints).
        gravity_feedforward: Add ``g(q)`` for the controlled joints.
        velocity_feedforward: Use the reference rate in the D term (else ``-Kd v_f``).
        derivative_filter: Time constant T_f [s] of the rate filter (0: none).
        integral_limit: Bound on ``|Ki I|`` per joint [N m | N]; default the effort limits.
        rate_hz: Rate at which the reference is sampled (held in between).
        reference_mode: ``"hold"`` or ``"extrapolate"``.
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | str, reference=None,
                 gains: Mapping | None = None, gravity_feedforward: bool = True,
                 velocity_feedforward: bool = True, derivative_filter: float = 0.002,
                 integral_limit=None, rate_hz: float = 200.0, reference_mode: str = "hold"):
        super().__init__(robot, joints)
        names = self.joints.names
        if gains is None:
            gains = robot.gains.get("pid")
            if not gains:
                raise InvalidInputError(f"robot {robot.name!r} has no gains.pid; pass gains")
        self.kp, self.ki, self.kd = _pid_gains(gains, names)
        if not (np.isfinite(derivative_filter) and derivative_filter >= 0):
            raise InvalidInputError(f"JointPID.derivative_filter must be >= 0 [s], got "
                                    f"{derivative_filter!r}")
        self.derivative_filter = float(derivative_filter)
        self._limit = np.array(robot.effort_limit, dtype=float)[self.idx_v]
        if integral_limit is None:
            self._i_max = self._limit.copy()
        else:
            self._i_max = np.broadcast_to(np.asarray(integral_limit, dtype=float),
                                          (self.joints.n,)).copy()
            if np.any(~(self._i_max >= 0)):
                raise InvalidInputError(f"JointPID.integral_limit must be >= 0, got "
                                        f"{self._i_max.tolist()}")
        if reference is not None:
            self.check_reference(reference)
        self._base_reference = reference
        self._rate = rate_hz
        self._mode = reference_mode
        self.reference = None if reference is None else RateLimited(reference, rate_hz,
                                                                    reference_mode)
        self.gravity_feedforward = bool(gravity_feedforward)
        self.velocity_feedforward = bool(velocity_feedforward)
        self._no_gravity = np.zeros(self.model.nv)
        # Packed kernel arguments (numba's dispatch costs per array argument): per-joint
        # floats (_jf rows) and indices (_ji rows); the attributes below are views into them.
        jf = self._jf = np.zeros((_JF_ROWS, self.joints.n))
        jf[_JF_KP], jf[_JF_KI], jf[_JF_KD], jf[_JF_LIMIT] = (self.kp, self.ki, self.kd,
                                                             self._limit)
        jf[_JF_I_BOUND] = np.divide(self._i_max, self.ki, out=np.full_like(self.ki, np.inf),
                                    where=self.ki > 0)
        self.kp, self.ki, self.kd = jf[_JF_KP], jf[_JF_KI], jf[_JF_KD]
        self._limit, self._i_bound = jf[_JF_LIMIT], jf[_JF_I_BOUND]
        self._ji = np.array([self.joints.idx_q, self.idx_v, self.joints.continuous],
                            dtype=np.int64)
        self.reset()

    def set_reference(self, reference) -> None:
        """Track a new reference (``sample(t) -> (q, v, a)``, None: hold the next state seen)
        from now on; the integral and the rate filter carry over (bumpless switch)."""
        if reference is not None and not hasattr(reference, "sample"):
            raise InvalidInputError(f"JointPID: reference {reference!r} has no sample(t)")
        if reference is not None:
            self.check_reference(reference)
        self._base_reference = reference
        self.reference = (None if reference is None
                          else RateLimited(reference, self._rate, self._mode))

    def reset(self) -> None:
        """Zero the integral and the filter; forget the held reference."""
        jf = self._jf
        jf[_JF_INTEGRAL] = jf[_JF_V_F] = jf[_JF_ERR] = 0.0
        self._integral = jf[_JF_INTEGRAL]
        self._v_f: np.ndarray | None = None  # filtered joint rates (a view of _jf once set)
        self._t_prev: float | None = None  # time of the previous command [s]
        self.last_error = jf[_JF_ERR]
        if self._base_reference is None:
            self.reference = None
        elif self.reference is not None:
            self.reference.reset()

    def command(self, t: float, state: State) -> np.ndarray:
        """Effort (nv,) with the controlled joints' entries set, zeros elsewhere."""
        tau = np.zeros(state.v.shape[0])
        self.add_command(t, state, tau)
        return tau

    def add_command(self, t: float, state: State, tau: np.ndarray) -> None:
        """Add the effort of :meth:`command` to ``tau`` (nv,) in place."""
        q, v = state.q, state.v
        if self.reference is None:  # hold where we are
            self.reference = RateLimited(Hold(self.joints.positions(q)), self._rate, self._mode)
        q_ref, v_ref, _ = self.reference.sample(t)
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        if self._v_f is None:
            self._v_f = self._jf[_JF_V_F]
            self._v_f[:] = v[self.idx_v]
        alpha = 1.0 if self.derivative_filter == 0.0 else dt / (self.derivative_filter + dt)
        if self.gravity_feedforward:
            g = pin.computeGeneralizedGravity(self.model, self.data, q)
        else:
            g = self._no_gravity
        _pid_kernel(q, v, np.asarray(q_ref, dtype=float), np.asarray(v_ref, dtype=float), g,
                    self._jf, self._ji, dt, alpha, self.velocity_feedforward, tau)


# Rows of the packed kernel arguments.
_JF_KP, _JF_KI, _JF_KD, _JF_LIMIT, _JF_I_BOUND, _JF_INTEGRAL, _JF_V_F, _JF_ERR = range(8)
_JF_ROWS = 8  # of _jf (n,) floats; _ji rows: q index, v index, continuous (0/1)


@numba.njit(cache=True)
def _pid_kernel(q, v, q_ref, v_ref, g, jf, ji, dt, alpha, velocity_ff, tau):
    """The PID law of the module docstring for every joint, added to ``tau``; updates the
    integral, the filtered rates and the errors (rows of ``jf``, named ``_JF_*``)."""
    kp = jf[_JF_KP]
    ki = jf[_JF_KI]
    kd = jf[_JF_KD]
    lim = jf[_JF_LIMIT]
    i_bound = jf[_JF_I_BOUND]
    integral = jf[_JF_INTEGRAL]
    v_f = jf[_JF_V_F]
    err = jf[_JF_ERR]
    for i in range(ji.shape[1]):
        e = joint_error(q_ref[i], q, ji[0, i], ji[2, i] != 0)
        err[i] = e
        iv = ji[1, i]
        v_f[i] += alpha * (v[iv] - v_f[i])
        rate = (v_ref[i] - v_f[i]) if velocity_ff else -v_f[i]
        u = kp[i] * e + kd[i] * rate + g[iv]
        if dt > 0.0:
            trial = u + ki[i] * (integral[i] + dt * e)
            frozen = (trial > lim[i] and e > 0.0) or (trial < -lim[i] and e < 0.0)
            if not frozen:
                integral[i] = min(max(integral[i] + dt * e, -i_bound[i]), i_bound[i])
        u += ki[i] * integral[i]
        tau[iv] += min(max(u, -lim[i]), lim[i])
