"""`wbc bench wbc`: the drive-and-reach path, the measurements, the peers' models, the JSON."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import wbc.bench.wbc as bench_wbc
from wbc.bench.drive_and_reach import (
    RATE_HZ,
    axle_point,
    drive_and_reach_path,
    start_configuration,
)
from wbc.bench.tracking import TrackedRun, summarize
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.planning.cartesian import GripperPath, Segment
from wbc.robot import load_robot

HAS_RTB = importlib.util.find_spec("roboticstoolbox") is not None


@pytest.fixture(scope="module")
def robot():
    return load_robot("fetch")


@pytest.fixture(scope="module")
def path(robot):
    return drive_and_reach_path(robot)


def _short_path(robot) -> GripperPath:
    """Two 5 cm legs with 0.25 s ramps: 100 ticks each, the same shape as the benchmark's."""
    full = drive_and_reach_path(robot)
    p1 = full.T_start.translation + [0.05, 0.0, 0.0]
    legs = [Segment(end=tuple(p1)), Segment(end=tuple(p1 + [0.0, 0.05, 0.0]))]
    return GripperPath(full.T_start, legs, ramp=0.25)


# ---------------------------------------------------------------------------------------- path
def test_path_legs_speed_and_rest(robot, path):
    T0 = Configuration(robot, start_configuration(robot)).frame_placement("gripper_link")
    assert np.allclose(path.position(0.0), T0.translation)
    assert np.allclose(path.position(path.duration), T0.translation + [3.0, 1.0, 0.0])
    assert path.duration == pytest.approx(3.0 / 0.2 + 1.0 + 1.0 / 0.2 + 1.0)
    t = path.times(RATE_HZ)
    assert t[1] - t[0] == pytest.approx(1 / 200) and t[-1] == pytest.approx(path.duration)
    speed = np.linalg.norm(path.velocity(t), axis=1)
    assert speed.max() == pytest.approx(0.2, abs=1e-12)
    cruise = ((t > 1.0) & (t < 15.0)) | ((t > 17.0) & (t < 21.0))
    assert np.allclose(speed[cruise], 0.2, atol=1e-12)
    for at_rest in (0.0, 16.0, path.duration):  # start, corner, end
        assert np.linalg.norm(path.velocity(at_rest)) < 1e-12
        assert np.linalg.norm(path.acceleration(at_rest)) < 1e-12
    # Constant height and orientation; leg 1 along +x only, leg 2 along +y only.
    p = path.position(t)
    assert np.ptp(p[:, 2]) < 1e-12
    assert np.ptp(p[t <= 16.0, 1]) < 1e-12 and np.ptp(p[t >= 16.0, 0]) < 1e-12
    assert np.allclose(path.pose(7.0).rotation, T0.rotation)
    assert np.allclose(path.twist(7.0), [0.2, 0, 0, 0, 0, 0])
    T, twist = path.sample(18.0)
    assert np.allclose(T.translation, path.position(18.0)) and np.allclose(twist[:2], [0, 0.2])


def test_path_continuous_and_consistent(path):
    """Velocity is the derivative of position and acceleration that of velocity, everywhere
    (across the ramps' ends and the corner): central differences agree to O(h^2)."""
    t = np.linspace(0.0, path.duration, 20001)[1:-1]
    h = 1e-5
    dp = (path.position(t + h) - path.position(t - h)) / (2 * h)
    dv = (path.velocity(t + h) - path.velocity(t - h)) / (2 * h)
    assert np.abs(dp - path.velocity(t)).max() < 1e-8
    assert np.abs(dv - path.acceleration(t)).max() < 1e-6
    # No jumps: over 1 ms the acceleration changes by at most the jerk bound times 1 ms.
    a = path.acceleration(np.arange(0.0, path.duration, 1e-3))
    jerk_max = 1.2  # V / T_r^2 max|sigma''| = 0.2 * 5.77 m/s^3
    assert np.abs(np.diff(a, axis=0)).max() < jerk_max * 1e-3
    assert np.linalg.norm(a, axis=1).max() == pytest.approx(0.375, rel=1e-3)


# ------------------------------------------------------------------------------ measurements
def _run_from(path, p_gripper, R_gripper, p_base, R_base) -> TrackedRun:
    n = path.times(RATE_HZ).size - 1
    return TrackedRun.from_arrays(np.full(n, 1e-4), p_gripper, R_gripper, p_base, R_base)


