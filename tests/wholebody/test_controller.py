"""WholeBodyController at velocity level: fulfilled tasks, convergence, limits, infeasibility."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.configuration import Configuration
from wbc.errors import InfeasibleQPError, InvalidInputError
from wbc.kinematics import lateral_velocity
from wbc.references import BaseReference, JointReference
from wbc.sim.simulator import SimOptions, Simulator
from wbc.state import State
from wbc.wholebody.controller import WholeBodyController
from wbc.wholebody.options import WholeBodyOptions

DT = 0.005  # [s] one QP tick at 200 Hz


class _Fixed:
    """A static gripper target."""

    def __init__(self, T):
        self.T = T

    def sample(self, t):
        return self.T, np.zeros(6)


class _Line:
    """The gripper along a straight line at a constant speed after t0, smoothly started."""

    def __init__(self, T0, velocity, t0=0.2, ramp=0.5):
        self.T0, self.vel, self.t0, self.ramp = T0, np.asarray(velocity), t0, ramp

    def sample(self, t):
        s = max(0.0, t - self.t0)
        r = self.ramp  # quadratic ramp of the speed over r seconds, then constant
        dist, speed = (s * s / (2 * r), s / r) if s < r else (s - r / 2, 1.0)
        T = self.T0.copy()
        T.translation = self.T0.translation + self.vel * dist
        return T, np.r_[self.vel * speed, np.zeros(3)]


def _controller(robot, q0, **options):
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, np.array([robot.get_joint(q0, j) for j in joints]))
    base_ref = BaseReference(robot.base_pose(q0))
    return WholeBodyController(robot, arm_ref, base_ref, WholeBodyOptions(**options))


def _run_kinematic(ctrl, robot, q, ticks, t0=0.0):
    """Integrate the QP's nu: q <- q (+) S nu dt. Returns the final q and every nu."""
    v = np.zeros(robot.nv)
    nus = []
    for k in range(ticks):
        nu = ctrl.update(t0 + k * DT, State(t0 + k * DT, q, v))
        v = ctrl.conf.S @ nu
        q = pin.integrate(robot.model, q, v * DT)
        nus.append(nu)
    return q, np.array(nus)


@pytest.fixture(scope="module")
def q_ready(robot):
    return robot.with_base_pose(robot.pose("ready"), 1.0, -0.5, 0.3)


def test_fulfilled_tasks_give_zero_velocity(robot, q_ready):
    ctrl = _controller(robot, q_ready)
    T = Configuration(robot, q_ready).frame_placement("gripper_link")
    ctrl.set_ee_reference(_Fixed(T))
    nu = ctrl.update(0.0, State(0.0, q_ready, np.zeros(robot.nv)))
    np.testing.assert_allclose(nu, 0.0, atol=1e-7)
    ctrl.set_ee_reference(None)  # joint and base tracking of held references: also nothing
    nu = ctrl.update(DT, State(DT, q_ready, np.zeros(robot.nv)))
    np.testing.assert_allclose(nu, 0.0, atol=1e-7)


def test_converges_to_a_static_gripper_target_with_the_base_helping(robot, q_ready):
    ctrl = _controller(robot, q_ready)
    T0 = Configuration(robot, q_ready).frame_placement("gripper_link")
    # 0.6 m ahead along the base's heading: beyond a comfortable reach, the base drives
    yaw = robot.base_pose(q_ready)[2]
    T = pin.SE3(T0.rotation @ pin.exp3(np.array([0.0, 0.0, 0.3])),
                T0.translation + 0.6 * np.array([np.cos(yaw), np.sin(yaw), 0.0]))
    ctrl.set_ee_reference(_Fixed(T))
    q, nus = _run_kinematic(ctrl, robot, q_ready.copy(), 1200)
    err = pin.log6(T.actInv(Configuration(robot, q).frame_placement("gripper_link"))).vector
    assert np.linalg.norm(err[:3]) < 1e-4 and np.linalg.norm(err[3:]) < 1e-4
    moved = np.linalg.norm(robot.base_pose(q)[:2] - robot.base_pose(q_ready)[:2])
    assert moved > 0.1, "the base should have carried part of the motion"
    # only the slow posture regulariser still moves, in the gripper task's null space
    assert np.linalg.norm(nus[-1]) < 1e-2 < np.linalg.norm(nus[:100], axis=1).max()


