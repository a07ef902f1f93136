"""Whole-body tasks, one per module, each an error and its Jacobian in nu (:class:`Task`)."""

from wbc.wholebody.tasks.base_task import BaseTask
from wbc.wholebody.tasks.base_twist_task import BaseTwistTask
from wbc.wholebody.tasks.frame_task import FrameTask
from wbc.wholebody.tasks.joint_centering_task import JointCenteringTask
from wbc.wholebody.tasks.posture_task import PostureTask
from wbc.wholebody.tasks.task import Task

__all__ = ["BaseTask", "BaseTwistTask", "FrameTask", "JointCenteringTask", "PostureTask", "Task"]
