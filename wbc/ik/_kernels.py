"""Numba kernels of the IK inner loops (private).

Everything here works on small dense arrays and is compiled once (``cache=True`` keeps the
machine code in ``__pycache__``). Pinocchio computes the forward kinematics and the Jacobian; these
kernels turn them into the pose error, its Jacobian and a step, in one call per iteration, because
in Python the overhead of a dozen small numpy calls costs more than the arithmetic.

Conventions (shared with :mod:`wbc.ik.chain`):

- ``R, p``: rotation and position of the tip in the chain's base frame (``T_base_tip``).
- ``RtT, pt``: transpose of the target rotation and target position (``T_base_target``).
- Error twist, expressed in the TARGET frame::

      e = [ R_t^T (p - p_t) ;  log3(R_t^T R) ]          (m, m, m, rad, rad, rad)

  Components with ``|e_i| <= bounds_i`` count as 0 (TRAC-IK's bounds semantics).
- ``J``: the tip's LOCAL_WORLD_ALIGNED Jacobian (rows v_x v_y v_z w_x w_y w_z in base axes).
  The Jacobian of ``e`` is ``Jt = [R_t^T J_v ; Jr^-1(w) R^T J_w]`` with ``Jr^-1`` the inverse
  right Jacobian of SO(3) (pinocchio's ``Jlog3``), so Newton steps are exact in rotation too.
  Rows of axes with an infinite bound are zeroed (free directions).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from wbc._linalg import cholesky, cholesky_solve
from wbc.angles import kernel_wrap

# Layout of the per-problem configuration vector ``cfg`` (see ``pack_config``):
#   RtT (9) | pt (3) | bounds (6) | mask (6) | lo (n) | hi (n) | params (N_PARAMS)
CFG_HEAD = 24
P_LAM0, P_LAMB, P_LAMUP, P_STALL, P_RHO, P_EPS = range(6)
N_PARAMS = 6

# Layout of the pseudoinverse state ``st``:
#   best_E | lam | count | ref_E | q_acc (n) | e_acc (6) | Jt_acc (6 n)
S_BEST, S_LAM, S_COUNT, S_REF = range(4)
S_HEAD = 4

CONVERGED, CONTINUE, STALLED = 0, 1, 2
UNBOUNDED = 1e300  # stands for "no joint limit" inside the kernels
_PIVOT_FLOOR = 1e-300  # Cholesky pivots not above this are replaced by its square root


def pack_config(RtT, pt, bounds, mask, lo, hi, params) -> np.ndarray:
    """Concatenate the problem data into the flat ``cfg`` vector the kernels read."""
    return np.concatenate((np.ravel(RtT), pt, bounds, mask, lo, hi, params))


def state_size(n: int) -> int:
    """Length of the pseudoinverse state vector for an ``n``-joint chain."""
    return S_HEAD + n + 6 + 6 * n


def reset_state(st: np.ndarray) -> None:
    """Forget the accepted iterate (start of an attempt or a restart)."""
    st[S_BEST] = np.inf
    st[S_LAM] = 0.0
    st[S_COUNT] = 0.0
    st[S_REF] = np.inf


@nb.njit(cache=True)
def log3(R, w):
    """Write w = log(R) in so(3) (rotation vector [rad]); returns the angle |w| in [0, pi]."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = 0.5 * (tr - 1.0)
    c = min(1.0, max(-1.0, c))
    th = math.acos(c)
    wx = R[2, 1] - R[1, 2]
    wy = R[0, 2] - R[2, 0]
    wz = R[1, 0] - R[0, 1]
    if th < 1e-4:
        f = 0.5 * (1.0 + th * th / 6.0)
        w[0] = f * wx
        w[1] = f * wy
        w[2] = f * wz
    elif th < math.pi - 1e-3:
        f = th / (2.0 * math.sin(th))
        w[0] = f * wx
        w[1] = f * wy
        w[2] = f * wz
    else:
        # Near pi the antisymmetric part vanishes: take the axis from the diagonal, the signs
        # from the symmetric off-diagonal terms and the (small) antisymmetric part.
        d = 1.0 - c
        ax = math.sqrt(max(0.0, (R[0, 0] - c) / d))
        ay = math.sqrt(max(0.0, (R[1, 1] - c) / d))
        az = math.sqrt(max(0.0, (R[2, 2] - c) / d))
        if ax >= ay and ax >= az:
            if wx < 0.0:
                ax = -ax
            ay = math.copysign(ay, (R[0, 1] + R[1, 0]) * ax)
            az = math.copysign(az, (R[0, 2] + R[2, 0]) * ax)
        elif ay >= az:
            if wy < 0.0:
                ay = -ay
            ax = math.copysign(ax, (R[0, 1] + R[1, 0]) * ay)
            az = math.copysign(az, (R[1, 2] + R[2, 1]) * ay)
        else:
            if wz < 0.0:
                az = -az
            ax = math.copysign(ax, (R[0, 2] + R[2, 0]) * az)
            ay = math.copysign(ay, (R[1, 2] + R[2, 1]) * az)
        s = th / math.sqrt(ax * ax + ay * ay + az * az)
        w[0] = s * ax
        w[1] = s * ay
        w[2] = s * az
    return th


