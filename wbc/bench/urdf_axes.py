"""A copy of a URDF whose chosen joints turn about their own z axis, the robot unchanged.

PlaCo's WheelTask takes a wheel's axle as the z axis of the wheel joint's frame; Fetch's wheel
joints turn about y. :func:`joints_about_z` rotates each named joint's frame by the rotation R
with R e_z = a (a: the joint's axis in its frame) and counter-rotates what hangs from the joint
(the child link's inertial, visual and collision origins and the child joints' origins) by R^T,
so every link keeps its pose in the world and the joint turns about the same line:

    T_parent_joint' = T_parent_joint R,   axis' = e_z,   T_joint'_x = R^T T_joint_x.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError, UnknownNameError

__all__ = ["joints_about_z"]


def _origin(elem: ET.Element | None) -> pin.SE3:
    o = None if elem is None else elem.find("origin")
    if o is None:
        return pin.SE3.Identity()
    xyz = np.array([float(x) for x in o.get("xyz", "0 0 0").split()])
    rpy = np.array([float(x) for x in o.get("rpy", "0 0 0").split()])
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)


def _set_origin(elem: ET.Element, T: pin.SE3) -> None:
    o = elem.find("origin")
    if o is None:
        o = ET.SubElement(elem, "origin")
    o.set("xyz", " ".join(f"{x:.17g}" for x in T.translation))
    o.set("rpy", " ".join(f"{x:.17g}" for x in pin.rpy.matrixToRpy(T.rotation)))


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation R with R e_z = axis (unit)."""
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).matrix()


def joints_about_z(urdf: str | Path, joints: tuple[str, ...], out: str | Path) -> Path:
    """Write to ``out`` a copy of ``urdf`` in which each of ``joints`` turns about its z axis.

    Args:
        urdf: The source URDF file.
        joints: Names of revolute or continuous joints to rotate.
        out: The file to write (its folder is created). Mesh paths are not rewritten: a URDF
            with relative mesh files should be written next to the source.

    Returns:
        ``out`` as a Path.

    Raises:
        UnknownNameError: A joint is not in the URDF.
        InvalidInputError: A joint is not revolute/continuous, or its axis is zero.
    """
    tree = ET.parse(str(urdf))
    root = tree.getroot()
    by_name = {j.get("name", ""): j for j in root.iter("joint")}
    links = {ln.get("name"): ln for ln in root.iter("link")}
    for name in joints:
        joint = by_name.get(name)
        if joint is None:
            raise UnknownNameError("joint", name, by_name)
        if joint.get("type") not in ("revolute", "continuous"):
            raise InvalidInputError(f"{urdf}: joint {name!r}: expected a revolute or continuous "
                                    f"joint, got type {joint.get('type')!r}")
        ax = joint.find("axis")
        xyz = ax.get("xyz", "1 0 0") if ax is not None else "1 0 0"  # URDF's default axis
        a = np.array([float(x) for x in xyz.split()])
        if not np.linalg.norm(a) > 0:
            raise InvalidInputError(f"{urdf}: joint {name!r}: axis must be nonzero, got {a}")
        R = pin.SE3(_z_to(a / np.linalg.norm(a)), np.zeros(3))
        _set_origin(joint, _origin(joint) * R)
        if ax is None:
            ax = ET.SubElement(joint, "axis")
        ax.set("xyz", "0 0 1")
        child_elem = joint.find("child")
        if child_elem is None:
            raise InvalidInputError(f"{urdf}: joint {name!r}: no <child> element")
        child = child_elem.get("link")
        hung = [e for tag in ("inertial", "visual", "collision") for e in links[child].iter(tag)]
        hung += [j for j in by_name.values()
                 if (parent := j.find("parent")) is not None and parent.get("link") == child]
        for elem in hung:
            _set_origin(elem, R.inverse() * _origin(elem))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(str(out), xml_declaration=True, encoding="utf-8")
    return out
