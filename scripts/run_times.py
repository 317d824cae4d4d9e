#!/usr/bin/env python
"""How long the committed training runs took, read from their own records: per run leg, the sum of its
chunk times (from each seed's log: the differences of `wall_s`, a new process counted from its start, so
compiles are included) with the seeds trained together, the CPU and the command of its run record.
Prints a table and writes JSON; the docs' run times are read from it.

    python scripts/run_times.py --out results/run_times.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def chunk_seconds(rows: list[dict]) -> float:
    """Training seconds of one seed's log: `wall_s` counts from each process's start, so a drop is a resume."""
    total, prev = 0.0, 0.0
    for r in rows:
        w = float(r["wall_s"])
        total += w - prev if w >= prev else w
        prev = w
    return total


def legs(run: Path) -> list[dict]:
    """One entry per run record (run.json, run_seeds<lo>-<hi>.json): its seeds, CPU, command, chunk seconds."""
    from lfjax.monitor import log_file, read_log

    out = []
    for rec in sorted(run.glob("run*.json")):
        meta = json.loads(rec.read_text())
        seeds = meta.get("seeds") or []
        dirs = [run / f"seed{s}" for s in seeds if log_file(run / f"seed{s}") is not None]
        dirs = dirs or ([run] if log_file(run) is not None else [])  # a one-seed run kept flat (results/quick/)
        if not dirs:
            continue
        seconds = chunk_seconds(read_log(dirs[0]))  # the seeds of one leg share one program and one clock
        cpus = {(leg.get("cpu") or "").split(";")[0] for leg in [meta, *meta.get("resumes", [])]} - {""}
        out.append({"record": rec.name, "seeds": seeds, "seeds_together": len(seeds), "chunks": len(read_log(dirs[0])),
                    "minutes": round(seconds / 60, 1), "minutes_per_seed": round(seconds / 60 / len(seeds), 1),
                    "cpu": sorted(cpus) or ["not recorded"], "command": meta.get("command")})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "results" / "run_times.json"))
    args = ap.parse_args(argv)
    from lfjax.provenance import command_line, stamp

    runs = {}
    for run in sorted(p for p in (ROOT / "results" / "runs").iterdir() if p.is_dir()) + [ROOT / "results" / "quick"]:
        if found := legs(run):
            runs[run.relative_to(ROOT / "results").as_posix()] = found
    print(f"{'run':<36} {'record':<20} {'seeds':>5} {'min':>7} {'min/seed':>8}  cpu")
    for name, entries in runs.items():
        for e in entries:
            print(f"{name:<36} {e['record']:<20} {e['seeds_together']:>5} {e['minutes']:>7.1f} {e['minutes_per_seed']:>8.1f}"
                  f"  {', '.join(e['cpu'])}")
    payload = {**stamp(command_line("python scripts/run_times.py", argv)),
               "what": "per run record: the sum of its chunk times from the seed logs (compiles included), "
                       "the seeds trained together in that program, and the CPU its record names", "runs": runs}
    Path(args.out).write_text(json.dumps(payload, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
