"""A rigid payload (a held object) added to a model's body inertia.

A grasped object moves with the gripper, so the arm carries its inertia: its spatial inertia
about its own frame, ``I_obj``, expressed in the frame of the joint that carries the gripper,
``(T_joint_frame * T_frame_payload).act(I_obj)``, is added to that joint's body inertia. Both the
simulator (the true object) and the controllers (the object they believe is held) own a copy of
the robot's model and load it this way.
"""

from __future__ import annotations

import pinocchio as pin

from wbc.errors import InvalidInputError

__all__ = ["PayloadMixin", "attach_payload"]


def attach_payload(model: pin.Model, frame: str, inertia: pin.Inertia,
                   T_frame_payload: pin.SE3) -> tuple[int, pin.Inertia]:
    """Add a rigid payload's inertia to the body that carries ``frame``, in place.

    The payload's spatial inertia, given about its own frame, is expressed in the parent
    joint's frame, ``(T_joint_frame * T_frame_payload).act(inertia)``, and added to
    ``model.inertias[joint]``.

    Args:
        model: Model to modify (a copy owned by the caller).
        frame: Frame the payload is rigidly attached to, e.g. ``"gripper_link"``.
        inertia: Spatial inertia of the payload in its frame (mass [kg], CoM [m], rotational
            inertia [kg m^2] about the CoM).
        T_frame_payload: Pose of the payload's frame in ``frame``.

    Returns:
        ``(joint_id, original_inertia)`` so the caller can restore the body.
    """
    if not model.existFrame(frame):
        raise InvalidInputError(f"unknown frame {frame!r} for the payload; valid frames: "
                                f"{', '.join(f.name for f in model.frames)}")
    f = model.frames[model.getFrameId(frame)]
    jid = f.parentJoint
    original = pin.Inertia(model.inertias[jid])
    model.inertias[jid] = original + (f.placement * T_frame_payload).act(inertia)
    return jid, original


class PayloadMixin:
    """``set_payload`` / ``clear_payload`` for a class that owns a copy ``self.model``.

    The class must initialise ``self._payload_original = {}``.
    """

    model: pin.Model
    _payload_original: dict[int, pin.Inertia]

    def set_payload(self, frame: str = "gripper_link", inertia: pin.Inertia | None = None,
                    T_frame_payload: pin.SE3 | None = None) -> None:
        """Rigidly attach a payload (a held object) to ``frame``; replaces a previous one.

        Args:
            frame: Frame holding the payload.
            inertia: Payload's spatial inertia about its own frame.
            T_frame_payload: Pose of the payload's frame in ``frame`` (identity by default).
        """
        if not isinstance(inertia, pin.Inertia):
            raise InvalidInputError(f"set_payload: inertia must be a pin.Inertia, got "
                                    f"{inertia!r}")
        self.clear_payload()
        T = pin.SE3.Identity() if T_frame_payload is None else T_frame_payload
        jid, original = attach_payload(self.model, frame, inertia, T)
        self._payload_original[jid] = original

    def clear_payload(self) -> None:
        """Remove the payload: restore the bodies' original inertias."""
        for jid, original in self._payload_original.items():
            self.model.inertias[jid] = original
        self._payload_original.clear()
