"""DH tables derived from the model reproduce Pinocchio's forward kinematics."""

from __future__ import annotations

import importlib.metadata
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from model_sampling import random_q

import wbc
from wbc.dh import DHRow, DHTable, chain_joints, dh_table, main
from wbc.errors import InvalidInputError, UnknownNameError

N_CONFIGS = 300
TOL = 1e-9  # [m] and [rad]


def _chain_values(model: pin.Model, chain: list[int], q: np.ndarray) -> np.ndarray:
    """The chain joints' values in q: angles (continuous: atan2(sin, cos)) or displacements."""
    out = []
    for j in chain:
        iq = model.joints[j].idx_q
        out.append(np.arctan2(q[iq + 1], q[iq]) if model.joints[j].nq == 2 else q[iq])
    return np.array(out)


def _pin_T(model: pin.Model, data: pin.Data, q: np.ndarray, base: str, tip: str) -> np.ndarray:
    pin.framesForwardKinematics(model, data, q)
    return (data.oMf[model.getFrameId(base)].inverse()
            * data.oMf[model.getFrameId(tip)]).homogeneous


def _pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """(translation error [m], rotation angle error [rad])."""
    dp = np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])
    dR = np.linalg.norm(pin.log3(T_a[:3, :3].T @ T_b[:3, :3]))
    return float(dp), float(dR)


def _assert_dh_matches_pin(model: pin.Model, base: str, tip: str, seed: int,
                           n: int = N_CONFIGS) -> DHTable:
    table = dh_table(model, base, tip)
    chain = chain_joints(model, base, tip)
    data = model.createData()
    rng = np.random.default_rng(seed)
    worst = (0.0, 0.0)
    for _ in range(n):
        q = random_q(model, rng)
        err = _pose_error(_pin_T(model, data, q, base, tip),
                          table.forward(_chain_values(model, chain, q)))
        worst = (max(worst[0], err[0]), max(worst[1], err[1]))
    assert worst[0] < TOL and worst[1] < TOL, f"{base}->{tip}: worst error {worst}"
    return table


def _panda_urdf() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    wanted = "robots/panda_description/urdf/panda.urdf"
    files = [f for f in (dist.files or []) if str(f).replace("\\", "/").endswith(wanted)]
    assert files, "example-robot-data does not ship the Panda URDF"
    return Path(str(dist.locate_file(files[0])))


@pytest.fixture(scope="module")
def fetch():
    return wbc.load_robot("fetch")


@pytest.fixture(scope="module")
def fetch_table(fetch):
    return dh_table(fetch, "torso_lift_link", "gripper_link")


# --------------------------------------------------------------------------- FK agreement
def test_fetch_arm_dh_equals_pinocchio_fk(fetch):
    _assert_dh_matches_pin(fetch.model, "torso_lift_link", "gripper_link", seed=1)


def test_fetch_with_prismatic_torso_equals_pinocchio_fk(fetch):
    table = _assert_dh_matches_pin(fetch.model, "base_link", "gripper_link", seed=2)
    assert table.rows[0].joint == "torso_lift_joint"
    assert table.rows[0].kind == "prismatic"


def test_panda_dh_equals_pinocchio_fk():
    robot = wbc.load_robot(_panda_urdf())
    table = _assert_dh_matches_pin(robot.model, "panda_link0", "panda_link8", seed=3)
    assert table.joints == tuple(f"panda_joint{i}" for i in range(1, 8))


def test_tiago_arm_dh_equals_pinocchio_fk():
    robot = wbc.load_robot("tiago")
    table = _assert_dh_matches_pin(robot.model, "torso_lift_link", "arm_tool_link", seed=4)
    assert table.joints == robot.groups["arm"].joints


def test_tiago_defaults_are_arm_base_and_end_effector():
    robot = wbc.load_robot("tiago")
    table = dh_table(robot)
    assert (table.base, table.tip) == (robot.arm_base, robot.end_effector)


