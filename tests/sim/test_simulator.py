"""Behaviour of the nonholonomic whole-body simulator (wbc.sim.simulator)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from rk4 import rk4

import wbc
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError, SimulationDiverged
from wbc.kinematics import ReducedCoordinates, lateral_velocity
from wbc.log import RunLog
from wbc.robot import Robot
from wbc.sim.simulator import SimOptions, Simulator


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def _v(robot, joint):
    return robot.joint_v(joint).start


def _arm_robot(robot, keep, q_lock_values=None):
    """A fixed-base model of some arm joints (the others locked), wrapped as a Robot."""
    fixed = pin.buildModelFromUrdf(str(robot.urdf_path))
    q_lock = pin.neutral(fixed)
    for name, value in (q_lock_values or {}).items():
        q_lock[fixed.joints[fixed.getJointId(name)].idx_q] = value
    lock = [j for j in range(1, fixed.njoints) if fixed.names[j] not in keep]
    model = pin.buildReducedModel(fixed, lock, q_lock)
    return Robot(name="fetch_arm", model=model, urdf_path=robot.urdf_path, description_path=None,
                 groups={}, base=None, end_effector="gripper_link", arm_base="torso_lift_link",
                 poses={}, gains={}, gripper=None)


def _hold_torques(sim, q_hold, kp=2000.0, kd=100.0, joints_v=None):
    """Gravity compensation + PD on the given v indices (a helper controller for the tests)."""
    def command(state):
        tau = pin.computeGeneralizedGravity(sim.model, sim.data, state.q)
        err = pin.difference(sim.model, state.q, q_hold)
        tau = tau + kp * err - kd * state.v
        out = np.zeros(sim.model.nv)
        out[joints_v] = tau[joints_v]
        return out
    return command


# --------------------------------------------------------------------------- constraint
def test_no_lateral_slip_and_rolling_without_slip_while_driving_and_swinging(robot):
    sim = Simulator(robot, robot.pose("ready"))
    red = ReducedCoordinates.of(robot)
    i_r, i_l = _v(robot, robot.base.right_wheel), _v(robot, robot.base.left_wheel)
    arm = [_v(robot, j) for j in robot.group("arm").joints]
    lateral = []
    for k in range(1500):
        t = k * sim.dt
        tau = np.zeros(robot.nv)
        tau[i_r], tau[i_l] = 6.0, 2.0 + 4.0 * np.sin(3 * t)  # drive and turn
        tau[arm] = 20.0 * np.sin(5 * t + np.arange(len(arm)))  # swing the arm
        state = sim.step(tau)
        lateral.append(abs(lateral_velocity(robot, state.v)))  # at the contact line
        # wheel rates are exactly those of rolling without slip
        w = robot.base.wheel_speeds(state.v[0], state.v[2])
        np.testing.assert_allclose(state.v[[i_r, i_l]], w, atol=1e-12)
        np.testing.assert_allclose(red.S @ red.nu_from_v(state.v), state.v, atol=1e-12)
    assert max(lateral) <= 1e-12
    x, y, _ = robot.base_pose(sim.q)
    assert np.hypot(x, y) > 0.1  # it did drive


def test_arm_motion_pushes_the_base(robot):
    """Coupling through M: swinging the pan joint yaws the free base the other way."""
    sim = Simulator(robot, robot.pose("ready"))
    i_pan = _v(robot, "shoulder_pan_joint")
    for _ in range(200):
        tau = np.zeros(robot.nv)
        tau[i_pan] = 20.0
        sim.step(tau)
    assert sim.v[i_pan] > 0.5
    assert sim.v[2] < -0.01  # reaction: base yaw rate opposite to the arm's
    assert abs(lateral_velocity(robot, sim.v)) <= 1e-12


def test_reduced_dynamics_match_pinocchio_aba_with_a_workless_constraint_force(robot):
    """v_dot of the simulator = pin.aba(q, v, tau + f) with f in the constraint space:
    S^T f = 0, so f does no work on any admissible velocity."""
    sim = Simulator(robot, robot.pose("ready"), options=SimOptions(effort_limits=False,
                                                                   damping=False))
    S = sim.S
    rng = np.random.default_rng(3)
    data = sim.model.createData()
    for _ in range(5):
        q = robot.with_base_pose(robot.pose("ready"), *rng.uniform(-1, 1, 3))
        nu = rng.normal(size=S.shape[1])
        v = S @ nu
        tau = rng.normal(size=robot.nv) * 5.0
        tau[:3] = 0.0
        a = sim.acceleration(tau, q, v)
        f = pin.crba(sim.model, data, q) @ a + pin.nonLinearEffects(sim.model, data, q, v) - tau
        np.testing.assert_allclose(S.T @ f, 0.0, atol=1e-9)
        np.testing.assert_allclose(pin.aba(sim.model, data, q, v, tau + f), a, atol=1e-8)
        assert abs(lateral_velocity(robot, a)) < 1e-12  # no sideways acceleration at the axle


def test_full_robot_matches_rk4_of_the_same_reduced_dynamics(robot):
    """Semi-implicit Euler at dt = 1e-4 (O(dt) error) vs RK4 at 1e-3 of nu_dot = M_r^-1 S^T(...)"""
    q0 = robot.configuration({"torso_lift_joint": 0.2, "shoulder_lift_joint": 1.47,
                              "elbow_flex_joint": 0.15, "wrist_flex_joint": 0.1},
                             robot.pose("ready"))
    opts = dict(effort_limits=False, hard_stops=False, damping=False, gravity=False)
    v0 = np.zeros(robot.nv)
    v0[0], v0[2] = 0.4, 0.3
    v0[_v(robot, "shoulder_pan_joint")] = 0.5
    v0[_v(robot, "elbow_flex_joint")] = -0.4
    ref = Simulator(robot, q0, v0, SimOptions(**opts))
    model, S = ref.model, ref.S
    nu0 = ref.nu

    def f(q, nu):
        return np.linalg.solve(S.T @ pin.crba(model, ref.data, q) @ S,
                               -S.T @ pin.nonLinearEffects(model, ref.data, q, S @ nu))

    q, nu, h = ref.q, nu0.copy(), 1e-3
    for _ in range(500):
        k1 = f(q, nu)
        k2 = f(pin.integrate(model, q, 0.5 * h * S @ nu), nu + 0.5 * h * k1)
        n2 = nu + 0.5 * h * k1
        k3 = f(pin.integrate(model, q, 0.5 * h * S @ n2), nu + 0.5 * h * k2)
        n3 = nu + 0.5 * h * k2
        k4 = f(pin.integrate(model, q, h * S @ n3), nu + h * k3)
        n4 = nu + h * k3
        q = pin.integrate(model, q, h / 6 * S @ (nu + 2 * n2 + 2 * n3 + n4))
        nu = nu + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    sim = Simulator(robot, q0, v0, SimOptions(dt=1e-4, **opts))
    for _ in range(5000):
        sim.step(np.zeros(robot.nv))
    assert np.abs(pin.difference(model, q, sim.q)).max() < 2e-4
    np.testing.assert_allclose(sim.nu, nu, atol=2e-3)


def _aba_rk4(model, q0, tau_of_v, h, steps):
    """q after ``steps`` RK4 steps of size h of q_ddot = aba(q, v, tau(v)) from rest at q0."""
    data = model.createData()

    def f(q, v):
        return pin.aba(model, data, q, v, tau_of_v(v))

    q, _ = rk4(model, q0, np.zeros(model.nv), f, h, steps)
    return q


def test_fixed_base_arm_matches_pinocchio_aba_rk4(robot):
    """Free motion of a fixed-base 4-DOF arm (pan, lift, elbow, wrist flex; the rest locked)
    near its hanging equilibrium: the simulator at dt = 1e-4 s (semi-implicit Euler is O(dt), so
    1e-3 s would give ~4e-4 rad) against pin.aba integrated by RK4 at 1e-3 s, over 1 s."""
    arm = _arm_robot(robot, {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_flex_joint",
                             "wrist_flex_joint"}, {"torso_lift_joint": 0.2})
    model = arm.model
    q0 = arm.configuration({"shoulder_pan_joint": 0.3, "shoulder_lift_joint": 1.47,
                            "elbow_flex_joint": 0.15, "wrist_flex_joint": 0.1})

    q = _aba_rk4(model, q0, lambda v: np.zeros(model.nv), h=1e-3, steps=1000)
    sim = Simulator(arm, q0, options=SimOptions(dt=1e-4, hard_stops=False, effort_limits=False,
                                                damping=False))
    for _ in range(10000):
        sim.step(np.zeros(model.nv))
    err = np.abs(pin.difference(model, q, sim.q))
    assert err.max() < 1e-4
    assert np.abs(q0 - q).max() > 0.05  # it really moved


def test_whole_seven_joint_arm_with_urdf_damping_matches_pinocchio_aba_rk4(robot):
    """The Fetch arm's free fall with its URDF joint damping, all 7 joints: the simulator at
    dt = 1e-4 s against pin.aba (tau = -D v) integrated by RK4 at 2.5e-4 s, over 1 s. (Without
    damping the 7-joint arm is chaotic through its light roll joints: two exact integrators part
    by 0.2 rad within a second.)"""
    arm = _arm_robot(robot, set(robot.groups["arm"].joints), {"torso_lift_joint": 0.2})
    model = arm.model
    D = np.array(model.damping)
    q0 = arm.configuration({"shoulder_pan_joint": 0.3, "shoulder_lift_joint": 1.2,
                            "upperarm_roll_joint": 0.2, "elbow_flex_joint": 0.5,
                            "wrist_flex_joint": 0.3})

    q = _aba_rk4(model, q0, lambda v: -D * v, h=2.5e-4, steps=4000)
    sim = Simulator(arm, q0, options=SimOptions(dt=1e-4, hard_stops=False, effort_limits=False))
    for _ in range(10000):
        sim.step(np.zeros(model.nv))
    assert np.abs(pin.difference(model, q, sim.q)).max() < 1e-4
    assert np.abs(pin.difference(model, q0, q)).max() > 0.3  # it really moved


# --------------------------------------------------------------------------- energy
def test_energy_is_conserved_without_damping(robot):
    """Total energy KE + PE (+ the potentials of the conservative holding forces below) drifts
    less than 1e-3 of its initial value over 5 s at dt = 1 ms. The arm swings freely from a
    non-equilibrium pose while the base rolls and turns; the torso, head and fingers are held by
    ideal springs (conservative: potential F0 q + k (q - q0)^2 / 2) so nothing falls away; no
    damping, no hard stops."""
    q0 = robot.configuration({"torso_lift_joint": 0.2, "shoulder_lift_joint": 1.4,
                              "elbow_flex_joint": 0.3, "wrist_flex_joint": 0.4,
                              "r_gripper_finger_joint": 0.03, "l_gripper_finger_joint": 0.03},
                             robot.pose("ready"))
    v0 = np.zeros(robot.nv)
    v0[0], v0[2] = 0.3, 0.1
    sim = Simulator(robot, q0, v0, SimOptions(damping=False, hard_stops=False))
    held = ["torso_lift_joint", "head_pan_joint", "head_tilt_joint", "r_gripper_finger_joint",
            "l_gripper_finger_joint"]
    iv = np.array([_v(robot, j) for j in held])
    iq = np.array([robot.joint_q(j).start for j in held])
    k = np.array([2e4, 20.0, 20.0, 800.0, 800.0])
    F0 = pin.computeGeneralizedGravity(sim.model, sim.data, q0)[iv]

    def energy():
        q = sim.q
        return sum(sim.energy()) - F0 @ q[iq] + 0.5 * np.sum(k * (q[iq] - q0[iq]) ** 2)

    E0 = energy()
    drift = []
    for _ in range(5000):
        tau = np.zeros(robot.nv)
        tau[iv] = F0 + k * (q0[iq] - sim.q[iq])
        sim.step(tau)
        drift.append(energy() - E0)
    assert sim.energy()[0] > 1.0  # it moves
    assert np.max(np.abs(drift)) / abs(E0) < 1e-3


def test_power_balance_when_driven(robot):
    """E_{k+1} - E_k = dt (tau_k - D v_{k+1}) . v_{k+1} up to O(dt^2) per step."""
    q0 = robot.configuration({"torso_lift_joint": 0.2}, robot.pose("ready"))
    sim = Simulator(robot, q0, options=SimOptions(hard_stops=False))
    D = robot.damping
    hold = _hold_torques(sim, q0, joints_v=[_v(robot, j) for j in
                                            ("torso_lift_joint", "head_pan_joint",
                                             "head_tilt_joint", "r_gripper_finger_joint",
                                             "l_gripper_finger_joint")])
    i_r, i_l = _v(robot, robot.base.right_wheel), _v(robot, robot.base.left_wheel)
    arm = [_v(robot, j) for j in robot.group("arm").joints]
    E = [sum(sim.energy())]
    work = []
    for k in range(2000):
        t = k * sim.dt
        tau = hold(sim.state)
        tau[i_r], tau[i_l] = 5.0, 3.0
        tau[arm] += 10.0 * np.sin(4 * t + np.arange(len(arm)))
        state = sim.step(tau)
        v = state.v
        work.append(sim.dt * (sim.tau_applied - D * v) @ v)
        E.append(sum(sim.energy()))
    dE = np.diff(E)
    work = np.array(work)
    scale = np.abs(work).max()
    assert scale > 1e-3
    # per step: O(dt^2) residual relative to the work of a step
    assert np.abs(dE - work).max() < 0.05 * scale
    # over the run the power balance holds to 1 % of the work done
    assert abs((E[-1] - E[0]) - work.sum()) < 0.01 * np.abs(work).sum()


# --------------------------------------------------------------------------- actuators
def test_efforts_saturate_at_the_urdf_limits(robot):
    sim = Simulator(robot, robot.pose("ready"))
    tau = np.full(robot.nv, 1e4)
    sim.step(tau)
    lim = robot.effort_limit
    actuated = np.arange(3, robot.nv)
    np.testing.assert_allclose(sim.tau_applied[actuated], lim[actuated])
    assert np.all(sim.tau_applied[:3] == 0.0)  # the planar base is not actuated
    i_r = _v(robot, robot.base.right_wheel)
    assert sim.tau_applied[i_r] == pytest.approx(8.85)
    # the dynamics saw the saturated effort: same step as commanding the limits directly
    a = Simulator(robot, robot.pose("ready"))
    b = Simulator(robot, robot.pose("ready"))
    sa = a.step(np.where(np.arange(robot.nv) >= 3, 1e4, 0.0))
    sb = b.step(np.where(np.arange(robot.nv) >= 3, lim, 0.0))
    np.testing.assert_array_equal(sa.v, sb.v)


def test_hard_stop_clamps_and_removes_the_velocity_into_the_limit(robot):
    sim = Simulator(robot, robot.pose("ready"))
    i = _v(robot, "elbow_flex_joint")
    iq = robot.joint_q("elbow_flex_joint").start
    hi = robot.position_limits[1][iq]
    tau = np.zeros(robot.nv)
    tau[i] = 40.0
    reached = False
    for _ in range(3000):
        state = sim.step(tau)
        assert state.q[iq] <= hi
        if state.q[iq] == hi:
            reached = True
            assert state.v[i] <= 1e-12  # inelastic: nothing left going into the stop
    assert reached
    # released: it comes back off the stop
    tau[i] = -40.0
    for _ in range(50):
        state = sim.step(tau)
    assert state.q[iq] < hi and state.v[i] < 0


def test_hard_stop_impact_only_loses_energy(robot):
    q0 = robot.configuration({"torso_lift_joint": 0.2, "elbow_flex_joint": 2.2},
                             robot.pose("ready"))
    v0 = np.zeros(robot.nv)
    v0[_v(robot, "elbow_flex_joint")] = 1.0
    sim = Simulator(robot, q0, v0, SimOptions(gravity=False, damping=False))
    ke0 = sim.energy()[0]
    for _ in range(100):
        sim.step(np.zeros(robot.nv))
    assert sim.q[robot.joint_q("elbow_flex_joint").start] == pytest.approx(2.251)
    ke1 = sim.energy()[0]
    assert ke1 < ke0  # the stop absorbed the elbow's velocity into it
    assert abs(lateral_velocity(robot, sim.v)) <= 1e-12


# --------------------------------------------------------------------------- payload
def test_payload_adds_m_g_r_at_the_shoulder(robot):
    q = robot.pose("home")  # arm stretched forward, horizontal
    sim = Simulator(robot, q)
    i = _v(robot, "shoulder_lift_joint")
    g0 = pin.computeGeneralizedGravity(sim.model, sim.data, q)[i]
    m = 2.0
    T = pin.SE3(np.eye(3), np.array([0.05, 0.0, 0.0]))
    sim.set_payload("gripper_link", pin.Inertia.FromBox(m, 0.1, 0.1, 0.1), T)
    g1 = pin.computeGeneralizedGravity(sim.model, sim.data, q)[i]
    p_obj = Configuration(robot, q).frame_placement("gripper_link").act(T.translation)
    p_axis = Configuration(robot, q).frame_placement("shoulder_lift_link").translation
    r = p_obj[0] - p_axis[0]  # horizontal lever arm along x (the arm points along +x)
    assert r > 0.8
    # g is the torque that holds the arm (M a + g = tau); holding it up takes a negative
    # shoulder-lift torque, larger by m g r with the payload
    assert g0 < 0
    assert g0 - g1 == pytest.approx(m * 9.81 * r, rel=1e-9)
    # the dynamics change: the efforts that hold the robot still without the payload let the
    # arm sag with it
    g_full = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    g_full[:3] = 0.0
    sim.clear_payload()
    np.testing.assert_allclose(sim.acceleration(g_full, q, np.zeros(robot.nv)), 0.0, atol=1e-9)
    sim.set_payload("gripper_link", pin.Inertia.FromBox(m, 0.1, 0.1, 0.1), T)
    assert sim.acceleration(g_full, q, np.zeros(robot.nv))[i] > 0.5  # + lift = arm going down
    sim.clear_payload()
    assert pin.computeGeneralizedGravity(sim.model, sim.data, q)[i] == pytest.approx(g0)
    assert robot.model.inertias[sim.model.getJointId("wrist_roll_joint")].mass == \
        pytest.approx(sim.model.inertias[sim.model.getJointId("wrist_roll_joint")].mass)


def test_payload_needs_a_known_frame(robot):
    sim = Simulator(robot, robot.pose("tuck"))
    with pytest.raises(InvalidInputError, match="unknown frame"):
        sim.set_payload("no_such_frame", pin.Inertia.FromSphere(1.0, 0.05))
    with pytest.raises(InvalidInputError, match="pin.Inertia"):
        sim.set_payload("gripper_link", None)


# --------------------------------------------------------------------------- guard
class _Scripted:
    def __init__(self, nv, bad_at):
        self.nv, self.bad_at, self.calls = nv, bad_at, 0

    def command(self, t, state):
        self.calls += 1
        tau = np.zeros(self.nv)
        if self.calls >= self.bad_at:
            tau[8] = np.nan
        return tau


def test_guard_stops_on_nan_and_keeps_the_log(robot, tmp_path):
    sim = Simulator(robot, robot.pose("tuck"))
    log = RunLog.for_robot(robot, dt=sim.dt)
    with pytest.raises(SimulationDiverged, match="shoulder_pan_joint") as info:
        sim.run(_Scripted(robot.nv, bad_at=101), 1.0, log=log)
    assert "t = 0.100000 s" in str(info.value)
    assert len(log) == 101  # initial row + 100 good steps
    assert log.meta["error"] == str(info.value)
    assert sim.t == pytest.approx(0.1)
    assert np.all(np.isfinite(sim.q))
    saved = log.save(tmp_path / "partial.npz")
    assert len(RunLog.load(saved)) == 101


def test_guard_stops_an_exploding_state(robot):
    sim = Simulator(robot, robot.pose("ready"), options=SimOptions(max_speed=2.0, gravity=False,
                                                                      damping=False))
    tau = np.zeros(robot.nv)
    tau[_v(robot, "wrist_roll_joint")] = 7.0
    with pytest.raises(SimulationDiverged, match="wrist_roll_joint.*max_speed"):
        for _ in range(2000):
            sim.step(tau)


def test_reset_validates_and_makes_v_admissible(robot):
    sim = Simulator(robot)
    v = np.zeros(robot.nv)
    v[0], v[1], v[2] = 0.5, 0.3, 0.2
    state = sim.reset(robot.pose("tuck"), v)
    assert state.v[1] == -robot.base.axle_offset * 0.2 and state.v[0] == 0.5 and state.v[2] == 0.2
    i_r, i_l = _v(robot, robot.base.right_wheel), _v(robot, robot.base.left_wheel)
    np.testing.assert_allclose(state.v[[i_r, i_l]], robot.base.wheel_speeds(0.5, 0.2))
    bad = robot.pose("tuck")
    bad[robot.joint_q("elbow_flex_joint").start] = 3.0
    with pytest.raises(InvalidInputError, match="elbow_flex_joint"):
        sim.reset(bad)
    with pytest.raises(InvalidInputError, match="shape"):
        sim.step(np.zeros(3))
    with pytest.raises(InvalidInputError):
        SimOptions(dt=0.0)


def test_joint_bounds_can_be_moved_and_restored(robot):
    """A finger closing on an object: its lower stop moved to the object's surface."""
    finger = "r_gripper_finger_joint"
    sim = Simulator(robot, robot.pose("tuck"))
    assert sim.joint_bounds(finger) == (0.0, 0.05)
    sim.set_joint_bounds(finger, lower=0.02)
    assert sim.joint_bounds(finger) == (0.02, 0.05)
    iq, iv = robot.joint_q(finger).start, _v(robot, finger)
    tau = np.zeros(robot.nv)
    tau[iv] = -60.0  # close hard
    for _ in range(300):
        state = sim.step(tau)
        assert state.q[iq] >= 0.02
    assert state.q[iq] == pytest.approx(0.02, abs=1e-6) and state.v[iv] >= -1e-12
    sim.set_joint_bounds(finger)  # restored: it closes further
    assert sim.joint_bounds(finger) == (0.0, 0.05)
    for _ in range(300):
        state = sim.step(tau)
    assert state.q[iq] < 0.02
    with pytest.raises(InvalidInputError, match="no position limits"):
        sim.set_joint_bounds("upperarm_roll_joint", lower=0.0)
    with pytest.raises(InvalidInputError, match="lower <= upper"):
        sim.set_joint_bounds(finger, lower=0.04, upper=0.03)
