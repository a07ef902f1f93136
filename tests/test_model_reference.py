"""Our Fetch model against the manufacturer's URDF and an independent URDF parser (yourdfpy);
the nonholonomic base map; TIAGo; the Robot API's names and index maps.

The reference URDF (``../shared/reference/fetch.urdf``, next to the repository) is read only
here, for comparison; those tests skip where it is absent. It models ``bellows_joint`` (a cosmetic
cover hanging from the torso) as a prismatic DOF, ours makes it fixed: joints are mapped by name
and the reference's bellows is held at 0, where the two agree. Our base_link stands on the floor
where the wheels touch it, the reference's 5.975 mm higher (its axle is 0.055325 m above its
base_link, the wheels' radius 0.0613 m): every frame is the reference's raised by that height.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from hypothesis import given, settings
from hypothesis import strategies as st
from model_sampling import random_q

import wbc
from wbc import dynamics as dyn
from wbc.configuration import Configuration
from wbc.errors import UnknownNameError
from wbc.kinematics import ReducedCoordinates, lateral_velocity
from wbc.robot import BASE_JOINT, available_robots

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
REFERENCE_URDF = SHARED / "reference" / "fetch.urdf"
needs_reference = pytest.mark.skipif(not REFERENCE_URDF.is_file(),
                                     reason=f"reference URDF absent: {REFERENCE_URDF}")
N_FK = 1000
TOL = 1e-9


def _joint_values(model: pin.Model, q: np.ndarray) -> dict[str, float]:
    """{joint name: angle [rad] or displacement [m]} for every 1-DOF joint (not the base)."""
    out = {}
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nv != 1:
            continue
        iq = jm.idx_q
        out[model.names[j]] = (float(np.arctan2(q[iq + 1], q[iq])) if jm.nq == 2
                               else float(q[iq]))
    return out


def _q_from_values(model: pin.Model, values: dict[str, float]) -> np.ndarray:
    """A configuration of ``model`` with its joints set by name; joints not named stay at 0."""
    q = pin.neutral(model)
    for name, value in values.items():
        if not model.existJointName(name):
            continue
        jm = model.joints[model.getJointId(name)]
        if jm.nq == 2:
            q[jm.idx_q:jm.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            q[jm.idx_q] = value
    return q


def _placements_in(model: pin.Model, data: pin.Data, q: np.ndarray, root: str, frames):
    """{frame: 4x4 T_root_frame} at q."""
    pin.framesForwardKinematics(model, data, q)
    T_root_world = data.oMf[model.getFrameId(root)].inverse()
    return {f: (T_root_world * data.oMf[model.getFrameId(f)]).homogeneous for f in frames}


def _yourdfpy(urdf: Path) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(urdf), load_meshes=False, build_scene_graph=True,
                              build_collision_scene_graph=False, load_collision_meshes=False)


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


@pytest.fixture(scope="module")
def reference():
    return pin.buildModelFromUrdf(str(REFERENCE_URDF))


ARM_LINKS = ("shoulder_pan_link", "shoulder_lift_link", "upperarm_roll_link", "elbow_flex_link",
             "forearm_roll_link", "wrist_flex_link", "wrist_roll_link", "gripper_link")
OTHER_LINKS = ("torso_lift_link", "head_pan_link", "head_tilt_link",
               "head_camera_rgb_optical_frame", "r_wheel_link", "l_wheel_link",
               "r_gripper_finger_link", "l_gripper_finger_link", "laser_link", "bellows_link")


# --------------------------------------------------------------------------- FK vs reference
def _base_link_height(reference: pin.Model, robot) -> float:
    """How far the reference's base_link stands above the floor its wheels touch [m]."""
    z_axle = reference.jointPlacements[reference.getJointId(robot.base.right_wheel)].translation[2]
    return robot.base.wheel_radius - z_axle


@needs_reference
def test_our_base_link_is_the_reference_lowered_onto_the_floor(robot, reference):
    assert _base_link_height(reference, robot) == pytest.approx(0.0613 - 0.055325, abs=1e-12)
    for wheel in (robot.base.right_wheel, robot.base.left_wheel):
        p = robot.model.jointPlacements[robot.model.getJointId(wheel)].translation
        assert p[2] == pytest.approx(robot.base.wheel_radius, abs=1e-12)  # the wheel on z = 0
    assert robot.base.axle_offset == pytest.approx(0.0012914, abs=1e-12)


