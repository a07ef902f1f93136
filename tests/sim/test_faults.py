"""Injected faults: each drawn as documented, seeded, independent of the others; validated."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wbc import scenario
from wbc.overrides import parse_assignment, with_overrides
from wbc.robot import BASE_JOINT, load_robot
from wbc.scenario import FaultSpec, ScenarioError, WeakMotor
from wbc.sim.faults import FaultInjector
from wbc.sim.simulator import Simulator
from wbc.state import State
from wbc.world import WorldObject

DEMO = Path(__file__).resolve().parents[2] / "scenarios" / "warehouse_pick.yaml"


@pytest.fixture(scope="module")
def robot():
    return load_robot("fetch")


@pytest.fixture(scope="module")
def demo():
    return scenario.load(DEMO)


def box(x=1.0, yaw=0.3, mass=0.5):
    T = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([x, 2.0, 0.83]))
    return WorldObject("box_1", "box", (0.06, 0.06, 0.16), mass, 0.6, T)


def test_perception_error_has_the_stated_spread_and_leaves_the_truth(robot):
    faults = FaultInjector(FaultSpec(object_pose_sigma=(0.01, 0.02)), robot, seed=4)
    obj = box()
    seen = [faults.perceive(obj) for _ in range(4000)]
    dp = np.array([T.translation - obj.T_world_object.translation for T in seen])
    dyaw = np.array([np.arctan2(T.rotation[1, 0], T.rotation[0, 0]) - 0.3 for T in seen])
    assert np.allclose(dp.std(axis=0), 0.01, rtol=0.06) and np.allclose(dp.mean(axis=0), 0,
                                                                         atol=1e-3)
    assert dyaw.std() == pytest.approx(0.02, rel=0.06)
    for T in seen[:10]:  # still upright: the error is a yaw
        assert np.allclose(T.rotation[:, 2], [0, 0, 1])
    assert obj.T_world_object.translation[0] == 1.0


def test_draws_are_seeded_and_each_fault_has_its_own_stream(robot):
    obj = box()
    a = FaultInjector(FaultSpec(object_pose_sigma=(0.01, 0.0)), robot, seed=7)
    b = FaultInjector(FaultSpec(object_pose_sigma=(0.01, 0.0), mass_error=0.1, wheel_slip=0.1,
                                joint_noise=0.01), robot, seed=7)
    b.mass_factor("box_1"), b.wheel_speed_scale()  # other faults draw in between
    assert np.allclose(a.perceive(obj).translation, b.perceive(obj).translation)
    c = FaultInjector(FaultSpec(object_pose_sigma=(0.01, 0.0)), robot, seed=8)
    assert not np.allclose(FaultInjector(FaultSpec(object_pose_sigma=(0.01, 0.0)), robot,
                                         seed=7).perceive(obj).translation,
                           c.perceive(obj).translation)


def test_mass_error_scales_the_true_inertia_once_per_object(robot):
    faults = FaultInjector(FaultSpec(mass_error=0.1), robot, seed=1)
    factors = [FaultInjector(FaultSpec(mass_error=0.1), robot, seed=s).mass_factor("box_1")
               for s in range(400)]
    assert min(factors) >= 0.9 and max(factors) <= 1.1 and np.std(factors) > 0.04
    obj = box(mass=0.5)
    k = faults.mass_factor("box_1")
    assert faults.mass_factor("box_1") == k  # drawn once
    true = faults.true_inertia(obj)
    assert true.mass == pytest.approx(0.5 * k)
    assert np.allclose(true.inertia, k * obj.inertia().inertia)


def test_wheel_slip_loses_a_uniform_fraction(robot):
    faults = FaultInjector(FaultSpec(wheel_slip=0.05), robot, seed=2)
    scales = np.array([faults.wheel_speed_scale() for _ in range(5000)])
    assert scales.min() >= 0.95 and scales.max() <= 1.0
    assert scales.mean() == pytest.approx(0.975, abs=1e-3)
    assert FaultInjector(FaultSpec(), robot, seed=2).wheel_speed_scale() == (1.0, 1.0)


def test_encoders_and_odometry_are_noisy_velocities_exact(robot):
    spec = FaultSpec(joint_noise=0.001, odometry_noise=0.002)
    faults = FaultInjector(spec, robot, seed=3)
    q = robot.with_base_pose(robot.pose("tuck"), 1.0, 2.0, 0.5)
    v = np.linspace(-0.1, 0.1, robot.nv)
    state = State(1.0, q, v)
    j = robot.joint_q("elbow_flex_joint").start
    rows = [faults.measure(state) for _ in range(3000)]
    assert all(r.v is v for r in rows[:5]) and rows[0].t == 1.0
    base = np.array([robot.base_pose(r.q) for r in rows]) - robot.base_pose(q)
    assert np.allclose(base[:, :2].std(axis=0), 0.002, rtol=0.07)
    half_track = 0.5 * robot.base.limits.wheel_separation
    assert base[:, 2].std() == pytest.approx(0.002 / half_track, rel=0.07)
    elbow = np.array([r.q[j] for r in rows]) - q[j]
    assert elbow.std() == pytest.approx(0.001, rel=0.07)
    lo, hi = robot.position_limits
    assert all(np.all(r.q >= lo) and np.all(r.q <= hi) for r in rows)  # clamped to limits
    assert not FaultInjector(FaultSpec(mass_error=0.1), robot, 3).noisy_sensors


def test_weak_motor_lowers_the_simulators_effort_limit(robot):
    sim = Simulator(robot, robot.pose("tuck"))
    iv = robot.joint_v("shoulder_lift_joint").start
    full = sim.effort_limit[iv]
    FaultInjector(FaultSpec(weak_motor=WeakMotor("shoulder_lift_joint", 0.25)), robot,
                  0).effort_limits(sim.effort_limit)
    assert sim.effort_limit[iv] == pytest.approx(0.25 * full)
    tau = np.zeros(robot.nv)
    tau[iv] = full
    sim.step(tau)
    assert sim.tau_applied[iv] == pytest.approx(0.25 * full)  # the kernel saturates there


def test_the_faults_section_is_validated(demo):
    def faults(text):
        return with_overrides(demo, [parse_assignment(f"faults={text}")]).faults

    spec = faults("{object_pose_sigma: [0.01, 0.02], mass_error: 0.1, wheel_slip: 0.05, "
                  "joint_noise: 0.001, odometry_noise: 0.002, "
                  "weak_motor: {joint: elbow_flex_joint, effort_scale: 0.5}}")
    assert spec.object_pose_sigma == (0.01, 0.02) and spec.weak_motor.effort_scale == 0.5
    assert spec.any and not faults("{}").any
    for bad, match in [
        ("{wheel_slp: 0.1}", r"faults.wheel_slp: unknown key \(did you mean 'wheel_slip'\?\)"),
        ("{mass_error: -0.1}", r"faults.mass_error: expected a number in \[0, 0.9\]"),
        ("{object_pose_sigma: 0.01}", r"faults.object_pose_sigma: expected \[position std"),
        ("{object_pose_sigma: [0.01, 9]}", r"faults.object_pose_sigma\[1\]: expected a number"),
        ("{joint_noise: true}", r"faults.joint_noise: expected a number"),
        ("{weak_motor: {joint: elbow, effort_scale: 0.5}}",
         r"faults.weak_motor.joint: expected an actuated joint of 'fetch' \(.*elbow_flex_joint"),
        (f"{{weak_motor: {{joint: {BASE_JOINT}, effort_scale: 0.5}}}}",
         r"faults.weak_motor.joint: expected an actuated joint"),
        ("{weak_motor: {joint: elbow_flex_joint, effort_scale: 1.5}}",
         r"faults.weak_motor.effort_scale: expected a number in \[0, 1\]"),
        ("{weak_motor: {joint: elbow_flex_joint}}", r"faults.weak_motor.effort_scale: missing"),
    ]:
        with pytest.raises(ScenarioError, match=match):
            faults(bad)


SHORT_DRIVE = """
version: 1
name: short_drive
robot: {name: fetch, pose: tuck, start: {x: 1.0, y: 1.0, yaw: 0.0}}
world:
  map: {size: [3.0, 2.0], resolution: 0.05}
