"""Computed-torque (inverse dynamics) control of a set of joints.

For the controlled joints c, with the tracking errors ``e = q_ref - q`` (wrapped for continuous
joints) and ``e_dot = v_ref - v``::

    a_c   = a_ref + Kd e_dot + Kp e (+ Ki int(e) dt)                [rad/s^2 | m/s^2]
    tau_c = [M(q) a + C(q, v) v + g(q)]_c + D_c v_c                 [N m | N]

The bracket comes from two passes over the controller's own full model: ``M(q)`` from one CRBA
(which the estimate of the uncontrolled accelerations below needs anyway) and
``h = C(q, v) v + g(q)`` from one ``pin.nonLinearEffects``; its rows c, ``M_c a + h_c``, are what
``pin.rnea(q, v, a)`` returns, to round-off. ``D_c v_c`` cancels the joints' own viscous damping
(from the URDF). With an exact model this makes each joint's error obey
``e_ddot + Kd e_dot + Kp e = 0`` (critically damped for ``Kd = 2 sqrt(Kp)``; the defaults 400 / 40
give omega_n = 20 rad/s).

Optional integral action (``Ki``, default ``robot.gains["computed_torque"].get("ki", 0)``):
with a wrong model (an unknown or mis-estimated payload) the error settles where ``M Kp e``
balances the unmodelled torque, and ``M`` is tiny for the wrist and forearm rolls (a 0.5 kg
object 5 cm off their axes costs several centiradians). The integral removes that offset; the
error dynamics ``e^(3) + Kd e'' + Kp e' + Ki e = 0`` are stable for ``Ki < Kd Kp`` (Routh), and
with an exact model the integral stays at 0 and changes nothing. Anti-windup: frozen while the
output saturates, and ``|Ki int(e)| <= integral_limit`` [rad/s^2].

Acceleration of the uncontrolled DOFs
-------------------------------------
Rows c of ``M a`` include the coupling ``M_cu a_u`` with the UNCONTROLLED DOFs u (the base, its
wheels, joints other controllers drive): an arm on an accelerating base needs torque to ride
along. The controlled joints' rows of the model's dynamics hold exactly (the floor's constraint
forces act on the base and wheel rows only), so the TRUE ``a_u`` linearises them exactly. But
``a_u`` depends on the torques being computed (the arm pushes the base back), so it cannot just
be measured one step late: feeding ``a_u(k-1)`` closes a loop whose gain is the share of the
base's inertia the arm carries, which for Fetch's yaw exceeds the stability bound (1/2) and
oscillates. ``uncontrolled_acceleration=`` chooses:

* ``"estimate"`` (default): a consistent prediction in the reduced coordinates nu
  (:class:`wbc.kinematics.ReducedCoordinates`, ``v = S nu``). With ``M_r = S^T M S``, the rows U
  of the uncontrolled reduced coordinates read ``M_UU a_U + M_UC a_C + h_U = f_U`` where ``f_U``
  (wheel torques from the base controller, damping...) is unknown to this controller but varies
  slowly. Estimating it from the accelerations measured over the last period, ``a_hat = (nu_k -
  nu_{k-1}) / dt``, gives for the new command ``a_C``::

      a_U = a_hat_U + M_UU^{-1} M_UC (a_hat_C - a_C)

  (M_r at the current state; the change of h over one period is neglected). Then
  ``a = S (a_U, a_C)`` enters ``M a + h``. Cost: a small Cholesky solve per call.
* ``"zero"``: ``a_u = 0`` (the base treated as unaccelerated): exact for a parked base, a
  tracking error of about ``|M_cc^{-1} M_cu a_u| / Kp`` while the base accelerates.

Robustness: the controller has its own copy of the model; :meth:`set_payload` updates it with
the payload the controller BELIEVES is held (which may differ from the simulated one).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numba
import numpy as np
import pinocchio as pin

from wbc._linalg import cholesky, cholesky_solve
from wbc.control._joints import JointController, joint_error
from wbc.control.rate_limited import RateLimited
from wbc.errors import InvalidInputError
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.state import State

__all__ = ["ComputedTorque"]

# CRBA in local frames: the same M as the default (world) convention, faster.
_LOCAL = pin.Convention.LOCAL

_ACC_MODES = ("estimate", "zero")


def _gain_vector(name: str, value, joints: tuple[str, ...]) -> np.ndarray:
    """A per-joint gain vector from a scalar, a sequence, or a {joint: value} mapping."""
    if isinstance(value, Mapping):
        missing = [j for j in joints if j not in value]
        if missing:
            raise InvalidInputError(f"{name}: no gain for joints {missing}; given for "
                                    f"{sorted(value)}")
        arr = np.array([float(value[j]) for j in joints])
    else:
        try:
            arr = np.broadcast_to(np.asarray(value, dtype=float), (len(joints),)).copy()
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name}: expected a scalar, {len(joints)} values or a "
                                    f"{{joint: gain}} mapping, got {value!r}") from exc
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InvalidInputError(f"{name}: gains must be finite and >= 0, got {arr.tolist()}")
    return arr


class ComputedTorque(JointController):
    """Inverse-dynamics tracking of a joint reference (see the module docstring).

    Args:
        robot: The robot (its model is copied).
        joints: Controlled joints: names, a group (``"arm"``) or groups (``"torso+arm"``).
        reference: ``sample(t) -> (q, v, a)`` in the order of ``joints`` (a JointTrajectory,
            a :class:`~wbc.references.Hold`...).
        kp: Position gain(s) [1/s^2]: scalar, per joint, or {joint: kp}; default
            ``robot.gains["computed_torque"]["kp"]``.
        kd: Rate gain(s) [1/s]; default ``robot.gains["computed_torque"]["kd"]``.
        ki: Integral gain(s) [1/s^3]; default ``robot.gains["computed_torque"].get("ki", 0)``;
            must satisfy ``ki < kd kp`` (stability).
        integral_limit: Bound on ``|Ki int(e)|`` [rad/s^2 | m/s^2].
        rate_hz: Rate at which the reference is sampled (200 Hz like the robot's command
            stream); ``math.inf`` samples every call.
        reference_mode: ``"extrapolate"`` (default) or ``"hold"`` between reference samples
            (:class:`~wbc.control.rate_limited.RateLimited`).
        uncontrolled_acceleration: ``"estimate"`` or ``"zero"`` (module docstring).
        compensate_damping: Add ``D_c v_c`` to cancel the URDF joint damping.
        saturate: Clip the output at the effort limits.
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | str, reference, kp=None, kd=None,
                 ki=None, integral_limit: float = 20.0, rate_hz: float = 200.0,
                 reference_mode: str = "extrapolate",
                 uncontrolled_acceleration: str = "estimate", compensate_damping: bool = True,
                 saturate: bool = True):
        super().__init__(robot, joints)
        names = self.joints.names
        defaults = robot.gains.get("computed_torque", {})
        if (kp is None or kd is None) and not {"kp", "kd"} <= set(defaults):
            raise InvalidInputError(f"robot {robot.name!r} has no gains.computed_torque "
                                    "{kp, kd}; pass kp and kd")
        self.kp = _gain_vector("ComputedTorque.kp", defaults["kp"] if kp is None else kp, names)
        self.kd = _gain_vector("ComputedTorque.kd", defaults["kd"] if kd is None else kd, names)
        self.ki = _gain_vector("ComputedTorque.ki", defaults.get("ki", 0.0) if ki is None else ki,
                               names)
        unstable = (self.ki > 0) & (self.ki >= self.kd * self.kp)
        if np.any(unstable):
            raise InvalidInputError(
                f"ComputedTorque: ki must be < kd kp for stability (Routh); got ki = "
                f"{self.ki.tolist()}, kd kp = {(self.kd * self.kp).tolist()}")
        if not integral_limit >= 0:
            raise InvalidInputError(f"ComputedTorque.integral_limit must be >= 0, got "
                                    f"{integral_limit!r}")
        self._i_bound = np.divide(float(integral_limit), self.ki,
                                  out=np.full_like(self.ki, np.inf), where=self.ki > 0)
        if uncontrolled_acceleration not in _ACC_MODES:
            raise InvalidInputError(f"ComputedTorque: unknown uncontrolled_acceleration "
                                    f"{uncontrolled_acceleration!r}; valid: "
                                    f"{', '.join(_ACC_MODES)}")
        if not hasattr(reference, "sample"):
            raise InvalidInputError(f"ComputedTorque: reference {reference!r} has no sample(t)")
        self.check_reference(reference)
        self.reference = RateLimited(reference, rate_hz, reference_mode)
        self._extrapolate = reference_mode == "extrapolate"
        self.uncontrolled_acceleration = uncontrolled_acceleration
        # Packed kernel arguments (numba's dispatch costs per array argument), one float and
        # one int buffer (_unpack): per-joint floats (_jf rows), per-joint indices (_ji rows),
        # S's sparse columns with each column's count and pivot row (_sp_i) and pivot value
        # (_sp_f) appended, the uncontrolled columns of nu (_U), M_UU and its Cholesky factor
        # (_AL); the attributes below are views into them.
        reduced = ReducedCoordinates.of(robot)
        S = reduced.S
        rows, vals, cnt = reduced.sparse_columns()
        n_c, n, width = self.joints.n, S.shape[1], rows.shape[1]
        nU = n - n_c  # each controlled joint has its own column of nu
        self._fbuf = np.zeros(_JF_ROWS * n_c + n * (width + 1) + 2 * nU * nU)
        self._ibuf = np.zeros(_HEADER + _JI_ROWS * n_c + n * (width + 2) + nU, dtype=np.int64)
        self._ibuf[:_HEADER] = n_c, n, width, nU
        self._jf, self._sp_f, self._AL, self._ji, self._sp_i, self._U = _unpack.py_func(
            self._fbuf, self._ibuf)
        self._jf[_JF_KP], self._jf[_JF_KD], self._jf[_JF_KI] = self.kp, self.kd, self.ki
        self.kp, self.kd, self.ki = self._jf[_JF_KP], self._jf[_JF_KD], self._jf[_JF_KI]
        self._jf[_JF_I_BOUND] = self._i_bound
        self._i_bound = self._jf[_JF_I_BOUND]
        if compensate_damping:
            self._jf[_JF_DAMP] = np.array(robot.damping, dtype=float)[self.idx_v]
        self._damping = self._jf[_JF_DAMP]
        lim = np.array(robot.effort_limit, dtype=float)[self.idx_v]
        self._jf[_JF_LIMIT] = lim if saturate else np.full_like(lim, np.inf)
        self._limit = self._jf[_JF_LIMIT]
        # Reduced coordinates for the consistent estimate of the uncontrolled accelerations.
        self._sp_i[:, :width], self._sp_i[:, width] = rows, cnt
        self._sp_i[:, width + 1] = reduced.pivot
        self._sp_f[:, :width] = vals
        self._sp_f[:, width] = S[reduced.pivot, np.arange(S.shape[1])]
        col_of_v = {int(r): i for i, r in enumerate(reduced.pivot)}
        self._ji[_JI_IQ], self._ji[_JI_IV] = self.joints.idx_q, self.idx_v
        self._ji[_JI_CONT] = self.joints.continuous
        self._ji[_JI_C] = [col_of_v[int(iv)] for iv in self.idx_v]
        self._C = self._ji[_JI_C]
        self._U[:] = sorted(set(range(n)) - set(self._C.tolist()))
        self._estimate = uncontrolled_acceleration == "estimate"
        self.reset()

    def set_reference(self, reference) -> None:
        """Track a new reference (``sample(t) -> (q, v, a)``) from now on."""
        if not hasattr(reference, "sample"):
            raise InvalidInputError(f"ComputedTorque: reference {reference!r} has no sample(t)")
        self.reference = RateLimited(reference, self.reference.rate_hz, self.reference.mode)
        self._extrapolate = self.reference.mode == "extrapolate"

    def reset(self) -> None:
        """Forget the previous state (acceleration estimate) and the held reference."""
        self.reference.reset()
        self._v_prev: np.ndarray | None = None  # v at the previous command
        self._t_prev: float | None = None  # time of the previous command [s]
        jf = self._jf
        jf[_JF_ERR] = jf[_JF_INTEGRAL] = jf[_JF_SATURATED] = 0.0
        self.last_error = jf[_JF_ERR]
        self.last_acceleration = np.zeros(self.model.nv)  #: the ``a`` of ``M a + h``
        self._integral = jf[_JF_INTEGRAL]
        self._saturated = jf[_JF_SATURATED]  # 1.0 where the last output saturated

    def command(self, t: float, state: State) -> np.ndarray:
        """Effort (nv,) with the controlled joints' entries set, zeros elsewhere."""
        tau = np.zeros(state.v.shape[0])
        self.add_command(t, state, tau)
        return tau

    def add_command(self, t: float, state: State, tau: np.ndarray) -> None:
        """Add the effort of :meth:`command` to ``tau`` (nv,) in place (no allocation: what
        :class:`~wbc.control.compose.Composite` calls)."""
        q, v = state.q, state.v
        (q_ref, v_ref, a_ref), age = self.reference.held(t)
        t_prev = self._t_prev
        dt = 0.0 if t_prev is None else t - t_prev
        if self._estimate and dt > 0.0:
            inv_dt, v_prev = 1.0 / dt, self._v_prev
        else:  # a_u = 0 ("zero", or no previous state to estimate from)
            inv_dt, v_prev = 0.0, v
        model, data = self.model, self.data
        M = pin.crba(model, data, q, _LOCAL)
        h = pin.nonLinearEffects(model, data, q, v)
        a = np.empty(v.shape[0])
        ok = _computed_torque(
            q, v, np.asarray(q_ref, dtype=float), np.asarray(v_ref, dtype=float),
            np.asarray(a_ref, dtype=float), M, h, v_prev, a, tau, self._fbuf, self._ibuf,
            age if self._extrapolate else 0.0, dt, inv_dt)
        if not ok:
            raise InvalidInputError("ComputedTorque: the reduced mass matrix of the "
                                    "uncontrolled DOFs is not positive definite")
        self._v_prev, self._t_prev = v, t
        self.last_acceleration = a


