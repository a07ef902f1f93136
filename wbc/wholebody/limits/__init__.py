"""Whole-body limits, one per module, each linear inequalities ``G nu <= h`` (:class:`Limit`)."""

from wbc.wholebody.limits.base_acceleration import BaseAccelerationLimit
from wbc.wholebody.limits.collision_distance import CollisionDistanceLimit
from wbc.wholebody.limits.joint_position import JointPositionLimit
from wbc.wholebody.limits.joint_velocity import VelocityLimit
from wbc.wholebody.limits.limit import Limit
from wbc.wholebody.limits.wheel_speed import WheelSpeedLimit
from wbc.wholebody.limits.zmp_limit import ZMPLimit

__all__ = ["BaseAccelerationLimit", "CollisionDistanceLimit", "JointPositionLimit", "Limit",
           "VelocityLimit", "WheelSpeedLimit", "ZMPLimit"]
