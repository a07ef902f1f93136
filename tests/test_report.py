"""The report's effort table lists every actuator that spent time at its limit, fingers and
wheels included, next to the arm's tracking rows."""

from __future__ import annotations

from wbc.report import _metric_tables


def test_effort_table_includes_the_fingers():
    metrics = {
        "arm": {"per_joint": {"shoulder_pan_joint": {"rms": 1e-4, "max": 3e-4, "final": 1e-5}}},
        "saturation": {"time_s": 19.3, "per_joint": {"shoulder_pan_joint": 0.0,
                                                     "l_gripper_finger_joint": 19.3,
                                                     "r_gripper_finger_joint": 19.3}},
    }
    text = "\n".join(_metric_tables(metrics))
    assert "| l_gripper_finger_joint | - | - | - | 19.3 |" in text
    assert "| r_gripper_finger_joint | - | - | - | 19.3 |" in text
    assert "| shoulder_pan_joint | 0.0001 | 0.0003 | 1e-05 | 0 |" in text
    assert "any actuator at its effort limit: 19.3 s" in text