def test_summarize_measures_what_it_says(robot):
    path = _short_path(robot)
    t = path.times(RATE_HZ)
    n = t.size
    p_ref = path.position(t)
    R = np.repeat(path.R_world_frame[None], n, axis=0)
    # A base driving straight ahead at 0.1 m/s while its axle slides left at 0.02 m/s.
    p_base = np.c_[0.1 * t, 0.02 * t, np.zeros(n)]
    I = np.repeat(np.eye(3)[None], n, axis=0)
    s = summarize(_run_from(path, p_ref, R, p_base, I), path, axle_point(robot))
    assert s["ee_rms_pos_err_m"] < 1e-15 and s["ee_rms_rot_err_rad"] < 1e-15
    assert s["max_lateral_velocity_mps"] == pytest.approx(0.02, rel=1e-9)
    assert s["tick_median_ms"] == pytest.approx(0.1)
    # 1 mm off in z and 0.01 rad about x, everywhere.
    R_off = R @ pin.exp3(np.array([0.01, 0.0, 0.0]))
    s = summarize(_run_from(path, p_ref + [0, 0, 1e-3], R_off, p_base, I), path,
                  axle_point(robot))
    assert s["ee_rms_pos_err_m"] == pytest.approx(1e-3, rel=1e-9)
    assert s["ee_rms_rot_err_rad"] == pytest.approx(0.01, rel=1e-9)
    # Turning on the spot about base_link's origin moves the axle (1.3 mm ahead) sideways.
    yaw = 0.5 * t
    R_yaw = np.array([pin.rpy.rpyToMatrix(0, 0, y) for y in yaw])
    s = summarize(_run_from(path, p_ref, R, np.zeros((n, 3)), R_yaw), path, axle_point(robot))
    assert s["max_lateral_velocity_mps"] == pytest.approx(0.5 * axle_point(robot)[0], rel=1e-6)
    assert s["max_lateral_velocity_base_link_mps"] < 1e-12


def test_summarize_measures_a_simulated_run_per_step(robot):
    """A base rolling without slip whose turn rate changes at every 1 ms step (an exact arc per
    step about the axle): per step it never slides; over a 5 ms tick the arcs' chord does not
    match one twist, so the per-tick figure shows an apparent slip (kept apart)."""
    path = _short_path(robot)
    n = path.times(RATE_HZ).size
    steps, h = 5, 1e-3
    d = axle_point(robot)[0]  # base_link d behind the axle: the axle rolls, base_link slides
    rng = np.random.default_rng(3)
    pose = np.zeros(3)  # (x, y, yaw) of base_link
    p_steps, R_steps = [np.zeros(3)], [np.eye(3)]
    for _ in range((n - 1) * steps):
        v, w = 0.2, rng.uniform(-0.5, 0.5)
        twist = pin.Motion(np.array([v, -d * w, 0.0]) * h, np.array([0.0, 0.0, w]) * h)
        T = pin.SE3(pin.rpy.rpyToMatrix(0, 0, pose[2]), np.r_[pose[:2], 0.0]) * pin.exp6(twist)
        pose = np.r_[T.translation[:2], np.arctan2(T.rotation[1, 0], T.rotation[0, 0])]
        p_steps.append(T.translation.copy())
        R_steps.append(T.rotation.copy())
    p_steps, R_steps = np.array(p_steps), np.array(R_steps)
    t = path.times(RATE_HZ)
    run = _run_from(path, path.position(t), np.repeat(path.R_world_frame[None], n, axis=0),
                    p_steps[::steps], R_steps[::steps])
    s = summarize(dataclasses.replace(run, base_steps=(p_steps, R_steps, h)), path,
                  axle_point(robot))
    assert s["max_lateral_velocity_mps"] < 1e-12
    assert s["max_lateral_velocity_base_link_mps"] == pytest.approx(0.5 * d, rel=0.02)
    assert s["max_lateral_velocity_per_tick_mps"] > 1e-6  # the chord of changing arcs


def test_tracked_run_checks_shapes(robot):
    with pytest.raises(InvalidInputError, match="R_world_gripper"):
        TrackedRun.from_arrays(np.zeros(3), np.zeros((3, 3)), np.zeros((4, 9)),
                               np.zeros((4, 3)), np.zeros((4, 9)))