# Rows of the packed kernel arguments.
_JF_KP, _JF_KD, _JF_KI, _JF_I_BOUND, _JF_INTEGRAL, _JF_ERR, _JF_DAMP, _JF_LIMIT, \
    _JF_SATURATED = range(9)  # of _jf (n_c,) floats
_JF_ROWS = 9
_JI_IQ, _JI_IV, _JI_CONT, _JI_C = range(4)  # of _ji (n_c,) int64: q index, v index,
_JI_ROWS = 4  # continuous (0/1), column of nu
_HEADER = 4  # _ibuf starts with (n_c, n, w, nU): controlled joints, columns of nu, S's nonzeros
# per column (at most), uncontrolled columns


@numba.njit(cache=True)
def _unpack(fbuf, ibuf):
    """Views ``(jf, sp_f, AL, ji, sp_i, U)`` of the packed buffers: ``jf`` (_JF_ROWS, n_c),
    ``sp_f`` (n, w + 1), ``AL`` (2, nU, nU), ``ji`` (_JI_ROWS, n_c), ``sp_i`` (n, w + 2), ``U``
    (nU,). Also run as plain Python (``py_func``) by the controller to make its views."""
    n_c, n, w, nU = ibuf[0], ibuf[1], ibuf[2], ibuf[3]
    o = 0
    jf = fbuf[o:o + _JF_ROWS * n_c].reshape((_JF_ROWS, n_c))
    o += _JF_ROWS * n_c
    sp_f = fbuf[o:o + n * (w + 1)].reshape((n, w + 1))
    o += n * (w + 1)
    AL = fbuf[o:o + 2 * nU * nU].reshape((2, nU, nU))
    o = _HEADER
    ji = ibuf[o:o + _JI_ROWS * n_c].reshape((_JI_ROWS, n_c))
    o += _JI_ROWS * n_c
    sp_i = ibuf[o:o + n * (w + 2)].reshape((n, w + 2))
    o += n * (w + 2)
    U = ibuf[o:o + nU]
    return jf, sp_f, AL, ji, sp_i, U


