"""``make fuzz``: a long property run of the scenario loader over generated bad input.

    python tests/fuzz_scenarios.py [--examples N] [--seed S]

Runs N examples from each source of :mod:`scenario_fuzz` (random bytes, random YAML, mutations
of the demo scenario) and checks, for every input (<= 1 MiB), that it ended in a valid scenario
or an error of the project's family, within 10 s; and that the process's peak resident memory
stayed under 1 GiB (so no input needed more). Prints the counts per source and outcome, the
slowest input's time and the peak memory; exits 1 on any failure (hypothesis shows the shrunk
input).
"""

from __future__ import annotations

import argparse
import collections
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from hypothesis import HealthCheck, given, seed, settings  # noqa: E402
from scenario_fuzz import MAX_INPUT_BYTES, SOURCES, check  # noqa: E402

TIME_LIMIT_S = 10.0
MEMORY_LIMIT_BYTES = 1 << 30


def _property(name, strategy, outcomes, folder, seed_value, examples, slowest):
    """The hypothesis test of one source: each input's outcome counted, its time bounded."""

    @seed(seed_value)
    @settings(max_examples=examples, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def run(data: bytes) -> None:
        assert len(data) <= MAX_INPUT_BYTES
        t0 = time.perf_counter()
        outcome = check(data, folder)
        elapsed = time.perf_counter() - t0
        assert elapsed <= TIME_LIMIT_S, f"{elapsed:.1f} s for a {len(data)}-byte input"
        outcomes[outcome] += 1
        if elapsed > slowest[0]:
            slowest[:] = [elapsed, name, len(data)]

    return run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=7_000, help="per source (3 sources)")
    parser.add_argument("--seed", type=int, default=14)
    args = parser.parse_args(argv)
    counts: dict[str, collections.Counter] = {}
    slowest = [0.0, "", 0]  # seconds, source, bytes
    folder = Path(tempfile.mkdtemp(prefix="wbc-fuzz-"))
    t_start = time.perf_counter()
    for name, strategy in SOURCES.items():
        outcomes = counts.setdefault(name, collections.Counter())
        run = _property(name, strategy, outcomes, folder, args.seed, args.examples, slowest)
        t0 = time.perf_counter()
        run()
        total = sum(outcomes.values())
        print(f"{name:15s} {total:6d} inputs in {time.perf_counter() - t0:6.1f} s: "
              + ", ".join(f"{k} {v}" for k, v in outcomes.most_common()), flush=True)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: kB
    total = sum(sum(c.values()) for c in counts.values())
    print(f"total {total} inputs in {time.perf_counter() - t_start:.1f} s, every one a valid "
          f"scenario or a wbc error; slowest {slowest[0] * 1e3:.0f} ms ({slowest[1]}, "
          f"{slowest[2]} bytes); peak RSS {peak / 2**20:.0f} MiB")
    if peak > MEMORY_LIMIT_BYTES:
        print(f"FAIL: peak RSS {peak / 2**20:.0f} MiB > {MEMORY_LIMIT_BYTES / 2**20:.0f} MiB")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