@needs_reference
def test_fk_of_every_link_equals_the_reference_urdf(robot, reference):
    T_ours_ref = pin.SE3(np.eye(3), np.array([0.0, 0.0, _base_link_height(reference, robot)]))
    frames = sorted({f.name for f in robot.model.frames} & {f.name for f in reference.frames}
                    - {"universe", "base_link"})
    assert set(ARM_LINKS + OTHER_LINKS) <= set(frames)
    ours, ref = robot.model.createData(), reference.createData()
    rng = np.random.default_rng(11)
    worst, where = 0.0, ""
    for _ in range(N_FK):
        q = random_q(robot.model, rng)
        q_ref = _q_from_values(reference, _joint_values(robot.model, q))  # bellows_joint = 0
        a = _placements_in(robot.model, ours, q, "base_link", frames)
        b = _placements_in(reference, ref, q_ref, "base_link", frames)
        for f in frames:
            err = np.abs(a[f] - T_ours_ref.homogeneous @ b[f]).max()
            if err > worst:
                worst, where = err, f
    assert worst < TOL, f"worst difference {worst:.2e} at {where}"


def test_fk_of_every_link_equals_yourdfpy(robot):
    """An independent parser of our own URDF; yourdfpy's world is the URDF root, base_link."""
    urdf = _yourdfpy(robot.urdf_path)
    assert urdf.base_link == "base_link"
    links = sorted(urdf.link_map)
    assert set(ARM_LINKS + OTHER_LINKS) <= set(links)
    data = robot.model.createData()
    rng = np.random.default_rng(12)
    worst, where = 0.0, ""
    for _ in range(300):  # yourdfpy's scene graph costs ~1 ms per configuration
        q = random_q(robot.model, rng)
        values = _joint_values(robot.model, q)
        urdf.update_cfg({j: values[j] for j in urdf.actuated_joint_names})
        ours = _placements_in(robot.model, data, q, "base_link", links)
        for link in links:
            err = np.abs(ours[link] - urdf.get_transform(link, "base_link")).max()
            if err > worst:
                worst, where = err, link
    assert worst < TOL, f"worst difference {worst:.2e} at {where}"


# --------------------------------------------------------------------------- M vs reference
@needs_reference
def test_fixed_base_arm_mass_matrix_equals_the_reference(robot, reference):
    """Torso + arm free, everything else (base, wheels, head, fingers; the reference's bellows)
    locked at 0. The bellows is then rigid on the torso in both models, so the full 8x8 M,
    torso entries included, agrees; g as well."""
    ours = dyn.fixed_base_arm_model(robot)
    keep = robot.groups["torso"].joints + robot.groups["arm"].joints
    ref = dyn.reduced_model(reference, keep, pin.neutral(reference))
    assert [ref.names[j] for j in range(1, ref.njoints)] == list(keep)
    rng = np.random.default_rng(13)
    for _ in range(200):
        q = random_q(ours, rng)
        q_ref = _q_from_values(ref, _joint_values(ours, q))
        M, M_ref = dyn.mass_matrix(ours, q), dyn.mass_matrix(ref, q_ref)
        assert np.linalg.norm(M - M_ref) < 1e-9 * np.linalg.norm(M_ref)
        g, g_ref = dyn.gravity(ours, q), dyn.gravity(ref, q_ref)
        assert np.linalg.norm(g - g_ref) < 1e-9 * np.linalg.norm(g_ref)


@needs_reference
def test_mobile_mass_matrix_equals_the_reference_with_bellows_locked(robot):
    """The whole mobile robot (planar base, wheels, head, gripper too), v mapped by joint name."""
    planar = pin.buildModelFromUrdf(str(REFERENCE_URDF), pin.JointModelPlanar(), BASE_JOINT)
    ref = pin.buildReducedModel(planar, [planar.getJointId("bellows_joint")], pin.neutral(planar))
    perm = np.concatenate([np.arange(ref.joints[ref.getJointId(robot.model.names[j])].idx_v,
                                     ref.joints[ref.getJointId(robot.model.names[j])].idx_v
                                     + robot.model.joints[j].nv)
                           for j in range(1, robot.model.njoints)])  # our v index -> ref's
    rng = np.random.default_rng(14)
    for _ in range(100):
        q = random_q(robot.model, rng)
        q_ref = _q_from_values(ref, _joint_values(robot.model, q))
        q_ref[ref.joints[1].idx_q:ref.joints[1].idx_q + 4] = q[robot.joint_q(BASE_JOINT)]
        M, M_ref = dyn.mass_matrix(robot, q), dyn.mass_matrix(ref, q_ref)[np.ix_(perm, perm)]
        assert np.linalg.norm(M - M_ref) < 1e-9 * np.linalg.norm(M_ref)