@numba.njit(cache=True)
def _computed_torque(q, v, q0, v0, a0, M, h, v_prev, a, tau, fbuf, ibuf, age, dt, inv_dt):
    """Adds ``tau_c = sat([M a + h]_c + D_c v_c)`` to ``tau`` (flags the saturated joints); the
    acceleration a (nv) is written to ``a``.

    The reference is the held sample extrapolated by ``age`` [s]; a_c = a_ref + Kd (v_ref - v_c)
    + Kp e (e wrapped for continuous joints); the uncontrolled DOFs get 0 (``inv_dt = 0``) or
    the consistent prediction of the module docstring from the rates ``v_prev`` ``1 / inv_dt``
    [s] ago. False (tau untouched) if M_UU is not positive definite. ``fbuf`` and ``ibuf`` are
    the packed buffers (:func:`_unpack`; the rows of jf and ji are named ``_JF_*``, ``_JI_*``).
    """
    jf, sp_f, AL, ji, sp_i, U = _unpack(fbuf, ibuf)
    kp = jf[_JF_KP]
    kd = jf[_JF_KD]
    ki = jf[_JF_KI]
    i_bound = jf[_JF_I_BOUND]
    integral = jf[_JF_INTEGRAL]
    err = jf[_JF_ERR]
    saturated = jf[_JF_SATURATED]
    idx_q = ji[_JI_IQ]
    idx_v = ji[_JI_IV]
    n_c = idx_q.shape[0]
    a_c = np.empty(n_c)
    for i in range(n_c):
        q_ref = q0[i] + age * (v0[i] + 0.5 * age * a0[i])
        v_ref = v0[i] + age * a0[i]
        e = joint_error(q_ref, q, idx_q[i], ji[_JI_CONT, i] != 0)
        err[i] = e
        iv = idx_v[i]
        if ki[i] > 0.0 and dt > 0.0 and saturated[i] == 0.0:
            integral[i] = min(max(integral[i] + dt * e, -i_bound[i]), i_bound[i])
        a_c[i] = a0[i] + kd[i] * (v_ref - v[iv]) + kp[i] * e + ki[i] * integral[i]
    if inv_dt == 0.0:
        for r in range(a.shape[0]):
            a[r] = 0.0
        for i in range(n_c):
            a[idx_v[i]] = a_c[i]
    elif not _consistent_acceleration(M, sp_i, sp_f, U, ji[_JI_C], v, v_prev, inv_dt, a_c,
                                      AL[0], AL[1], a):
        return False
    damping = jf[_JF_DAMP]
    lim = jf[_JF_LIMIT]
    nv = a.shape[0]
    for i in range(n_c):
        iv = idx_v[i]
        u = h[iv] + damping[i] * v[iv]
        for k in range(nv):
            u += M[iv, k] * a[k]
        saturated[i] = 1.0 if abs(u) >= lim[i] else 0.0
        tau[iv] += min(max(u, -lim[i]), lim[i])
    return True


