"""Seeded random configurations of any Pinocchio model, for the model tests.

Imported by name (``from model_sampling import random_q``): pytest puts this folder on sys.path
for the test modules in it (rootdir-based importing, no ``__init__.py``), as tests/viz does with
viz_fixtures.py. Unlike :meth:`wbc.robot.Robot.random_configuration`, this takes a bare
``pin.Model`` (reduced and reference models included) and draws the planar base pose too.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def random_q(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    """Uniform over the joint limits (angles in [-pi, pi] for continuous joints, base in a
    4 m square with any heading)."""
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        jm, iq = model.joints[j], model.joints[j].idx_q
        if jm.nq == 4 and jm.nv == 3:  # planar base
            yaw = rng.uniform(-np.pi, np.pi)
            q[iq:iq + 4] = (*rng.uniform(-2.0, 2.0, 2), np.cos(yaw), np.sin(yaw))
        elif jm.nq == 2:  # continuous
            angle = rng.uniform(-np.pi, np.pi)
            q[iq:iq + 2] = (np.cos(angle), np.sin(angle))
        elif jm.nq == 1:
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            ok = max(abs(lo), abs(hi)) < 1e3 and hi > lo
            q[iq] = rng.uniform(lo, hi) if ok else rng.uniform(-np.pi, np.pi)
        else:
            raise AssertionError(f"no sampler for {jm.shortname()}")
    return q
