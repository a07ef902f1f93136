"""Small dense Cholesky kernels for numba code (private).

Used inside other compiled kernels (the simulator's step, the computed-torque estimate, the IK
steps), where a call into LAPACK per step would cost more than the arithmetic on matrices of a
few to a few dozen rows. numba's cache does not see changes here from the kernels that call
these: after editing this file, clear the callers' ``__pycache__`` numba entries (``*.nbi``).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["cholesky", "cholesky_solve"]


@numba.njit(cache=True)
def cholesky(A, L, tiny=0.0):
    """Lower Cholesky factor of the symmetric n x n A into L, A = L L^T.

    Only the lower triangles are read (A) and written (L); L may be A itself (in place: each
    entry of A is read before it is overwritten).

    Args:
        A: (n, n) symmetric matrix.
        L: (n, n) output.
        tiny: 0 (strict): a pivot that is not > 0 (A not positive definite, or NaN) stops the
            factorisation and the result is False. > 0 (regularised): a pivot that is not
            > tiny is replaced by ``sqrt(tiny)`` and the factorisation goes on, so a singular
            A still gives a finite factor.

    Returns:
        True if every pivot was > tiny; with tiny = 0, False as soon as one is not.
    """
    n = A.shape[0]
    ok = True
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > tiny:
            if tiny <= 0.0:
                return False
            ok = False
            s = tiny
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return ok


@numba.njit(cache=True)
def cholesky_solve(L, b, x):
    """Solve ``L L^T x = b`` for x (n,) given the lower factor L from :func:`cholesky`
    (forward then back substitution; only L's lower triangle is read)."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