def test_limits_hold_over_1000_random_targets(robot, q_ready):
    """A randomised stress: every nu within the velocity, wheel and acceleration limits, every
    joint within its position limits, no sideways base motion."""
    rng = np.random.default_rng(1000)
    ctrl = _controller(robot, q_ready)
    o = ctrl.options
    lim = robot.base.limits
    lo, hi = robot.position_limits
    names = ctrl.conf.reduced.names
    vmax = np.array([robot.velocity_limit[robot.joint_v(j).start] for j in ctrl.joints])
    cols = np.array([names.index(j) for j in ctrl.joints])
    bounded = [j for j in ctrl.joints if np.isfinite(lo[robot.joint_q(j).start])]
    q, v, t = q_ready.copy(), np.zeros(robot.nv), 0.0
    nu_prev = np.zeros(ctrl.conf.reduced.n)
    tol = 1e-6
    for _ in range(1000):
        T_here = Configuration(robot, q).frame_placement("gripper_link")
        ctrl.set_ee_reference(_Fixed(T_here * pin.exp6(rng.normal(scale=[0.4] * 3 + [1.0] * 3))))
        for _ in range(5):
            nu = ctrl.update(t, State(t, q, v))
            assert np.all(np.abs(nu[cols]) <= o.velocity_scale * vmax + tol)
            assert abs(nu[0]) <= o.velocity_scale * lim.v_max + tol
            w = robot.base.wheel_speeds(nu[0], nu[1])
            assert np.all(np.abs(w) <= o.velocity_scale * lim.wheel_speed_max + tol)
            assert abs(nu[0] - nu_prev[0]) <= lim.a_max * DT + tol
            assert abs(nu[1] - nu_prev[1]) <= lim.alpha_max * DT + tol
            v = ctrl.conf.S @ nu
            assert lateral_velocity(robot, v) == 0.0
            q = pin.integrate(robot.model, q, v * DT)
            for j in bounded:
                i = robot.joint_q(j).start
                assert lo[i] - tol <= q[i] <= hi[i] + tol, j
            nu_prev, t = nu, t + DT
    assert not ctrl.qp.events


def test_closed_loop_tracks_a_line_and_never_slides(robot):
    q0 = robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0)
    sim = Simulator(robot, q0, options=SimOptions(dt=0.001))
    ctrl = _controller(robot, q0)
    T0 = Configuration(robot, q0).frame_placement("gripper_link")
    line = _Line(T0, [0.2, 0.0, 0.0])  # 0.2 m/s forward: the base must drive
    ctrl.set_ee_reference(line)
    state = sim.state
    errs, lateral = [], []
    for k in range(3000):
        state = sim.step(ctrl.command(state.t, state))
        lateral.append(abs(lateral_velocity(robot, state.v)))
        if k % 10 == 0:
            T = Configuration(robot, state.q).frame_placement("gripper_link")
            errs.append(np.linalg.norm(T.translation - line.sample(state.t)[0].translation))
    assert np.sqrt(np.mean(np.square(errs))) < 2e-3 and max(errs) < 5e-3
    assert max(lateral) <= 1e-9
    assert robot.base_pose(state.q)[0] > 0.3  # the base drove, the arm alone cannot go 0.5 m


def test_an_unsatisfiable_qp_names_its_constraints(robot, q_ready):
    ctrl = _controller(robot, q_ready)
    nu0 = np.zeros(ctrl.conf.reduced.n)
    nu0[0] = robot.base.limits.v_max + 0.1  # pushed beyond v_max: braking takes > 1 tick
    v = ctrl.conf.S @ nu0
    ctrl.nu = nu0
    with pytest.raises(InfeasibleQPError, match=r"nu_max\[base_v\].*accel_min\[base_v\]|"
                                                 r"accel_min\[base_v\].*nu_max\[base_v\]") as exc:
        ctrl.update(0.0, State(0.0, q_ready, v))
    assert set(exc.value.rows) == {"nu_max[base_v]", "accel_min[base_v]"}
    assert exc.value.problem.C.shape[1] == len(exc.value.problem.columns)


