"""The torque-level whole-body QP: inverse dynamics on the reduced (nonholonomic) model.

Decision ``x = (nu_dot_A, tau)``: the accelerations of the active entries A of nu and the
torques of the actuated joints (wheels and the controlled joints). The reduced dynamics
(:mod:`wbc.sim.simulator`: ``S^T M S nu_dot + S^T (h + D v) = S^T B tau``, the floor's
constraint forces eliminated by S) are its equality, over the rows A with the other entries'
accelerations taken as zero (the gripper fingers, driven by their own controller):

    M_r[A, A] nu_dot_A - (S^T B)[A] tau = -S^T (h + D v)[A]

Tasks become accelerations. With ``e_dot = J nu - f`` (:class:`~wbc.wholebody.tasks.Task`),
each task asks for the error dynamics ``e_ddot = -kp e - kd e_dot``:

    J nu_dot = -kp e - kd (J nu - f) - d,     d = d/dt (J nu - f) at constant nu

where the drift d (J_dot nu and the target's own acceleration) is a finite difference over
eps = 1e-4 s: the configuration moved by ``S nu eps`` and the targets at ``t + eps``. The cost is
``sum_k ||W_k (J_k nu_dot - a_k)||^2 + lambda ||nu_dot||^2 + mu ||tau||^2``.

Limits: every velocity-level limit ``G nu <= h`` holds at the next tick,
``G (nu + dt nu_dot) <= h``, and the torques are bounded by the URDF's effort limits
(rows ``tau_max[joint]``, ``tau_min[joint]``). A limit on accelerations written at velocity
level as ``(G_a / dt) nu <= h_a + G_a nu0 / dt`` (the base accelerations, the zero-moment point)
comes back exactly as ``G_a nu_dot <= h_a``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from wbc.configuration import Configuration
from wbc.payload import PayloadMixin
from wbc.robot import Robot
from wbc.wholebody.limits.limit import Limit
from wbc.wholebody.qp import LimitRows
from wbc.wholebody.solver import ProxQPSolver, QPEvent, QPProblem
from wbc.wholebody.tasks.task import Task

__all__ = ["TorqueQP"]

_EPS = 1e-4  # [s] step of the drift's finite difference


class TorqueQP(PayloadMixin):
    """Build and solve the inverse-dynamics QP (module docstring).

    Args:
        robot: The robot.
        tasks: The tasks (their error, Jacobian and feed-forward).
        limits: The velocity-level limits, imposed at the next tick.
        columns: Active entries A of nu.
        actuated: The actuated joints' v indices (the order of tau in x).
        kp: Task stiffness [1/s^2]; kd = 2 sqrt(kp) [1/s] (critically damped).
        regularization: lambda on ``||nu_dot||^2``.
        torque_weight: mu on ``||tau||^2`` [1/(N m)^2].
        on_infeasible: ``"raise"`` or ``"slack"``.

    The QP's dynamics model is a copy of the robot's (``set_payload`` adds a held object).

    Attributes:
        solver: The :class:`~wbc.wholebody.solver.ProxQPSolver`.
    """

    def __init__(self, robot: Robot, tasks: Sequence[Task], limits: Sequence[Limit],
                 columns: np.ndarray, actuated: np.ndarray, kp: float,
                 regularization: float = 1e-6, torque_weight: float = 1e-6,
                 on_infeasible: str = "raise"):
        self.robot = robot
        self.tasks = list(tasks)
        self.limits = list(limits)
        self.columns = np.asarray(columns, dtype=np.int64)
        self.actuated = np.asarray(actuated, dtype=np.int64)
        self.kp = float(kp)
        self.kd = 2.0 * np.sqrt(self.kp)
        self.regularization = float(regularization)
        self.torque_weight = float(torque_weight)
        self.solver = ProxQPSolver(on_infeasible)
        self._rows = LimitRows(self.columns)
        self.model = robot.model.copy()  # its own: set_payload changes it
        self._payload_original = {}
        self._data = self.model.createData()
        self._damping = np.array(robot.damping, dtype=float)
        lim = np.array(robot.effort_limit, dtype=float)[self.actuated]
        self._tau_max = lim
        names = [_v_name(robot, i) for i in self.actuated]
        self._tau_rows = tuple([f"tau_max[{j}]" for j in names] + [f"tau_min[{j}]" for j in names])
        self._conf_eps: Configuration | None = None

    @property
    def events(self) -> list[QPEvent]:
        """Ticks solved with slack."""
        return self.solver.events

    def build(self, conf: Configuration, t: float, dt: float,
              set_targets: Callable[[float], None]) -> QPProblem:
        """The QP at ``conf`` (q and v measured) and time t, for a period dt [s].

        Args:
            conf: The robot's configuration, with its velocity.
            t: Time [s] (targets are set at t and t + eps through ``set_targets``).
            dt: Control period [s] (the limits hold at t + dt).
            set_targets: ``set_targets(t)`` aims every task at its reference at time t.
        """
        cols, n_tau = self.columns, self.actuated.size
        n_a = cols.size
        S = conf.S
        nu = conf.nu
        # Drift of every task's e_dot at constant nu: moved configuration, targets at t + eps.
        q_eps = pin.integrate(conf.model, conf.q, S @ nu * _EPS)
        if self._conf_eps is None:
            self._conf_eps = Configuration(self.robot, q_eps, conf.v)
        else:
            self._conf_eps.update(q_eps, conf.v)
        set_targets(t + _EPS)
        rate_eps = [task.jacobian(self._conf_eps) @ nu - _ff(task, self._conf_eps)
                    for task in self.tasks]
        set_targets(t)
        n = n_a + n_tau
        H = np.zeros((n, n))
        H[:n_a, :n_a] = self.regularization * np.eye(n_a)
        H[n_a:, n_a:] = self.torque_weight * np.eye(n_tau)
        g = np.zeros(n)
        for task, r_eps in zip(self.tasks, rate_eps, strict=True):
            J = task.jacobian(conf)
            rate = J @ nu - _ff(task, conf)
            a = -self.kp * task.error(conf) - self.kd * rate \
                - (r_eps - rate) / _EPS
            w = task.weight
            Jw = (w[:, None] * J if isinstance(w, np.ndarray) and w.ndim else w * J)[:, cols]
            aw = w * a
            H[:n_a, :n_a] += Jw.T @ Jw
            g[:n_a] -= Jw.T @ aw
        # Reduced dynamics over the active rows.
        model, data = self.model, self._data
        M = pin.crba(model, data, conf.q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, conf.q, conf.v) + self._damping * conf.v
        SA = S[:, cols]
        A_eq = np.hstack([SA.T @ M @ SA, -S[self.actuated][:, cols].T])
        b_eq = -SA.T @ h
        # Limits at the next tick, torque limits, extra rows.
        Cs: list[np.ndarray] = []
        us: list[np.ndarray] = []
        names: list[str] = []
        for limit in self.limits:
            G, hl = limit.inequalities(conf, dt)
            keep, rows = self._rows.of(limit, G)
            Gk = G[keep]
            Cs.append(np.hstack([dt * Gk[:, cols], np.zeros((keep.size, n_tau))]))
            us.append(np.asarray(hl, dtype=float)[keep] - Gk @ nu)
            names.extend(rows)
        Cs.append(np.hstack([np.zeros((2 * n_tau, n_a)), np.vstack([np.eye(n_tau),
                                                                     -np.eye(n_tau)])]))
        us.append(np.concatenate((self._tau_max, self._tau_max)))
        names.extend(self._tau_rows)
        return QPProblem(H=H, g=g, C=np.vstack(Cs), u=np.concatenate(us), rows=tuple(names),
                         A=A_eq, b=b_eq, columns=cols, n_nu=S.shape[1])

    def solve(self, problem: QPProblem, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(nu_dot (n_nu,), tau (nv,))``: zero on inactive entries and unactuated joints."""
        x = self.solver.solve(problem, t)
        n_a = problem.columns.size
        nu_dot = np.zeros(problem.n_nu)
        nu_dot[problem.columns] = x[:n_a]
        tau = np.zeros(self.robot.nv)
        tau[self.actuated] = x[n_a:]
        return nu_dot, tau


def _ff(task: Task, conf: Configuration) -> np.ndarray | float:
    f = task.feedforward(conf)
    return 0.0 if f is None else f


def _v_name(robot: Robot, iv: int) -> str:
    for j in robot.joint_names:
        sl = robot.joint_v(j)
        if sl.start <= iv < sl.stop:
            return j
    return str(iv)