# --------------------------------------------------------------------------- base map
@pytest.fixture(scope="module")
def reduced(robot):
    return ReducedCoordinates.of(robot)


finite = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=100, deadline=None)
@given(nu_values=st.lists(finite, min_size=20, max_size=20))
def test_admissible_velocities_never_slip_sideways(robot, reduced, nu_values):
    nu = np.array(nu_values[:reduced.n])
    v = reduced.v_from_nu(nu)
    assert lateral_velocity(robot, v) == 0.0
    # base_link, d behind the contact line, slides sideways at -d omega while the base turns
    assert v[robot.joint_v(BASE_JOINT).start + 1] == -robot.base.axle_offset * nu[1]
    base = robot.base
    w = v[[robot.joint_v(base.right_wheel).start, robot.joint_v(base.left_wheel).start]]
    np.testing.assert_allclose(w, base.wheel_speeds(nu[0], nu[1]), rtol=1e-15, atol=1e-12)
    np.testing.assert_array_equal(reduced.nu_from_v(v), nu)


def test_wheels_touch_the_floor_and_do_not_slip_where_they_touch(robot, reduced):
    """Independent of S's construction: the material points of the wheels at their lowest
    point (one radius below each axle, on z = 0) have zero velocity, from Pinocchio's frame
    Jacobians, for any admissible velocity and any wheel angle."""
    rng = np.random.default_rng(5)
    r = robot.base.wheel_radius
    data = robot.model.createData()
    for _ in range(20):
        q = random_q(robot.model, rng)
        v = reduced.v_from_nu(rng.normal(size=reduced.n))
        pin.computeJointJacobians(robot.model, data, q)
        pin.framesForwardKinematics(robot.model, data, q)
        for wheel in (robot.base.right_wheel, robot.base.left_wheel):
            jid = robot.model.getJointId(wheel)
            p_axle = data.oMi[jid].translation
            assert p_axle[2] == pytest.approx(r, abs=1e-12)
            J = pin.getJointJacobian(robot.model, data, jid, pin.LOCAL_WORLD_ALIGNED)
            twist = J @ v
            v_contact = twist[:3] + np.cross(twist[3:], [0.0, 0.0, -r])
            np.testing.assert_allclose(v_contact, 0.0, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-2.0, 2.0), omega=st.floats(-3.0, 3.0))
def test_wheel_speeds_invert_exactly(robot, v, omega):
    v2, omega2 = robot.base.twist_from_wheel_speeds(*robot.base.wheel_speeds(v, omega))
    assert abs(v2 - v) < 1e-12 and abs(omega2 - omega) < 1e-12


def test_wheel_speeds_roll_the_wheels_without_slip(robot):
    """w = v / r for straight driving; in a turn, the wheel contact points' speeds differ by
    omega b, and both wheel axes are the base's y (so positive rates drive forward)."""
    base = robot.base
    np.testing.assert_allclose(base.wheel_speeds(0.5, 0.0), [0.5 / 0.0613] * 2, rtol=1e-14)
    w_r, w_l = base.wheel_speeds(0.0, 1.0)
    assert (w_r - w_l) * base.wheel_radius == pytest.approx(base.wheel_separation, rel=1e-14)
    assert base.right_sign == base.left_sign == 1.0


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-3, 3), y=st.floats(-3, 3), yaw=st.floats(-np.pi, np.pi),
       speed=st.floats(-1.0, 1.0), omega=st.floats(-1.5, 1.5), dt=st.floats(1e-3, 1.0))
