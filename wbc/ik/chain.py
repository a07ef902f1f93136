"""A serial kinematic chain between two frames of a Pinocchio model, prepared for IK.

The chain's joints are those that move the ``tip`` frame relative to the ``base`` frame: the
joints supporting the tip that do not also support the base (``model.supports``). Every other
joint of the model is locked at the model's neutral configuration (for Fetch: the planar base at
the origin, the head and the fingers at 0; joints that support both frames cancel out anyway).

The chain vector ``q`` (length ``n``, chain order from base to tip, TRAC-IK's convention) holds
one number per joint: the position of a revolute or prismatic joint, the angle of a continuous
joint (Pinocchio stores those as (cos, sin), nq=2). Continuous joints (and revolute joints without
finite limits) have no limits; solvers return them wrapped to [-pi, pi).

For speed the solvers run on a small "fast" Pinocchio model of the chain alone, whose root is the
base frame and whose continuous joints are plain revolute joints (nq = nv = n). Every solution is
then checked by forward kinematics on the full model (:meth:`Chain.fk`), which shares nothing
with the fast model but the URDF numbers.

Error twist of the tip relative to a target, expressed in the TARGET frame (KDL's
``diffRelative``, the quantity TRAC-IK compares with its ``bounds`` and ``eps``)::

    e = [ R_t^T (p_tip - p_t) ; log3(R_t^T R_tip) ]      (x, y, z in m; rx, ry, rz in rad)
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.angles import wrap_angle
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.ik._kernels import pose_defect, to_full, wrap_within

_CONTINUOUS = {
    "JointModelRUBX": pin.JointModelRX,
    "JointModelRUBY": pin.JointModelRY,
    "JointModelRUBZ": pin.JointModelRZ,
}
_BIG = 1e10  # a joint limit beyond this magnitude counts as "no limit"
_UNBOUNDED_PRISMATIC_RANGE = 1.0  # [m] sampling range of a prismatic joint without limits


class ChainError(InvalidInputError):
    """The base and tip frames do not define a chain the IK can solve."""


class UnknownFrameError(UnknownNameError):
    """A frame name is not in the model; the message lists every valid frame name."""

    def __init__(self, name: str, valid):
        super().__init__("frame", name, valid)
        self.args = (f"unknown frame {name!r}; valid frames: {', '.join(self.valid)}",)


def as_model(model_or_robot: Any) -> pin.Model:
    """The pinocchio Model of a ``pin.Model`` or of an object with a ``.model`` (a wbc Robot)."""
    model = getattr(model_or_robot, "model", model_or_robot)
    if not isinstance(model, pin.Model):
        raise InvalidInputError(
            f"expected a pinocchio.Model or an object with a .model (wbc.Robot), "
            f"got {type(model_or_robot).__name__}"
        )
    return model


def as_pose(T_base_target: Any, name: str = "T_base_target") -> tuple[np.ndarray, np.ndarray]:
    """Validate a pose given as a ``pin.SE3`` or a 4x4 homogeneous matrix.

    Returns:
        (R, p): the 3x3 rotation (C-contiguous copy) and the position [m].

    Raises:
        InvalidInputError: wrong shape, NaN/inf entries, a rotation that is not orthonormal
            with determinant +1 (tolerance 1e-6), or a last row other than [0, 0, 0, 1].
    """
    if isinstance(T_base_target, pin.SE3):
        R = np.ascontiguousarray(T_base_target.rotation)
        p = np.array(T_base_target.translation)
    else:
        try:
            T = np.asarray(T_base_target, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name} must be a pin.SE3 or a 4x4 array: {exc}") from None
        if T.shape != (4, 4):
            raise InvalidInputError(f"{name} must be a pin.SE3 or a 4x4 array, got shape {T.shape}")
        if not np.all(np.isfinite(T)):
            raise InvalidInputError(f"{name} has NaN or infinite entries")
        if np.max(np.abs(T[3] - (0.0, 0.0, 0.0, 1.0))) > 1e-9:  # noqa: SIM300
            raise InvalidInputError(f"{name}: last row must be [0, 0, 0, 1], got {T[3].tolist()}")
        R = np.ascontiguousarray(T[:3, :3])
        p = T[:3, 3].copy()
    defect = pose_defect(R, p)
    if defect == 1:
        raise InvalidInputError(f"{name} has NaN or infinite entries")
    if defect == 2:
        ortho = np.max(np.abs(R.T @ R - np.eye(3)))
        raise InvalidInputError(
            f"{name}: rotation is not a rotation matrix (|R^T R - I| = {ortho:.2e}, "
            f"det = {np.linalg.det(R):.3f})"
        )
    return R, p


def as_tolerances(tolerances: Any) -> np.ndarray:
    """Per-axis bounds on the error twist: None -> zeros(6); else 6 values >= 0 (inf = free).

    Order (x, y, z, rx, ry, rz) in the target frame, m and rad.
    """
    if tolerances is None:
        return np.zeros(6)
    try:
        b = np.asarray(tolerances, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"tolerances must be 6 numbers: {exc}") from None
    if b.shape != (6,):
        raise InvalidInputError(
            f"tolerances must be 6 numbers (x, y, z, rx, ry, rz), got {b.size}"
        )
    if np.any(np.isnan(b)) or np.any(b < 0.0):
        raise InvalidInputError(f"tolerances must be >= 0 (inf = free axis), got {b.tolist()}")
    return b


class Chain:
    """The joints between a base frame and a tip frame, with everything IK needs precomputed.

    Build it through :func:`get_chain` (cached per model, base and tip). The chain snapshots the
    model's limits and geometry when built: after changing the model, call :func:`clear_cache`.

    Attributes:
        model: The full pinocchio Model.
        base, tip: Frame names.
        joint_names: Names of the chain's joints, base to tip.
        n: Number of joints.
        lower, upper: Joint limits [rad or m]; -inf / inf for continuous joints.
        continuous: True for joints without limits that are revolute (wrapped to [-pi, pi)).
        sample_lower, sample_upper: Box of random configurations (continuous: [-pi, pi]).
        fast_model: The chain alone as a pinocchio Model (root = base frame, nq = nv = n).
        fast_tip_id: Frame id of the tip in ``fast_model``.
    """

    def __init__(self, model: pin.Model, base: str, tip: str):
        self.model = model
        self.base = base
        self.tip = tip
        self.base_frame_id = _frame_id(model, base)
        self.tip_frame_id = _frame_id(model, tip)
        base_joint = model.frames[self.base_frame_id].parentJoint
        tip_joint = model.frames[self.tip_frame_id].parentJoint
        base_support = set(model.supports[base_joint])
        ids = [j for j in model.supports[tip_joint] if j != 0 and j not in base_support]
        if not ids:
            raise ChainError(f"no joint moves frame {tip!r} relative to frame {base!r}")
        self.joint_ids = tuple(ids)
        self.joint_names = tuple(model.names[j] for j in ids)
        self.n = len(ids)

        lower, upper, continuous, slo, shi, idx_q, nq = [], [], [], [], [], [], []
        fast_joints = []
        for j in ids:
            jm = model.joints[j]
            kind = jm.shortname()
            iq = jm.idx_q
            if kind in _CONTINUOUS or kind == "JointModelRevoluteUnboundedUnaligned":
                fast_joints.append(_fast_continuous(jm, kind))
                lower.append(-np.inf)
                upper.append(np.inf)
                continuous.append(True)
                slo.append(-np.pi)
                shi.append(np.pi)
            elif jm.nq == 1 and jm.nv == 1:
                fast_joints.append(jm)
                lo = float(model.lowerPositionLimit[iq])
                hi = float(model.upperPositionLimit[iq])
                revolute = kind.startswith("JointModelR")
                if not (np.isfinite(lo) and np.isfinite(hi)) or max(abs(lo), abs(hi)) > _BIG:
                    lo, hi = -np.inf, np.inf
                    r = np.pi if revolute else _UNBOUNDED_PRISMATIC_RANGE
                    slo.append(-r)
                    shi.append(r)
                    continuous.append(revolute)
                else:
                    if lo > hi:
                        raise ChainError(f"joint {model.names[j]!r} has lower limit {lo} > {hi}")
                    slo.append(lo)
                    shi.append(hi)
                    continuous.append(False)
                lower.append(lo)
                upper.append(hi)
            else:
                raise ChainError(
                    f"joint {model.names[j]!r} ({kind}, nq={jm.nq}, nv={jm.nv}) is not supported "
                    "by the IK: chains may hold revolute, prismatic and continuous joints only"
                )
            idx_q.append(iq)
            nq.append(jm.nq)
        self.lower = _frozen(lower)
        self.upper = _frozen(upper)
        self.continuous = _frozen(continuous, dtype=bool)
        self.sample_lower = _frozen(slo)
        self.sample_upper = _frozen(shi)
        self._idx_q = np.array(idx_q, dtype=np.int64)
        self._is_pair = np.array(nq) == 2
        # Kernel-side limits: finite stand-ins for "no limit".
        self.kernel_lower = np.where(np.isfinite(self.lower), self.lower, -1e300)
        self.kernel_upper = np.where(np.isfinite(self.upper), self.upper, 1e300)
        # Writable copies for the numba kernels (a read-only array is another type to numba,
        # hence another compilation).
        self._k_continuous = np.array(self.continuous)
        self._k_lower = np.array(self.lower)
        self._k_upper = np.array(self.upper)
        bounded = np.isfinite(self.lower)
        middle = np.zeros(self.n)
        middle[bounded] = 0.5 * (self.lower[bounded] + self.upper[bounded])
        self._middle = _frozen(middle)
        self.q_full_neutral = pin.neutral(model)
        self.q_full_neutral.flags.writeable = False

        # Fast model: root = base frame, the chain's joints as nq = nv = 1 joints.
        data = model.createData()
        pin.framesForwardKinematics(model, data, self.q_full_neutral)
        T_base_anchor = data.oMf[self.base_frame_id].actInv(data.oMi[model.parents[ids[0]]])
        fast = pin.Model()
        fast.name = f"{model.name}:{base}->{tip}"
        parent = 0
        for k, (j, jm) in enumerate(zip(ids, fast_joints, strict=True)):
            placement = model.jointPlacements[j]
            if k == 0:
                placement = T_base_anchor * placement
            parent = fast.addJoint(parent, jm, placement, model.names[j])
        tip_frame = model.frames[self.tip_frame_id]
        self.fast_tip_id = fast.addFrame(
            pin.Frame(tip, parent, 0, tip_frame.placement, pin.FrameType.OP_FRAME)
        )
        self.fast_model = fast

    # -- configurations --------------------------------------------------------------------
    def middle(self) -> np.ndarray:
        """The middle of the joint limits (0 for continuous joints): TRAC-IK's nominal seed."""
        return self._middle.copy()

    def random(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration drawn uniformly in [sample_lower, sample_upper]."""
        return rng.uniform(self.sample_lower, self.sample_upper)

    def wrap(self, q: np.ndarray) -> np.ndarray:
        """Copy of q with the continuous joints wrapped to [-pi, pi)."""
        q = np.array(q, dtype=float)
        c = self.continuous
        q[c] = wrap_angle(q[c])
        return q

    def difference(self, q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
        """q_a - q_b, with the continuous joints' differences wrapped to [-pi, pi)."""
        d = np.asarray(q_a, dtype=float) - np.asarray(q_b, dtype=float)
        c = self.continuous
        d[c] = wrap_angle(d[c])
        return d

    def wrap_within(self, q: np.ndarray, out: np.ndarray) -> bool:
        """Write q into out with continuous joints wrapped; True if out is within the limits."""
        return wrap_within(q, self._k_continuous, self._k_lower, self._k_upper, out)

    def within_limits(self, q: np.ndarray, tol: float = 0.0) -> bool:
        """True if lower - tol <= q <= upper + tol for every joint."""
        q = np.asarray(q)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def check_q(self, q: Any, name: str = "q") -> np.ndarray:
        """Validate a chain vector (length n, finite); returns a float copy."""
        try:
            arr = np.array(q, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name} must be {self.n} numbers: {exc}") from None
        if arr.shape != (self.n,):
            raise InvalidInputError(
                f"{name} must have one entry per chain joint ({self.n}: "
                f"{', '.join(self.joint_names)}), got {arr.size}"
            )
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"{name} has NaN or infinite entries: {arr.tolist()}")
        return arr

    def to_full(self, q: np.ndarray, q_full: np.ndarray | None = None) -> np.ndarray:
        """Full-model configuration with the chain's joints set to q (others from q_full, or
        neutral)."""
        out = np.array(self.q_full_neutral if q_full is None else q_full, dtype=float)
        q = np.asarray(q, dtype=float)
        pair = self._is_pair
        single = ~pair
        out[self._idx_q[single]] = q[single]
        out[self._idx_q[pair]] = np.cos(q[pair])
        out[self._idx_q[pair] + 1] = np.sin(q[pair])
        return out

    def from_full(self, q_full: np.ndarray) -> np.ndarray:
        """The chain vector of a full-model configuration."""
        q_full = np.asarray(q_full, dtype=float)
        q = q_full[self._idx_q].copy()
        pair = self._is_pair
        q[pair] = np.arctan2(q_full[self._idx_q[pair] + 1], q_full[self._idx_q[pair]])
        return q

    # -- kinematics ------------------------------------------------------------------------
    def fk(self, q: np.ndarray, data: pin.Data | None = None) -> pin.SE3:
        """T_base_tip by forward kinematics on the FULL model (the reference the solvers' answers
        are checked against). Pass a ``data`` of ``model`` to avoid allocating one."""
        data = self.model.createData() if data is None else data
        q_full = np.array(self.q_full_neutral)
        to_full(np.asarray(q, dtype=float), self._idx_q, self._is_pair, q_full)
        pin.forwardKinematics(self.model, data, q_full)
        T_world_base = pin.updateFramePlacement(self.model, data, self.base_frame_id)
        T_world_tip = pin.updateFramePlacement(self.model, data, self.tip_frame_id)
        return T_world_base.actInv(T_world_tip)

    def error_twist(self, q: np.ndarray, T_base_target: Any,
                    data: pin.Data | None = None) -> np.ndarray:
        """The error twist e(q) (6,) of the tip relative to the target, in the target frame
        (see the module docstring), by full-model forward kinematics. No tolerances applied."""
        R_t, p_t = as_pose(T_base_target)
        T = self.fk(q, data)
        e = np.empty(6)
        e[:3] = R_t.T @ (T.translation - p_t)
        e[3:] = pin.log3(R_t.T @ T.rotation)
        return e


