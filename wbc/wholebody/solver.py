"""The QP solver of the whole-body controllers: ProxQP, warm-started, infeasibility explained.

Problems have the form

    minimise    1/2 x^T H x + g^T x
    subject to  A x = b,   C x <= u

(:class:`QPProblem`: every inequality row named, so a failure can say which constraints
conflict).

Why ProxQP called directly rather than through qpsolvers: the problem keeps its size every
tick, so one ``proxqp.dense.QP`` is initialised once and then only updated and warm-started
from the previous tick's primal-dual solution; ``qpsolvers.solve_qp`` builds a new solver (and
converts the matrices) at every call, which costs more than the solve itself at these sizes
(12 to 24 variables, 50 to 80 constraints).

Infeasibility: when ProxQP reports the constraints primal infeasible (a base driven beyond its
speed limit that cannot brake in one period, say), an elastic problem finds the smallest
violations ``s >= 0`` of ``C x <= u + s`` with the exact (L1) penalty ``w sum(s)``, ``w = 1e4``
(larger than any multiplier here, so a feasible problem keeps s = 0 and an infeasible one
violates only rows in conflict); the rows in conflict are those whose multipliers reach w (the
violated rows and the rows they are violated for). ``on_infeasible="raise"`` raises
:class:`wbc.errors.InfeasibleQPError` naming them; ``"slack"`` returns the elastic solution
(the smallest total violation) and records a :class:`QPEvent` in :attr:`ProxQPSolver.events`.
Equalities stay hard.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from proxsuite import proxqp

from wbc.errors import InfeasibleQPError, InvalidInputError
from wbc.wholebody.options import INFEASIBLE_MODES

__all__ = ["ProxQPSolver", "QPEvent", "QPProblem"]

_SLACK_WEIGHT = 1e4
_BIG = 1e20  # ProxQP's "no bound"


@dataclass(frozen=True)
class QPProblem:
    """One tick's QP (module docstring).

    Attributes:
        H: (n, n) Hessian.
        g: (n,) linear term.
        C: (m, n) inequality matrix, ``C x <= u``.
        u: (m,) bounds.
        rows: Name of each inequality.
        A: (p, n) equality matrix (p = 0 without equalities).
        b: (p,) equality right-hand side.
        columns: Which entries of nu the first variables are (for the controllers' maps).
        n_nu: Size of nu.
    """

    H: np.ndarray
    g: np.ndarray
    C: np.ndarray
    u: np.ndarray
    rows: tuple[str, ...]
    A: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    b: np.ndarray = field(default_factory=lambda: np.zeros(0))
    columns: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    n_nu: int = 0

    def violations(self, x: np.ndarray, tol: float = 1e-6) -> tuple[str, ...]:
        """Names of the rows with ``C x > u + tol``."""
        return tuple(self.rows[i] for i in np.flatnonzero(self.C @ x > self.u + tol))


@dataclass(frozen=True)
class QPEvent:
    """A tick whose QP was infeasible and was solved with slack.

    Attributes:
        t: Time of the tick [s].
        rows: The constraints in conflict.
        max_violation: Largest violation ``max(C x - u)`` [unit of the row].
    """

    t: float
    rows: tuple[str, ...]
    max_violation: float


class ProxQPSolver:
    """Solve a sequence of same-shaped QPs with ProxQP (module docstring).

    Args:
        on_infeasible: ``"raise"`` or ``"slack"``.
        eps_abs: ProxQP's absolute tolerance.

    Attributes:
        events: :class:`QPEvent` of every tick solved with slack.
        iterations: ProxQP's iteration count at the last solve.
    """

    def __init__(self, on_infeasible: str = "raise", eps_abs: float = 1e-7):
        if on_infeasible not in INFEASIBLE_MODES:
            raise InvalidInputError(f"on_infeasible: expected one of "
                                    f"{', '.join(INFEASIBLE_MODES)}, got {on_infeasible!r}")
        self.on_infeasible = on_infeasible
        self.eps_abs = float(eps_abs)
        self.events: list[QPEvent] = []
        self.iterations = 0
        self._qp: proxqp.dense.QP | None = None
        self._C: np.ndarray | None = None  # the C the solver holds
        self._lower = np.zeros(0)

    def solve(self, p: QPProblem, t: float = 0.0) -> np.ndarray:
        """The minimiser x (n,).

        Raises:
            InfeasibleQPError: The constraints contradict each other and ``on_infeasible`` is
                ``"raise"`` (the message and ``rows`` name the conflicting constraints).
        """
        x = self._solve(p)
        return self._elastic(p, t) if x is None else x

    def _new_qp(self, n: int, n_eq: int, m: int) -> proxqp.dense.QP:
        qp = proxqp.dense.QP(n, n_eq, m)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        # ProxQP's default infeasibility threshold (1e-4) misfires on the nearly parallel
        # bounds of a velocity and an acceleration limit on the same entry: be strict.
        qp.settings.eps_primal_inf = 1e-9
        qp.settings.eps_dual_inf = 1e-9
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        return qp

    def _solve(self, p: QPProblem) -> np.ndarray | None:
        n, m, n_eq = p.H.shape[0], p.C.shape[0], p.A.shape[0]
        A, b = (p.A, p.b) if n_eq else (None, None)
        if self._lower.shape[0] != m:
            self._lower = np.full(m, -_BIG)
        lower = self._lower
        qp = self._qp
        solved = proxqp.QPSolverOutput.PROXQP_SOLVED
        if qp is not None and not (qp.model.dim == n and qp.model.n_in == m
                                   and qp.model.n_eq == n_eq):
            qp = None  # another shape: no warm start
        if qp is not None:
            # Only what changed: a C that is the last tick's object is left out (and with it
            # the lower bounds, which never change).
            same_C = p.C is self._C
            qp.update(H=p.H, g=p.g, A=A, b=b, C=None if same_C else p.C,
                      l=None if same_C else lower, u=p.u)
            qp.solve()
        if qp is None or qp.results.info.status != solved:
            # A warm start can mislead ProxQP's infeasibility test: retry from scratch.
            qp = self._new_qp(n, n_eq, m)
            qp.init(p.H, p.g, A, b, p.C, lower, p.u)
            qp.solve()
        self.iterations = int(qp.results.info.iter)
        if qp.results.info.status != solved:
            self._qp = None  # a failed solve spoils the warm start
            return None
        self._qp, self._C = qp, p.C
        return np.array(qp.results.x)

    def _elastic(self, p: QPProblem, t: float) -> np.ndarray:
        """Solve the elastic problem: min objective + w sum(s), C x - s <= u, s >= 0."""
        n, m, n_eq = p.H.shape[0], p.C.shape[0], p.A.shape[0]
        H = np.zeros((n + m, n + m))
        H[:n, :n] = p.H
        H[n:, n:] = 1e-9 * np.eye(m)  # conditioning only
        g = np.r_[p.g, np.full(m, _SLACK_WEIGHT)]
        C = np.block([[p.C, -np.eye(m)], [np.zeros((m, n)), -np.eye(m)]])
        u = np.r_[p.u, np.zeros(m)]
        A, b = (np.hstack([p.A, np.zeros((n_eq, m))]), p.b) if n_eq else (None, None)
        qp = self._new_qp(n + m, n_eq, 2 * m)
        qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
        qp.init(H, g, A, b, C, np.full(2 * m, -_BIG), u)
        qp.solve()
        x = np.array(qp.results.x[:n])
        worst = float(np.max(p.C @ x - p.u, initial=0.0))
        if worst <= 1e-6:  # the elastic problem met every constraint: ProxQP had only stalled
            return x
        z = np.array(qp.results.z[:m])
        rows = tuple(p.rows[i] for i in np.flatnonzero(z >= 0.5 * _SLACK_WEIGHT))
        if self.on_infeasible == "raise":
            raise InfeasibleQPError(
                f"whole-body QP infeasible at t = {t:.3f} s: these constraints cannot all hold: "
                f"{', '.join(rows)} (largest violation {worst:.3g}); relax them or set "
                "on_infeasible: slack", rows=rows, problem=p)
        self.events.append(QPEvent(t=t, rows=rows, max_violation=worst))
        return x
