"""What every IK solver shares: input validation, the per-call problem, checking and answers.

A solve call becomes a :class:`Problem`: the target, the tolerances, ``eps``, the seed, the mode
and one clock. Solvers run *attempts* on it (an attempt is one solver's iteration state: a
current configuration and what it has learnt). An attempt offers each converged iterate to the
problem, which checks it independently (full-model forward kinematics, joint limits and, when
the caller gives one, a validity test such as a collision check) before calling it a solution;
a refused iterate is not a solution, the attempt keeps searching (restarts). Several attempts
can share one problem, which is how :class:`~wbc.ik.racing.RacingIK` races its solvers.

Success criterion (TRAC-IK's, from KDL's ``Equal(twist, Twist::Zero(), eps)``): every component
of the error twist (see :mod:`wbc.ik.chain`), after the per-axis tolerances, is within ``eps``
(m for x, y, z; rad for rx, ry, rz).

Modes:
    ``"speed"``: return the first solution found.
    ``"distance"``: use the whole time budget and return the solution closest to ``q_seed``
        (Euclidean norm of the joint difference, continuous joints' differences wrapped).

Determinism: every random draw comes from ``np.random.default_rng((seed, stream))``. A speed-mode
solve that finishes within its budget is therefore reproducible (same inputs, same seed, same
answer); one that runs out of time, and every distance-mode solve, depends on how many
iterations fit in the budget, which varies with machine load. ``max_iterations`` gives a
reproducible budget instead.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError, UnknownNameError
from wbc.ik import _kernels as K
from wbc.ik.chain import Chain, as_pose, as_tolerances, get_chain
from wbc.ik.result import IKResult

MODES = ("speed", "distance")
_ZEROS6 = np.zeros(6)  # shared defaults (never written; writable for numba's sake)
_ONES6 = np.ones(6)
_perf_counter = time.perf_counter


class Problem:
    """The state of one solve call shared by the attempts that work on it (internal).

    Attributes:
        chain: The chain.
        R_t, p_t: Target rotation and position in the chain's base frame.
        RtT: R_t transposed (C-contiguous), as the kernels want it.
        bounds: Per-axis tolerances (6,), zeros when none.
        mask: 0 for free axes (infinite tolerance), 1 otherwise.
        eps: Convergence threshold per axis.
        q_seed: Seed, clamped into the limits.
        speed: True in speed mode.
        deadline: perf_counter() value at which the budget ends.
        max_iterations: Iteration cap (all attempts together).
    """

    def __init__(self, chain: Chain, R_t, p_t, q_seed, eps, bounds, mode, seed, deadline,
                 max_iterations, check_data, valid=None):
        self.chain = chain
        self.R_t = R_t
        self.p_t = p_t
        self.RtT = np.ascontiguousarray(R_t.T)
        self.bounds = bounds
        self.mask = _ONES6 if bounds is _ZEROS6 else np.where(np.isinf(bounds), 0.0, 1.0)
        self.eps = eps
        self.q_seed = q_seed
        self.speed = mode == "speed"
        self.seed = seed
        self.deadline = deadline
        self.max_iterations = max_iterations
        self.iterations = 0
        self.restarts = 0
        self.done = False  # a speed-mode solution exists
        self.solution: np.ndarray | None = None
        self.solution_solver = ""
        self.solution_distance = math.inf
        self.best_E = math.inf
        self.best_q: np.ndarray | None = None
        self.best_solver = ""
        self._check_data = check_data
        self.valid = valid
        self.refused = 0  # answers the validity test refused
        self._q_full = np.array(chain.q_full_neutral)
        self._solution_error: np.ndarray | None = None
        self._rngs: dict[int, np.random.Generator] = {}

    def rng(self, stream: int) -> np.random.Generator:
        """The random generator of one attempt (created on first use: most solves never need
        one)."""
        g = self._rngs.get(stream)
        if g is None:
            g = self._rngs[stream] = np.random.default_rng((self.seed, stream))
        return g

    def out_of_budget(self) -> bool:
        """True once the iteration cap or the wall-clock deadline is reached."""
        return self.iterations >= self.max_iterations or _perf_counter() > self.deadline

    def offer(self, q: np.ndarray, solver: str) -> bool:
        """Check a converged iterate; keep it if it is a solution (and, in distance mode, the
        closest to the seed so far). Returns True if it is a solution."""
        chain = self.chain
        qw = np.empty(chain.n)
        if not chain.wrap_within(q, qw):
            return False
        e = np.empty(6)
        if self._check(qw, e) > self.eps:
            return False
        if self.valid is not None and not self.valid(qw):
            self.refused += 1
            return False
        if self.speed:
            self.solution, self.solution_solver, self.done = qw, solver, True
            self._solution_error = e
            return True
        d = float(np.linalg.norm(chain.difference(qw, self.q_seed)))
        if d < self.solution_distance:
            self.solution, self.solution_solver, self.solution_distance = qw, solver, d
            self._solution_error = e
        return True

    def note(self, q: np.ndarray, E: float, solver: str) -> None:
        """Remember q if its (bounded) squared error E is the lowest seen."""
        if E < self.best_E:
            self.best_E = E
            self.best_q = np.array(q)
            self.best_solver = solver

    def _check(self, q: np.ndarray, e: np.ndarray) -> float:
        """Raw error twist of q into e by full-model forward kinematics; returns the largest
        component outside its tolerance."""
        chain, model, data = self.chain, self.chain.model, self._check_data
        K.to_full(q, chain._idx_q, chain._is_pair, self._q_full)
        pin.forwardKinematics(model, data, self._q_full)
        T_world_base = pin.updateFramePlacement(model, data, chain.base_frame_id)
        T = T_world_base.actInv(pin.updateFramePlacement(model, data, chain.tip_frame_id))
        return K.check_error(T.rotation, T.translation, self.RtT, self.p_t, self.bounds, e)

    def result(self, t0: float) -> IKResult:
        """The answer: the solution if any, else the best iterate (or the seed)."""
        if self.solution is not None and self._solution_error is not None:  # set together
            q, success, solver = self.solution, True, self.solution_solver
            e = self._solution_error
        else:
            q = self.q_seed if self.best_q is None else self.chain.wrap(self.best_q)
            success, solver = False, self.best_solver
            e = np.empty(6)
            self._check(q, e)
        e = np.where(np.abs(e) <= self.bounds, 0.0, e)
        q.flags.writeable = False
        return IKResult(
            success=success,
            q=q,
            error_pos_m=float(math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2)),
            error_rot_rad=float(math.sqrt(e[3] ** 2 + e[4] ** 2 + e[5] ** 2)),
            iterations=self.iterations,
            restarts=self.restarts,
            solve_time_s=_perf_counter() - t0,
            solver=solver,
        )


class Attempt(ABC):
    """One solver's iteration state on a problem."""

    name: str

    @abstractmethod
    def run(self, k: int) -> None:
        """Run up to k iterations; return early when the problem is done or out of budget."""