@numba.njit(cache=True)
def _mr(M, sp_i, sp_f, cnt, i, j):
    """Entry (i, j) of S^T M S from S's sparse columns (``sp_i`` rows, ``sp_f`` values)."""
    s = 0.0
    for a in range(sp_i[i, cnt]):
        for b in range(sp_i[j, cnt]):
            s += sp_f[i, a] * sp_f[j, b] * M[sp_i[i, a], sp_i[j, b]]
    return s


@numba.njit(cache=True)
def _consistent_acceleration(M, sp_i, sp_f, U, C, v, v_prev, inv_dt, a_c, A, L, a):
    """Acceleration a = S (a_U, a_C), a_U = a_hat_U + M_UU^-1 M_UC (a_hat_C - a_C) (see the
    module docstring)."""
    n = sp_i.shape[0]
    cnt = sp_i.shape[1] - 2  # the column of the counts; the pivot rows follow it
    a_hat = np.empty(n)
    for i in range(n):  # reduced rates from v, read at each column's pivot row
        r = sp_i[i, cnt + 1]
        a_hat[i] = (v[r] - v_prev[r]) * inv_dt / sp_f[i, cnt]
    nU = U.shape[0]
    rhs = np.empty(nU)
    x = np.empty(nU)
    for ii in range(nU):
        for jj in range(ii + 1):
            m = _mr(M, sp_i, sp_f, cnt, U[ii], U[jj])
            A[ii, jj] = m
            A[jj, ii] = m
        s = 0.0
        for jj in range(C.shape[0]):
            s += _mr(M, sp_i, sp_f, cnt, U[ii], C[jj]) * (a_hat[C[jj]] - a_c[jj])
        rhs[ii] = s
    if nU > 0:
        if not cholesky(A, L):
            return False
        cholesky_solve(L, rhs, x)
    a_nu = np.empty(n)
    for ii in range(nU):
        a_nu[U[ii]] = a_hat[U[ii]] + x[ii]
    for jj in range(C.shape[0]):
        a_nu[C[jj]] = a_c[jj]
    for r in range(a.shape[0]):
        a[r] = 0.0
    for i in range(n):
        for k in range(sp_i[i, cnt]):
            a[sp_i[i, k]] += sp_f[i, k] * a_nu[i]
    return True
