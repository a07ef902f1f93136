"""Finite-difference helpers of the whole-body tests: move a configuration along nu."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.configuration import Configuration

EPS = 1e-6  # [s] step of the finite differences
FD_ATOL = 1e-5  # tolerance on a rate computed by finite differences


def random_conf(robot, rng) -> Configuration:
    """A random configuration anywhere on a 6 m x 6 m floor, any heading."""
    q = robot.random_configuration(rng)
    q = robot.with_base_pose(q, *rng.uniform(-3.0, 3.0, 2), rng.uniform(-np.pi, np.pi))
    return Configuration(robot, q)


def moved(conf: Configuration, nu: np.ndarray, dt: float = EPS) -> Configuration:
    """The configuration after moving at the reduced velocity nu for dt [s]."""
    return Configuration(conf.robot, pin.integrate(conf.model, conf.q, conf.S @ nu * dt))
