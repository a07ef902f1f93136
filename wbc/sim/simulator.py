"""Forward simulation of the whole robot: base and arm coupled, wheels rolling without slip.

Model and constraint
--------------------
The state is the full Pinocchio model's ``(q, v)`` (planar base, wheels, torso, arm, head,
fingers). Its unconstrained dynamics are ``M(q) v_dot + h(q, v) = tau + A(q)^T lambda`` with
``h = C(q, v) v + g(q)`` (Pinocchio's nonLinearEffects) and ``lambda`` the contact forces of the
floor on the wheels. A differential drive cannot slip sideways where its wheels touch the floor
(the lateral velocity of the contact line's midpoint, ``v_y + d omega`` in the base frame with d
the axle's offset ahead of base_link, is 0) and its wheels roll without slipping (each wheel's
rate is fixed by the base's forward speed v and yaw rate omega). In Pinocchio's local tangent
space both constraints are linear with CONSTANT coefficients, so every admissible velocity is
``v = S nu`` with ``nu = (v, omega, rates of the other joints)`` and a constant ``S`` (nv x n_nu,
:class:`wbc.kinematics.ReducedCoordinates`), hence ``v_dot = S nu_dot`` (``S_dot = 0``).

The constraint forces act only along the forbidden directions: ``A S = 0`` (A spans the lateral
slip and the wheel slips), so ``S^T A^T lambda = 0``. They do no work on any admissible motion
(power ``lambda^T A v = lambda^T A S nu = 0``), which is the d'Alembert principle. Projecting the
dynamics onto the admissible directions removes lambda exactly:

    S^T M S nu_dot = S^T (tau - h)                                   (reduced dynamics)

M_r = S^T M S is symmetric positive definite (S has full column rank), so nu_dot is unique.
Integrating nu and mapping back with ``v = S nu`` keeps ``v_y = -d omega`` and the wheel rates
equal to ``(v +- omega b/2) / r`` at every step, to round-off: no lateral slip and rolling without
slipping hold by construction, not by a penalty or a stabilisation. The wheel torques drive the
base through ``S^T tau`` (their column entries in S are the wheel rates per unit v and omega), and
the arm and the base push on each other through the off-diagonal blocks of M_r (e.g. a fast arm
swing yaws the base). The constraint is imposed on the wheels' contact line, as in
:mod:`wbc.kinematics` (the Fetch model's axle sits 1.2914 mm ahead of base_link, so base_link
itself moves sideways at -d omega while the base turns).

A model without a differential-drive base (a bare URDF, fixed to the world) uses ``S = I``.

Integration: semi-implicit (symplectic) Euler
---------------------------------------------
With the effort ``tau_k`` held over the step::

    (M_r(q_k) + dt S^T D S) nu_dot = S^T (sat(tau_k) - h(q_k, v_k) - D v_k)
    nu_{k+1} = nu_k + dt nu_dot
    q_{k+1}  = q_k (+) S nu_{k+1} dt      (wbc.kinematics.integrate: the base on its exact arc)

``D`` is the URDF's viscous joint damping (``tau_damp = -D v``), treated linearly implicitly (the
``dt S^T D S`` term, i.e. the damping force at ``v_{k+1}``) so stiff damping (the fingers: 100 N s/m
on 0.08 kg) cannot make the explicit step unstable; it is switchable (``SimOptions.damping``).
Semi-implicit Euler is first order (O(dt) error in the trajectory) but, unlike explicit Euler,
keeps the energy of a conservative system bounded instead of drifting: the energy error
oscillates at O(dt).

Actuators, limits, payload
--------------------------
* Efforts saturate at the URDF's effort limits (wheels 8.85 N m, shoulder lift 131.76 N m, ...);
  the base's own entries of tau (the planar joint is not actuated) are ignored.
* Joint position limits are hard stops: a joint that would leave its range is clamped to the
  limit and its velocity into the limit is removed by an INELASTIC impulse
  ``Delta nu = -(nu_j / (M_r^{-1})_jj) M_r^{-1} e_j`` (coefficient of restitution 0). The impulse
  is the one a stop exerting a pure joint torque would apply: the other joints and the base react
  to it through M_r, momentum along the other directions is conserved, and kinetic energy is
  only lost. Several stops engaged at once are resolved by projected Gauss-Seidel sweeps (each
  stop's impulse in turn, repeated until none has a rate into it; at most 20 sweeps). The
  positions are integrated with the pre-impulse rates, then clamped onto the limits.
* A held object adds its inertia to the body of the joint that carries the gripper frame
  (:meth:`Simulator.set_payload`); :meth:`Simulator.clear_payload` restores the original.
* A guard stops the run with :class:`wbc.errors.SimulationDiverged` (time and joint named) when
  the effort command or the state becomes NaN/inf or a rate exceeds ``SimOptions.max_speed``;
  the state stays the last good one and a log kept by the caller keeps what was recorded.

Speed: the inner step is one Pinocchio CRBA (local convention), one RNEA at zero acceleration
(h), one numba kernel (M_r by index arithmetic on S's sparse columns, linearly implicit damping,
Cholesky, solve, hard stops, guard), one pin.integrate and one small kernel (the base's exact
arc, joints at a stop clamped):
about 10 us for Fetch (nv = 17, n_nu = 14; more while stops are engaged) on the benchmark
machine, against about 25 us for the dense NumPy formulation
(``S.T @ M @ S``, ``np.linalg.solve``) without hard stops or guard.

Example:
    >>> sim = Simulator(robot, robot.pose("tuck"))
    >>> log = RunLog.for_robot(robot, dt=sim.dt, decimation=10)
    >>> state = sim.run(controller, 5.0, log=log)   # controller.command(t, state) -> tau
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin

from wbc import checks
from wbc._linalg import cholesky, cholesky_solve
from wbc.errors import InvalidInputError, SimulationDiverged
from wbc.kinematics import ReducedCoordinates, _base_arc
from wbc.payload import PayloadMixin
from wbc.robot import BASE_JOINT, Robot
from wbc.state import State

__all__ = ["SimOptions", "Simulator"]

# CRBA in local frames: the same M as the default (world) convention to round-off, in about
# 70 % of the time (it skips the world-frame Jacobians nothing here reads).
_LOCAL = pin.Convention.LOCAL

# Status codes of the step kernel (numba reads module-level ints as compile-time constants).
_STATUS_STOP_HIT = -1  # ok, and a hard stop was hit
_STATUS_OK, _STATUS_NONFINITE_TAU, _STATUS_NOT_PD, _STATUS_NONFINITE, _STATUS_FAST = range(5)


@dataclass(frozen=True)
class SimOptions:
    """Options of the :class:`Simulator`.

    Attributes:
        dt: Time step [s].
        gravity: Apply gravity (9.81 m/s^2 along -z of the world).
        damping: Apply the URDF's viscous joint damping.
        effort_limits: Saturate efforts at the URDF's effort limits.
        hard_stops: Treat joint position limits as inelastic hard stops.
        max_speed: Guard: any reduced rate |nu_i| above this [rad/s or m/s] stops the run.
    """

    dt: float = 1e-3
    gravity: bool = True
    damping: bool = True
    effort_limits: bool = True
    hard_stops: bool = True
    max_speed: float = 1e3

    def __post_init__(self) -> None:
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise InvalidInputError(f"SimOptions.dt: expected a positive time step [s], got "
                                    f"{self.dt!r}")
        if not self.max_speed > 0:
            raise InvalidInputError(f"SimOptions.max_speed: expected a positive bound, got "
                                    f"{self.max_speed!r}")


# --------------------------------------------------------------------------- numba kernel
# Packed kernel arguments (numba's dispatch costs ~0.1 us per array argument, so the step
# passes its buffers as one float and one int array, sliced by _unpack). Rows of the buffers:
_NV_LIMIT, _NV_DAMP, _NV_TAU, _NV_STEP = range(4)  # rows of nv_buf (nv,)
_N_RHS, _N_X = range(2)  # rows of n_buf (n,)
_NN_MR, _NN_A, _NN_L, _NN_X = range(4)  # of nn_buf (n, n); _NN_X row l: M_r^-1 e_k of stop l
_LIM_NU, _LIM_Q, _LIM_SIDE = range(3)  # rows of lim_idx (int64)
_LIM_LO, _LIM_HI = range(2)  # rows of lim_val
_P_DT, _P_MAX_SPEED, _P_HARD_STOPS = range(3)  # entries of params


_HEADER = 4  # ibuf starts with (nv, n, w, L): velocities, reduced rates, S's nonzeros per
# column (at most), hard stops


@numba.njit(cache=True)
def _unpack(fbuf, ibuf):
    """The buffers packed in ``fbuf`` (floats) and ``ibuf`` (ints), as views: ``nv_buf`` (4, nv),
    ``n_buf`` (2, n), ``nn_buf`` (4, n, n), ``vals`` (n, w), ``lim_val`` (2, L), ``params`` (3,),
    ``rows`` (n, w), ``cnt`` (n,), ``lim_idx`` (3, L). Also run as plain Python (``py_func``)
    by the simulator to make its views of the same memory."""
    nv, n, w, L = ibuf[0], ibuf[1], ibuf[2], ibuf[3]
    o = 0
    nv_buf = fbuf[o:o + 4 * nv].reshape((4, nv))
    o += 4 * nv
    n_buf = fbuf[o:o + 2 * n].reshape((2, n))
    o += 2 * n
    nn_buf = fbuf[o:o + 4 * n * n].reshape((4, n, n))
    o += 4 * n * n
    vals = fbuf[o:o + n * w].reshape((n, w))
    o += n * w
    lim_val = fbuf[o:o + 2 * L].reshape((2, L))
    o += 2 * L
    params = fbuf[o:o + 3]
    o = _HEADER
    rows = ibuf[o:o + n * w].reshape((n, w))
    o += n * w
    cnt = ibuf[o:o + n]
    o += n
    lim_idx = ibuf[o:o + 3 * L].reshape((3, L))
    return nv_buf, n_buf, nn_buf, vals, lim_val, params, rows, cnt, lim_idx


def _packed_sizes(nv: int, n: int, w: int, L: int) -> tuple[int, int]:
    """Lengths of (fbuf, ibuf) for :func:`_unpack`."""
    return 4 * nv + 2 * n + 4 * n * n + n * w + 2 * L + 3, _HEADER + n * w + n + 3 * L


@numba.njit(cache=True)
def _step_kernel(M, h, tau_cmd, prev, q, out, fbuf, ibuf):
    """One semi-implicit Euler step of the reduced dynamics (see the module docstring).

    ``prev`` and ``out`` are (nu, v) stacked, the state before and after the step. The packed
    buffers (:func:`_unpack`) hold the effort limits, damping, applied effort and position step
    (``nv_buf``), solve vectors (``n_buf``), M_r, its damped version and a Cholesky factor
    (``nn_buf``), S's sparse columns (``rows``, ``vals``, ``cnt``), the stops' nu and q indices
    and sides (``lim_idx``) and bounds (``lim_val``), and
    ``params = (dt, max_speed, hard_stops)``.

    Returns (status, index): ``_STATUS_OK``; ``_STATUS_STOP_HIT`` (ok, ``lim_idx[_LIM_SIDE]``
    flags the stops hit); ``_STATUS_NONFINITE_TAU`` at a v-index; ``_STATUS_NOT_PD`` (M_r not
    positive definite); ``_STATUS_NONFINITE`` or ``_STATUS_FAST`` (rate above max_speed) at a
    nu-index.
    """
    nv_buf, n_buf, nn_buf, vals, lim_val, params, rows, cnt, lim_idx = _unpack(fbuf, ibuf)
    nv = M.shape[0]
    n = cnt.shape[0]
    dt = params[_P_DT]
    max_speed = params[_P_MAX_SPEED]
    nu = prev[:n]
    v = prev[n:]
    nu_out = out[:n]
    v_out = out[n:]
    tau_lim = nv_buf[_NV_LIMIT]
    damp = nv_buf[_NV_DAMP]
    tau_sat = nv_buf[_NV_TAU]
    v_step = nv_buf[_NV_STEP]
    rhs = n_buf[_N_RHS]
    x = n_buf[_N_X]
    Mr = nn_buf[_NN_MR]
    A = nn_buf[_NN_A]
    L = nn_buf[_NN_L]
    X = nn_buf[_NN_X]
    lim_nu = lim_idx[_LIM_NU]
    lim_q = lim_idx[_LIM_Q]
    side = lim_idx[_LIM_SIDE]
    lim_lo = lim_val[_LIM_LO]
    lim_hi = lim_val[_LIM_HI]
    f = np.empty(nv)
    for i in range(nv):
        t = tau_cmd[i]
        if not np.isfinite(t):
            return _STATUS_NONFINITE_TAU, i
        lim = tau_lim[i]
        if t > lim:
            t = lim
        elif t < -lim:
            t = -lim
        tau_sat[i] = t
        f[i] = t - h[i] - damp[i] * v[i]
    # rhs = S^T f, Mr = S^T M S, A = Mr + dt S^T D S, by S's sparse columns.
    for i in range(n):
        s = 0.0
        for a in range(cnt[i]):
            s += vals[i, a] * f[rows[i, a]]
        rhs[i] = s
        for j in range(i + 1):
            s = 0.0
            d = 0.0
            for a in range(cnt[i]):
                ra = rows[i, a]
                va = vals[i, a]
                for b in range(cnt[j]):
                    rb = rows[j, b]
                    s += va * vals[j, b] * M[ra, rb]
                    if ra == rb:
                        d += va * vals[j, b] * damp[ra]
            Mr[i, j] = s
            Mr[j, i] = s
            A[i, j] = s + dt * d
            A[j, i] = s + dt * d
    if not cholesky(A, L):
        return _STATUS_NOT_PD, 0
    cholesky_solve(L, rhs, x)
    for i in range(n):
        w = nu[i] + dt * x[i]
        if not np.isfinite(w):
            return _STATUS_NONFINITE, i
        if abs(w) > max_speed:
            return _STATUS_FAST, i
        nu_out[i] = w
    for r in range(nv):
        v_step[r] = 0.0
    for i in range(n):
        for a in range(cnt[i]):
            v_step[rows[i, a]] += vals[i, a] * nu_out[i] * dt
    any_hit = False
    if params[_P_HARD_STOPS] != 0.0:
        # Projected Gauss-Seidel over the stops: an impulse at one stop changes the others'
        # rates, so sweep until no stop has a rate into it (restitution 0, no adhesion). Each
        # stop's response M_r^-1 e_k is solved once per step (row l of X), not once per sweep.
        factored = False
        solved = np.zeros(lim_nu.shape[0], dtype=np.bool_)
        for l in range(lim_nu.shape[0]):
            qp = q[lim_q[l]] + dt * nu_out[lim_nu[l]]
            side[l] = -1 if qp < lim_lo[l] else (1 if qp > lim_hi[l] else 0)
            # the integrated position crosses: clamp it afterwards
            any_hit = any_hit or side[l] != 0
        for _ in range(20):
            changed = False
            for l in range(lim_nu.shape[0]):
                k = lim_nu[l]
                w = nu_out[k]
                if side[l] == 0 or w * side[l] <= 1e-12:
                    continue
                changed = True
                if not factored:  # the impulse sees the inertia alone (no dt S^T D S)
                    cholesky(Mr, L)
                    factored = True
                xl = X[l]
                if not solved[l]:
                    for i in range(n):
                        rhs[i] = 0.0
                    rhs[k] = 1.0
                    cholesky_solve(L, rhs, xl)
                    solved[l] = True
                lam = w / xl[k]
                for i in range(n):
                    nu_out[i] -= lam * xl[i]
                nu_out[k] = 0.0
            if not changed:
                break
    for r in range(nv):
        v_out[r] = 0.0
    for i in range(n):
        for a in range(cnt[i]):
            v_out[rows[i, a]] += vals[i, a] * nu_out[i]
    return (_STATUS_STOP_HIT if any_hit else _STATUS_OK), 0


@numba.njit(cache=True)
def _finish_step(q, q_new, fbuf, ibuf, base_iq, base_iv, status):
    """After ``q_new = pin.integrate(q, v_step)``: the base moved along its exact arc
    (:func:`wbc.kinematics._base_arc`, when the model has a base: ``base_iq >= 0``) and, after
    ``_STATUS_STOP_HIT``, the joints that hit a stop clamped onto their limits (one call)."""
    nv_buf, _, _, _, lim_val, _, _, _, lim_idx = _unpack(fbuf, ibuf)
    if base_iq >= 0:
        _base_arc(q, nv_buf[_NV_STEP], 1.0, base_iq, base_iv, q_new)
    if status == _STATUS_STOP_HIT:
        for l in range(lim_idx.shape[1]):
            if lim_idx[_LIM_SIDE, l] != 0:
                iq = lim_idx[_LIM_Q, l]
                q_new[iq] = min(max(q_new[iq], lim_val[_LIM_LO, l]), lim_val[_LIM_HI, l])


# --------------------------------------------------------------------------- simulator
class Simulator(PayloadMixin):
    """Semi-implicit Euler simulation of a robot's reduced (nonholonomic) dynamics.

    Args:
        robot: The robot; the simulator works on its own copy of ``robot.model``.
        q: Initial configuration (nq,); default ``robot.neutral()``.
        v: Initial velocity (nv,), made admissible (see :meth:`reset`); default 0.
        options: :class:`SimOptions`.
        t: Initial time [s].

    Example:
        >>> sim = Simulator(robot, robot.pose("tuck"))
        >>> state = sim.step(np.zeros(robot.nv))
    """

    _state: State | None  # the current state; None after a reset until first read
    _q: np.ndarray  # configuration (nq,)
    _state_buf: np.ndarray  # (nu, v) stacked; _v is a view of it
    _v: np.ndarray

    def __init__(self, robot: Robot, q: np.ndarray | None = None, v: np.ndarray | None = None,
                 options: SimOptions | None = None, t: float = 0.0):
        checks.instance_of("Simulator: robot", robot, Robot, " (wbc.load_robot(name))")
        if options is not None:
            checks.instance_of("Simulator: options", options, SimOptions)
        self.robot = robot
        self.options = options if options is not None else SimOptions()
        self.model = pin.Model(robot.model)
        if not self.options.gravity:
            self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        nv = self.model.nv
        self.reduced = ReducedCoordinates.of(robot)
        self.S, self.nu_names = self.reduced.S, self.reduced.names
        n = self.S.shape[1]
        # Sparse columns of S: at most 3 nonzeros each (v: v_x and both wheels).
        rows, vals, cnt = self.reduced.sparse_columns()
        # Hard stops on joints with finite limits (revolute/prismatic, nq = nv = 1).
        lo, hi = robot.position_limits
        lim_q, lim_nu, lim_lo, lim_hi, self._lim_names = [], [], [], [], []
        for name in robot.joint_names:
            jm = robot.model.joints[robot.model.getJointId(name)]
            if jm.nq == 1 and np.isfinite(lo[jm.idx_q]) and np.isfinite(hi[jm.idx_q]):
                lim_q.append(jm.idx_q)
                lim_nu.append(int(np.flatnonzero(self.reduced.pivot == jm.idx_v)[0]))
                lim_lo.append(lo[jm.idx_q])
                lim_hi.append(hi[jm.idx_q])
                self._lim_names.append(name)
        # Packed kernel buffers (_unpack); the attributes below are views into them, so writing
        # one in place (a weak motor, a moved stop) is what the kernel reads.
        n_f, n_i = _packed_sizes(nv, n, rows.shape[1], len(lim_q))
        self._fbuf, self._ibuf = np.zeros(n_f), np.zeros(n_i, dtype=np.int64)
        self._ibuf[:_HEADER] = nv, n, rows.shape[1], len(lim_q)
        (self._nv_buf, self._n_buf, self._nn_buf, self._vals, self._lim_val, self._params,
         self._rows, self._cnt, self._lim_idx) = _unpack.py_func(self._fbuf, self._ibuf)
        self._rows[:], self._vals[:], self._cnt[:] = rows, vals, cnt
        # Actuators: every v entry but the base's; limits.
        lim = self._nv_buf[_NV_LIMIT]
        lim[:] = np.array(robot.effort_limit, dtype=float)
        if BASE_JOINT in robot.joint_names and robot.base is not None:
            lim[robot.joint_v(BASE_JOINT)] = 0.0
        if not self.options.effort_limits:
            lim[lim > 0] = np.inf
        self.effort_limit = lim
        self._damp = self._nv_buf[_NV_DAMP]
        if self.options.damping:
            self._damp[:] = np.array(robot.damping, dtype=float)
        self._tau_applied = self._nv_buf[_NV_TAU]
        self._v_step = self._nv_buf[_NV_STEP]
        self._lim_idx[_LIM_NU] = lim_nu
        self._lim_idx[_LIM_Q] = lim_q
        self._lim_val[_LIM_LO] = lim_lo
        self._lim_val[_LIM_HI] = lim_hi
        self._lim_q = self._lim_idx[_LIM_Q]
        self._lim_lo = self._lim_val[_LIM_LO]
        self._lim_hi = self._lim_val[_LIM_HI]
        self._urdf_bounds = list(zip(lim_lo, lim_hi, strict=True))
        self._params[:] = self.options.dt, self.options.max_speed, float(self.options.hard_stops)
        self._payload_original: dict[int, pin.Inertia] = {}
        self._zero_v = np.zeros(nv)
        self._nv_shape = (nv,)
        self._n = n
        self._dt = self.options.dt
        self._base_iq, self._base_iv = (robot.base_indices if robot.base is not None
                                        else (-1, -1))
        self.reset(q, v, t)

    # ----------------------------------------------------------------- state
    @property
    def n_nu(self) -> int:
        """Number of reduced velocities."""
        return self.S.shape[1]

    @property
    def dt(self) -> float:
        """Integration step [s]."""
        return self.options.dt

    @property
    def t(self) -> float:
        """Current time [s]."""
        return self._t0 + self._k * self.options.dt

    @property
    def q(self) -> np.ndarray:
        """Current full-model configuration (nq,) (a copy)."""
        return self._q.copy()

    @property
    def v(self) -> np.ndarray:
        """Current full-model velocity (nv,) (a copy), v = S(q) nu."""
        return self._v.copy()

    @property
    def nu(self) -> np.ndarray:
        """Reduced velocity (v, omega, joint rates)."""
        return self._state_buf[:self._n].copy()

    @property
    def tau_applied(self) -> np.ndarray:
        """The effort applied over the last step (saturated; base entries 0) [N m | N]."""
        return self._tau_applied.copy()

    @property
    def state(self) -> State:
        """The current :class:`State` (its arrays are never modified by later steps)."""
        if self._state is None:
            self._state = State(self.t, self._q, self._v)
        return self._state

    def reset(self, q: np.ndarray | None = None, v: np.ndarray | None = None,
              t: float = 0.0) -> State:
        """Set the state. v is made admissible: the base's (v_x, omega) and the joints' rates
        are kept, v_y follows from omega (-d omega) and the wheel rates from (v_x, omega).

        Raises:
            InvalidInputError: Wrong sizes, non-finite values, or q beyond a joint limit by
                more than 1e-6 (within that it is clamped).
        """
        model = self.model
        q = (self.robot.neutral() if q is None
             else checks.finite_vector("Simulator.reset: q", q, model.nq))
        v = (np.zeros(model.nv) if v is None
             else checks.finite_vector("Simulator.reset: v", v, model.nv))
        t = checks.finite_scalar("Simulator.reset: t [s]", t)
        q = pin.normalize(model, q)
        for name, iq, lo, hi in zip(self._lim_names, self._lim_q, self._lim_lo, self._lim_hi,
                                    strict=True):
            if not lo - 1e-6 <= q[iq] <= hi + 1e-6:
                raise InvalidInputError(f"Simulator.reset: joint {name!r} at {q[iq]:.6g} is "
                                        f"outside its limits [{lo:.6g}, {hi:.6g}]")
            q[iq] = min(max(q[iq], lo), hi)
        nu = self.reduced.nu_from_v(v)
        self._set_state(q, np.concatenate([nu, self.S @ nu]))
        self._t0 = float(t)
        self._k = 0
        self._state = None
        return self.state

    # ----------------------------------------------------------------- dynamics
    def step(self, tau: np.ndarray) -> State:
        """Advance one time step with the effort ``tau`` held over it.

        Args:
            tau: Effort command (nv,) [N m | N]; the base entries are ignored, the rest are
                saturated at the effort limits.

        Returns:
            The new :class:`State`.

        Raises:
            SimulationDiverged: NaN/inf in the command or the state, or a rate beyond
                ``options.max_speed``. The state is left at the last good step.
        """
        if type(tau) is not np.ndarray or tau.dtype != np.float64:
            try:
                tau = np.asarray(tau, dtype=float)
            except (TypeError, ValueError):
                raise InvalidInputError(f"Simulator.step: tau must be {self.model.nv} numbers, got "
                                        f"{type(tau).__name__}") from None
        if tau.shape != self._nv_shape:
            raise InvalidInputError(f"Simulator.step: tau must have shape ({self.model.nv},), got "
                                    f"{tau.shape}")
        model, data, q = self.model, self.data, self._q
        M = pin.crba(model, data, q, _LOCAL)
        h = pin.rnea(model, data, q, self._v, self._zero_v)  # h(q, v): RNEA at zero acceleration
        out = np.empty(self._state_buf.shape[0])  # (nu, v) after the step
        status, index = _step_kernel(M, h, tau, self._state_buf, q, out, self._fbuf, self._ibuf)
        if status > _STATUS_OK:
            self._diverged(status, index, tau)
        # q (+) v_step: wbc.kinematics.integrate (the base along its exact arc), its two parts
        # called directly with the base's indices cached; joints at a stop clamped
        q_new = pin.integrate(model, q, self._v_step)
        _finish_step(q, q_new, self._fbuf, self._ibuf, self._base_iq, self._base_iv, status)
        n = self._n
        self._q, self._state_buf = q_new, out
        v = self._v = out[n:]
        self._k += 1
        state = self._state = State(self._t0 + self._k * self._dt, q_new, v)
        return state

    def _set_state(self, q: np.ndarray, nu_v: np.ndarray) -> None:
        """The state: q and the stacked (nu, v) (``_v`` is a view of it)."""
        n = self._n_buf.shape[1]
        self._q, self._state_buf = q, nu_v
        self._v = nu_v[n:]

    def _diverged(self, status: int, index: int, tau: np.ndarray) -> None:
        t = self.t
        if status == _STATUS_NONFINITE_TAU:
            joint = self._v_name(index)
            msg = f"effort command for {joint!r} is {tau[index]} (NaN/inf)"
        elif status == _STATUS_NOT_PD:
            msg = "the reduced mass matrix is not positive definite (NaN in the state?)"
        elif status == _STATUS_NONFINITE:
            msg = f"the rate of {self.nu_names[index]!r} became NaN/inf"
        else:
            msg = (f"the rate of {self.nu_names[index]!r} exceeded the guard "
                   f"max_speed={self.options.max_speed:g} (state exploding)")
        raise SimulationDiverged(f"simulation diverged at t = {t:.6f} s (step {self._k}): {msg}; "
                                 "the state is left at the last good step")

    def _v_name(self, iv: int) -> str:
        for j in range(1, self.model.njoints):
            jm = self.model.joints[j]
            if jm.idx_v <= iv < jm.idx_v + jm.nv:
                return self.model.names[j]
        return str(iv)

    def acceleration(self, tau: np.ndarray, q: np.ndarray | None = None,
                     v: np.ndarray | None = None) -> np.ndarray:
        """Model acceleration ``v_dot = S nu_dot`` of the reduced dynamics (no step taken).

        Uses saturation and damping (explicitly, at v) as configured; no hard stops.
        """
        nq, nv = self.model.nq, self.model.nv
        q = self._q if q is None else checks.finite_vector("Simulator.acceleration: q", q, nq)
        v = self._v if v is None else checks.finite_vector("Simulator.acceleration: v", v, nv)
        tau = checks.finite_vector("Simulator.acceleration: tau", tau, nv)
        M = pin.crba(self.model, self.data, q, _LOCAL)
        h = pin.rnea(self.model, self.data, q, v, self._zero_v)
        lim = self.effort_limit
        f = np.clip(np.asarray(tau, dtype=float), -lim, lim) - h - self._damp * v
        Mr = self.S.T @ M @ self.S
        return self.S @ np.linalg.solve(Mr, self.S.T @ f)

    def energy(self, q: np.ndarray | None = None, v: np.ndarray | None = None
               ) -> tuple[float, float]:
        """(kinetic, potential) energy [J] of the robot (payload included); potential from
        the world's z = 0 with the simulator's gravity."""
        q = self._q if q is None else checks.finite_vector("Simulator.energy: q", q,
                                                            self.model.nq)
        v = self._v if v is None else checks.finite_vector("Simulator.energy: v", v,
                                                            self.model.nv)
        ke = pin.computeKineticEnergy(self.model, self.data, q, v)
        pe = pin.computePotentialEnergy(self.model, self.data, q)
        return float(ke), float(pe)

    # ----------------------------------------------------------------- hard stops
    def _stop_index(self, joint: str) -> int:
        checks.name("joint", joint)
        if joint not in self._lim_names:
            raise InvalidInputError(f"joint {joint!r} has no position limits (hard stops); "
                                    f"joints with stops: {', '.join(self._lim_names)}")
        return self._lim_names.index(joint)

    def joint_bounds(self, joint: str) -> tuple[float, float]:
        """(lower, upper) position of the joint's hard stops now [rad | m]."""
        i = self._stop_index(joint)
        return float(self._lim_lo[i]), float(self._lim_hi[i])

    def set_joint_bounds(self, joint: str, lower: float | None = None,
                         upper: float | None = None) -> None:
        """Move a joint's hard stops (e.g. a finger stopped by a grasped object's surface).

        Each bound not given returns to the URDF limit, so ``set_joint_bounds(joint)`` restores
        both. The stops act from the next step on; a joint already beyond a new bound is stopped
        there as soon as it moves further out (it is not teleported).

        Raises:
            InvalidInputError: Unknown joint or one without limits, or lower > upper.
        """
        i = self._stop_index(joint)
        lo_urdf, hi_urdf = self._urdf_bounds[i]
        lo = lo_urdf if lower is None else checks.finite_scalar("set_joint_bounds: lower", lower)
        hi = hi_urdf if upper is None else checks.finite_scalar("set_joint_bounds: upper", upper)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise InvalidInputError(f"set_joint_bounds({joint!r}): need finite lower <= upper, "
                                    f"got [{lo}, {hi}]")
        self._lim_lo[i] = lo  # in place: the kernel reads these arrays
        self._lim_hi[i] = hi

    # ----------------------------------------------------------------- loop
    def run(self, controller, duration: float, log=None,
            channels: Callable[[State], Mapping[str, np.ndarray]] | None = None,
            record_initial: bool = True) -> State:
        """Step under ``controller.command(t, state)`` for ``duration`` [s].

        Args:
            controller: Any object with ``command(t, state) -> tau (nv,)``; one that also has
                ``add_command(t, state, tau)`` (adds its effort into tau in place, as wbc's
                controllers do) is called that way, into one buffer zeroed every step.
            duration: Simulated time [s] (rounded to whole steps).
            log: Optional :class:`wbc.log.RunLog`; records (t, q, v, tau applied) at its
                decimation (``log.due()`` is asked once for the initial state and once per
                step, so rows fall on every ``decimation``-th step from the start). On
                :class:`SimulationDiverged` it keeps what was recorded and its
                ``meta["error"]`` holds the message.
            channels: Optional ``f(state) -> {name: array}`` of extra channels to record.
            record_initial: Record the initial state (with a zero effort) first.

        Returns:
            The final state.
        """
        duration = checks.finite_scalar("Simulator.run: duration [s]", duration, 0.0)
        steps = int(round(duration / self.options.dt))
        if not callable(getattr(controller, "command", None)):
            raise InvalidInputError(f"Simulator.run: controller must have a command(t, state) "
                                    f"method, got {type(controller).__name__}")
        state = self.state
        if log is not None and record_initial and len(log) == 0 and log.due():
            extra = channels(state) if channels is not None else {}
            log.record(state.t, state.q, state.v, np.zeros(self.model.nv), **extra)
        step, nv = self.step, self.model.nv
        add = getattr(controller, "add_command", None)
        tau = np.zeros(nv)  # the effort buffer a controller with add_command adds into
        try:
            for _ in range(steps):
                if add is not None:
                    tau.fill(0.0)
                    add(state.t, state, tau)
                    state = step(tau)
                else:
                    state = step(controller.command(state.t, state))
                if log is not None and log.due():
                    extra = channels(state) if channels is not None else {}
                    log.record(state.t, state.q, state.v, self._tau_applied, **extra)
        except SimulationDiverged as exc:
            if log is not None:
                log.meta["error"] = str(exc)
            raise
        return state