def test_slack_mode_solves_and_records_the_event(robot, q_ready):
    ctrl = _controller(robot, q_ready, on_infeasible="slack")
    nu0 = np.zeros(ctrl.conf.reduced.n)
    nu0[0] = robot.base.limits.v_max + 0.1
    ctrl.nu = nu0
    nu = ctrl.update(0.0, State(0.0, q_ready, ctrl.conf.S @ nu0))
    assert len(ctrl.qp.events) == 1
    assert set(ctrl.qp.events[0].rows) == {"nu_max[base_v]", "accel_min[base_v]"}
    # the elastic solution lies between the two bounds it cannot both meet
    v_max, dv = robot.base.limits.v_max, robot.base.limits.a_max * DT
    assert v_max - 1e-6 <= nu[0] <= nu0[0] - dv + 1e-6


def test_options_are_validated(robot, q_ready):
    with pytest.raises(InvalidInputError, match="whole_body.level"):
        WholeBodyOptions(level="acceleration")
    with pytest.raises(InvalidInputError, match="unknown keys.*valid keys"):
        WholeBodyOptions.from_mapping({"ee_gian": 3.0})
    with pytest.raises(InvalidInputError, match="ee_gain"):
        WholeBodyOptions.from_mapping({"ee_gain": -1.0})


def _closed_loop_line(robot, level, rate_hz, seconds=3.0):
    q0 = robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0)
    sim = Simulator(robot, q0, options=SimOptions(dt=0.001))
    ctrl = _controller(robot, q0, level=level, rate_hz=rate_hz)
    line = _Line(Configuration(robot, q0).frame_placement("gripper_link"), [0.2, 0.0, 0.0])
    ctrl.set_ee_reference(line)
    state = sim.state
    errs, lateral, tau_ratio = [], [], []
    lim = np.array(robot.effort_limit)[ctrl.idx_v]
    for k in range(int(seconds / 0.001)):
        tau = ctrl.command(state.t, state)
        tau_ratio.append(np.max(np.abs(tau[ctrl.idx_v]) / lim))
        state = sim.step(tau)
        lateral.append(abs(lateral_velocity(robot, state.v)))
        if k % 10 == 0:
            T = Configuration(robot, state.q).frame_placement("gripper_link")
            errs.append(np.linalg.norm(T.translation - line.sample(state.t)[0].translation))
    return np.array(errs), max(lateral), max(tau_ratio), robot.base_pose(state.q)


def test_torque_level_tracks_a_line_through_the_reduced_dynamics(robot):
    errs, lateral, tau_ratio, base = _closed_loop_line(robot, "torque", 1000.0)
    assert np.sqrt(np.mean(np.square(errs))) < 1e-3 and errs.max() < 3e-3
    assert lateral <= 1e-9 and tau_ratio <= 1.0 + 1e-9
    assert base[0] > 0.3


def test_torque_level_holds_a_still_robot_against_gravity(robot, q_ready):
    sim = Simulator(robot, q_ready, options=SimOptions(dt=0.001))
    ctrl = _controller(robot, q_ready, level="torque", rate_hz=1000.0)
    T0 = Configuration(robot, q_ready).frame_placement("gripper_link")
    ctrl.set_ee_reference(_Fixed(T0))
    state = sim.state
    for _ in range(1000):
        state = sim.step(ctrl.command(state.t, state))
    T = Configuration(robot, state.q).frame_placement("gripper_link")
    assert np.linalg.norm(T.translation - T0.translation) < 1e-4
    # gravity is held by torques, not by luck: the shoulder lift carries the arm's weight
    assert abs(ctrl.command(state.t + 0.001, state)[robot.joint_v("shoulder_lift_joint").start]) > 5


