"""A short scenario for sweeps: Fetch drives 0.6 m forward (a few seconds of simulation)."""

import pytest
import yaml

SHORT = {
    "version": 1, "name": "short_drive", "description": "a short drive for sweep tests",
    "robot": {"name": "fetch", "start": {"x": 1.0, "y": 1.0, "yaw": 0.0}, "pose": "tuck"},
    "world": {"map": {"size": [3.0, 2.0], "resolution": 0.05},
              "objects": [{"name": "crate", "shape": "box", "size": [0.2, 0.2, 0.2],
                           "mass": 1.0, "pose": [2.6, 1.6, 0.1, 0.0]}]},
    "task": [{"go_to": {"pose": {"x": 1.6, "y": 1.0, "yaw": 0.0}}}],
    "sim": {"dt": 0.001, "time_limit": 20.0, "seed": 3},
    "output": {"plots": False, "playback": False},
}


@pytest.fixture
def short_scenario(tmp_path):
    path = tmp_path / "short_drive.yaml"
    path.write_text(yaml.safe_dump(SHORT))
    return path