@nb.njit(cache=True)
def raw_error(R, p, RtT, pt, e, w):
    """Error twist e (6, target frame) without bounds; w receives the rotation part; returns
    the rotation angle."""
    Re = np.empty((3, 3))
    for i in range(3):
        s = 0.0
        for k in range(3):
            s += RtT[i, k] * (p[k] - pt[k])
        e[i] = s
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += RtT[i, k] * R[k, j]
            Re[i, j] = s
    th = log3(Re, w)
    e[3] = w[0]
    e[4] = w[1]
    e[5] = w[2]
    return th


@nb.njit(cache=True)
def apply_bounds(e, bounds):
    """Zero the components inside their bound; returns (max |e_i|, sum e_i^2) of the rest."""
    emax = 0.0
    E = 0.0
    for i in range(6):
        a = abs(e[i])
        if a <= bounds[i]:
            e[i] = 0.0
        else:
            emax = max(emax, a)
            E += a * a
    return emax, E


@nb.njit(cache=True)
def target_jacobian(J, R, RtT, w, th, mask, Jt):
    """Jt = d e / d q (6 x n): [R_t^T J_v ; Jr^-1(w) R^T J_w], rows scaled by mask."""
    n = J.shape[1]
    K = np.zeros((3, 3))
    K[0, 1] = -w[2]
    K[0, 2] = w[1]
    K[1, 0] = w[2]
    K[1, 2] = -w[0]
    K[2, 0] = -w[1]
    K[2, 1] = w[0]
    if th < 1e-4:
        cc = 1.0 / 12.0
    else:
        cc = 1.0 / (th * th) - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    KK = K @ K
    Jr = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Jr[i, j] = 0.5 * K[i, j] + cc * KK[i, j]
        Jr[i, i] += 1.0
    M = np.empty((3, 3))  # Jr^-1 R^T
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += Jr[i, k] * R[j, k]
            M[i, j] = s
    for i in range(3):
        for j in range(n):
            sv = 0.0
            sw = 0.0
            for k in range(3):
                sv += RtT[i, k] * J[k, j]
                sw += M[i, k] * J[3 + k, j]
            Jt[i, j] = sv * mask[i]
            Jt[3 + i, j] = sw * mask[3 + i]


@nb.njit(cache=True)
def _chol_solve(A, b, y):
    """Solve A y = b for SPD A (lower triangle read, overwritten by its Cholesky factor; a
    pivot <= 1e-300 is replaced by 1e-150, so a singular A still gives a finite step)."""
    cholesky(A, A, _PIVOT_FLOOR)
    cholesky_solve(A, b, y)