def test_zmp_constraint_keeps_the_margin_the_free_motion_would_lose(robot, q_ready):
    T0 = Configuration(robot, q_ready).frame_placement("gripper_link")
    yaw = robot.base_pose(q_ready)[2]
    T = pin.SE3(T0.rotation, T0.translation + 0.8 * np.array([np.cos(yaw), np.sin(yaw), 0.0]))
    free = _controller(robot, q_ready)
    still = free.stability_margin
    free.set_ee_reference(_Fixed(T))
    margins_free = []
    q, v = q_ready.copy(), np.zeros(robot.nv)
    for k in range(300):
        nu = free.update(k * DT, State(k * DT, q, v))
        margins_free.append(free.stability_margin)
        v = free.conf.S @ nu
        q = pin.integrate(robot.model, q, v * DT)
    # the arm's first jerk toward a far target throws the ZMP out of the polygon...
    assert np.nanmin(margins_free) < -0.01
    required = 0.0  # ...which the constraint forbids
    ctrl = _controller(robot, q_ready, zmp=True, zmp_margin=required)
    ctrl.set_ee_reference(_Fixed(T))
    q, v = q_ready.copy(), np.zeros(robot.nv)
    margins = []
    for k in range(300):
        nu = ctrl.update(k * DT, State(k * DT, q, v))
        margins.append(ctrl.stability_margin)
        v = ctrl.conf.S @ nu
        q = pin.integrate(robot.model, q, v * DT)
    assert np.isnan(still)  # nothing computed before the first tick
    assert min(margins) >= required - 1e-6
    assert not ctrl.qp.events


def test_slack_events_group_consecutive_ticks_for_the_report(robot, q_ready):
    """Three consecutive infeasible ticks with the same rows are one report event naming the
    rows, the span and the count; a later one is another."""
    ctrl = _controller(robot, q_ready, on_infeasible="slack")
    for t in (0.0, DT, 2 * DT, 1.0):
        nu0 = np.zeros(ctrl.conf.reduced.n)
        nu0[0] = robot.base.limits.v_max + 0.1
        ctrl.nu = nu0
        ctrl.update(t, State(t, q_ready, ctrl.conf.S @ nu0))
    events = ctrl.slack_events()
    assert [t for t, _ in events] == [0.0, 1.0]
    assert "from t = 0.000 s to 0.010 s (3 ticks)" in events[0][1]
    assert "nu_max[base_v]" in events[0][1] and "accel_min[base_v]" in events[0][1]
    assert "at t = 1.000 s" in events[1][1] and "largest violation" in events[1][1]


def test_a_run_reports_its_slack_events(tmp_path):
    """A run whose QP is infeasible (the tuck's torso, 0.05 m up, starts inside a 0.2 m joint
    margin its damper asks it to leave faster than 10 % of its speed limit allows) is solved
    with slack and says so in report.json's events, once for the run of ticks."""
    from wbc.runner import run
    from wbc.scenario import load

    path = tmp_path / "slack.yaml"
    path.write_text("""version: 1
name: slack
robot: {name: fetch, start: {x: 2.0, y: 2.0, yaw: 0.0}, pose: tuck}
world: {map: {size: [4.0, 4.0], resolution: 0.05}}
task: [{reach: {named: tuck}}]
control:
  arm: whole_body
  whole_body: {on_infeasible: slack, joint_limit_margin: 0.2, velocity_scale: 0.1}
sim: {dt: 0.001, time_limit: 3.0, seed: 0}
output: {plots: false, playback: false}
""", encoding="utf-8")
    result = run(load(path), tmp_path / "run")
    slack = [text for _, text in result.report.events if text.startswith("whole-body QP")]
    assert len(slack) == 1 and "solved with slack on q_min[torso_lift_joint]" in slack[0]
    assert "(600 ticks)" in slack[0]  # every tick of the 3 s run at 200 Hz
    import json
    saved = json.loads((tmp_path / "run" / "report.json").read_text(encoding="utf-8"))
    assert any(e["text"] == slack[0] for e in saved["events"])
