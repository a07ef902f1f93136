"""RunLog: recording, channels, decimation, .npz round trip, CSV."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import wbc
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.log import RunLog, q_entry_names, v_entry_names


def _filled(n=5, **kw):
    log = RunLog({"robot": "test", "seed": 3}, **kw)
    for k in range(n):
        extra = {"held": float(k % 2)}
        if k >= 2:
            extra["base_ref"] = [k, 2 * k, 0.1]
        log.record(0.01 * k, np.arange(4) + k, np.ones(3) * k, -np.ones(3) * k, **extra)
    return log


def test_record_and_read_back():
    log = _filled()
    assert len(log) == 5
    np.testing.assert_allclose(log.t, 0.01 * np.arange(5))
    assert log.q.shape == (5, 4) and log.v.shape == (5, 3) and log.tau.shape == (5, 3)
    assert log.channel("held").shape == (5, 1)
    ref = log.channel("base_ref")
    assert np.all(np.isnan(ref[:2])) and ref[4].tolist() == [4, 8, 0.1]
    assert set(log.channels) == {"held", "base_ref"}
    with pytest.raises(UnknownNameError, match="base_ref"):
        log.channel("nope")


def test_inputs_are_copied():
    log = RunLog()
    q = np.zeros(2)
    log.record(0.0, q, q, q)
    q[:] = 5.0
    assert log.q[0].tolist() == [0.0, 0.0]


def test_widths_are_checked():
    log = _filled()
    with pytest.raises(InvalidInputError, match="base_ref"):
        log.record(1.0, np.zeros(4), np.zeros(3), np.zeros(3), base_ref=[1, 2])
    with pytest.raises(InvalidInputError, match="q has shape"):
        log.record(1.0, np.zeros(5), np.zeros(3), np.zeros(3))


def test_decimation():
    log = RunLog(decimation=3)
    due = [log.due() for _ in range(7)]
    assert due == [True, False, False, True, False, False, True]
    with pytest.raises(InvalidInputError):
        RunLog(decimation=0)


def test_save_load_round_trip(tmp_path):
    log = _filled()
    log.describe("held", "1 while an object is held")
    path = log.save(tmp_path / "run" / "log")
    assert path.suffix == ".npz" and path.is_file()
    back = RunLog.load(path)
    assert len(back) == 5
    np.testing.assert_array_equal(back.q, log.q)
    np.testing.assert_array_equal(back.tau, log.tau)
    np.testing.assert_array_equal(back.channel("base_ref"), log.channel("base_ref"))
    assert back.meta["seed"] == 3 and back.meta["channels"]["held"].startswith("1 while")
    with np.load(path, allow_pickle=False) as z:  # no pickles inside
        assert json.loads(str(z["meta"]))["robot"] == "test"
    # saving part-way and again later overwrites atomically
    log.record(1.0, np.zeros(4), np.zeros(3), np.zeros(3), held=1.0)
    assert len(RunLog.load(log.save(path))) == 6
    assert not list(tmp_path.glob("run/*.tmp"))


def test_empty_log_saves_and_loads(tmp_path):
    back = RunLog.load(RunLog({"a": 1}).save(tmp_path / "empty.npz"))
    assert len(back) == 0 and back.meta == {"a": 1}


def test_load_rejects_other_files(tmp_path):
    with pytest.raises(InvalidInputError, match="not found"):
        RunLog.load(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(3))
    with pytest.raises(InvalidInputError, match="not a wbc run log"):
        RunLog.load(bad)


def test_csv_with_robot_names(tmp_path):
    robot = wbc.load_robot("fetch")
    log = RunLog.for_robot(robot, dt=1e-3)
    q = robot.pose("tuck")
    log.record(0.0, q, np.zeros(robot.nv), np.zeros(robot.nv), base_ref=[0.0, 0.0, 0.0])
    path = log.to_csv(tmp_path / "log.csv")
    with path.open() as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert header[0] == "t" and "q:base.x" in header and "q:upperarm_roll_joint.cos" in header
    assert "v:base.omega" in header and "tau:elbow_flex_joint" in header
    assert header[-3:] == ["base_ref[0]", "base_ref[1]", "base_ref[2]"]
    assert len(rows) == 2 and len(rows[1]) == len(header)
    assert len(q_entry_names(robot)) == robot.nq and len(v_entry_names(robot)) == robot.nv
    assert log.meta["dt"] == 1e-3 and log.meta["nq"] == robot.nq
