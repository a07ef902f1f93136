"""Sequential-QP IK: a trust-region Gauss-Newton step per iteration, solved by ProxQP.

Each iteration linearises the error twist e(q) (target frame, see :mod:`wbc.ik.chain`) at the
accepted iterate q and solves the box-constrained QP

    min_dq  1/2 |e + Jt dq|^2 + 1/2 mu |dq|^2 + 1/2 w |N (q - q_seed + dq)|^2
    s.t.    max(lower - q, -Delta) <= dq <= min(upper - q, Delta)

with ProxQP (``proxsuite.proxqp.dense.QP`` with box constraints; one QP object per solver,
initialised once and updated every iteration). ``w`` is 0 in speed mode and
``distance_weight`` in distance mode, where N projects onto the null space of Jt so that the pull
toward the seed uses only the redundancy. The trust radius Delta follows the ratio of the actual
to the predicted decrease of E = |e|^2 (shrink by 4 below 0.25, double above 0.75 when the step
reached the boundary); a step is accepted when E falls. When Delta collapses or E stalls, the
solver restarts from a random configuration within the limits.

Joint limits are hard constraints of every QP, so the iterates never leave them (unlike the
pseudoinverse solver, which clamps).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from wbc.errors import InvalidInputError
from wbc.ik import _kernels as K
from wbc.ik.base import Attempt, IKSolver, Problem

_LWA = pin.LOCAL_WORLD_ALIGNED
_perf_counter = time.perf_counter
_INITIAL_GUESS = {
    "equality": proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS,
    "warm": proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT,
}


@dataclass(frozen=True)
class SQPOptions:
    """Tuning of :class:`SQPIK`.

    Attributes:
        mu: Levenberg regularisation floor of the QP Hessian (> 0).
        mu_error: Error-dependent part of the regularisation: mu + mu_error |e|^2 (>= 0).
        distance_weight: Weight w of the pull toward the seed in distance mode (>= 0).
        trust_radius: Initial half-width Delta of the step box [rad or m].
        max_trust_radius: Largest Delta.
        min_trust_radius: Restart when Delta falls below this.
        stall_window: Iterations over which E must fall by the factor rho, else restart.
        rho: Required decrease factor of E over the window, in (0, 1].
        qp_eps_abs, qp_eps_rel: ProxQP's absolute and relative stopping tolerances.
        qp_max_iter: ProxQP's cap on outer iterations per QP; inner iterations are capped at 20
            (an unfinished QP still gives a step, which the trust region judges: ProxQP can
            take thousands of inner iterations on a nearly degenerate box).
        initial_guess: ProxQP's starting point for each QP: ``"equality"`` (the unconstrained
            minimiser, measured faster here) or ``"warm"`` (the previous QP's solution).
    """

    mu: float = 1e-6
    mu_error: float = 1e-1
    distance_weight: float = 0.1
    trust_radius: float = 0.5
    max_trust_radius: float = 1.0
    min_trust_radius: float = 1e-4
    stall_window: int = 6
    rho: float = 0.9
    qp_eps_abs: float = 1e-10
    qp_eps_rel: float = 1e-3
    qp_max_iter: int = 30
    initial_guess: str = "equality"

    def __post_init__(self) -> None:
        if not self.mu > 0:
            raise InvalidInputError(f"mu must be > 0, got {self.mu}")
        if not self.mu_error >= 0:
            raise InvalidInputError(f"mu_error must be >= 0, got {self.mu_error}")
        if not self.distance_weight >= 0:
            raise InvalidInputError(f"distance_weight must be >= 0, got {self.distance_weight}")
        if not 0 < self.min_trust_radius <= self.trust_radius <= self.max_trust_radius:
            raise InvalidInputError(
                "need 0 < min_trust_radius <= trust_radius <= max_trust_radius"
            )
        if not (isinstance(self.stall_window, int) and self.stall_window >= 1):
            raise InvalidInputError(f"stall_window must be an int >= 1, got {self.stall_window}")
        if not 0 < self.rho <= 1:
            raise InvalidInputError(f"rho must be in (0, 1], got {self.rho}")
        if self.initial_guess not in _INITIAL_GUESS:
            raise InvalidInputError(
                f"initial_guess must be one of {sorted(_INITIAL_GUESS)}, got {self.initial_guess!r}"
            )


class SQPIK(IKSolver):
    """Trust-region SQP IK on ProxQP with the joint limits as box constraints.

    Args:
        model_or_robot: A pinocchio Model, or an object with a ``.model`` (wbc Robot).
        base: Frame the target is expressed in, e.g. ``"torso_lift_link"``.
        tip: Frame to place, e.g. ``"gripper_link"``.
        options: :class:`SQPOptions`.
    """

    name = "sqp"

    def __init__(self, model_or_robot, base: str, tip: str, options: SQPOptions | None = None):
        super().__init__(model_or_robot, base, tip)
        self.options = o = SQPOptions() if options is None else options
        n = self.chain.n
        qp = proxqp.dense.QP(n, 0, 0, box_constraints=True)
        qp.init(H=np.eye(n), g=np.zeros(n), l_box=-np.ones(n), u_box=np.ones(n))
        qp.settings.eps_abs = o.qp_eps_abs
        qp.settings.eps_rel = o.qp_eps_rel
        qp.settings.verbose = False
        qp.settings.max_iter = o.qp_max_iter
        qp.settings.max_iter_in = 20
        # ProxQP crashes when asked to warm start from a result it does not have yet: solve
        # once before choosing the initial guess.
        qp.solve()
        qp.settings.initial_guess = _INITIAL_GUESS[o.initial_guess]
        self.qp = qp

    def attempt(self, problem: Problem, stream: int) -> _SQPAttempt:
        """An SQP attempt from ``problem.q_seed``; ``stream`` selects its random generator."""
        return _SQPAttempt(self, problem, stream)


class _SQPAttempt(Attempt):
    name = SQPIK.name

    def __init__(self, solver: SQPIK, problem: Problem, stream: int):
        chain = problem.chain
        n = chain.n
        o = solver.options
        self.o = o
        self.problem = problem
        self.stream = stream
        self.solver = solver
        self.model = chain.fast_model
        self.data = solver._fast_data
        self.tip = chain.fast_tip_id
        self.cfg = K.pack_config(problem.RtT, problem.p_t, problem.bounds, problem.mask,
                                 chain.kernel_lower, chain.kernel_upper, np.zeros(K.N_PARAMS))
        self.w = 0.0 if problem.speed else o.distance_weight
        self.d = np.zeros(n)
        self.cand = (np.empty(6), np.empty((6, n)), np.empty((n, n)), np.empty(n))
        self.acc = (np.empty(6), np.empty((6, n)), np.empty((n, n)), np.empty(n))
        self.q = problem.q_seed.copy()
        self.dq = np.empty(n)
        self.lb = np.empty(n)
        self.ub = np.empty(n)
        self.qp_solves = 0
        self._reset()

    def _reset(self) -> None:
        self.q_acc: np.ndarray | None = None  # the accepted iterate (None: just restarted)
        self.E_acc = math.inf
        self.delta = self.o.trust_radius
        self.pred = 0.0
        self.step = 0.0
        self.count = 0
        self.ref = math.inf

    def _restart(self) -> None:
        p = self.problem
        self.q = p.chain.random(p.rng(self.stream))
        self._reset()
        p.restarts += 1

    def run(self, k: int) -> None:
        p, o = self.problem, self.o
        chain = p.chain
        model, data, tip, cfg = self.model, self.data, self.tip, self.cfg
        qp = self.solver.qp
        lo, hi = chain.kernel_lower, chain.kernel_upper
        distance = self.w > 0.0
        for _ in range(k):
            q = self.q
            J = pin.computeFrameJacobian(model, data, q, tip, _LWA)
            T = pin.updateFramePlacement(model, data, tip)
            if distance:
                self.d = chain.difference(q, p.q_seed)
            e, Jt, H, g = self.cand
            emax, E = K.qp_terms(J, T.rotation, T.translation, q, cfg, self.d, self.w, o.mu,
                                 o.mu_error, e, Jt, H, g)
            p.iterations += 1
            if emax <= p.eps:
                p.note(q, 0.0, self.name)
                if p.offer(q, self.name) and p.speed:
                    return
                self._restart()
            else:
                if self._update(q, E):
                    self._restart()
            if _perf_counter() > p.deadline or p.iterations >= p.max_iterations:
                break
            if self.q_acc is None:  # just restarted: evaluate the new start first
                continue
            # QP at the accepted iterate; when the unconstrained minimiser lies in the box it is
            # the QP's solution, and ProxQP is only asked when a bound is active.
            e_a, Jt_a, H_a, g_a = self.acc
            dq, lb, ub = self.dq, self.lb, self.ub
            if not K.trust_box_step(H_a, g_a, self.q_acc, lo, hi, self.delta, lb, ub, dq):
                qp.update(H=H_a, g=g_a, l_box=lb, u_box=ub, update_preconditioner=False)
                qp.solve()
                dq = qp.results.x
                if not np.all(np.isfinite(dq)):
                    self._restart()
                    continue
                self.qp_solves += 1
            self.pred, self.step = K.predicted_decrease(e_a, Jt_a, dq, self.E_acc)
            self.q = self.q_acc + dq
        if self.q_acc is not None:
            p.note(self.q_acc, self.E_acc, self.name)

    def _update(self, q: np.ndarray, E: float) -> bool:
        """Trust-region bookkeeping after evaluating the candidate q; True means restart."""
        o = self.o
        if self.q_acc is None:
            accept = True
        else:
            ratio = (self.E_acc - E) / self.pred if self.pred > 0.0 else -1.0
            if ratio < 0.25:
                self.delta = 0.25 * min(self.delta, max(self.step, o.min_trust_radius))
            elif ratio > 0.75 and self.step >= 0.99 * self.delta:
                self.delta = min(2.0 * self.delta, o.max_trust_radius)
            accept = E < self.E_acc
        if accept:
            self.cand, self.acc = self.acc, self.cand
            self.q_acc = q.copy()
            self.E_acc = E
        q_acc = self.q_acc
        assert q_acc is not None  # the first candidate after a restart is always accepted
        self.count += 1
        if self.count >= o.stall_window:
            if self.E_acc > o.rho * self.ref:
                self.problem.note(q_acc, self.E_acc, self.name)
                return True
            self.ref = self.E_acc
            self.count = 0
        if self.delta < o.min_trust_radius:
            self.problem.note(q_acc, self.E_acc, self.name)
            return True
        return False
