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

__all__ = ["LimitRows", "LimitStack", "VelocityQP"]


class LimitRows:
    """The rows of each limit that act on the active entries of nu, found once per limit
    (a limit's rows keep their structure tick to tick): a row left out acts only on inactive
    entries; an all-zero row is a row that does not bind this tick (the Limit contract: it keeps
    its place, e.g. a distance pair beyond its influence distance) and is kept."""

    def __init__(self, columns: np.ndarray):
        self.columns = columns
        self._cache: dict[int, tuple] = {}

    def of(self, limit: Limit, G: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]]:
        """``(row indices, row names)`` of the limit's rows on active entries."""
        cached = self._cache.get(id(limit))
        if cached is None or cached[0] is not limit:
            nonzero = G != 0.0
            keep = np.flatnonzero(nonzero[:, self.columns].any(axis=1) | ~nonzero.any(axis=1))
            cached = (limit, keep, tuple(limit.rows[i] for i in keep))
            self._cache[id(limit)] = cached
        return cached[1], cached[2]


class LimitStack:
    """The limits' rows ``C x <= u`` stacked into one matrix, rebuilt only where they change.

    Each limit's kept rows (:class:`LimitRows`) get a fixed block of rows of C. A limit whose
    :meth:`~wbc.wholebody.limits.limit.Limit.inequalities` returns the same read-only G as at
    the last tick (the constant limits: joint velocities, wheel speeds, the dampers' +-1 rows)
    keeps its block; C is copied out (read-only) only when some block changed, so an unchanged
    C is the very object of the last tick (the solver then leaves it out of its update).

    A limit's block is ``scale G[keep][:, columns]`` and its bounds ``h[keep] - G[keep] nu0``
    (at velocity level scale 1 and nu0 = 0; the torque QP imposes ``G (nu0 + dt nu_dot) <= h``:
    scale dt).

    Args:
        columns: Active entries of nu (the columns of C taken from G).
        n_extra: Columns of C after the limits' (zero in their rows; the torque QP's tau).
    """

    def __init__(self, columns: np.ndarray, n_extra: int = 0):
        self.columns = columns
        self.n_extra = int(n_extra)
        self.rows: tuple[str, ...] = ()
        self._rows = LimitRows(columns)
        self._limits: tuple[Limit, ...] | None = None
        self._scale = 1.0

    def _arrange(self, limits: tuple[Limit, ...], Gs) -> None:
        blocks: list[tuple[int, int, np.ndarray | None]] = []
        names: list[str] = []
        start = 0
        for limit, G in zip(limits, Gs, strict=True):
            keep, rows = self._rows.of(limit, G)
            # keep None: every row (no copy by index each tick)
            blocks.append((start, start + keep.size, None if keep.size == len(G) else keep))
            names.extend(rows)
            start += keep.size
        self._limits, self._blocks, self.rows = limits, blocks, tuple(names)
        self._C = np.zeros((start, self.columns.size + self.n_extra))
        self._C_out: np.ndarray | None = None
        self._G: list = [None] * len(blocks)      # the G each block was built from
        self._G_kept: list = [None] * len(blocks)  # its kept rows over all of nu

    def stack(self, limits: Sequence[Limit], conf: Configuration, dt: float,
              nu0: np.ndarray | None = None, scale: float = 1.0
              ) -> tuple[np.ndarray, np.ndarray]:
        """``(C (m, n) read-only, u (m,))`` of the limits at conf (class docstring); the rows'
        names are :attr:`rows`."""
        limits = tuple(limits)
        pairs = [limit.inequalities(conf, dt) for limit in limits]
        if self._limits != limits or scale != self._scale:
            self._arrange(limits, [G for G, _ in pairs])
            self._scale = scale
        cols, changed = self.columns, self._C_out is None
        u = np.empty(self._C.shape[0])
        for i, ((a, b, keep), (G, h)) in enumerate(zip(self._blocks, pairs, strict=True)):
            if G is not self._G[i] or G.flags.writeable:
                Gk = G if keep is None else G[keep]
                self._C[a:b, :cols.size] = Gk[:, cols] * scale
                self._G[i], self._G_kept[i] = G, Gk
                changed = True
            u[a:b] = h if keep is None else np.asarray(h, dtype=float)[keep]
            if nu0 is not None:
                u[a:b] -= self._G_kept[i] @ nu0
        if changed or self._C_out is None:
            self._C_out = self._C.copy()
            self._C_out.setflags(write=False)
        return self._C_out, u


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
        self._stack = LimitStack(self.columns)
        self._subset = not np.array_equal(self.columns, np.arange(self.n_nu))
        self._H0 = self.regularization * np.eye(self.columns.size)

    @property
    def events(self) -> list[QPEvent]:
        """Ticks solved with slack."""
        return self.solver.events

    def build(self, conf: Configuration, dt: float) -> QPProblem:
        """The QP at ``conf`` for a control period dt [s] (module docstring).

        A task whose weights are all zero adds nothing and is not evaluated; the limits' C is
        rebuilt only where it changed (:class:`LimitStack`)."""
        cols = self.columns
        terms = [task.residual(conf) for task in self.tasks if task.active]
        if terms:  # all tasks' rows stacked: H = lambda I + A^T A, g = -A^T b
            A = np.vstack([A for A, _ in terms])
            b = np.concatenate([b for _, b in terms])
            if self._subset:
                A = A[:, cols]
            H = self._H0 + A.T @ A
            g = -(A.T @ b)
        else:
            H, g = self._H0.copy(), np.zeros(cols.size)
        C, u = self._stack.stack(self.limits, conf, dt)
        return QPProblem(H=H, g=g, C=C, u=u, rows=self._stack.rows, columns=cols,
                         n_nu=self.n_nu)

    def solve(self, problem: QPProblem, t: float = 0.0) -> np.ndarray:
        """The nu (n_nu,) minimising the problem, zero on the inactive entries.

        Raises:
            InfeasibleQPError: The constraints contradict each other and the solver's
                ``on_infeasible`` is ``"raise"``.
        """
        nu = np.zeros(self.n_nu)
        nu[problem.columns] = self.solver.solve(problem, t)
        return nu
