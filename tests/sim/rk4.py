"""Classical RK4 for a mechanical system on a Pinocchio configuration space, for reference
solutions in the tests: ``q_dot = v`` (integrated with ``pin.integrate``), ``v_dot = f(q, v)``."""

from __future__ import annotations

import pinocchio as pin


def rk4(model, q0, v0, f, h: float, steps: int):
    """(q, v) after ``steps`` RK4 steps of size h [s] of v_dot = f(q, v) from (q0, v0)."""
    q, v = q0.copy(), v0.copy()
    for _ in range(steps):
        k1v, k1q = f(q, v), v
        k2q = v + 0.5 * h * k1v
        k2v = f(pin.integrate(model, q, 0.5 * h * k1q), k2q)
        k3q = v + 0.5 * h * k2v
        k3v = f(pin.integrate(model, q, 0.5 * h * k2q), k3q)
        k4q = v + h * k3v
        k4v = f(pin.integrate(model, q, h * k3q), k4q)
        q = pin.integrate(model, q, h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q))
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return q, v
