"""RunLog: the time series of a run, in memory, saved as .npz (and CSV on request).

Rows are recorded at a decimated rate (``decimation`` steps per row; 1 = every step). Each row
holds the time ``t`` [s], the full model's ``q`` (nq,) and ``v`` (nv,), the applied effort
``tau`` (nv,) [N m | N], and any named channels (``q_ref``, ``base_ref`` (x, y, yaw),
``wheel_speed``, ``object/<name>`` pose xyz + quaternion xyzw, ...), each a fixed-width vector.
A channel missing from a row (it started later or stopped) reads as NaN there.

``meta`` is a JSON-able dict (robot, scenario, seed, dt, joint names, channel descriptions...).

The .npz layout: ``t`` (N,), ``q`` (N, nq), ``v`` (N, nv), ``tau`` (N, nv), ``channel_<i>``
(N, k_i), ``channel_names`` (a JSON list giving the name of channel i) and ``meta`` (a JSON
string); no pickles. Saving works part-way through a run (what is logged so far), and is atomic
(a temporary file renamed into place).
"""

from __future__ import annotations

import csv
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from wbc.errors import InvalidInputError

__all__ = ["RunLog", "q_entry_names", "state_changes", "v_entry_names"]


def q_entry_names(robot) -> list[str]:
    """Names of the entries of q: ``base.x, base.y, base.cos_yaw, base.sin_yaw``, ``j.cos,
    j.sin`` for a continuous joint, the joint name otherwise."""
    names = []
    model = robot.model
    for j in range(1, model.njoints):
        name, jm = model.names[j], model.joints[j]
        if jm.nq == 4 and jm.nv == 3:
            names += [f"{name}.x", f"{name}.y", f"{name}.cos_yaw", f"{name}.sin_yaw"]
        elif jm.nq == 2 and jm.nv == 1:
            names += [f"{name}.cos", f"{name}.sin"]
        else:
            names += [name] if jm.nq == 1 else [f"{name}.{k}" for k in range(jm.nq)]
    return names


def v_entry_names(robot) -> list[str]:
    """Names of the entries of v: ``base.vx, base.vy, base.omega``, then joint names."""
    names = []
    model = robot.model
    for j in range(1, model.njoints):
        name, jm = model.names[j], model.joints[j]
        if jm.nq == 4 and jm.nv == 3:
            names += [f"{name}.vx", f"{name}.vy", f"{name}.omega"]
        else:
            names += [name] if jm.nv == 1 else [f"{name}.{k}" for k in range(jm.nv)]
    return names


