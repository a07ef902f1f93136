"""Grasp frames and base standoffs computed from the world."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.planning.grid import OccupancyGrid
from wbc.task import targets
from wbc.world import DropZone, Shelf, WorldObject


def test_grasp_frame_points_x_along_the_approach_and_z_up():
    T = targets.grasp_frame(np.array([1.0, 2.0, 0.8]), np.array([0.0, 3.0, 0.5]))
    assert np.allclose(T.rotation[:, 0], [0, 1, 0]) and np.allclose(T.rotation[:, 2], [0, 0, 1])
    assert np.allclose(T.rotation[:, 1], [-1, 0, 0])
    assert np.isclose(np.linalg.det(T.rotation), 1.0)
    back = targets.offset(T, [-0.15, 0.0, 0.0])
    assert np.allclose(back.translation, [1.0, 1.85, 0.8])
    assert np.allclose(targets.lifted(T, 0.05).translation, [1.0, 2.0, 0.85])
    with pytest.raises(ValueError):
        targets.grasp_frame(np.zeros(3), np.array([0.0, 0.0, 1.0]))


def test_shelf_standoff_faces_the_open_side_in_line_with_the_object():
    shelf = Shelf("s", (9.0, 7.6), -np.pi / 2, (0.5, 1.2, 1.6), (0.75,))
    obj = WorldObject("b", "box", (0.06, 0.06, 0.16), 0.5, 0.6,
                      pin.SE3(np.eye(3), np.array([9.2, 7.45, 0.83])))
    pose = targets.shelf_standoff(shelf, obj, reach=0.72, clearance=0.45)
    assert pose[0] == pytest.approx(9.2)  # in line with the object
    assert pose[1] == pytest.approx(7.45 - 0.72)  # reach along the open side's normal
    assert pose[2] == pytest.approx(np.pi / 2)  # facing the shelf
    deep = targets.shelf_standoff(shelf, obj, reach=0.2, clearance=0.45)
    front_y = 7.6 - 0.25
    assert front_y - deep[1] == pytest.approx(0.45)  # never closer than the clearance


def test_zone_standoff_picks_the_nearest_free_side():
    zone = DropZone("bin", (2.0, 2.0, 0.45), (0.4, 0.4), 0.15)
    grid = OccupancyGrid.empty((4.0, 4.0), 0.05).with_rectangle((2.0, 2.0), (0.4, 0.4))
    pose = targets.zone_standoff(zone, grid.inflate(0.35), np.array([3.8, 2.1]), 0.7, 0.4)
    assert np.allclose(pose[:2], [2.7, 2.0])
    assert np.cos(pose[2]) == pytest.approx(-1.0)  # facing -x, the bin
    blocked = grid.with_rectangle((2.7, 2.0), (0.3, 0.3))
    pose = targets.zone_standoff(zone, blocked.inflate(0.35), np.array([3.8, 2.1]), 0.7, 0.4)
    assert not np.allclose(pose[:2], [2.7, 2.0])
