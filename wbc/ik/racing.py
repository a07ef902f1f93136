"""Racing IK: the pseudoinverse and the SQP solver on one target, first valid answer wins.

TRAC-IK (Beeson & Ames, "TRAC-IK: An open-source library for improved solving of generic inverse
kinematics", Humanoids 2015) runs KDL-RR and an SQP solver in two threads and takes the first
answer. Here the two run interleaved in one thread on one clock: the pseudoinverse solver alone
for its first ``pi_lead`` iterations, then round-robin, ``pi_burst`` pseudoinverse iterations,
then ``sqp_burst`` SQP iterations, and so on. The SQP attempt starts from the seed when it joins.

Why interleaving, not threads: Pinocchio's and ProxQP's Python calls hold the GIL (two threads
doing twice the work of one took 2.7x and 2.0x its time: no parallelism), so Python threads would
only take turns, at the interpreter's switch interval (5 ms by default: the whole budget), and
starting and joining a thread costs ~100 us, twice a median solve. Interleaving costs nothing,
needs no second core (the target machine has two, shared) and is deterministic: a speed-mode
answer found before the timeout depends only on the inputs and the seed.

Why this schedule (measured with ``wbc bench ik``, 10,000 targets, Fetch arm and Panda): a
pseudoinverse iteration costs ~5 us, an SQP iteration 20-60 us (ProxQP), the pseudoinverse
solves the median target in ~9 iterations, and on these arms the SQP rarely finishes a target the
pseudoinverse has not (the clamping active set already handles the joint limits that hurt KDL).
Giving the SQP turns from the start (``pi_lead=0, pi_burst=12``) cost both success rate and time,
so by default it only joins targets the pseudoinverse has not solved in 200 iterations (~1 ms).

Modes: ``"speed"`` returns the first solution found by either solver; ``"distance"`` runs both
for the whole budget and returns the solution closest to ``q_seed``.
"""

from __future__ import annotations

import threading
from typing import Any

from wbc.errors import InvalidInputError
from wbc.ik.base import IKSolver, Problem, _perf_counter
from wbc.ik.chain import get_chain
from wbc.ik.pseudoinverse import PseudoinverseIK, PseudoinverseOptions
from wbc.ik.result import IKResult
from wbc.ik.sqp import SQPIK, SQPOptions


class RacingIK(IKSolver):
    """Pseudoinverse and SQP IK interleaved on one clock; the first solution wins.

    Args:
        model_or_robot: A pinocchio Model, or an object with a ``.model`` (wbc Robot).
        base: Frame the target is expressed in, e.g. ``"torso_lift_link"``.
        tip: Frame to place, e.g. ``"gripper_link"``.
        pi_lead: Pseudoinverse iterations before the SQP solver joins (>= 0).
        pi_burst: Pseudoinverse iterations per round (>= 1).
        sqp_burst: SQP iterations per round (>= 0; 0 runs the pseudoinverse alone).
        pi_options: :class:`PseudoinverseOptions`.
        sqp_options: :class:`SQPOptions`.

    The result's ``solver`` names the solver that found the answer.
    """

    name = "racing"

    def __init__(self, model_or_robot, base: str, tip: str, *, pi_lead: int = 200,
                 pi_burst: int = 20, sqp_burst: int = 1,
                 pi_options: PseudoinverseOptions | None = None,
                 sqp_options: SQPOptions | None = None):
        super().__init__(model_or_robot, base, tip)
        if not (isinstance(pi_lead, int) and pi_lead >= 0):
            raise InvalidInputError(f"pi_lead must be an int >= 0, got {pi_lead}")
        if not (isinstance(pi_burst, int) and pi_burst >= 1):
            raise InvalidInputError(f"pi_burst must be an int >= 1, got {pi_burst}")
        if not (isinstance(sqp_burst, int) and sqp_burst >= 0):
            raise InvalidInputError(f"sqp_burst must be an int >= 0, got {sqp_burst}")
        self.pi_lead = pi_lead
        self.pi_burst = pi_burst
        self.sqp_burst = sqp_burst
        self.pseudoinverse = PseudoinverseIK(model_or_robot, base, tip, pi_options)
        self.sqp = SQPIK(model_or_robot, base, tip, sqp_options)

    def attempt(self, problem: Problem, stream: int):
        """A pseudoinverse attempt (the faster one alone; :meth:`solve` races both)."""
        return self.pseudoinverse.attempt(problem, stream)

    def solve(self, T_base_target: Any, q_seed: Any = None, *, timeout: float = 0.005,
              eps: float = 1e-5, mode: str = "speed", tolerances: Any = None, seed: int = 0,
              max_iterations: int | None = None, valid=None) -> IKResult:
        """Race both solvers on one target; arguments and result as :meth:`IKSolver.solve`
        (``valid`` refuses answers of either solver: the race checks every answer at one
        place, :meth:`Problem.offer`)."""
        t0 = _perf_counter()
        problem = self.prepare(T_base_target, q_seed, timeout=timeout, eps=eps, mode=mode,
                               tolerances=tolerances, seed=seed, max_iterations=max_iterations,
                               t0=t0, valid=valid)
        pi = self.pseudoinverse.attempt(problem, 0)
        if self.pi_lead:
            pi.run(self.pi_lead)
            if problem.done or problem.out_of_budget():
                return problem.result(t0)
        sqp = self.sqp.attempt(problem, 1) if self.sqp_burst else None
        while True:
            pi.run(self.pi_burst)
            if problem.done or problem.out_of_budget():
                break
            if sqp is not None:
                sqp.run(self.sqp_burst)
                if problem.done or problem.out_of_budget():
                    break
        return problem.result(t0)


