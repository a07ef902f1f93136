"""Property: every generated input ends in a valid scenario or the project's own error.

A few hundred examples per run (``make test``); ``make fuzz`` runs the same sources with tens of
thousands (tests/fuzz_scenarios.py, which also bounds each input's time and memory).
"""

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from scenario_fuzz import DEMO, MUTATIONS, RANDOM_BYTES, RANDOM_YAML, check

FAST = settings(max_examples=120, deadline=None, derandomize=True, database=None,
                suppress_health_check=list(HealthCheck))


def _outcome(data: bytes) -> str:
    with tempfile.TemporaryDirectory() as folder:
        return check(data, Path(folder))


@FAST
@given(RANDOM_BYTES)
def test_random_bytes_end_in_the_projects_error(data):
    assert _outcome(data) != "valid"


@FAST
@given(RANDOM_YAML)
def test_random_yaml_ends_in_a_valid_scenario_or_the_projects_error(data):
    _outcome(data)  # check() re-raises anything outside wbc.errors


@FAST
@given(MUTATIONS)
def test_mutations_of_the_demo_end_in_a_valid_scenario_or_the_projects_error(data):
    _outcome(data)


def test_the_unmutated_demo_is_valid():
    assert _outcome(DEMO.read_bytes()) == "valid"