# --------------------------------------------------------------------------- synthetic chains
def _chain_model(joints: list[tuple[pin.JointModel, pin.SE3]], tip: pin.SE3) -> pin.Model:
    """A serial chain: frame "base" on the universe, each joint at its placement in the
    previous joint's frame, frame "tip" at ``tip`` in the last joint."""
    model = pin.Model()
    model.addFrame(pin.Frame("base", 0, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    parent = 0
    for k, (jm, placement) in enumerate(joints):
        parent = model.addJoint(parent, jm, placement, f"j{k + 1}")
        model.appendBodyToJoint(parent, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", parent, 0, tip, pin.FrameType.OP_FRAME))
    return model


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _se3(rng: np.random.Generator, scale: float = 0.3) -> pin.SE3:
    return pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=scale, size=3))


def test_random_skew_chains_with_all_joint_kinds():
    rng = np.random.default_rng(5)
    for trial in range(8):
        joints = []
        for k in range(6):
            axis = _unit(rng.normal(size=3))
            kind = (trial + k) % 4
            jm = (pin.JointModelRevoluteUnaligned(axis), pin.JointModelRUBZ(),  # continuous
                  pin.JointModelPrismaticUnaligned(axis), pin.JointModelRY())[kind]
            joints.append((jm, _se3(rng)))
        model = _chain_model(joints, _se3(rng))
        _assert_dh_matches_pin(model, "base", "tip", seed=10 + trial, n=60)


def test_parallel_coincident_and_intersecting_axes():
    """Planar 3R (parallel z axes, one with a collinear prismatic), two revolute joints on the
    same line, and intersecting axes: every free-choice branch of the derivation."""
    t = pin.SE3.Identity()

    def at(xyz, R=None):
        return pin.SE3(np.eye(3) if R is None else R, np.array(xyz, dtype=float))

    R_tilt = pin.exp3(np.array([0.3, -0.2, 0.1]))
    cases = {
        "planar_3R": [(pin.JointModelRZ(), at([0.1, 0.2, 0.3])),
                      (pin.JointModelRZ(), at([0.5, 0, 0])),
                      (pin.JointModelRZ(), at([0.4, 0.1, 0.2]))],
        "parallel_then_prismatic": [(pin.JointModelRZ(), at([0, 0, 0.3])),
                                    (pin.JointModelRZ(), at([0.5, 0, 0])),
                                    (pin.JointModelPZ(), at([0.0, 0.0, 0.1]))],
        "coincident": [(pin.JointModelRZ(), at([0.2, 0, 0])),
                       (pin.JointModelRZ(), at([0, 0, 0.4])),
                       (pin.JointModelRX(), at([0.3, 0, 0]))],
        "intersecting": [(pin.JointModelRZ(), t), (pin.JointModelRY(), at([0, 0, 0.3])),
                         (pin.JointModelRX(), t), (pin.JointModelRY(), at([0.4, 0, 0]))],
        "first_axis_tilted": [(pin.JointModelRX(), at([0.3, 0.1, 0.2], R_tilt)),
                              (pin.JointModelRX(), at([0, 0.2, 0.1]))],
        "single_joint": [(pin.JointModelRY(), at([0.1, -0.2, 0.3], R_tilt))],
    }
    for name, joints in cases.items():
        model = _chain_model(joints, at([0.05, 0.02, 0.1], R_tilt))
        table = _assert_dh_matches_pin(model, "base", "tip", seed=len(name), n=60)
        assert len(table.rows) == len(joints), name
    # Parallel axes: a = the distance between the lines, alpha = 0; d = 0 by our free choice.
    planar = dh_table(_chain_model(cases["planar_3R"], t), "base", "tip")
    assert [r.alpha for r in planar.rows[1:]] == [0.0, 0.0]
    assert planar.rows[1].a == pytest.approx(0.5, abs=1e-12)
    assert planar.rows[2].a == pytest.approx(np.hypot(0.4, 0.1), abs=1e-12)
    assert planar.rows[1].d == 0.0 and planar.rows[2].d == 0.0


def test_near_parallel_axes_still_reproduce_fk():
    """Axes 1e-4 rad apart and 0.01 m off: the common normal is ~100 m away, and still exact."""
    R = pin.exp3(np.array([1e-4, 0.0, 0.0]))
    model = _chain_model([(pin.JointModelRZ(), pin.SE3.Identity()),
                          (pin.JointModelRZ(), pin.SE3(R, np.array([0.3, 0.01, 0.0])))],
                         pin.SE3.Identity())
    table = _assert_dh_matches_pin(model, "base", "tip", seed=7, n=60)
    assert abs(table.rows[0].d) > 50.0


# --------------------------------------------------------------------------- structure, JSON
def test_fetch_table_structure(fetch, fetch_table):
    t = fetch_table
    assert t.convention == "modified"
    assert (t.base, t.tip) == ("torso_lift_link", "gripper_link")
    assert len(t.rows) == 7
    assert t.joints == fetch.groups["arm"].joints
    assert all(r.kind == "revolute" for r in t.rows)
    # Hand derivation from the URDF's joint origins: shoulder_pan's z axis is torso z, so frame 0
    # is torso_lift_link; the pan axis sits 0.119525 m forward and the shoulder_lift axis
    # 0.34858 + 0.06 m up; the upper arm (upperarm_roll axis from shoulder to elbow) is
    # 0.219 + 0.133 m, the forearm 0.197 + 0.1245 m, and the gripper frame is
    # 0.1385 + 0.16645 m out along the wrist_roll axis from the wrist centre.
    np.testing.assert_allclose(t.T_base_first, np.eye(4), atol=1e-12)
    a = [r.a for r in t.rows]
    d = [r.d for r in t.rows]
    np.testing.assert_allclose(a, [0.119525, 0.117, 0, 0, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(d, [0.40858, 0, 0.352, 0, 0.3215, 0, 0], atol=1e-12)
    # Flex (y) and roll (x) axes alternate and intersect: |alpha| = pi/2 after the pan joint.
    np.testing.assert_allclose(np.abs([r.alpha for r in t.rows[1:]]), np.pi / 2, atol=1e-12)
    np.testing.assert_allclose(t.T_last_tip[:3, 3], [0.0, 0.0, 0.1385 + 0.16645], atol=1e-12)


def test_json_round_trip_rebuilds_the_same_fk(fetch_table):
    d = fetch_table.to_json()
    assert set(d) == {"convention", "base", "tip", "T_base_first", "rows", "T_last_tip"}
    assert d["convention"] == "modified"
    assert all(set(r) == {"joint", "theta_offset", "d", "a", "alpha"} for r in d["rows"])
    again = DHTable.from_json(json.loads(json.dumps(d)))
    assert again.joints == fetch_table.joints
    rng = np.random.default_rng(8)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 7)
        np.testing.assert_array_equal(again.forward(q), fetch_table.forward(q))


def test_json_round_trip_keeps_prismatic_rows(fetch):
    table = dh_table(fetch, "base_link", "gripper_link")
    d = table.to_json()
    assert d["rows"][0]["kind"] == "prismatic"
    again = DHTable.from_json(json.loads(json.dumps(d)))
    q = np.linspace(0.1, 0.8, 8)
    np.testing.assert_array_equal(again.forward(q), table.forward(q))


def test_format_table_lists_every_joint(fetch_table):
    text = fetch_table.format_table()
    assert "Modified (Craig)" in text and "-0.000000" not in text
    for joint in fetch_table.joints:
        assert joint in text


def test_dhrow_transform_is_rotx_transx_rotz_transz():
    row = DHRow(joint="j", theta_offset=0.2, d=0.1, a=0.3, alpha=-0.7)
    q = 0.5
    expected = (pin.SE3(pin.exp3(np.array([-0.7, 0, 0])), np.zeros(3))
                * pin.SE3(np.eye(3), np.array([0.3, 0, 0]))
                * pin.SE3(pin.exp3(np.array([0, 0, 0.7])), np.zeros(3))
                * pin.SE3(np.eye(3), np.array([0, 0, 0.1]))).homogeneous
    np.testing.assert_allclose(row.transform(q), expected, atol=1e-15)


# --------------------------------------------------------------------------- errors, CLI
def test_unknown_frame_lists_valid_frames(fetch):
    with pytest.raises(UnknownNameError) as info:
        dh_table(fetch, "torso_lift_link", "no_such_link")
    assert "gripper_link" in info.value.valid


@pytest.mark.parametrize("base, tip", [
    ("gripper_link", "torso_lift_link"),  # reversed
    ("head_pan_link", "gripper_link"),  # another branch
    ("gripper_link", "gripper_link"),  # no joint between
    ("universe", "base_link"),  # the planar joint has 3 DOF
])
def test_bad_chains_raise_invalid_input(fetch, base, tip):
    with pytest.raises(InvalidInputError):
        dh_table(fetch, base, tip)


def test_forward_checks_the_number_of_values(fetch_table):
    with pytest.raises(InvalidInputError, match="expected 7"):
        fetch_table.forward(np.zeros(6))


def test_cli_prints_table_and_json(fetch_table, capsys):
    assert main(["fetch"]) == 0
    out = capsys.readouterr().out
    assert "shoulder_pan_joint" in out and "wrist_roll_joint" in out
    assert main(["fetch", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(fetch_table.to_json()))
    assert main(["fetch", "--tip", "nope"]) == 2
    assert "nope" in capsys.readouterr().err
