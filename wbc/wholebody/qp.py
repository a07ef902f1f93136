"""The velocity-level whole-body QP: tasks and limits -> one quadratic program in nu.

With the tasks' weighted least-squares terms ``||A_k nu - b_k||^2`` (:meth:`Task.residual`), a
small regularisation and the limits' inequalities ``G_l nu <= h_l``:

    minimise    1/2 nu^T H nu + g^T nu,   H = sum_k A_k^T A_k + lambda I,   g = -sum_k A_k^T b_k
    subject to  C nu <= u,                C = [G_l], u = [h_l]

over the ACTIVE entries of nu (the others, e.g. joints another controller drives, are zero).
:meth:`VelocityQP.build` returns the problem (:class:`QPProblem`, to inspect), apart from
:meth:`VelocityQP.solve`.

Solver: ProxQP (proxsuite), called directly rather than through qpsolvers. The problem keeps its
size every tick, so one ``proxqp.dense.QP`` is initialised once and then only updated and
warm-started from the previous tick's primal-dual solution; ``qpsolvers.solve_qp`` would build
a new solver (and convert the matrices) at every call, which costs more than the solve itself
at these sizes (about 20 variables, 50 constraints).

Infeasibility: when ProxQP reports the constraints primal infeasible (a base driven beyond its
speed limit that cannot brake in one period, say), an elastic problem finds the smallest
violations ``s >= 0`` of ``C nu <= u + s`` with the exact (L1) penalty ``w sum(s)``, ``w = 1e4``
(larger than any multiplier here, so a feasible problem keeps s = 0 and an infeasible one
violates only the rows in conflict). The rows in conflict are those whose multipliers reach w:
the violated rows and the rows they are violated for. ``on_infeasible="raise"`` raises
:class:`wbc.errors.InfeasibleQPError` naming them; ``"slack"`` returns the elastic solution
(the smallest total violation) and records the event in :attr:`VelocityQP.events`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from proxsuite import proxqp

from wbc.configuration import Configuration
from wbc.errors import InfeasibleQPError, InvalidInputError
from wbc.wholebody.limits.limit import Limit
from wbc.wholebody.options import INFEASIBLE_MODES
from wbc.wholebody.tasks.task import Task

__all__ = ["QPEvent", "QPProblem", "VelocityQP"]

_SLACK_WEIGHT = 1e4
_BIG = 1e20  # ProxQP's "no bound"


@dataclass(frozen=True)
class QPProblem:
    """One tick's QP over the active entries x = nu[columns] (module docstring).

    Attributes:
        H: (n, n) Hessian.
        g: (n,) linear term.
        C: (m, n) inequality matrix, ``C x <= u``.
        u: (m,) bounds.
        columns: Indices of the active entries in nu.
        rows: Name of each inequality.
        n_nu: Size of nu.
    """

    H: np.ndarray
    g: np.ndarray
    C: np.ndarray
    u: np.ndarray
    columns: np.ndarray
    rows: tuple[str, ...]
    n_nu: int

    def violations(self, x: np.ndarray, tol: float = 1e-6) -> tuple[str, ...]:
        """Names of the rows with ``C x > u + tol``."""
        return tuple(self.rows[i] for i in np.flatnonzero(self.C @ x > self.u + tol))


@dataclass(frozen=True)
class QPEvent:
    """A tick whose QP was infeasible and was solved with slack.

    Attributes:
        t: Time of the tick [s] (as given to :meth:`VelocityQP.solve`).
        rows: The constraints the elastic solution violates.
        max_violation: Largest violation ``max(C x - u)`` [unit of the row].
    """

    t: float
    rows: tuple[str, ...]
    max_violation: float


class VelocityQP:
    """Build and solve the velocity-level QP of a set of tasks and limits.

    Args:
        tasks: The tasks.
        limits: The limits.
        n_nu: Size of nu.
        columns: Active entries of nu (default all).
        regularization: lambda of ``lambda ||nu||^2`` [cost s^2], > 0.
        on_infeasible: ``"raise"`` or ``"slack"`` (module docstring).
        eps_abs: ProxQP's absolute tolerance.

    Attributes:
        events: :class:`QPEvent` of every tick solved with slack.
        iterations: ProxQP's iteration count at the last solve.
    """

    def __init__(self, tasks: Sequence[Task], limits: Sequence[Limit], n_nu: int,
                 columns: Sequence[int] | None = None, regularization: float = 1e-6,
                 on_infeasible: str = "raise", eps_abs: float = 1e-7):
        if on_infeasible not in INFEASIBLE_MODES:
            raise InvalidInputError(f"VelocityQP.on_infeasible: expected one of "
                                    f"{', '.join(INFEASIBLE_MODES)}, got {on_infeasible!r}")
        if not (np.isfinite(regularization) and regularization > 0):
            raise InvalidInputError(f"VelocityQP.regularization: expected a number > 0, got "
                                    f"{regularization!r}")
        self.tasks = list(tasks)
        self.limits = list(limits)
        self.n_nu = int(n_nu)
        self.columns = (np.arange(self.n_nu) if columns is None
                        else np.array(columns, dtype=np.int64))
        self.regularization = float(regularization)
        self.on_infeasible = on_infeasible
        self.eps_abs = float(eps_abs)
        self.events: list[QPEvent] = []
        self.iterations = 0
        self._qp: proxqp.dense.QP | None = None
        self._row_cache: dict[int, tuple] = {}

    # ----------------------------------------------------------------- build
    def build(self, conf: Configuration, dt: float) -> QPProblem:
        """The QP at ``conf`` for a control period dt [s] (module docstring)."""
        cols = self.columns
        n = cols.size
        H = self.regularization * np.eye(n)
        g = np.zeros(n)
        for task in self.tasks:
            A, b = task.residual(conf)
            A = A[:, cols]
            H += A.T @ A
            g -= A.T @ b
        Cs, us, names = [], [], []
        for limit in self.limits:
            G, h = limit.inequalities(conf, dt)
            keep, rows = self._rows_of(limit, G)
            Cs.append(G[keep][:, cols])
            us.append(np.asarray(h, dtype=float)[keep])
            names.extend(rows)
        C = np.vstack(Cs) if Cs else np.zeros((0, n))
        u = np.concatenate(us) if us else np.zeros(0)
        return QPProblem(H=H, g=g, C=C, u=u, columns=cols, rows=tuple(names), n_nu=self.n_nu)

    def _rows_of(self, limit: Limit, G: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]]:
        """The rows of a limit that act on active entries (a limit's rows keep their structure:
        computed once per limit)."""
        cached = self._row_cache.get(id(limit))
        if cached is None or cached[0] is not limit:
            keep = np.flatnonzero(np.any(G[:, self.columns] != 0.0, axis=1))
            cached = (limit, keep, tuple(limit.rows[i] for i in keep))
            self._row_cache[id(limit)] = cached
        return cached[1], cached[2]

    # ----------------------------------------------------------------- solve
    def solve(self, problem: QPProblem, t: float = 0.0) -> np.ndarray:
        """The nu (n_nu,) minimising the problem, zero on the inactive entries.

        Raises:
            InfeasibleQPError: The constraints contradict each other and ``on_infeasible`` is
                ``"raise"`` (the message and ``rows`` name the conflicting constraints).
        """
        x = self._solve_x(problem)
        if x is None:
            x = self._elastic(problem, t)
        nu = np.zeros(self.n_nu)
        nu[problem.columns] = x
        return nu

    def _new_qp(self, n: int, m: int) -> proxqp.dense.QP:
        qp = proxqp.dense.QP(n, 0, m)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        # ProxQP's default infeasibility threshold (1e-4) misfires on the nearly parallel
        # bounds of a velocity and an acceleration limit on the same entry: be strict.
        qp.settings.eps_primal_inf = 1e-9
        qp.settings.eps_dual_inf = 1e-9
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        return qp

    def _solve_x(self, p: QPProblem) -> np.ndarray | None:
        n, m = p.H.shape[0], p.C.shape[0]
        lower = np.full(m, -_BIG)
        qp = self._qp
        warm = qp is not None and qp.model.dim == n and qp.model.n_in == m
        if warm:
            qp.update(p.H, p.g, None, None, p.C, lower, p.u)
            qp.solve()
        if not warm or qp.results.info.status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            # A warm start can mislead ProxQP's infeasibility test: retry from scratch.
            qp = self._new_qp(n, m)
            qp.init(p.H, p.g, None, None, p.C, lower, p.u)
            qp.solve()
        self.iterations = int(qp.results.info.iter)
        if qp.results.info.status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            self._qp = None  # a failed solve spoils the warm start
            return None
        self._qp = qp
        return np.array(qp.results.x)

    def _elastic(self, p: QPProblem, t: float) -> np.ndarray:
        """Solve the elastic problem: min objective + w sum(s), C x - s <= u, s >= 0."""
        n, m = p.H.shape[0], p.C.shape[0]
        H = np.zeros((n + m, n + m))
        H[:n, :n] = p.H
        H[n:, n:] = 1e-9 * np.eye(m)  # conditioning only
        g = np.r_[p.g, np.full(m, _SLACK_WEIGHT)]
        C = np.block([[p.C, -np.eye(m)], [np.zeros((m, n)), -np.eye(m)]])
        u = np.r_[p.u, np.zeros(m)]
        qp = self._new_qp(n + m, 2 * m)
        qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
        qp.init(H, g, None, None, C, np.full(2 * m, -_BIG), u)
        qp.solve()
        x = np.array(qp.results.x[:n])
        worst = float(np.max(p.C @ x - p.u, initial=0.0))
        if worst <= 1e-6:  # the elastic problem met every constraint: ProxQP had only stalled
            return x
        # The rows in conflict: the violated ones and those holding against them, whose
        # multipliers reach the penalty w (relaxing any of them would reduce the violation).
        z = np.array(qp.results.z[:m])
        rows = tuple(p.rows[i] for i in np.flatnonzero(z >= 0.5 * _SLACK_WEIGHT))
        if self.on_infeasible == "raise":
            raise InfeasibleQPError(
                f"whole-body QP infeasible at t = {t:.3f} s: these constraints cannot all hold: "
                f"{', '.join(rows)} (largest violation "
                f"{worst:.3g}); relax them or set on_infeasible: slack", rows=rows, problem=p)
        self.events.append(QPEvent(t=t, rows=rows, max_violation=worst))
        return x