# ------------------------------------------------------------------------------------- PlaCo
def test_placo_urdf_wheels_turn_about_z(robot, tmp_path):
    from wbc.bench.placo_peer import placo_urdf

    out = placo_urdf(robot, tmp_path / "fetch_placo.urdf")
    joints = {j.get("name"): j for j in ET.parse(out).getroot().iter("joint")}
    for w in (robot.base.right_wheel, robot.base.left_wheel):
        assert joints[w].find("axis").get("xyz") == "0 0 1"
    ours, theirs = pin.buildModelFromUrdf(str(robot.urdf_path)), pin.buildModelFromUrdf(str(out))
    for w in (robot.base.right_wheel, robot.base.left_wheel):
        assert theirs.joints[theirs.getJointId(w)].shortname() in ("JointModelRZ",
                                                                   "JointModelRUBZ")
    # Same robot: at random q every link other than the wheels is where it was, and the
    # wheels' inertias (in the world) and axes (in the world) are unchanged.
    d1, d2 = ours.createData(), theirs.createData()
    pin.seed(3)
    for _ in range(5):
        q = pin.randomConfiguration(ours, np.clip(ours.lowerPositionLimit, -3, 3),
                                    np.clip(ours.upperPositionLimit, -3, 3))
        pin.framesForwardKinematics(ours, d1, q)
        pin.framesForwardKinematics(theirs, d2, q)
        for i, f in enumerate(theirs.frames):
            if f.type == pin.FrameType.BODY and "wheel" not in f.name:
                T = d1.oMf[ours.getFrameId(f.name)]
                assert np.allclose(T.homogeneous, d2.oMf[i].homogeneous, atol=1e-12), f.name
        for w in (robot.base.right_wheel, robot.base.left_wheel):
            j1, j2 = ours.getJointId(w), theirs.getJointId(w)
            I1 = d1.oMi[j1].act(ours.inertias[j1]).matrix()
            I2 = d2.oMi[j2].act(theirs.inertias[j2]).matrix()
            assert np.allclose(I1, I2, atol=1e-12)
            assert np.allclose(d1.oMi[j1].rotation[:, 1], d2.oMi[j2].rotation[:, 2], atol=1e-12)


def test_placo_tracks_a_short_path(robot):
    from wbc.bench.placo_peer import PlacoUnavailable, placo_python, run_placo

    try:
        placo_python()
    except PlacoUnavailable:
        pytest.skip("no .venv-placo (`make bench-wbc` creates it)")
    path = _short_path(robot)
    run = run_placo(robot, path, start_configuration(robot))
    assert "error" not in run.notes and run.notes["placo"] == "0.10.2"
    s = summarize(run, path, axle_point(robot))
    assert s["ee_rms_pos_err_m"] < 1e-3 and s["ee_rms_rot_err_rad"] < 1e-3
    assert s["max_lateral_velocity_mps"] < 1e-6  # hard wheel: no sideways slip
    assert np.abs(run.p_world_base[:, 2]).max() < 1e-5  # the base stays on the floor


# --------------------------------------------------------------------------- Robotics Toolbox
@pytest.mark.skipif(not HAS_RTB, reason="roboticstoolbox-python not installed")
def test_rtb_model_is_our_urdf(robot):
    from wbc.bench.rtb_peer import VIRTUAL_JOINTS, load_rtb_model

    model = load_rtb_model(robot)
    names = [lk._joint_name for lk in model.links if lk.isjoint]
    assert names == [*VIRTUAL_JOINTS, "torso_lift_joint", *robot.groups["arm"].joints]
    # Its forward kinematics is ours: the gripper at random arm configurations, base at the
    # origin (the virtual joints at zero sit at the axle point).
    rng = np.random.default_rng(0)
    x_axle, y_axle, _ = axle_point(robot)
    for _ in range(5):
        q = robot.with_base_pose(robot.random_configuration(rng), 0.0, 0.0, 0.0)
        conf = Configuration(robot, q)
        q_rtb = np.array([0.0, 0.0] + [conf.joint(j) for j in names[2:]])
        T_root_gripper = model.fkine(q_rtb, end="gripper_link").A
        T = conf.frame_placement("gripper_link").homogeneous
        T[:2, 3] -= [x_axle, y_axle]
        assert np.allclose(T_root_gripper, T, atol=1e-12)
    # Yaw then forward, at the axle: the two virtual joints' columns.
    J0 = model.jacob0(np.zeros(model.n), end="gripper_link")
    assert np.allclose(J0[:, 1], [1, 0, 0, 0, 0, 0])
    assert np.allclose(J0[3:, 0], [0, 0, 1])


