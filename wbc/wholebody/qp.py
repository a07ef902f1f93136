"""The velocity-level whole-body QP: tasks and limits -> one quadratic program in nu.

With the tasks' weighted least-squares terms ``||A_k nu - b_k||^2`` (:meth:`Task.residual`), a
small regularisation and the limits' inequalities ``G_l nu <= h_l``:

    minimise    1/2 nu^T H nu + g^T nu,   H = sum_k A_k^T A_k + lambda I,   g = -sum_k A_k^T b_k
    subject to  C nu <= u,                C = [G_l], u = [h_l]

over the ACTIVE entries of nu (the others, e.g. joints another controller drives, are zero).
:meth:`VelocityQP.build` returns the problem (:class:`~wbc.wholebody.solver.QPProblem`, to
inspect), apart from :meth:`VelocityQP.solve` (ProxQP, warm-started; infeasibility named or
relaxed: :mod:`wbc.wholebody.solver`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.wholebody.limits.limit import Limit
from wbc.wholebody.solver import ProxQPSolver, QPEvent, QPProblem
from wbc.wholebody.tasks.task import Task

__all__ = ["LimitRows", "VelocityQP"]


class LimitRows:
    """The rows of each limit that act on the active entries of nu, found once per limit
    (a limit's rows keep their structure tick to tick)."""

    def __init__(self, columns: np.ndarray):
        self.columns = columns
        self._cache: dict[int, tuple] = {}

    def of(self, limit: Limit, G: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]]:
        """``(row indices, row names)`` of the limit's rows on active entries."""
        cached = self._cache.get(id(limit))
        if cached is None or cached[0] is not limit:
            keep = np.flatnonzero(np.any(G[:, self.columns] != 0.0, axis=1))
            cached = (limit, keep, tuple(limit.rows[i] for i in keep))
            self._cache[id(limit)] = cached
        return cached[1], cached[2]


class VelocityQP:
    """Build and solve the velocity-level QP of a set of tasks and limits.

    Args:
        tasks: The tasks.
        limits: The limits.
        n_nu: Size of nu.
        columns: Active entries of nu (default all).
        regularization: lambda of ``lambda ||nu||^2`` [cost s^2], > 0.
        on_infeasible: ``"raise"`` or ``"slack"`` (:mod:`wbc.wholebody.solver`).

    Attributes:
        solver: The :class:`~wbc.wholebody.solver.ProxQPSolver` (events, iterations).
    """

    def __init__(self, tasks: Sequence[Task], limits: Sequence[Limit], n_nu: int,
                 columns: Sequence[int] | None = None, regularization: float = 1e-6,
                 on_infeasible: str = "raise"):
        if not (np.isfinite(regularization) and regularization > 0):
            raise InvalidInputError(f"VelocityQP.regularization: expected a number > 0, got "
                                    f"{regularization!r}")
        self.tasks = list(tasks)
        self.limits = list(limits)
        self.n_nu = int(n_nu)
        self.columns = (np.arange(self.n_nu) if columns is None
                        else np.array(columns, dtype=np.int64))
        self.regularization = float(regularization)
        self.solver = ProxQPSolver(on_infeasible)
        self._rows = LimitRows(self.columns)

    @property
    def events(self) -> list[QPEvent]:
        """Ticks solved with slack."""
        return self.solver.events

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
        Cs: list[np.ndarray] = []
        us: list[np.ndarray] = []
        names: list[str] = []
        for limit in self.limits:
            G, h = limit.inequalities(conf, dt)
            keep, rows = self._rows.of(limit, G)
            Cs.append(G[keep][:, cols])
            us.append(np.asarray(h, dtype=float)[keep])
            names.extend(rows)
        C = np.vstack(Cs) if Cs else np.zeros((0, n))
        u = np.concatenate(us) if us else np.zeros(0)
        return QPProblem(H=H, g=g, C=C, u=u, rows=tuple(names), columns=cols, n_nu=self.n_nu)

    def solve(self, problem: QPProblem, t: float = 0.0) -> np.ndarray:
        """The nu (n_nu,) minimising the problem, zero on the inactive entries.

        Raises:
            InfeasibleQPError: The constraints contradict each other and the solver's
                ``on_infeasible`` is ``"raise"``.
        """
        nu = np.zeros(self.n_nu)
        nu[problem.columns] = self.solver.solve(problem, t)
        return nu