class RunLog:
    """Time series of a run.

    Args:
        meta: JSON-able metadata (copied).
        decimation: Record one row every ``decimation`` calls of :meth:`due`.

    Example:
        >>> log = RunLog.for_robot(robot, dt=1e-3, decimation=10)
        >>> if log.due():
        ...     log.record(t, q, v, tau, base_ref=[x, y, yaw])
        >>> log.save("runs/demo/log.npz")
    """

    def __init__(self, meta: Mapping[str, Any] | None = None, decimation: int = 1):
        if int(decimation) != decimation or decimation < 1:
            raise InvalidInputError(f"RunLog.decimation: expected an integer >= 1, got "
                                    f"{decimation!r}")
        self.meta: dict[str, Any] = dict(meta) if meta is not None else {}
        self.decimation = int(decimation)
        self._calls = 0
        self._t: list[float] = []  # [s] one per row
        self._rows: dict[str, list[np.ndarray]] = {"q": [], "v": [], "tau": []}
        self._channels: dict[str, tuple[int, list[tuple[int, np.ndarray]]]] = {}
        self._cache: dict[str, np.ndarray] = {}

    @classmethod
    def for_robot(cls, robot, dt: float | None = None, decimation: int = 1,
                  **meta: Any) -> RunLog:
        """A log with the robot's name, sizes and entry names in ``meta``."""
        info: dict[str, Any] = {
            "robot": robot.name, "nq": robot.nq, "nv": robot.nv,
            "joint_names": list(robot.joint_names),
            "q_names": q_entry_names(robot), "v_names": v_entry_names(robot),
            "decimation": int(decimation), "channels": {},
        }
        if dt is not None:
            info["dt"] = float(dt)
        info.update(meta)
        return cls(info, decimation)

    # ----------------------------------------------------------------- recording
    def due(self) -> bool:
        """Call once per simulation step: True on the steps a row should be recorded
        (the 1st, then every ``decimation``-th)."""
        due = self._calls % self.decimation == 0
        self._calls += 1
        return due

    def record(self, t: float, q, v, tau, **channels) -> None:
        """Append one row (always; use :meth:`due` to decimate).

        Args:
            t: Time [s].
            q: Full-model configuration (nq,) (copied).
            v: Full-model velocity (nv,) [rad/s | m/s] (copied).
            tau: Applied generalised efforts (nv,) [N m | N] (copied).
            **channels: Named vectors (or scalars) of a fixed width per name.
        """
        rows = self._rows
        n = len(self._t)
        if n:
            for key, x in (("q", q), ("v", v), ("tau", tau)):
                if np.shape(x) != rows[key][0].shape:
                    raise InvalidInputError(f"RunLog.record: {key} has shape {np.shape(x)}, "
                                            f"earlier rows {rows[key][0].shape}")
        self._t.append(float(t))
        rows["q"].append(np.array(q, dtype=float))
        rows["v"].append(np.array(v, dtype=float))
        rows["tau"].append(np.array(tau, dtype=float))
        for name, value in channels.items():
            arr = np.array(value, dtype=float).reshape(-1)
            entry = self._channels.get(name)
            if entry is None:
                self._channels[name] = (arr.shape[0], [(n, arr)])
            else:
                if arr.shape[0] != entry[0]:
                    raise InvalidInputError(f"RunLog.record: channel {name!r} has width "
                                            f"{arr.shape[0]}, earlier rows {entry[0]}")
                entry[1].append((n, arr))
        self._cache.clear()

    def describe(self, name: str, text: str) -> None:
        """Describe a channel in ``meta["channels"]``."""
        self.meta.setdefault("channels", {})[name] = text

    def __len__(self) -> int:
        return len(self._t)

    # ----------------------------------------------------------------- access
    def _stacked(self, key: str) -> np.ndarray:
        if key not in self._cache:
            if key == "t":
                self._cache[key] = np.array(self._t, dtype=float)
            else:
                rows = self._rows[key]
                self._cache[key] = np.array(rows, dtype=float) if rows else np.zeros((0, 0))
        return self._cache[key]

    @property
    def t(self) -> np.ndarray:
        """(N,) times [s]."""
        return self._stacked("t")

    @property
    def q(self) -> np.ndarray:
        """(N, nq) configurations."""
        return self._stacked("q")

    @property
    def v(self) -> np.ndarray:
        """(N, nv) velocities."""
        return self._stacked("v")

    @property
    def tau(self) -> np.ndarray:
        """(N, nv) applied efforts."""
        return self._stacked("tau")

    @property
    def channel_names(self) -> list[str]:
        """Names of the recorded channels, in the order they first appeared."""
        return list(self._channels)

    def channel(self, name: str) -> np.ndarray:
        """(N, k) values of a channel, NaN in rows where it was not recorded."""
        if name not in self._channels:
            from wbc.errors import UnknownNameError

            raise UnknownNameError("channel", name, self._channels)
        key = "ch:" + name
        if key not in self._cache:
            width, entries = self._channels[name]
            out = np.full((len(self), width), np.nan)
            if entries:
                idx = np.fromiter((i for i, _ in entries), dtype=int, count=len(entries))
                out[idx] = np.stack([a for _, a in entries])
            self._cache[key] = out
        return self._cache[key]

    @property
    def channels(self) -> dict[str, np.ndarray]:
        """Every channel by name, each (N, k)."""
        return {name: self.channel(name) for name in self._channels}

    # ----------------------------------------------------------------- files
    def save(self, path: str | Path) -> Path:
        """Write the log (so far) to ``path`` (.npz, written atomically). Returns the path."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz") if path.suffix else \
                path.with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        names = self.channel_names
        arrays = {"t": self.t, "q": self.q, "v": self.v, "tau": self.tau,
                  "meta": np.array(json.dumps(self.meta, default=_json_default)),
                  "channel_names": np.array(json.dumps(names))}
        for i, name in enumerate(names):
            arrays[f"channel_{i}"] = self.channel(name)
        fd, tmp = tempfile.mkstemp(prefix=path.name, suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                # numpy's stub types **kwds as possibly allow_pickle; our keys never are.
                np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return path

    @classmethod
    def load(cls, path: str | Path) -> RunLog:
        """Read a log written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise InvalidInputError(f"{path}: run log not found")
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                names = json.loads(str(z["channel_names"]))
                t, q, v, tau = (np.array(z[k]) for k in ("t", "q", "v", "tau"))
                chans = {name: np.array(z[f"channel_{i}"]) for i, name in enumerate(names)}
        except (KeyError, ValueError, OSError) as exc:
            raise InvalidInputError(f"{path}: not a wbc run log: {exc}") from exc
        log = cls(meta, int(meta.get("decimation", 1)) if isinstance(meta, dict) else 1)
        for i in range(t.shape[0]):
            row = {name: arr[i] for name, arr in chans.items() if not np.all(np.isnan(arr[i]))}
            log.record(t[i], q[i], v[i], tau[i], **row)
        for name, arr in chans.items():  # channels that are NaN everywhere keep their width
            if name not in log._channels:
                log._channels[name] = (arr.shape[1], [])
        return log

    def to_csv(self, path: str | Path) -> Path:
        """Write every row as CSV: t, q entries, v entries, tau entries, channel entries."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        n = len(self)
        q, v, tau = self.q, self.v, self.tau
        nq = q.shape[1] if n else 0
        nv = v.shape[1] if n else 0
        q_names = self.meta.get("q_names") or [str(i) for i in range(nq)]
        v_names = self.meta.get("v_names") or [str(i) for i in range(nv)]
        header = ["t"] + [f"q:{s}" for s in q_names] + [f"v:{s}" for s in v_names] \
            + [f"tau:{s}" for s in v_names]
        blocks = [self.t[:, None], q.reshape(n, -1), v.reshape(n, -1), tau.reshape(n, -1)]
        for name in self.channel_names:
            arr = self.channel(name)
            header += [f"{name}[{k}]" for k in range(arr.shape[1])]
            blocks.append(arr)
        table = np.hstack(blocks) if n else np.zeros((0, len(header)))
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for row in table:
                w.writerow([repr(float(x)) for x in row])
        return path


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"meta value {obj!r} of type {type(obj).__name__} is not JSON-able")


def state_changes(log) -> list[list]:
    """[[t_start, name], ...] of the task state machine from a log's ``state_index`` channel
    (index into ``meta["states"]``; -1 after the last state: "done", or "failed" when
    ``meta["success"]`` is False). Empty when the log has neither."""
    meta = getattr(log, "meta", None) or {}
    names = list(meta.get("states") or [])
    values = (getattr(log, "channels", None) or {}).get("state_index")
    t = np.asarray(log.t, dtype=float).reshape(-1)
    if not names or values is None or np.shape(values)[:1] != t.shape or len(t) == 0:
        return []
    index = np.asarray(values, dtype=float).reshape(len(t), -1)[:, 0]
    ok = np.isfinite(index) & np.isfinite(t)
    t, index = t[ok], np.round(index[ok]).astype(int)
    changes: list[list] = []
    last = None
    for tk, i in zip(t, index, strict=True):
        if 0 <= i < len(names):
            name = str(names[i])
        elif i == -1 and changes:
            name = "failed" if meta.get("success") is False else "done"
        else:
            name = ""
        if name != last:
            changes.append([round(float(tk), 4), name])
            last = name
    return changes
