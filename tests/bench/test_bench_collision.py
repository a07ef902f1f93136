"""`wbc bench collision` dispatches, times every query and writes its JSON."""

from __future__ import annotations

import json

from wbc.cli import main as wbc_main


def test_bench_collision_writes_every_query(tmp_path):
    out = tmp_path / "collision.json"
    assert wbc_main(["bench", "collision", "--n", "40", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["n"] == 40 and "machine" in data
    assert data["pairs"]["world"] > 500 and data["pairs"]["self"] > 50
    names = {name.split(" (")[0] for name in data["queries"]}
    assert names == {"distance world", "distance self", "distance all", "check world",
                     "check all"}
    for q in data["queries"].values():
        assert q["mean_us"] > 0 and q["per_second"] > 0 and q["n"] >= 1
    assert 0.0 < data["colliding_fraction"] < 1.0
