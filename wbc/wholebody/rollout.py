"""What the whole-body controller will do: a kinematic rollout of its QP.

A motion handed to the whole-body controller (a gripper path, a base trajectory under the arm)
is followed by whatever its QP answers tick by tick: the gripper's pose task, the base's and
the posture's tasks, the joint and speed limits, the collision dampers. No differential IK of
a fixed chain predicts that; the QP itself does. :class:`WholeBodyRollout` runs a twin of the
controller (the same class, so the same tasks, limits and weights; its own solver, so the
controller's warm start is untouched) from where the controller is, one QP per control period
``dt = 1 / rate_hz``, and integrates the answer on its own copy of the configuration:

    q_{k+1} = integrate(q_k, S nu_k, dt)

(:func:`wbc.kinematics.integrate`: the joints as the controller integrates its references, the
base along the unicycle arc of its (v, omega), so it follows its reference through its own
nonholonomic model). The tracking loops are taken as perfect: the joints at their integrated
references, the base at the pose its commanded twist reaches. The twin solves the
velocity-level QP (the torque-level controller's tasks and limits at velocity level: its
kinematic counterpart).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.errors import InfeasibleQPError
from wbc.kinematics import integrate
from wbc.state import State
from wbc.wholebody.controller import WholeBodyController

__all__ = ["Prediction", "WholeBodyRollout"]

ACTIVE_TOLERANCE = 1e-6  # a limit's row binds when C nu >= u - this


@dataclass(frozen=True)
class Prediction:
    """The configurations the controller's QP leads to, one per control tick.

    Attributes:
        t: (N,) tick times [s].
        q: (N, nq) the configuration the QP sees at each tick (base integrated, joints at
            their integrated references).
        position_error: (N,) gripper position error against its reference [m] (0 without one).
        rotation_error: (N,) gripper rotation error [rad].
        active: Per tick, the names of the limits' rows that bind (``C nu = u``).
        infeasible: Why the rollout stopped early (the QP infeasible with ``on_infeasible:
            raise``), or None.
        slack_ticks: Ticks solved with slack (``on_infeasible: slack``).
    """

    t: np.ndarray
    q: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    active: tuple[tuple[str, ...], ...]
    infeasible: str | None = None
    slack_ticks: int = 0


class WholeBodyRollout:
    """Predict a :class:`WholeBodyController`'s motion by running its QP (module docstring).

    Args:
        controller: The controller whose ticks are predicted (read, never changed).
    """

    def __init__(self, controller: WholeBodyController):
        self.controller = controller
        self._twin: WholeBodyController | None = None

    def _twin_of(self) -> WholeBodyController:
        live = self.controller
        if self._twin is None:
            options = dataclasses.replace(live.options, level="velocity")
            self._twin = WholeBodyController(live.robot, live.arm_ref, live.base_ref, options,
                                             ee_frame=live.ee_task.frame, gains=live.gains,
                                             collision=live.collision)
        twin = self._twin
        twin.arm_ref, twin.base_ref = live.arm_ref, live.base_ref
        twin.continue_from(live)
        return twin

    def predict(self, q: np.ndarray, t0: float, t1: float, ee_reference=None) -> Prediction:
        """The ticks from t0 to t1 [s] from the measured q (nq,) (the base where it is, the
        joints where the controller commands them), the gripper following ``ee_reference``
        (``sample(t) -> (T_world_gripper, twist)``; None: the controller's joint and base
        references), the joint and base references the controller's own."""
        live = self.controller
        twin = self._twin_of()
        twin.set_ee_reference(ee_reference)
        robot, S = live.robot, live.conf.S
        rate = live.options.rate_hz
        dt = 1.0 / rate
        n = max(1, int(math.ceil((t1 - t0) * rate - 1e-9)) + 1)
        frame = twin.ee_task.frame
        events0 = len(twin.qp.events)
        q = np.array(q, dtype=float)
        v0 = np.zeros(robot.nv)
        ts, qs, e_pos, e_rot, active = [], [], [], [], []
        infeasible = None
        for k in range(n):
            t = t0 + k * dt
            try:
                nu = twin.update(t, State(t, q, v0))
            except InfeasibleQPError as exc:
                infeasible = str(exc)
                break
            conf = twin.conf
            ts.append(t)
            qs.append(conf.q.copy())
            sample = None if ee_reference is None else ee_reference.sample(t)
            if sample is None:
                e_pos.append(0.0)
                e_rot.append(0.0)
            else:
                e = pin.log6(sample[0].actInv(conf.frame_placement(frame))).vector
                e_pos.append(float(np.linalg.norm(e[:3])))
                e_rot.append(float(np.linalg.norm(e[3:])))
            p = twin.last_problem
            assert p is not None
            bind = p.C @ nu[p.columns] >= p.u - ACTIVE_TOLERANCE
            active.append(tuple(p.rows[i] for i in np.flatnonzero(bind)))
            q = integrate(robot, conf.q, S @ nu, dt)
        return Prediction(t=np.array(ts), q=np.array(qs).reshape(len(qs), robot.nq),
                          position_error=np.array(e_pos), rotation_error=np.array(e_rot),
                          active=tuple(active), infeasible=infeasible,
                          slack_ticks=len(twin.qp.events) - events0)
