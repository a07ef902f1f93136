"""Damped-pseudoinverse (Levenberg-Marquardt) IK with joint limits and random restarts.

Each iteration, at the candidate q (forward kinematics and the LOCAL_WORLD_ALIGNED Jacobian by
Pinocchio on the chain's fast model, the rest in one compiled kernel):

1. e = error twist in the target frame (see :mod:`wbc.ik.chain`), components within their
   tolerance set to 0; converged when max |e_i| <= eps.
2. Accept q if E = |e|^2 fell, else reject it and raise the damping (step from the last
   accepted iterate again). Damping lam = lam0 * E + lam_bias on acceptance (Sugihara 2011,
   "Solvability-unconcerned inverse kinematics by the Levenberg-Marquardt method"),
   lam *= lam_up on rejection.
3. Step: dq = Jt^T (Jt Jt^T + lam I)^-1 (-e), Jt = de/dq exact (inverse right Jacobian of SO(3)
   for the rotation rows, free axes' rows zeroed). Joints whose step leaves the limits are
   clamped at the limit and the step re-solved for the others (a clamping active set), so a
   joint resting on its limit does not stall the rest.
4. Local minimum: if E has not fallen below rho * (its value stall_window iterations ago),
   restart from a configuration drawn uniformly within the limits (KDL-RR, as in TRAC-IK),
   until the time budget ends.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError
from wbc.ik import _kernels as K
from wbc.ik.base import Attempt, IKSolver, Problem

_LWA = pin.LOCAL_WORLD_ALIGNED
_perf_counter = time.perf_counter


@dataclass(frozen=True)
class PseudoinverseOptions:
    """Tuning of :class:`PseudoinverseIK` (defaults tuned on the Fetch arm, 7 joints).

    Attributes:
        lam0: Damping per unit squared error, lam = lam0 E + lam_bias [1/(m^2 or rad^2)].
        lam_bias: Damping floor, keeps steps bounded at singularities.
        lam_up: Damping growth factor after a rejected step (> 1).
        stall_window: Iterations over which E must fall by the factor rho, else restart.
        rho: Required decrease factor of E over the window, in (0, 1].
    """

    lam0: float = 1e-2
    lam_bias: float = 1e-8
    lam_up: float = 10.0
    stall_window: int = 4
    rho: float = 0.9

    def __post_init__(self) -> None:
        if not (self.lam0 >= 0 and self.lam_bias > 0):
            raise InvalidInputError("lam0 must be >= 0 and lam_bias > 0")
        if not self.lam_up > 1:
            raise InvalidInputError(f"lam_up must be > 1, got {self.lam_up}")
        if not (isinstance(self.stall_window, int) and self.stall_window >= 1):
            raise InvalidInputError(f"stall_window must be an int >= 1, got {self.stall_window}")
        if not 0 < self.rho <= 1:
            raise InvalidInputError(f"rho must be in (0, 1], got {self.rho}")


class PseudoinverseIK(IKSolver):
    """Levenberg-Marquardt IK with clamped joint limits and random restarts (KDL-RR style).

    Args:
        model_or_robot: A pinocchio Model, or an object with a ``.model`` (wbc Robot).
        base: Frame the target is expressed in, e.g. ``"torso_lift_link"``.
        tip: Frame to place, e.g. ``"gripper_link"``.
        options: :class:`PseudoinverseOptions`.

    Example:
        >>> ik = PseudoinverseIK(robot, "torso_lift_link", "gripper_link")
        >>> result = ik.solve(T_torso_goal, timeout=0.005)
    """

    name = "pseudoinverse"

    def __init__(self, model_or_robot, base: str, tip: str,
                 options: PseudoinverseOptions | None = None):
        super().__init__(model_or_robot, base, tip)
        self.options = PseudoinverseOptions() if options is None else options
        o = self.options
        self._params = np.array([o.lam0, o.lam_bias, o.lam_up, float(o.stall_window), o.rho, 0.0])

    def attempt(self, problem: Problem, stream: int) -> _PseudoinverseAttempt:
        """A Levenberg-Marquardt attempt from ``problem.q_seed``; ``stream`` selects its
        random generator."""
        return _PseudoinverseAttempt(self, problem, stream)


class _PseudoinverseAttempt(Attempt):
    name = PseudoinverseIK.name

    def __init__(self, solver: PseudoinverseIK, problem: Problem, stream: int):
        chain = problem.chain
        params = solver._params.copy()
        params[K.P_EPS] = problem.eps
        self.cfg = K.pack_config(problem.RtT, problem.p_t, problem.bounds, problem.mask,
                                 chain.kernel_lower, chain.kernel_upper, params)
        self.st = np.empty(K.state_size(chain.n))
        K.reset_state(self.st)
        self.q = problem.q_seed.copy()
        self.problem = problem
        self.stream = stream
        self.model = chain.fast_model
        self.data = solver._fast_data
        self.tip = chain.fast_tip_id
        self._acc = slice(K.S_HEAD, K.S_HEAD + chain.n)

    def _restart(self) -> None:
        p = self.problem
        self.q = p.chain.random(p.rng(self.stream))
        K.reset_state(self.st)
        p.restarts += 1

    def run(self, k: int) -> None:
        p = self.problem
        model, data, tip, cfg, st = self.model, self.data, self.tip, self.cfg, self.st
        jacobian, placement, iterate = pin.computeFrameJacobian, pin.updateFramePlacement, \
            K.pi_iterate
        q = self.q
        deadline = p.deadline
        for _ in range(k):
            J = jacobian(model, data, q, tip, _LWA)
            T = placement(model, data, tip)
            code = iterate(J, T.rotation, T.translation, q, cfg, st)
            p.iterations += 1
            if code == K.CONVERGED:
                p.note(q, 0.0, self.name)
                if p.offer(q, self.name) and p.speed:
                    return
                self._restart()
                q = self.q
            elif code == K.STALLED:
                p.note(st[self._acc], st[K.S_BEST], self.name)
                self._restart()
                q = self.q
            if _perf_counter() > deadline or p.iterations >= p.max_iterations:
                break
        p.note(st[self._acc], st[K.S_BEST], self.name)
