"""The layering of wbc: each room imports only the rooms below it (every import, also inside
functions, found by walking the syntax tree of each module)."""

import ast
from pathlib import Path

import pytest

WBC = Path(__file__).resolve().parents[1] / "wbc"

# The model and the shared types: the bottom of the house.
MODEL = ["robot", "kinematics", "dynamics", "dynamics_lagrange", "configuration", "dh", "state",
         "world", "angles", "errors", "payload", "grasp", "references", "_linalg"]
ABOVE_MODEL = ["wbc.ik", "wbc.planning", "wbc.control", "wbc.wholebody", "wbc.collision",
               "wbc.task", "wbc.sim", "wbc.scenario", "wbc.runner", "wbc.report", "wbc.sweep",
               "wbc.cli", "wbc.viz", "wbc.bench"]
# Planners, controllers, IK and the task never reach into the simulator (or anything above).
SIM_FREE = ["ik", "planning", "control", "task", "wholebody"]
ABOVE_TASK = ["wbc.sim", "wbc.runner", "wbc.report", "wbc.sweep", "wbc.cli", "wbc.viz",
              "wbc.bench"]


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names |= {f"{node.module}.{a.name}" for a in node.names}
    return names


def _offending(paths, forbidden):
    bad = []
    for path in paths:
        for name in sorted(_imports(path)):
            if any(name == f or name.startswith(f + ".") for f in forbidden):
                bad.append(f"{path.relative_to(WBC.parent)} imports {name}")
    return bad


def test_the_model_imports_no_solver_simulator_or_task():
    paths = [WBC / f"{m}.py" for m in MODEL if (WBC / f"{m}.py").exists()]
    assert len(paths) >= 10
    assert _offending(paths, ABOVE_MODEL) == []


@pytest.mark.parametrize("package", SIM_FREE)
def test_planning_control_ik_task_never_import_the_simulator(package):
    paths = sorted((WBC / package).rglob("*.py")) if (WBC / package).exists() else []
    assert _offending(paths, ABOVE_TASK) == []


def test_the_check_sees_an_import_inside_a_function(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from wbc.sim.simulator import Simulator\n")
    assert "wbc.sim.simulator.Simulator" in _imports(bad)