@nb.njit(cache=True)
def clamped_dls(Jt, e, lam, q0, lo, hi, q_out):
    """Damped least-squares step toward e = 0 that respects the joint limits.

    Solves dq = Jf^T (Jf Jf^T + lam I)^-1 (-(e + Jc dq_c)) over the free joints f; a joint whose
    step would leave [lo, hi] is clamped to the limit (dq_c), taken out of the free set and the
    step re-solved for the others (at most n rounds). q_out = q0 + dq.
    """
    n = q0.shape[0]
    free = np.ones(n, dtype=np.bool_)
    dq = np.zeros(n)
    A = np.empty((6, 6))
    b = np.empty(6)
    y = np.empty(6)
    for _ in range(n):
        for i in range(6):
            s = e[i]
            for j in range(n):
                if not free[j]:
                    s += Jt[i, j] * dq[j]
            b[i] = -s
            for k in range(i + 1):
                s = 0.0
                for j in range(n):
                    if free[j]:
                        s += Jt[i, j] * Jt[k, j]
                A[i, k] = s
            A[i, i] += lam
        _chol_solve(A, b, y)
        for j in range(n):
            if free[j]:
                s = 0.0
                for i in range(6):
                    s += Jt[i, j] * y[i]
                dq[j] = s
        clamped = False
        for j in range(n):
            if free[j]:
                v = q0[j] + dq[j]
                if v < lo[j]:
                    dq[j] = lo[j] - q0[j]
                    free[j] = False
                    clamped = True
                elif v > hi[j]:
                    dq[j] = hi[j] - q0[j]
                    free[j] = False
                    clamped = True
        if not clamped:
            break
    for j in range(n):
        q_out[j] = min(hi[j], max(lo[j], q0[j] + dq[j]))


@nb.njit(cache=True)
def pi_iterate(J, R, p, q, cfg, st):
    """One Levenberg-Marquardt iteration of the pseudoinverse solver at the candidate q.

    Evaluates the error at q (FK and J by pinocchio, passed in). CONVERGED if every bounded
    component is within eps. Otherwise the candidate is accepted if it lowers E = |e|^2 (then
    lam = lam0 E + lam_bias, Sugihara's error-dependent damping) or rejected (lam *= lam_up, the
    step is recomputed from the last accepted iterate). STALLED if E did not fall below
    rho * (E of stall_window iterations ago). Otherwise writes the next candidate into q.
    """
    n = q.shape[0]
    RtT = cfg[0:9].reshape(3, 3)
    pt = cfg[9:12]
    bounds = cfg[12:18]
    mask = cfg[18:24]
    lo = cfg[CFG_HEAD:CFG_HEAD + n]
    hi = cfg[CFG_HEAD + n:CFG_HEAD + 2 * n]
    prm = cfg[CFG_HEAD + 2 * n:]
    q_acc = st[S_HEAD:S_HEAD + n]
    e_acc = st[S_HEAD + n:S_HEAD + n + 6]
    Jt = st[S_HEAD + n + 6:S_HEAD + 7 * n + 6].reshape(6, n)
    e = np.empty(6)
    w = np.empty(3)
    th = raw_error(R, p, RtT, pt, e, w)
    emax, E = apply_bounds(e, bounds)
    if emax <= prm[P_EPS]:
        return CONVERGED
    if E < st[S_BEST]:
        st[S_BEST] = E
        st[S_LAM] = prm[P_LAM0] * E + prm[P_LAMB]
        for j in range(n):
            q_acc[j] = q[j]
        for i in range(6):
            e_acc[i] = e[i]
        target_jacobian(J, R, RtT, w, th, mask, Jt)
    else:
        st[S_LAM] *= prm[P_LAMUP]
    st[S_COUNT] += 1.0
    if st[S_COUNT] >= prm[P_STALL]:
        if st[S_BEST] > prm[P_RHO] * st[S_REF]:
            return STALLED
        st[S_REF] = st[S_BEST]
        st[S_COUNT] = 0.0
    clamped_dls(Jt, e_acc, st[S_LAM], q_acc, lo, hi, q)
    return CONTINUE


