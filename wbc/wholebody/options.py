"""Options of the whole-body controller (``control.whole_body`` in a scenario), validated."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from wbc.errors import InvalidInputError

__all__ = ["INFEASIBLE_MODES", "LEVELS", "WholeBodyOptions"]

LEVELS = ("velocity", "torque")
INFEASIBLE_MODES = ("raise", "slack")  # what an infeasible QP does (wbc.wholebody.qp)


@dataclass(frozen=True)
class WholeBodyOptions:
    """How the whole-body controller weighs its tasks and limits.

    Gains are in [1/s] (an error decays as exp(-gain t)); weights are dimensionless multipliers
    of each task's error in its own unit ([m], [rad]); only their ratios matter.

    Attributes:
        level: ``"velocity"`` (a QP in nu per tick, nu driving the wheel PI and computed torque)
            or ``"torque"`` (an inverse-dynamics QP in (nu_dot, tau)).
        rate_hz: QP rate [Hz] (one QP per control tick).
        ee_gain: Gripper pose task gain [1/s].
        ee_position_weight: Weight of the gripper's position error [1/m].
        ee_orientation_weight: Weight of its orientation error [1/rad].
        base_gain: Base pose task gain [1/s].
        base_position_weight: Weight of the base's position error while the gripper has a
            task-space reference [1/m]; 0 (default) lets the base go where the gripper and the
            posture need it.
        base_heading_weight: Weight of the base's heading error with a gripper reference [1/rad].
        posture_gain: Posture task gain [1/s].
        posture_weight: Weight of the joint reference while the gripper has a task-space
            reference (a regulariser) [1/rad].
        tracking_weight: Weight of the base and joint references when the gripper has no
            task-space reference (the controller then tracks the joint and base plans).
        centering_weight: Weight of joint-range centring [-].
        joint_limit_gain: Rate of the joint-position velocity dampers [1/s].
        joint_limit_margin: Their safety margin [rad | m].
        velocity_scale: Fraction of every velocity limit used (joints, base, wheels), (0, 1].
        on_infeasible: ``"raise"`` or ``"slack"`` (:mod:`wbc.wholebody.qp`).
        kp: Torque level: task-space stiffness [1/s^2] (damping kd = 2 sqrt(kp)).
        zmp: Keep the zero-moment point inside the support polygon (a QP constraint).
        zmp_margin: Distance the ZMP keeps from the polygon's edges with ``zmp`` [m].
        collision_avoidance: Keep the arm's links, the gripper and the held object off the
            world (robot + world + held object collision model): a velocity damper on each
            link's closest pair (:class:`~wbc.wholebody.limits.CollisionDistanceLimit`).
        collision_gain: The dampers' rate [1/s]: a distance d may shrink at most at
            ``collision_gain (d - collision_safety)``.
        collision_safety: The distance the dampers keep [m].
        collision_influence: The distance below which a pair's damper acts [m]
            (> collision_safety).
        collision_recovery_speed: Largest speed asked of a link closer than the safety
            distance, to back away [m/s] (> 0).
    """

    level: str = "velocity"
    rate_hz: float = 200.0
    ee_gain: float = 20.0
    ee_position_weight: float = 1.0
    ee_orientation_weight: float = 0.5
    base_gain: float = 2.0
    base_position_weight: float = 0.0
    base_heading_weight: float = 0.0
    posture_gain: float = 2.0
    posture_weight: float = 0.01
    tracking_weight: float = 1.0
    centering_weight: float = 0.0
    joint_limit_gain: float = 5.0
    joint_limit_margin: float = 0.02
    velocity_scale: float = 1.0
    on_infeasible: str = "raise"
    kp: float = 400.0
    zmp: bool = False
    zmp_margin: float = 0.02
    collision_avoidance: bool = False
    collision_gain: float = 5.0
    collision_safety: float = 0.01
    collision_influence: float = 0.10
    collision_recovery_speed: float = 0.05

    def __post_init__(self) -> None:
        if self.level not in LEVELS:
            raise InvalidInputError(f"whole_body.level: expected one of {', '.join(LEVELS)}, "
                                    f"got {self.level!r}")
        if self.on_infeasible not in INFEASIBLE_MODES:
            raise InvalidInputError(f"whole_body.on_infeasible: expected one of "
                                    f"{', '.join(INFEASIBLE_MODES)}, got {self.on_infeasible!r}")
        for flag in ("zmp", "collision_avoidance"):
            if not isinstance(getattr(self, flag), bool):
                raise InvalidInputError(f"whole_body.{flag}: expected true or false, got "
                                        f"{getattr(self, flag)!r}")
        for f in fields(self):
            if f.name in ("level", "on_infeasible", "zmp", "collision_avoidance"):
                continue
            value = getattr(self, f.name)
            ok = (isinstance(value, (int, float, np.floating)) and not isinstance(value, bool)
                  and np.isfinite(value) and value >= 0)
            if f.name in ("rate_hz", "kp", "velocity_scale", "joint_limit_gain",
                          "collision_gain", "collision_recovery_speed"):
                ok = ok and value > 0
            if f.name == "velocity_scale":
                ok = ok and value <= 1
            if not ok:
                raise InvalidInputError(f"whole_body.{f.name}: expected a finite number >= 0 "
                                        f"(> 0 for rates, gains and scales; scale <= 1), got "
                                        f"{value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.collision_influence <= self.collision_safety:
            raise InvalidInputError(f"whole_body.collision_influence: expected more than "
                                    f"collision_safety ({self.collision_safety} m), got "
                                    f"{self.collision_influence} m")

    @classmethod
    def from_mapping(cls, raw: Mapping[str, Any] | None, where: str = "control.whole_body"
                     ) -> WholeBodyOptions:
        """Options from a YAML mapping; unknown keys are refused, naming the valid ones.

        Raises:
            InvalidInputError: naming ``where`` and the field.
        """
        raw = dict(raw or {})
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(raw) - set(valid))
        if unknown:
            raise InvalidInputError(f"{where}: unknown keys {unknown}; valid keys: "
                                    f"{', '.join(valid)}")
        try:
            return cls(**raw)
        except InvalidInputError as exc:
            raise InvalidInputError(f"{where}: {exc}") from None
