"""Diff-drive base paths and their timing: free space, limits, exact poses, no sideways motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbc.errors import InvalidInputError
from wbc.planning.base_path import (
    BasePath,
    DiffDriveLimits,
    DriveSection,
    PathOptions,
    TurnInPlace,
    build_path,
    plan_base_trajectory,
    shortcut_polyline,
    time_parameterise,
)
from wbc.planning.grid import OccupancyGrid, cells_to_polyline, segment_is_free

DT = 1e-3  # 1 kHz
FETCH_WHEELS = {"wheel_radius": 0.0613, "wheel_separation": 0.37476, "wheel_speed_max": 17.4}
LIMITS = DiffDriveLimits(v_max=1.0, a_max=0.5, omega_max=1.5, alpha_max=2.0, **FETCH_WHEELS)
REL = 1e-9


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _z_grid() -> OccupancyGrid:
    """12 x 8 m, 5 cm cells: a Z-shaped corridor (1.2 m wide), inflated by 0.3 m."""
    res = 0.05
    occ = np.ones((160, 240), dtype=bool)

    def carve(x0, x1, y0, y1):
        occ[
            int(round(y0 / res)) : int(round(y1 / res)), int(round(x0 / res)) : int(round(x1 / res))
        ] = False

    carve(0.4, 6.6, 0.4, 1.6)  # bottom leg along +x
    carve(5.4, 6.6, 0.4, 6.6)  # middle leg along +y
    carve(5.4, 11.6, 5.4, 6.6)  # top leg along +x
    return OccupancyGrid(occ, res).inflate(0.3)


Z_ROUTE = np.array([[1.0, 1.0], [6.0, 1.0], [6.0, 6.0], [11.0, 6.0]])


def _check(traj, grid, limits, pose_start, pose_goal, check_alpha=True):
    """Free space, limits at 1 kHz, exact end poses and nonholonomic consistency."""
    t = np.arange(traj.t0 - 0.1, traj.t_end + 0.1, DT)
    x, y, yaw, v, om = traj.sample(t)
    # Every sampled position lies in a free cell of the inflated grid.
    free = [grid.is_free_world(p) for p in np.stack([x, y], axis=1)]
    assert all(free), f"{free.count(False)} samples in occupied cells"
    # Limits (pointwise and by finite differences for the accelerations).
    assert np.all(v >= 0.0) and v.max() <= limits.v_max * (1 + REL)
    assert np.abs(om).max() <= limits.omega_max * (1 + REL)
    wheels = limits.wheel_speeds(v, om)  # [..., (right, left)]
    assert np.abs(wheels).max() <= limits.wheel_speed_max * (1 + REL)
    assert np.abs(np.diff(v) / DT).max() <= limits.a_max * (1 + 1e-6)
    if check_alpha:
        assert np.abs(np.diff(om) / DT).max() <= limits.alpha_max * (1 + 1e-6)
    a, alpha = traj.sample_acceleration(t)
    assert np.abs(a).max() <= limits.a_max * (1 + REL)
    assert np.abs(alpha).max() <= limits.alpha_max * (1 + REL)
    # Exact start and goal poses, at rest.
    s0 = traj.sample(traj.t0)
    s1 = traj.sample(traj.t_end)
    for got, want in ((s0, pose_start), (s1, pose_goal)):
        assert abs(got[0] - want[0]) <= 1e-9 and abs(got[1] - want[1]) <= 1e-9
        assert abs(_wrap(got[2] - want[2])) <= 1e-9
        assert got[3] == 0.0 and got[4] == 0.0
    # No sideways motion: central differences of (x, y, yaw) against v and omega.
    xc, yc, yawc, vc, omc = (arr[1:-1] for arr in (x, y, yaw, v, om))
    dx = (x[2:] - x[:-2]) / (2 * DT)
    dy = (y[2:] - y[:-2]) / (2 * DT)
    dyaw = (yaw[2:] - yaw[:-2]) / (2 * DT)
    lateral = -np.sin(yawc) * dx + np.cos(yawc) * dy
    forward = np.cos(yawc) * dx + np.sin(yawc) * dy
    assert np.abs(lateral).max() < 1e-5
    assert np.abs(forward - vc).max() < DT * limits.a_max
    assert np.abs(dyaw - omc).max() < DT * limits.alpha_max
    # Continuity: no jumps in the pose between 1 kHz samples.
    step = np.hypot(np.diff(x), np.diff(y))
    assert step.max() <= limits.v_max * DT * (1 + 1e-6)
    assert np.abs(np.diff(yaw)).max() <= limits.omega_max * DT * (1 + 1e-6)


# ---------------------------------------------------------------------------- free space


def test_segment_free_uses_closed_cells_and_grid_bounds():
    occ = np.zeros((10, 10), dtype=bool)
    occ[5, 5] = True  # covers [0.5, 0.6) x [0.5, 0.6) with 0.1 m cells
    grid = OccupancyGrid(occ, 0.1)
    assert segment_is_free(grid, (0.05, 0.05), (0.95, 0.05))
    assert not segment_is_free(grid, (0.05, 0.55), (0.95, 0.55))
    assert not segment_is_free(grid, (0.4, 0.4), (0.8, 0.8))  # straight through the diagonal
    assert not segment_is_free(grid, (0.3, 0.9), (0.7, 0.5))  # only touches a corner: blocked
    assert segment_is_free(grid, (0.3, 0.9), (0.7, 0.52))  # passes just above the corner
    assert not segment_is_free(grid, (0.05, 0.05), (1.5, 0.05))  # leaves the grid
    assert not segment_is_free(grid, (0.5, 0.2), (0.5, 0.9))  # along the cell's edge x = 0.5
    assert segment_is_free(grid, (0.45, 0.2), (0.45, 0.9))


def test_shortcut_straightens_a_staircase_and_respects_obstacles():
    grid = OccupancyGrid.empty((5.0, 5.0), 0.1)
    stairs = cells_to_polyline(grid, np.array([[i // 2 + i % 2, i // 2] for i in range(40)]))
    out = shortcut_polyline(grid, stairs)
    np.testing.assert_array_equal(out, stairs[[0, -1]])
    # Around a block: up, right, down (cell centres), the direct line is blocked.
    blocked = grid.with_rectangle((2.5, 2.5), (1.0, 1.0))
    cells = [(5, 25 + i) for i in range(11)] + [(5 + i, 35) for i in range(1, 36)]
    cells += [(40, 35 - i) for i in range(1, 11)]
    route = cells_to_polyline(blocked, np.array(cells))
    out = shortcut_polyline(blocked, route)
    assert 2 < len(out) < 6
    np.testing.assert_array_equal(out[[0, -1]], route[[0, -1]])
    for p, q in zip(out[:-1], out[1:], strict=True):
        assert segment_is_free(blocked, p, q)


# ---------------------------------------------------------------------------- timing


def test_straight_corridor_is_the_trapezoid():
    grid = OccupancyGrid.empty((10.0, 2.0), 0.05)
    start, goal = (0.5, 1.0, 0.0), (9.5, 1.0, 0.0)
    traj = plan_base_trajectory(grid, start, goal, None, LIMITS)
    kinds = [type(s) for s in traj.path.sections]
    assert kinds == [DriveSection]
    L, vm, am = 9.0, LIMITS.v_max, LIMITS.a_max
    T = L / vm + vm / am
    assert traj.duration == pytest.approx(T, abs=0.02)
    assert traj.duration >= T - 1e-9  # never faster than the ideal trapezoid
    t = np.arange(0.0, traj.duration, DT)
    _, y, yaw, v, om = traj.sample(t)
    assert v.max() == pytest.approx(vm, rel=1e-12)  # v_max reached
    ideal = np.minimum.reduce([am * t, np.full_like(t, vm), am * (traj.duration - t)])
    assert np.abs(v - ideal).max() < 0.02
    cruise = (t > vm / am + 0.05) & (t < traj.duration - vm / am - 0.05)
    np.testing.assert_allclose(v[cruise], vm, rtol=1e-12)
    assert not np.any(y - 1.0) and not np.any(yaw) and not np.any(om)
    _check(traj, grid, LIMITS, start, goal)


def test_short_move_is_a_triangle():
    grid = OccupancyGrid.empty((4.0, 2.0), 0.05)
    start, goal = (1.0, 1.0, 0.0), (1.5, 1.0, 0.0)
    traj = plan_base_trajectory(grid, start, goal, None, LIMITS)
    T = 2.0 * math.sqrt(0.5 / LIMITS.a_max)
    assert traj.duration == pytest.approx(T, rel=0.02)
    _check(traj, grid, LIMITS, start, goal)


def test_turn_only_trapezoid_in_omega():
    grid = OccupancyGrid.empty((2.0, 2.0), 0.05)
    start, goal = (1.0, 1.0, 0.1), (1.0, 1.0, 0.1 + 3.0)
    traj = plan_base_trajectory(grid, start, goal, None, LIMITS)
    assert [type(s) for s in traj.path.sections] == [TurnInPlace]
    wm, al = LIMITS.omega_max, LIMITS.alpha_max
    assert traj.duration == pytest.approx(3.0 / wm + wm / al, rel=1e-12)
    t = np.arange(0.0, traj.duration, DT)
    assert traj.sample(t)[4].max() == pytest.approx(wm, rel=1e-12)
    _check(traj, grid, LIMITS, start, goal)


def test_wheel_speed_limit_binds_turn_in_place():
    limits = DiffDriveLimits(v_max=1.0, a_max=0.5, omega_max=20.0, alpha_max=20.0,
                             **FETCH_WHEELS)
    grid = OccupancyGrid.empty((2.0, 2.0), 0.05)
    start, goal = (1.0, 1.0, 0.0), (1.0, 1.0, 3.0)
    traj = plan_base_trajectory(grid, start, goal, None, limits)
    t = np.arange(0.0, traj.duration, DT)
    w_right = traj.wheel_speeds(t)[:, 0]
    assert np.abs(w_right).max() == pytest.approx(limits.wheel_speed_max, rel=1e-9)
    _check(traj, grid, limits, start, goal)


def test_two_right_angle_turns_turn_in_place():
    grid = _z_grid()
    start, goal = (1.0, 1.0, math.pi / 2), (11.0, 6.0, -math.pi / 2)
    traj = plan_base_trajectory(grid, start, goal, Z_ROUTE, LIMITS)
    kinds = [type(s).__name__ for s in traj.path.sections]
    assert kinds == [
        "TurnInPlace",
        "DriveSection",
        "TurnInPlace",
        "DriveSection",
        "TurnInPlace",
        "DriveSection",
        "TurnInPlace",
    ]
    np.testing.assert_allclose(traj.path.waypoints_xy, Z_ROUTE)
    _check(traj, grid, LIMITS, start, goal)
    # It stops at each corner.
    for sec, t_start in zip(traj.path.sections, traj.section_start_times, strict=True):
        if isinstance(sec, TurnInPlace):
            x, y, _, v, _ = traj.sample(t_start + 1e-6)
            assert v == 0.0 and (x, y) == (sec.x, sec.y)


def test_two_right_angle_turns_rounded():
    grid = _z_grid()
    start, goal = (1.0, 1.0, 0.0), (11.0, 6.0, 0.0)
    options = PathOptions(turn_in_place_threshold_rad=math.radians(100.0))
    traj = plan_base_trajectory(grid, start, goal, Z_ROUTE, LIMITS, options)
    kinds = [type(s).__name__ for s in traj.path.sections]
    assert kinds == ["DriveSection"]  # no stop at all
    pieces = traj.path.sections[0].pieces
    assert sum(p.sharpness != 0.0 for p in pieces) == 4  # two clothoid pairs
    _check(traj, grid, LIMITS, start, goal)
    # Rounding is faster than stopping and turning.
    stop = plan_base_trajectory(grid, start, goal, Z_ROUTE, LIMITS)
    assert traj.duration < stop.duration


def test_pieces_join_continuously():
    grid = _z_grid()
    options = PathOptions(turn_in_place_threshold_rad=math.radians(100.0))
    path = build_path(grid, (1.0, 1.0, 0.0), (11.0, 6.0, 0.0), Z_ROUTE, options)
    pieces = path.sections[0].pieces
    for p, q in zip(pieces[:-1], pieces[1:], strict=True):
        x, y, yaw, kappa = p.end()
        assert math.hypot(x - q.x0, y - q.y0) < 1e-12
        assert abs(yaw - q.yaw0) < 1e-12
        assert abs(kappa - q.kappa0) < 1e-12


def test_astar_route_with_obstacles():
    from wbc.planning.astar import plan_world

    grid = (
        OccupancyGrid.empty((10.0, 6.0), 0.05)
        .with_rectangle((5.0, 2.0), (1.0, 4.0))
        .with_rectangle((2.5, 4.5), (1.0, 3.0))
        .with_circle((7.5, 3.5), 0.5)
        .inflate(0.3)
    )
    start, goal = (1.0, 1.0, 2.0), (9.0, 5.0, -2.0)
    route = plan_world(grid, start[:2], goal[:2])
    traj = plan_base_trajectory(grid, start, goal, route, LIMITS)
    _check(traj, grid, LIMITS, start, goal)
    P = traj.path_xy
    assert np.all([grid.is_free_world(p) for p in P])
    assert traj.path.length < route.cost_m  # the shortcut path is shorter than the cell path


def test_vectorised_sample_equals_scalar():
    grid = _z_grid()
    options = PathOptions(turn_in_place_threshold_rad=math.radians(100.0))
    traj = plan_base_trajectory(
        grid, (1.0, 1.0, 1.0), (11.0, 6.0, 0.5), Z_ROUTE, LIMITS, options, t0=2.0
    )
    rng = np.random.default_rng(3)
    t = np.concatenate([rng.uniform(traj.t0 - 1.0, traj.t_end + 1.0, 60), [traj.t0, traj.t_end]])
    X = traj.sample(t)
    for i, ti in enumerate(t):
        xi = traj.sample(float(ti))
        assert all(isinstance(v, float) for v in xi)
        assert xi == tuple(float(arr[i]) for arr in X)


def test_limits_hold_when_curvature_binds():
    # Slow turning, fast driving: the rounded corners cap the speed by omega_max and alpha_max.
    limits = DiffDriveLimits(
        v_max=1.0, a_max=1.0, omega_max=0.4, alpha_max=0.5, lateral_accel_max=0.3, **FETCH_WHEELS)
    grid = _z_grid()
    options = PathOptions(turn_in_place_threshold_rad=math.radians(100.0))
    traj = plan_base_trajectory(grid, (1.0, 1.0, 0.0), (11.0, 6.0, 0.0), Z_ROUTE, limits, options)
    _check(traj, grid, limits, (1.0, 1.0, 0.0), (11.0, 6.0, 0.0))
    t = np.arange(0.0, traj.duration, DT)
    _, _, _, v, om = traj.sample(t)
    assert np.abs(om).max() == pytest.approx(limits.omega_max, rel=1e-3)
    assert np.abs(v * om).max() <= limits.lateral_accel_max * (1 + REL)  # kappa v^2 = v omega


# ---------------------------------------------------------------------------- input checks


def test_bad_inputs_raise():
    grid = OccupancyGrid.empty((4.0, 4.0), 0.05).with_rectangle((2.0, 2.0), (1.0, 1.0))
    with pytest.raises(InvalidInputError, match="start position"):
        build_path(grid, (2.0, 2.0, 0.0), (3.5, 3.5, 0.0))
    with pytest.raises(InvalidInputError, match="goal position"):
        build_path(grid, (0.5, 0.5, 0.0), (5.0, 3.5, 0.0))
    with pytest.raises(InvalidInputError, match="pose_start"):
        build_path(grid, (0.5, np.nan, 0.0), (3.5, 3.5, 0.0))
    with pytest.raises(InvalidInputError, match="route"):
        build_path(grid, (0.5, 0.5, 0.0), (3.5, 3.5, 0.0), np.zeros((3, 3)))
    with pytest.raises(InvalidInputError, match="v_max: expected a positive number"):
        DiffDriveLimits(v_max=0.0, a_max=1.0, omega_max=1.0, alpha_max=1.0, **FETCH_WHEELS)
    with pytest.raises(InvalidInputError, match="alpha_max: expected a positive number"):
        DiffDriveLimits(v_max=1.0, a_max=1.0, omega_max=1.0, alpha_max=np.nan, **FETCH_WHEELS)
    with pytest.raises(InvalidInputError, match="turn_in_place_threshold_rad"):
        PathOptions(turn_in_place_threshold_rad=4.0)
    with pytest.raises(InvalidInputError, match="cells_to_polyline"):
        build_path(grid, (0.5, 0.5, 0.0), (3.5, 3.5, 0.0), np.array([[10, 10], [70, 70]]))
    path = build_path(grid, (0.5, 0.5, 0.0), (3.5, 0.5, 0.0))
    assert isinstance(path, BasePath)
    with pytest.raises(InvalidInputError, match="ds must be positive"):
        time_parameterise(path, LIMITS, ds=0.0)
    with pytest.raises(InvalidInputError, match="limits must be DiffDriveLimits"):
        time_parameterise(path, None)
    traj = time_parameterise(path, LIMITS)
    with pytest.raises(InvalidInputError, match="finite"):
        traj.sample([0.0, np.inf])