@nb.njit(cache=True)
def qp_terms(J, R, p, q, cfg, d_seed, w_seed, mu0, mu_e, e, Jt, H, g):
    """Error at q and the Gauss-Newton QP in dq of the SQP solver.

    minimise 1/2 |e + Jt dq|^2 + 1/2 mu |dq|^2 + 1/2 w_seed |N (d_seed + dq)|^2, i.e.
    H = Jt^T Jt + mu I + w_seed N, g = Jt^T e + w_seed N d_seed, where mu = mu0 + mu_e |e|^2
    (error-dependent Levenberg damping), d_seed = q - q_seed and
    N = I - Jt^T (Jt Jt^T + 1e-9 I)^-1 Jt projects onto the null space of the error Jacobian: the
    pull toward the seed only uses the redundancy, so the fixed points are exact solutions that
    are locally closest to the seed (first-order conditions of min |q - q_seed| s.t. e(q) = 0).
    Returns (max |e_i|, |e|^2) of the bounded error.
    """
    n = q.shape[0]
    RtT = cfg[0:9].reshape(3, 3)
    pt = cfg[9:12]
    bounds = cfg[12:18]
    mask = cfg[18:24]
    w = np.empty(3)
    th = raw_error(R, p, RtT, pt, e, w)
    emax, E = apply_bounds(e, bounds)
    target_jacobian(J, R, RtT, w, th, mask, Jt)
    mu = mu0 + mu_e * E
    for a in range(n):
        s = 0.0
        for i in range(6):
            s += Jt[i, a] * e[i]
        g[a] = s
        for b in range(a + 1):
            s = 0.0
            for i in range(6):
                s += Jt[i, a] * Jt[i, b]
            H[a, b] = s
            H[b, a] = s
        H[a, a] += mu
    if w_seed > 0.0:
        # X = (Jt Jt^T + 1e-9 I)^-1 Jt, column by column; N = I - Jt^T X
        A0 = np.empty((6, 6))
        for i in range(6):
            for k in range(i + 1):
                s = 0.0
                for j in range(n):
                    s += Jt[i, j] * Jt[k, j]
                A0[i, k] = s
            A0[i, i] += 1e-9
        X = np.empty((6, n))
        A = np.empty((6, 6))
        col = np.empty(6)
        y = np.empty(6)
        for j in range(n):
            for i in range(6):
                col[i] = Jt[i, j]
                for k in range(i + 1):
                    A[i, k] = A0[i, k]
            _chol_solve(A, col, y)
            for i in range(6):
                X[i, j] = y[i]
        for a in range(n):
            for b in range(n):
                s = 0.0
                for i in range(6):
                    s += Jt[i, a] * X[i, b]
                nab = (1.0 if a == b else 0.0) - s
                H[a, b] += w_seed * nab
                g[a] += w_seed * nab * d_seed[b]
    return emax, E


@nb.njit(cache=True)
def trust_box_step(H, g, q, lo, hi, delta, lb, ub, dq):
    """Step box lb = max(lo - q, -delta), ub = min(hi - q, delta), and the unconstrained
    minimiser dq = -H^-1 g of the QP. Returns True if dq lies in the box, in which case it is
    the QP's solution and no QP solver is needed."""
    n = q.shape[0]
    for j in range(n):
        lb[j] = max(lo[j] - q[j], -delta)
        ub[j] = min(hi[j] - q[j], delta)
    A = H.copy()
    b = np.empty(n)
    for j in range(n):
        b[j] = -g[j]
    _chol_solve(A, b, dq)
    for j in range(n):
        if not (lb[j] <= dq[j] <= ub[j]):
            return False
    return True


