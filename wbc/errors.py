"""The exception family of wbc.

Every error a user can cause derives from :class:`WbcError`; errors about bad input also derive
from :class:`ValueError` so ``except ValueError`` keeps working. Messages name what was wrong and,
where there is a finite set of valid choices, list them.
"""

from __future__ import annotations

from collections.abc import Iterable


class WbcError(Exception):
    """Base class of every exception raised by wbc."""


class InvalidInputError(WbcError, ValueError):
    """An argument, file or field does not have the expected type, shape or range."""


class UnknownNameError(InvalidInputError, KeyError):
    """A frame, joint, group, robot or other named thing does not exist.

    Args:
        kind: What was looked up, e.g. ``"frame"``.
        name: The name that was asked for.
        valid: The names that would have been accepted.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str]):
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        shown = ", ".join(self.valid[:40]) + (" ..." if len(self.valid) > 40 else "")
        super().__init__(f"unknown {kind} {name!r}; valid {kind}s: {shown}")

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return self.args[0]


class SimulationDiverged(WbcError, RuntimeError):
    """The simulated state became NaN/inf or exploded; the log up to that step is kept."""


class InfeasibleQPError(WbcError, RuntimeError):
    """A whole-body QP has no solution: its constraints contradict each other.

    Attributes:
        rows: Names of the constraints that could not all hold (the rows an elastic relaxation
            had to violate), e.g. ``("q_max[elbow_flex_joint]", "accel_min[base_v]")``.
        problem: The QP that failed (see :meth:`wbc.wholebody.qp.VelocityQP.build`), to inspect.
    """

    def __init__(self, message: str, rows: tuple[str, ...] = (), problem=None):
        super().__init__(message)
        self.rows = tuple(rows)
        self.problem = problem
