"""`wbc bench astar` on a tiny folder of MovingAI-format files written by the test."""

from __future__ import annotations

import json
import math

import pytest

from wbc.bench.astar import discover, main, sample_evenly
from wbc.planning.grid import MovingAIProblem

MAP = """type octile
height 4
width 6
map
......
.@@@..
....@.
......
"""
SQ2 = math.sqrt(2.0)


def _write(tmp_path):
    (tmp_path / "grid").mkdir()
    (tmp_path / "mapf").mkdir()
    (tmp_path / "grid" / "tiny.map").write_text(MAP)
    (tmp_path / "grid" / "tiny.map.scen").write_text(
        "version 1\n"
        f"0\ttiny.map\t6\t4\t0\t0\t1\t0\t{1.0:.8f}\n"
        f"1\ttiny.map\t6\t4\t0\t0\t5\t3\t{6 + SQ2:.8f}\n"
    )
    # MAPF naming, old-style map column, in another subfolder.
    (tmp_path / "mapf" / "tiny-even-1.scen").write_text(
        f"version 1.0\n0\tmaps/x/tiny.map\t6\t4\t0\t2\t3\t2\t{3.0:.8f}\n"
    )


def test_discover_pairs_both_namings(tmp_path):
    _write(tmp_path)
    pairs, notes = discover(tmp_path)
    assert not notes
    ((map_path, scens),) = pairs.items()
    assert map_path.name == "tiny.map"
    assert sorted(s.name for s, _ in scens) == ["tiny-even-1.scen", "tiny.map.scen"]


def test_bench_main_writes_json(tmp_path, capsys):
    _write(tmp_path)
    out = tmp_path / "out" / "astar.json"
    assert main(["--maps", str(tmp_path), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["machine"]["cpu_count"] >= 1
    entry = data["maps"]["tiny.map"]
    assert entry["queries"] == 3
    assert entry["optimal_match_pct"] == 100.0
    assert entry["median_ms"] > 0 and entry["mean_ms"] > 0
    assert entry["nodes_expanded_mean"] >= 1
    if "tcod" in entry:
        assert entry["tcod"]["optimal_match_pct"] == 100.0
        assert set(entry["tcod"]) == {"mean_ms", "median_ms", "optimal_match_pct"}
    assert "tiny.map" in capsys.readouterr().out


def test_bench_main_bad_folder(tmp_path):
    assert main(["--maps", str(tmp_path / "nope")]) == 2
    assert main(["--maps", str(tmp_path)]) == 2  # no scenarios


def test_sample_evenly_spreads_over_buckets():
    problems = [
        MovingAIProblem(b, "m.map", 9, 9, 0, 0, 1, 1, 1.0) for b in range(10) for _ in range(10)
    ]
    picked = sample_evenly(problems, 10)
    assert len(picked) == 10
    assert sorted(p.bucket for p in picked) == list(range(10))
    assert len(sample_evenly(problems, None)) == 100
    assert len(sample_evenly(problems, 500)) == 100


@pytest.mark.parametrize("n", [1, 3])
def test_sample_evenly_small(n):
    problems = [MovingAIProblem(b, "m.map", 9, 9, 0, 0, 1, 1, 1.0) for b in range(5)]
    assert len(sample_evenly(problems, n)) == n