@nb.njit(cache=True)
def predicted_decrease(e, Jt, dq, E):
    """E - |e + Jt dq|^2 (decrease of E predicted by the linear model) and max |dq|."""
    s = 0.0
    for i in range(6):
        r = e[i]
        for j in range(dq.shape[0]):
            r += Jt[i, j] * dq[j]
        s += r * r
    m = 0.0
    for j in range(dq.shape[0]):
        m = max(m, abs(dq[j]))
    return E - s, m


@nb.njit(cache=True)
def pose_defect(R, p):
    """0 if (R, p) is a valid pose; 1 if an entry is NaN/inf; 2 if R is not a rotation
    (|R^T R - I|_max > 1e-6 or det R < 0)."""
    for i in range(3):
        if not math.isfinite(p[i]):
            return 1
        for j in range(3):
            if not math.isfinite(R[i, j]):
                return 1
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += R[k, i] * R[k, j]
            if i == j:
                s -= 1.0
            if abs(s) > 1e-6:
                return 2
    det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
           - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
           + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
    if det < 0.0:
        return 2
    return 0


@nb.njit(cache=True)
def wrap_within(q, continuous, lo, hi, out):
    """Write q into out with continuous joints wrapped to [-pi, pi) [rad]; True if
    lo <= out <= hi."""
    ok = True
    for j in range(q.shape[0]):
        v = q[j]
        if continuous[j]:
            v = kernel_wrap(v)
        out[j] = v
        if not (lo[j] <= v <= hi[j]):
            ok = False
    return ok


@nb.njit(cache=True)
def to_full(q, idx_q, is_pair, out):
    """Write the chain vector q into the full configuration out (cos, sin for nq=2 joints)."""
    for j in range(q.shape[0]):
        i = idx_q[j]
        if is_pair[j]:
            out[i] = math.cos(q[j])
            out[i + 1] = math.sin(q[j])
        else:
            out[i] = q[j]


@nb.njit(cache=True)
def check_error(R, p, RtT, pt, bounds, e):
    """Raw error twist into e; returns max |e_i| over the components outside their bound."""
    w = np.empty(3)
    raw_error(R, p, RtT, pt, e, w)
    emax = 0.0
    for i in range(6):
        a = abs(e[i])
        if a > bounds[i]:
            emax = max(emax, a)
    return emax


_WARM = False


def warm_up() -> None:
    """Load (or compile, on the first run on a machine) every kernel, so that the first solve
    is not charged for it. Idempotent."""
    global _WARM
    if _WARM:
        return
    n = 2
    R = np.eye(3)
    Rf = np.asfortranarray(R)  # pinocchio hands out rotations in Fortran order
    p = np.zeros(3)
    J = np.ones((6, n))
    q = np.zeros(n)
    lo = -np.ones(n)
    hi = np.ones(n)
    params = np.zeros(N_PARAMS)
    params[P_LAMB] = 1e-8
    params[P_LAMUP] = 10.0
    params[P_STALL] = 4.0
    params[P_RHO] = 0.9
    params[P_EPS] = -1.0
    cfg = pack_config(R, np.ones(3), np.zeros(6), np.ones(6), lo, hi, params)
    st = np.empty(state_size(n))
    reset_state(st)
    pi_iterate(J, Rf, p, q, cfg, st)
    e = np.empty(6)
    qp_terms(J, Rf, p, q, cfg, q, 1.0, 1e-6, 1e-2, e, np.empty((6, n)), np.empty((n, n)),
             np.empty(n))
    H = np.eye(n)
    lb = np.empty(n)
    ub = np.empty(n)
    trust_box_step(H, q, q, lo, hi, 0.5, lb, ub, np.empty(n))
    predicted_decrease(e, np.empty((6, n)), q, 1.0)
    pose_defect(R, p)
    wrap_within(q, np.zeros(n, dtype=np.bool_), lo, hi, np.empty(n))
    to_full(q, np.arange(n, dtype=np.int64), np.zeros(n, dtype=np.bool_), np.empty(n + 1))
    check_error(Rf, p, R, p, np.zeros(6), e)
    _WARM = True