class IKSolver(ABC):
    """Base class of the IK solvers.

    Args:
        model_or_robot: A pinocchio Model, or an object with a ``.model`` (wbc Robot).
        base: Frame the target is expressed in (the chain's root), e.g. ``"torso_lift_link"``.
        tip: Frame to place, e.g. ``"gripper_link"``.

    Raises:
        UnknownNameError: A frame name is not in the model (the message lists the valid ones).
        ChainError: No joint between the frames, or an unsupported joint type.

    Not thread-safe: use one solver object per thread (:func:`wbc.ik.solve` does).
    """

    name = "solver"

    def __init__(self, model_or_robot: Any, base: str, tip: str):
        K.warm_up()
        self.chain = get_chain(model_or_robot, base, tip)
        self._fast_data = self.chain.fast_model.createData()
        self._check_data = self.chain.model.createData()

    @property
    def n(self) -> int:
        """Number of chain joints."""
        return self.chain.n

    def solve(self, T_base_target: Any, q_seed: Any = None, *, timeout: float = 0.005,
              eps: float = 1e-5, mode: str = "speed", tolerances: Any = None, seed: int = 0,
              max_iterations: int | None = None,
              valid: Callable[[np.ndarray], bool] | None = None) -> IKResult:
        """Find chain joint positions q that put the tip at ``T_base_target``.

        Args:
            T_base_target: Target pose of the tip in the chain's base frame: ``pin.SE3`` or a
                4x4 homogeneous matrix [m].
            q_seed: Initial guess (chain vector, length n); default: the middle of the limits
                (0 for continuous joints). Values outside the limits are clamped into them.
            timeout: Wall-clock budget of the call [s].
            eps: Convergence threshold on each error-twist component [m or rad].
            mode: ``"speed"`` (first solution) or ``"distance"`` (closest to q_seed within the
                budget).
            tolerances: Per-axis tolerances (x, y, z, rx, ry, rz) on the error twist in the
                target frame [m, rad]; a component within its tolerance counts as zero
                (TRAC-IK's bounds); ``inf`` frees an axis. Default: none.
            seed: Seed of the random restarts.
            max_iterations: Optional cap on the iterations (all solvers together).
            valid: Optional test of a converged chain q (e.g. "collision-free": a
                :class:`wbc.collision.CollisionChecker` behind it); an answer it refuses is not
                a solution.

        Returns:
            IKResult. An unreachable target is not an error: ``success`` is False and ``q`` is
            the best iterate.

        Raises:
            InvalidInputError: NaN or malformed pose, seed of the wrong length or not finite,
                non-positive timeout or eps, bad tolerances.
            UnknownNameError: Unknown mode.
        """
        t0 = _perf_counter()
        problem = self.prepare(T_base_target, q_seed, timeout=timeout, eps=eps, mode=mode,
                               tolerances=tolerances, seed=seed, max_iterations=max_iterations,
                               t0=t0, valid=valid)
        attempt = self.attempt(problem, 0)
        while not (problem.done or problem.out_of_budget()):
            attempt.run(1 << 30)
        return problem.result(t0)

    def prepare(self, T_base_target: Any, q_seed: Any, *, timeout: float, eps: float,
                mode: str, tolerances: Any, seed: int, max_iterations: int | None,
                t0: float, valid: Callable[[np.ndarray], bool] | None = None) -> Problem:
        """Validate the inputs of :meth:`solve` and build the problem."""
        chain = self.chain
        R_t, p_t = as_pose(T_base_target)
        if q_seed is None:
            q0 = chain.middle()
        else:
            q0 = chain.check_q(q_seed, "q_seed")
            np.clip(q0, chain.lower, chain.upper, out=q0)
        if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
            raise InvalidInputError(f"timeout must be a positive number of seconds, got {timeout}")
        if not (isinstance(eps, (int, float)) and math.isfinite(eps) and eps > 0):
            raise InvalidInputError(f"eps must be a positive number, got {eps}")
        if mode not in MODES:
            raise UnknownNameError("mode", str(mode), MODES)
        if max_iterations is None:
            max_iterations = 1 << 62
        elif not (isinstance(max_iterations, int) and max_iterations > 0):
            raise InvalidInputError(f"max_iterations must be a positive int, got {max_iterations}")
        bounds = _ZEROS6 if tolerances is None else as_tolerances(tolerances)
        if valid is not None and not callable(valid):
            raise InvalidInputError(f"valid must be a callable of the chain q, got {valid!r}")
        return Problem(chain, R_t, p_t, q0, float(eps), bounds, mode, int(seed), t0 + timeout,
                       max_iterations, self._check_data, valid)

    @abstractmethod
    def attempt(self, problem: Problem, stream: int) -> Attempt:
        """A fresh attempt of this solver on the problem, starting from ``problem.q_seed``;
        ``stream`` selects its random generator."""