def bounded_error(e: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Copy of the error twist with the components inside their bound set to 0 (TRAC-IK)."""
    e = np.array(e, dtype=float)
    e[np.abs(e) <= bounds] = 0.0
    return e


def _frame_id(model: pin.Model, name: str) -> int:
    if not isinstance(name, str) or not model.existFrame(name):
        raise UnknownFrameError(str(name), [f.name for f in model.frames])
    return model.getFrameId(name)


def _fast_continuous(jm, kind: str):
    if kind in _CONTINUOUS:
        return _CONTINUOUS[kind]()
    axis = np.asarray(jm.extract().axis, dtype=float)
    return pin.JointModelRevoluteUnaligned(axis)


def _frozen(values, dtype=float) -> np.ndarray:
    a = np.array(values, dtype=dtype)
    a.flags.writeable = False
    return a


_CACHE: OrderedDict[tuple, Chain] = OrderedDict()
_CACHE_SIZE = 64
_LOCK = threading.Lock()


def get_chain(model_or_robot: Any, base: str, tip: str) -> Chain:
    """The :class:`Chain` from ``base`` to ``tip`` of a pinocchio Model (or wbc Robot), cached.

    The cache key is (model identity, base, tip); the chain holds a reference to the model, so
    the identity stays valid while it is cached (at most 64 chains, least recently used first
    out).

    Raises:
        UnknownFrameError: ``base`` or ``tip`` is not a frame of the model (the message lists
            the valid frame names; a subclass of UnknownNameError).
        ChainError: no joint between the frames, or a joint type the IK does not handle.
    """
    model = as_model(model_or_robot)
    key = (id(model), base, tip)
    with _LOCK:
        chain = _CACHE.get(key)
        if chain is not None and chain.model is model:
            _CACHE.move_to_end(key)
            return chain
    chain = Chain(model, base, tip)
    with _LOCK:
        _CACHE[key] = chain
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return chain


def clear_cache() -> None:
    """Forget every cached chain (and the solvers built on them by :func:`wbc.ik.solve`)."""
    with _LOCK:
        _CACHE.clear()