def test_integrating_an_admissible_velocity_moves_along_the_heading(robot, reduced, x, y, yaw,
                                                                    speed, omega, dt):
    """Constant (v, omega) from (x, y, yaw) for dt: the axle's midpoint (the unicycle point, d
    ahead of base_link) follows a circular arc tangent to its heading, so its chord points at
    yaw + omega dt / 2 and has length 2 |v / omega| sin(|omega| dt / 2) (v dt when omega = 0);
    the yaw advances by omega dt.

    Tolerance: Pinocchio's planar exp (pin 4.1) evaluates (1 - cos theta) / theta without a
    series for 1e-8 < |theta| < 1e-5 and drops it to 0 below, an error of at most ~5e-9 m per
    metre travelled (at theta ~ 1e-8); hence 1e-8 |v| dt."""
    q0 = robot.with_base_pose(robot.pose("ready"), x, y, yaw)
    nu = np.zeros(reduced.n)
    nu[:2] = speed, omega
    q1 = pin.integrate(robot.model, q0, reduced.v_from_nu(nu) * dt)
    x, y, yaw = robot.base.axle_pose(robot.base_pose(q0))
    x1, y1, yaw1 = robot.base.axle_pose(robot.base_pose(q1))
    theta = omega * dt
    chord = speed * dt * (np.sinc(theta / (2 * np.pi)))  # 2 (v/omega) sin(theta/2)
    heading = yaw + theta / 2
    np.testing.assert_allclose([x1 - x, y1 - y], chord * np.array([np.cos(heading),
                                                                   np.sin(heading)]),
                               rtol=0, atol=1e-8 * abs(speed) * dt + 1e-14)
    assert np.angle(np.exp(1j * (yaw1 - yaw - theta))) == pytest.approx(0.0, abs=1e-12)
    lateral = -(x1 - x) * np.sin(yaw) + (y1 - y) * np.cos(yaw)  # sideways from the start
    assert abs(lateral) <= abs(speed) * dt * (abs(theta) / 2 + 1e-8) + 1e-14  # the arc bends


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-3, 3), y=st.floats(-3, 3), yaw=st.floats(-np.pi, np.pi),
       speed=st.floats(-1.0, 1.0), omega=st.sampled_from([0.0, 1e-10, -2e-8, 1.8e-6, -3e-5,
                                                          9.9e-4, 1.5e-3, 0.3, -1.5]),
       dt=st.floats(1e-3, 1.0))
