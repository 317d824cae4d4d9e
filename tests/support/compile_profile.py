"""The compile log of a test run (`compile_log/sitecustomize.py`) summed: where the suite's XLA compiles go."""

from __future__ import annotations

import collections
import json
from pathlib import Path

BIG_S = 5.0  # a compile at least this long is counted apart: the training chunks and the evaluation rollouts


def summary(log: Path, top: int = 10) -> dict:
    """Seconds per stage over every process, the compiles' count and those ≥ BIG_S, and the files that compile most."""
    rows = [json.loads(line) for line in log.read_text().splitlines() if line.strip()] if log.is_file() else []
    stage = collections.Counter()
    by_file = collections.Counter()
    compiles = [s for _, _, what, s in rows if what == "compile"]
    for _, test, what, s in rows:
        stage[what] += s
        if what == "compile":
            by_file[test.split("::")[0] or "(collection)"] += s
    big = [s for s in compiles if s >= BIG_S]
    return {"seconds": {k: round(v, 1) for k, v in stage.items()}, "compiles": len(compiles),
            f"compiles_over_{BIG_S:g}s": {"count": len(big), "seconds": round(sum(big), 1)},
            "compile_seconds_by_file": {f: round(s, 1) for f, s in by_file.most_common(top)},
            "what": "seconds summed over every process (two workers and the processes the tests start), so more "
                    "than the wall clock; compiles and stages of under 0.05 s are not logged"}