@pytest.mark.skipif(not HAS_RTB, reason="roboticstoolbox-python not installed")
def test_rtb_holistic_tracks_a_short_path(robot):
    from wbc.bench.rtb_peer import run_rtb_holistic

    path = _short_path(robot)
    run = run_rtb_holistic(robot, path, start_configuration(robot))
    s = summarize(run, path, axle_point(robot))
    assert s["ee_rms_pos_err_m"] < 5e-3 and s["ee_rms_rot_err_rad"] < 5e-2
    assert s["max_lateral_velocity_mps"] < 1e-9  # the virtual joints cannot slide
    assert run.notes["qp_solve_median_ms"] > 0


# ------------------------------------------------------------------------------ wbc's own rows
def test_wbc_rows_track_a_short_path(robot):
    from wbc.bench.wbc_rows import controller_class, run_wbc

    if controller_class("velocity") is None:
        pytest.skip("wbc.wholebody's WholeBodyController is not on this branch yet")
    path = _short_path(robot)  # 1.5 m/s^2 ramps: harsher than the benchmark's 0.375
    runs = [("velocity", False), ("velocity", True)]
    if controller_class("torque") is not None:
        runs.append(("torque", False))  # its closed loop runs a QP per 1 ms step: the bench's
    for level, closed_loop in runs:
        run = run_wbc(robot, path, start_configuration(robot), level, closed_loop)
        s = summarize(run, path, axle_point(robot))
        # Standing still would leave 5 cm of error at the end (and ~3 cm RMS).
        assert s["ee_rms_pos_err_m"] < 5e-3 and s["ee_rms_rot_err_rad"] < 1e-2, (level, s)
        # nu cannot slide the wheels' contact line sideways: integrated along the exact arc
        # (kinematically by the bench, closed loop by the simulator, measured per step), the
        # axle keeps to its heading to rounding.
        assert s["max_lateral_velocity_mps"] < 1e-11, (level, closed_loop, s)
        assert run.notes["qp_solve_median_ms"] > 0


def test_wbc_row_nests_its_closed_loop_run(robot):
    from wbc.bench.wbc_rows import controller_class

    if controller_class("velocity") is None:
        pytest.skip("wbc.wholebody's WholeBodyController is not on this branch yet")
    out = bench_wbc.run(("wbc_velocity",), robot=robot, path=_short_path(robot))
    entry = out["solvers"]["wbc_velocity"]
    assert entry["kinematic"]["ee_rms_pos_err_m"] == entry["ee_rms_pos_err_m"]
    assert entry["closed_loop"]["notes"]["closed_loop"] is True
    assert entry["closed_loop"]["ticks"] == entry["ticks"]


# --------------------------------------------------------------------------------- CLI / JSON
def test_bench_json_shape(robot, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(bench_wbc, "drive_and_reach_path", lambda r: _short_path(r))
    out = tmp_path / "wbc.json"
    solvers = "wbc_velocity,wbc_torque,placo" + (",rtb_holistic" if HAS_RTB else "")
    code = bench_wbc.main(["--solvers", solvers, "--no-closed-loop", "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    assert set(data) == {"machine", "path", "solvers", "skipped", "failed"}
    assert data["machine"]["cpu_count"] >= 1
    assert data["path"]["speed_mps"] == 0.2 and data["path"]["rate_hz"] == 200.0
    assert data["path"]["start_configuration"]["elbow_flex_joint"] == 1.70
    keys = {"tick_median_ms", "tick_p95_ms", "ee_rms_pos_err_m", "ee_rms_rot_err_rad",
            "max_lateral_velocity_mps"}
    for name in solvers.split(","):
        assert (name in data["solvers"]) != (name in data["skipped"])
        if name in data["solvers"]:
            assert keys <= set(data["solvers"][name])
            assert all(np.isfinite(data["solvers"][name][k]) for k in keys)
    table = capsys.readouterr().out
    assert "tick median ms" in table and "issue 11" in table
    for name in data["skipped"]:
        assert f"{name}" in table and "not run" in table


def test_bench_reports_a_failing_solver_and_runs_the_rest(robot, monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise RuntimeError("QP exploded")

    monkeypatch.setattr(bench_wbc, "run_wbc", broken)
    monkeypatch.setattr(bench_wbc, "drive_and_reach_path", lambda r: _short_path(r))
    assert bench_wbc.main(["--solvers", "wbc_velocity,placo"]) == 1
    table = capsys.readouterr().out
    assert "wbc_velocity" in table and "FAILED: RuntimeError: QP exploded" in table
    assert "placo" in table


def test_bench_rejects_unknown_solver():
    assert bench_wbc.main(["--solvers", "nope"]) == 2