def test_wbc_integrate_moves_the_axle_along_its_exact_arc(robot, reduced, x, y, yaw, speed,
                                                          omega, dt):
    """wbc.kinematics.integrate: the same arc as above to rounding (1e-14 m) at every turn rate,
    the tiny ones where Pinocchio's planar integrate drops digits included; the joints as
    Pinocchio integrates them."""
    from wbc.kinematics import integrate

    q0 = robot.with_base_pose(robot.pose("ready"), x, y, yaw)
    nu = np.linspace(-0.5, 0.5, reduced.n)
    nu[:2] = speed, omega
    v = reduced.v_from_nu(nu)
    q1 = integrate(robot, q0, v, dt)
    x, y, yaw = robot.base.axle_pose(robot.base_pose(q0))
    x1, y1, yaw1 = robot.base.axle_pose(robot.base_pose(q1))
    theta = omega * dt
    chord = speed * dt * (np.sinc(theta / (2 * np.pi)))
    heading = yaw + theta / 2
    np.testing.assert_allclose([x1 - x, y1 - y], chord * np.array([np.cos(heading),
                                                                   np.sin(heading)]),
                               rtol=0, atol=2e-14 * (1 + abs(speed) * dt))
    assert np.angle(np.exp(1j * (yaw1 - yaw - theta))) == pytest.approx(0.0, abs=1e-12)
    q_pin = pin.integrate(robot.model, q0, v * dt)
    np.testing.assert_allclose(q1[4:], q_pin[4:], rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- TIAGo
def test_tiago_loads_and_its_arm_fk_agrees_with_yourdfpy():
    robot = wbc.load_robot("tiago")
    assert robot.base is not None and robot.end_effector == "arm_tool_link"
    urdf = _yourdfpy(robot.urdf_path)
    arm_links = [f"arm_{i}_link" for i in range(1, 8)] + ["arm_tool_link"]
    data = robot.model.createData()
    rng = np.random.default_rng(15)
    worst = 0.0
    for _ in range(300):
        q = random_q(robot.model, rng)
        values = _joint_values(robot.model, q)
        urdf.update_cfg({j: values.get(j, 0.0) for j in urdf.actuated_joint_names})
        ours = _placements_in(robot.model, data, q, "torso_lift_link", arm_links)
        for link in arm_links:
            worst = max(worst, np.abs(ours[link] - urdf.get_transform(link, "torso_lift_link"))
                        .max())
        root = urdf.base_link
        T_root_torso = _placements_in(robot.model, data, q, root, ["torso_lift_link"])
        worst = max(worst, np.abs(T_root_torso["torso_lift_link"]
                                  - urdf.get_transform("torso_lift_link", root)).max())
    assert worst < TOL


# --------------------------------------------------------------------------- Robot API
def test_unknown_names_raise_and_list_the_valid_ones(robot):
    with pytest.raises(UnknownNameError) as info:
        wbc.load_robot("no_such_robot")
    assert {"fetch", "tiago"} <= set(info.value.valid) and "fetch" in str(info.value)
    assert set(available_robots()) >= {"fetch", "tiago"}
    cases = [(robot.frame_id, "no_frame", "gripper_link"),
             (robot.joint_id, "no_joint", "shoulder_pan_joint"),
             (robot.joint_id, "universe", "shoulder_pan_joint"),
             (robot.joint_q, "no_joint", "wrist_roll_joint"),
             (robot.group, "no_group", "arm"),
             (lambda n: robot.pose(n), "no_pose", "tuck")]
    for call, name, valid in cases:
        with pytest.raises(UnknownNameError) as info:
            call(name)
        assert valid in info.value.valid and valid in str(info.value)
        assert isinstance(info.value, KeyError) and isinstance(info.value, ValueError)


def test_poses_set_the_named_joints_and_keep_the_rest_neutral(robot):
    neutral = robot.neutral()
    for name, pose in robot.poses.items():
        q = robot.pose(name)
        for joint in robot.joint_names[1:]:
            expected = pose.get(joint, robot.get_joint(neutral, joint))
            assert robot.get_joint(q, joint) == pytest.approx(expected, abs=1e-15), (name, joint)
        np.testing.assert_array_equal(q[robot.joint_q(BASE_JOINT)], neutral[:4])
    q = robot.pose("tuck", robot.with_base_pose(neutral, 1.0, 2.0, 0.5))
    np.testing.assert_allclose(robot.base_pose(q), [1.0, 2.0, 0.5], atol=1e-15)


def test_q_and_v_index_maps_agree_with_the_model(robot):
    model = robot.model
    continuous = {"l_wheel_joint", "r_wheel_joint", "upperarm_roll_joint", "forearm_roll_joint",
                  "wrist_roll_joint"}
    assert {j for j in robot.joint_names if robot.is_continuous(j)} == continuous
    nq = nv = 0
    for name in robot.joint_names:
        jm = model.joints[model.getJointId(name)]
        assert robot.joint_q(name) == slice(jm.idx_q, jm.idx_q + jm.nq)
        assert robot.joint_v(name) == slice(jm.idx_v, jm.idx_v + jm.nv)
        if name in continuous:
            assert (jm.nq, jm.nv) == (2, 1)
        nq, nv = nq + jm.nq, nv + jm.nv
    assert (nq, nv) == (model.nq, model.nv) == (robot.nq, robot.nv)
    assert robot.joint_q(BASE_JOINT) == slice(0, 4) and robot.joint_v(BASE_JOINT) == slice(0, 3)
    for group in robot.groups.values():
        for k, joint in enumerate(group.joints):
            assert group.idx_q[k] == robot.joint_q(joint).start
            assert group.idx_v[k] == robot.joint_v(joint).start
        assert group.nq == sum(robot.joint_q(j).stop - robot.joint_q(j).start
                               for j in group.joints)


def test_set_and_get_joint_round_trip(robot):
    q = robot.neutral()
    for joint, value in [("upperarm_roll_joint", 3.0), ("wrist_roll_joint", -2.5),
                         ("elbow_flex_joint", 1.2), ("torso_lift_joint", 0.3)]:
        robot.set_joint(q, joint, value)
        assert robot.get_joint(q, joint) == pytest.approx(value, abs=1e-15)
    robot.set_joint(q, "forearm_roll_joint", 4.0)  # continuous: wraps into (-pi, pi]
    assert robot.get_joint(q, "forearm_roll_joint") == pytest.approx(4.0 - 2 * np.pi, abs=1e-14)
    sl = robot.joint_q("forearm_roll_joint")
    assert np.hypot(*q[sl]) == pytest.approx(1.0, abs=1e-15)
    arm = robot.group_positions(robot.set_group_positions(q, "arm", np.arange(7) * 0.1), "arm")
    np.testing.assert_allclose(arm, np.arange(7) * 0.1, atol=1e-15)


def test_world_base_map_and_frame_jacobian_agree_with_finite_differences(robot):
    from wbc.kinematics import base_velocity_map

    rng = np.random.default_rng(7)
    rc = ReducedCoordinates.of(robot)
    q = robot.with_base_pose(robot.pose("ready"), 1.0, -2.0, 0.8)
    nu = rng.normal(size=rc.n)
    dt = 1e-7
    q2 = pin.integrate(robot.model, q, rc.v_from_nu(nu) * dt)
    rates = (robot.base_pose(q2) - robot.base_pose(q)) / dt
    assert np.allclose(rates, base_velocity_map(0.8, robot.base.axle_offset) @ nu[:2], atol=1e-6)
    conf = Configuration(robot, q)
    J = conf.frame_jacobian("gripper_link")
    p0 = conf.frame_placement("gripper_link").translation
    v = rc.v_from_nu(nu)
    q1 = pin.integrate(robot.model, q, v * dt)
    p1 = Configuration(robot, q1).frame_placement("gripper_link").translation
    assert np.allclose((p1 - p0) / dt, J[:3] @ v, atol=1e-5)
