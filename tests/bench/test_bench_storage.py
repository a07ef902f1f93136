"""A storage hall of boxes nothing touches changes nothing about a run (``wbc bench storage``
times it; here, its outcome): the demo's first 20 s with and without 1,300 stored boxes (the
hall's first two shelves, behind the wall north of the demo) log the same motion, events and
metrics (the replayed clearances among them), and end the same way."""

import numpy as np
import yaml

from wbc.bench.storage import DEMO, storage_document
from wbc.runner import run
from wbc.scenario import parse

SIM_SECONDS = 20.0  # [s] to the pre-grasp: planning, motion checks, the replay metric


def _run(doc: dict, label: str):
    doc["sim"]["time_limit"] = SIM_SECONDS
    return run(parse(doc, label, base_dir=DEMO.parent), None)


def test_stored_boxes_change_nothing():
    demo = _run(yaml.safe_load(DEMO.read_text()), "demo")
    storage = _run(storage_document(1300), "storage")
    a, b = demo.report.to_json(), storage.report.to_json()
    assert demo.log.t[-1] >= SIM_SECONDS - 0.1
    for key in ("success", "failure_reason", "fsm", "events", "metrics", "objects",
                "sim_time_s"):
        assert a[key] == b[key], key
    np.testing.assert_array_equal(demo.log.q, storage.log.q)
