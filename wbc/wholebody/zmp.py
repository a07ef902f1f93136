"""The zero-moment point (ZMP) of the whole robot and its margin in the support polygon.

With the centroidal momentum rate ``dh_G = (f, tau)`` (``f = m c_ddot`` [N], ``tau`` the rate
of the angular momentum about the centre of mass c [N m], world axes), the ZMP on the floor
(z = 0) is

    p = c_xy - (c_z f_xy - (-tau_y, tau_x)) / (m g + f_z)

(the point about which gravity and the inertial forces have no horizontal moment). The robot
does not tip while p stays inside the support polygon (the convex hull of the wheels' and
casters' floor contacts, ``robot.base.support_polygon``). ``dh_G`` is linear in the reduced
accelerations, ``dh_G = A_G S nu_dot + dA_G v`` (A_G the centroidal momentum matrix, Orin &
Goswami 2008), and an edge condition ``n^T p <= d`` multiplied by ``m g + f_z > 0`` is linear
in dh_G, hence in nu_dot:

    (n^T c_xy - d) f_z - c_z n^T f_xy + n^T (-tau_y, tau_x) <= (d - n^T c_xy) m g

:func:`zmp_rows` gives those rows (one per edge), :func:`zmp_margin` the signed distance of p to
the polygon's boundary (positive inside) [m].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError

__all__ = ["SupportPolygon", "zmp", "zmp_margin", "zmp_rows"]


class SupportPolygon:
    """The convex hull of the base's floor contacts, as edges ``n_i^T p <= d_i`` (base frame).

    Args:
        points: Contact points (x, y) [m] in the base frame, at least 3 not all aligned.
    """

    def __init__(self, points):
        pts = np.array(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise InvalidInputError(f"SupportPolygon: expected >= 3 points (x, y), got {points!r}")
        hull = _convex_hull(pts)
        if len(hull) < 3:
            raise InvalidInputError("SupportPolygon: the points are aligned")
        self.vertices = hull  # counter-clockwise
        edges = np.roll(hull, -1, axis=0) - hull
        self.normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for a CCW hull
        self.normals /= np.linalg.norm(self.normals, axis=1)[:, None]
        self.offsets = np.einsum("ij,ij->i", self.normals, hull)

    def in_world(self, x: float, y: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """Edges ``(n (k, 2), d (k,))`` of the polygon placed at the base pose (x, y, yaw)."""
        c, s = np.cos(yaw), np.sin(yaw)
        R = np.array([[c, -s], [s, c]])
        n = self.normals @ R.T
        return n, self.offsets + n @ np.array([x, y])


def _convex_hull(pts: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain, counter-clockwise, no collinear points."""
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def half(seq):
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-1] - out[-2], p - out[-2]) <= 1e-12:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _centroidal(conf: Configuration, data: pin.Data, a: np.ndarray):
    """(m, c, dh_G (6,)) at conf's (q, v) and acceleration a (nv,)."""
    model = conf.model
    pin.computeCentroidalMomentumTimeVariation(model, data, conf.q, conf.v, a)
    m = float(data.mass[0])
    return m, np.array(data.com[0]), np.array(data.dhg.vector)


def zmp(conf: Configuration, nu_dot: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
    """The ZMP (x, y) [m] in the world at conf's (q, v) with reduced accelerations nu_dot."""
    data = conf.model.createData() if data is None else data
    m, c, dh = _centroidal(conf, data, conf.S @ nu_dot)
    f, tau = dh[:3], dh[3:]
    g = -float(conf.model.gravity.linear[2])
    return c[:2] - (c[2] * f[:2] - np.array([-tau[1], tau[0]])) / (m * g + f[2])


def zmp_margin(conf: Configuration, polygon: SupportPolygon, nu_dot: np.ndarray,
               data: pin.Data | None = None) -> float:
    """Signed distance [m] from the ZMP to the support polygon's boundary, positive inside."""
    n, d = polygon.in_world(*conf.base_pose())
    return float(np.min(d - n @ zmp(conf, nu_dot, data)))


def zmp_rows(conf: Configuration, polygon: SupportPolygon, data: pin.Data
             ) -> tuple[np.ndarray, np.ndarray]:
    """``(G (k, n_nu), h (k,))``: ``G nu_dot <= h`` keeps the ZMP inside (module docstring)."""
    model = conf.model
    m, c, drift = _centroidal(conf, data, np.zeros(model.nv))  # dA_G v
    A_G = pin.ccrba(model, data, conf.q, conf.v)  # dh_G = A_G v_dot + drift
    M = np.array(A_G) @ conf.S
    g = -float(model.gravity.linear[2])
    n, d = polygon.in_world(*conf.base_pose())
    s = n @ c[:2] - d  # (k,) <= 0 inside
    # row r^T dh_G with r = (-c_z n_x, -c_z n_y, s, n_y, -n_x, 0)
    R = np.zeros((len(d), 6))
    R[:, 0] = -c[2] * n[:, 0]
    R[:, 1] = -c[2] * n[:, 1]
    R[:, 2] = s
    R[:, 3] = n[:, 1]   # n^T (-tau_y, tau_x) = -n_x tau_y + n_y tau_x
    R[:, 4] = -n[:, 0]
    return R @ M, -s * m * g - R @ drift