_SOLVERS: dict[tuple, RacingIK] = {}
_SOLVERS_LOCK = threading.Lock()


def solve(model_or_robot: Any, base: str, tip: str, T_base_target: Any, q_seed: Any = None, *,
          timeout: float = 0.005, eps: float = 1e-5, mode: str = "speed",
          tolerances: Any = None, seed: int = 0, max_iterations: int | None = None,
          valid=None) -> IKResult:
    """Inverse kinematics of the chain base -> tip with the default solver (:class:`RacingIK`).

    Args:
        model_or_robot: A pinocchio Model, or an object with a ``.model`` (wbc Robot).
        base: Frame the target is expressed in (e.g. ``"torso_lift_link"``).
        tip: Frame to place (e.g. ``"gripper_link"``).
        T_base_target: Target pose of the tip in the base frame (``pin.SE3`` or 4x4) [m].
        q_seed: Initial guess, chain vector; default the middle of the limits.
        timeout: Wall-clock budget [s] (default 5 ms, TRAC-IK's).
        eps: Per-axis convergence threshold on the error twist [m or rad].
        mode: ``"speed"`` or ``"distance"``.
        tolerances: Per-axis tolerances (x, y, z, rx, ry, rz) in the target frame [m, rad];
            ``inf`` frees an axis.
        seed: Seed of the random restarts.
        max_iterations: Optional iteration budget (both solvers' iterations together). With a
            generous ``timeout`` it makes the answer independent of the machine's speed: the
            same inputs and seed give the same result, as a simulated run needs.
        valid: Optional test of a converged chain q (a collision check); refused answers are
            not solutions.

    Returns:
        IKResult (``success=False`` with the best iterate when the target is not reached).

    The solver object is built once per (model, base, tip, thread) and reused.
    """
    chain = get_chain(model_or_robot, base, tip)
    key = (id(chain.model), base, tip, threading.get_ident())
    solver = _SOLVERS.get(key)
    if solver is None or solver.chain is not chain:
        solver = RacingIK(chain.model, base, tip)
        with _SOLVERS_LOCK:
            _SOLVERS[key] = solver
            if len(_SOLVERS) > 64:
                _SOLVERS.pop(next(iter(_SOLVERS)))
    return solver.solve(T_base_target, q_seed, timeout=timeout, eps=eps, mode=mode,
                        tolerances=tolerances, seed=seed, max_iterations=max_iterations,
                        valid=valid)
