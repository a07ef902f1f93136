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
from wbc.kinematics import ReducedCoordinates
from wbc.payload import PayloadMixin
from wbc.robot import Robot
from wbc.wholebody.limits.limit import Limit
from wbc.wholebody.qp import LimitStack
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
        self.model = robot.model.copy()  # its own: set_payload changes it
        self._payload_original = {}
        self._data = self.model.createData()
        self._damping = np.array(robot.damping, dtype=float)
        lim = np.array(robot.effort_limit, dtype=float)[self.actuated]
        self._tau_max = lim
        names = [_v_name(robot, i) for i in self.actuated]
        self._tau_rows = tuple([f"tau_max[{j}]" for j in names] + [f"tau_min[{j}]" for j in names])
        self._conf_eps: Configuration | None = None
        # Constant parts of the problem.
        n_a, n_tau = self.columns.size, self.actuated.size
        self._S = S = ReducedCoordinates.of(robot).S
        self._SA = S[:, self.columns]
        self._lower = np.tril_indices(robot.nv, -1)  # M's strict lower triangle
        self._H0 = np.zeros((n_a + n_tau, n_a + n_tau))
        self._H0[:n_a, :n_a] = self.regularization * np.eye(n_a)
        self._H0[n_a:, n_a:] = self.torque_weight * np.eye(n_tau)
        self._A_eq = np.zeros((n_a, n_a + n_tau))
        self._A_eq[:, n_a:] = -S[self.actuated][:, self.columns].T
        self._stack = LimitStack(self.columns, n_extra=n_tau)
        self._C_tau = np.hstack([np.zeros((2 * n_tau, n_a)),
                                 np.vstack([np.eye(n_tau), -np.eye(n_tau)])])
        self._u_tau = np.concatenate((self._tau_max, self._tau_max))
        self._C_l: np.ndarray | None = None
        self._C = np.zeros((0, n_a + n_tau))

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
        cols, n_a = self.columns, self.columns.size
        nu = conf.nu
        # Drift of every task's e_dot at constant nu: moved configuration, targets at t + eps
        # (set first, so that the targets end at t: two settings per tick).
        q_eps = pin.integrate(conf.model, conf.q, self._S @ (nu * _EPS))
        if self._conf_eps is None:
            self._conf_eps = Configuration(self.robot, q_eps, conf.v)
        else:
            self._conf_eps.update(q_eps, conf.v)
        set_targets(t + _EPS)
        rate_eps = {id(task): _rate(task.terms(self._conf_eps), nu)
                    for task in self.tasks if task.active}
        set_targets(t)
        H = self._H0.copy()
        g = np.zeros(H.shape[0])
        Hn, gn = H[:n_a, :n_a], g[:n_a]
        for task in self.tasks:
            if not task.active:  # a zero weight adds nothing
                continue
            terms = task.terms(conf)
            rate = _rate(terms, nu)
            # (a task the references switch on within eps has no drift from them this tick)
            drift = (rate_eps.get(id(task), rate) - rate) / _EPS
            a = -self.kp * terms[0] - self.kd * rate - drift
            w = task.weight
            J = terms[1][:, cols]
            Jw = w[:, None] * J if isinstance(w, np.ndarray) and w.ndim else w * J
            Hn += Jw.T @ Jw
            gn -= Jw.T @ (w * a)
        # Reduced dynamics over the active rows.
        model, data, SA = self.model, self._data, self._SA
        M = pin.crba(model, data, conf.q)  # its upper triangle
        M[self._lower] = M.T[self._lower]
        h = pin.nonLinearEffects(model, data, conf.q, conf.v) + self._damping * conf.v
        A_eq = self._A_eq
        A_eq[:, :n_a] = SA.T @ M @ SA
        b_eq = -SA.T @ h
        # Limits at the next tick (C: dt G on nu_dot, u: h - G nu), then the torque limits.
        C_l, u_l = self._stack.stack(self.limits, conf, dt, nu0=nu, scale=dt)
        if C_l is not self._C_l:
            self._C_l = C_l
            self._C = np.vstack([C_l, self._C_tau])
            self._C.setflags(write=False)
        return QPProblem(H=H, g=g, C=self._C, u=np.concatenate((u_l, self._u_tau)),
                         rows=self._stack.rows + self._tau_rows, A=A_eq.copy(), b=b_eq,
                         columns=cols, n_nu=self._S.shape[1])

    def solve(self, problem: QPProblem, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """``(nu_dot (n_nu,), tau (nv,))``: zero on inactive entries and unactuated joints."""
        x = self.solver.solve(problem, t)
        n_a = problem.columns.size
        nu_dot = np.zeros(problem.n_nu)
        nu_dot[problem.columns] = x[:n_a]
        tau = np.zeros(self.robot.nv)
        tau[self.actuated] = x[n_a:]
        return nu_dot, tau


def _rate(terms: tuple, nu: np.ndarray) -> np.ndarray:
    """A task's ``e_dot = J nu - f`` from its :meth:`~wbc.wholebody.tasks.Task.terms`."""
    _, J, f = terms
    return J @ nu if f is None else J @ nu - f


def _v_name(robot: Robot, iv: int) -> str:
    for j in robot.joint_names:
        sl = robot.joint_v(j)
        if sl.start <= iv < sl.stop:
            return j
    return str(iv)