task:
  - go_to: {pose: {x: 1.8, y: 1.0, yaw: 0.0}}
control: {arm: ARM}
sim: {dt: 0.001, seed: 3, time_limit: 20.0}
output: {plots: false, playback: false}
"""


def _delivered_fraction(robot, arm: str, slip: float, tmp_path) -> float:
    """Measured / commanded wheel rate, averaged over the rows where the base drives."""
    from wbc.runner import run

    path = tmp_path / f"{arm}.yaml"
    path.write_text(SHORT_DRIVE.replace("ARM", arm))
    sc = with_overrides(scenario.load(path), [("faults.wheel_slip", slip)])
    result = run(sc)
    assert result.report.success, result.report.failure_reason
    log = result.log
    v, omega = log.channel("base_cmd").T
    commanded = np.array([robot.base.wheel_speeds(a, b) for a, b in zip(v, omega, strict=True)])
    measured = log.channel("wheel_speed")
    # cruising (both wheels above half the peak rate), not starting or stopping
    moving = np.abs(commanded).min(axis=1) > 0.5 * np.abs(commanded).max()
    assert moving.sum() > 50
    return float(np.mean(measured[moving] / commanded[moving]))


@pytest.mark.parametrize("arm", ["computed_torque", "whole_body"])
def test_wheel_slip_loses_wheel_speed_under_either_law(robot, arm, tmp_path):
    # U(0, 0.4) lost per tick: the wheels turn at 0.8 of the command on average (the loops lag
    # the per-tick draws a little); without the fault they track it.
    assert _delivered_fraction(robot, arm, 0.0, tmp_path) == pytest.approx(1.0, abs=0.02)
    assert _delivered_fraction(robot, arm, 0.4, tmp_path) == pytest.approx(0.8, abs=0.04)
