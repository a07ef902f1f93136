"""Injected faults: what the robot senses and does differs from the truth, by seeded draws.

A scenario's ``faults`` section (:class:`wbc.scenario.FaultSpec`) turns on any of:

* **perception** (``object_pose_sigma = [s_p, s_yaw]``): each time the task looks at an object
  (:meth:`FaultInjector.perceive`) it sees ``p + N(0, s_p^2 I_3)`` and ``yaw + N(0, s_yaw^2)``;
  the world keeps the true pose (physics, contact and reports use it);
* **payload mass** (``mass_error = e``): each object's true mass is its declared mass times
  ``1 + U(-e, e)`` (its inertia scales with it); the simulator carries the true inertia, the
  controllers and the grasp planning the declared one;
* **wheel slip** (``wheel_slip = s``): at every control tick each wheel loses a fraction
  ``U(0, s)`` of its commanded speed (the wheel loop tracks the reduced speed);
* **encoders** (``joint_noise = s_q``): every measured joint position is the true one plus
  ``N(0, s_q^2)`` (clamped to the joint's limits), at every simulation step;
* **odometry** (``odometry_noise = s_o``): the measured base position is the true one plus
  ``N(0, s_o^2)`` on x and y, its yaw plus ``N(0, (s_o / (b/2))^2)`` (b the wheel separation:
  the yaw error of opposite wheel errors of s_o);
* **a weak motor** (``weak_motor = {joint, effort_scale}``): the joint's effort limit in the
  simulator is multiplied by ``effort_scale``.

Seeds: every draw comes from ``SeedSequence([seed, FAULT_STREAM])`` of the run's seed (a sweep
gives run i the seed :func:`wbc.sweep.run_seed` of (scenario seed, i)), one child stream per fault
kind, so a fault's draws do not change when another fault is turned on, and a run is a pure
function of (scenario, seed).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.robot import BASE_JOINT, Robot
from wbc.scenario import FaultSpec
from wbc.state import State
from wbc.world import WorldObject

__all__ = ["FAULT_STREAM", "FaultInjector"]

FAULT_STREAM = 0xFA17  # second word of the faults' seed sequence
_BLOCK = 1024  # sensor-noise rows drawn at once


class FaultInjector:
    """The faults of one run.

    Args:
        spec: The scenario's fault levels.
        robot: The robot (joint layout, limits, wheel separation).
        seed: The run's seed.
    """

    def __init__(self, spec: FaultSpec, robot: Robot, seed: int):
        self.spec = spec
        self.robot = robot
        streams = np.random.SeedSequence([int(seed), FAULT_STREAM]).spawn(4)
        self._rng_perception, self._rng_mass, self._rng_slip, self._rng_sensors = (
            np.random.default_rng(s) for s in streams)
        self._mass_factor: dict[str, float] = {}
        model = robot.model
        # Tangent-space standard deviations of the measured configuration: base (x, y, yaw)
        # from the odometry, every other joint from its encoder.
        sigma = np.full(model.nv, spec.joint_noise)
        if BASE_JOINT in robot.joint_names and robot.base is not None:
            iv = robot.joint_v(BASE_JOINT)
            half_track = 0.5 * robot.base.limits.wheel_separation
            sigma[iv] = (spec.odometry_noise, spec.odometry_noise,
                         spec.odometry_noise / half_track)
        self._sigma_v = sigma
        self.noisy_sensors = bool(np.any(sigma > 0))
        self._lo, self._hi = (np.asarray(x, dtype=float) for x in robot.position_limits)
        self._noise = np.empty((0, model.nv))
        self._row = 0

    # ----------------------------------------------------------------- perception
    def perceive(self, obj: WorldObject) -> pin.SE3:
        """The pose of ``obj`` as the task sees it now (a fresh draw at every look)."""
        s_p, s_yaw = self.spec.object_pose_sigma
        T = obj.T_world_object
        if s_p == 0.0 and s_yaw == 0.0:
            return T
        dp = self._rng_perception.normal(0.0, s_p, 3) if s_p > 0 else np.zeros(3)
        dyaw = float(self._rng_perception.normal(0.0, s_yaw)) if s_yaw > 0 else 0.0
        return pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, dyaw) @ T.rotation, T.translation + dp)

    # ----------------------------------------------------------------- payload
    def mass_factor(self, name: str) -> float:
        """True mass / declared mass of object ``name`` (drawn once per object and run)."""
        if name not in self._mass_factor:
            e = self.spec.mass_error
            self._mass_factor[name] = 1.0 + (float(self._rng_mass.uniform(-e, e)) if e > 0
                                             else 0.0)
        return self._mass_factor[name]

    def true_inertia(self, obj: WorldObject) -> pin.Inertia:
        """The object's true spatial inertia (the declared one scaled by its mass factor)."""
        inertia = obj.inertia()
        k = self.mass_factor(obj.name)
        return pin.Inertia(k * inertia.mass, inertia.lever, k * inertia.inertia)

    # ----------------------------------------------------------------- actuators
    def wheel_speed_scale(self) -> tuple[float, float]:
        """(right, left) fraction of the commanded wheel speeds delivered this control tick."""
        s = self.spec.wheel_slip
        if s == 0.0:
            return 1.0, 1.0
        lost = self._rng_slip.uniform(0.0, s, 2)
        return 1.0 - float(lost[0]), 1.0 - float(lost[1])

    def effort_limits(self, limits: np.ndarray) -> None:
        """Weaken the weak motor's entry of the simulator's effort limits (in place)."""
        weak = self.spec.weak_motor
        if weak is not None:
            limits[self.robot.joint_v(weak.joint)] *= weak.effort_scale

    # ----------------------------------------------------------------- sensors
    def measure(self, state: State) -> State:
        """The state as the encoders and the odometry report it (velocities exact)."""
        if not self.noisy_sensors:
            return state
        if self._row >= self._noise.shape[0]:
            self._noise = self._rng_sensors.standard_normal((_BLOCK, self._sigma_v.shape[0]))
            self._noise *= self._sigma_v
            self._row = 0
        dv = self._noise[self._row]
        self._row += 1
        q = pin.integrate(self.robot.model, state.q, dv)
        np.clip(q, self._lo, self._hi, out=q)
        return State(state.t, q, state.v)
