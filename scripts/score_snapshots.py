#!/usr/bin/env python
"""Score a run's policy snapshots over its last episodes, so that one lucky or unlucky final checkpoint cannot
decide a row: `<run>/snapshots_eval.json`.

    python scripts/score_snapshots.py --run results/runs/full_lr_quarter --snapshots $LFJAX_RUNS/full_lr_quarter/seeds0-2 \
        --snapshots $LFJAX_RUNS/full_lr_quarter/seeds3-4 --last-episodes 5000 --episodes 200

For every seed, the snapshots `seed<k>/snapshots/ep<E>.msgpack` with E ≥ (the seed's final episode count −
`--last-episodes`) are rolled out greedily on Hard and fresh geometries with the evaluation key (the same
episodes for every snapshot, all of a seed's snapshots in one vmapped program). The row reports, per seed, the
mean over those snapshots, and across seeds the mean of the seed means. `--seed 3..4` scores only those seeds
(a row whose first seeds were trained without snapshots); Table 2 then says how many seeds its snapshots
cover. These are reporting numbers: nothing is chosen with them (selection uses the validation key,
`scripts/select_policy.py`).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

GEOMETRIES = ("hard", "generalization")


def final_episodes(seed_dir: Path) -> int:
    """The seed's final episode count, from the last line of its training log."""
    from lfjax.monitor import read_log

    return int(read_log(seed_dir)[-1]["episodes"])


def snapshot_files(snap_dir: Path, last_from: int) -> list[tuple[int, Path]]:
    """(episode, file) of the snapshots at or after episode `last_from`, in order."""
    found = []
    for f in sorted(snap_dir.glob("ep*.msgpack")):
        m = re.fullmatch(r"ep(\d+)\.msgpack", f.name)
        if m and int(m.group(1)) >= last_from:
            found.append((int(m.group(1)), f))
    return found


def snapshot_dir(seed: str, roots: list[Path]) -> Path:
    """`<root>/<seed>/snapshots` of the first root that has it (a run trained in legs keeps each leg's
    snapshots in its own folder)."""
    for root in roots:
        if (root / seed / "snapshots").is_dir():
            return root / seed / "snapshots"
    raise ValueError(f"no {seed}/snapshots/ under --snapshots {', '.join(map(str, roots))}")


def pick_seeds(run: Path, wanted: str | None) -> list[Path]:
    """The run's seed<k> folders with a training log; with `wanted` (`3..4`, `0,2`), exactly those seeds — for a
    row whose earlier seeds were trained before snapshots existed."""
    from lfjax.experiment import parse_seeds
    from lfjax.monitor import log_file

    seeds = sorted(p for p in run.glob("seed*") if log_file(p) is not None)
    if not seeds:
        raise ValueError(f"--run {str(run)!r} holds no seed<k>/log.jsonl(.gz)")
    if wanted is None:
        return seeds
    names = [f"seed{k}" for k in parse_seeds(wanted)]
    have = {p.name: p for p in seeds}
    missing = [n for n in names if n not in have]
    if missing:
        raise ValueError(f"--seed {wanted!r}: {', '.join(missing)} not in --policy {str(run)!r} (it has "
                         f"{', '.join(sorted(have))})")
    return [have[n] for n in names]


def score_run(run: Path, snapshots: list[Path], last_episodes: int, episodes: int, key: int,
              seeds: list[Path]) -> dict:
    import jax

    import lfjax
    from lfjax.evaluation.evaluator import evaluate_many

    out: dict = {}
    for seed_dir in seeds:
        final = final_episodes(seed_dir)
        snap_dir = snapshot_dir(seed_dir.name, snapshots)
        files = snapshot_files(snap_dir, final - last_episodes)
        if not files:
            raise ValueError(f"{snap_dir}: no snapshot at or after episode "
                             f"{final - last_episodes} (train with run.snapshot_every > 0 or --snapshot-every)")
        policies = [lfjax.load_policy(f) for _, f in files]
        scores = {g: [m["success_rate"] for m in evaluate_many(policies, g, episodes, jax.random.PRNGKey(key))]
                  for g in GEOMETRIES}
        out[seed_dir.name] = {
            "final_episodes": final,
            "snapshots": [{"episodes": e, **{g: scores[g][i] for g in GEOMETRIES}} for i, (e, _) in enumerate(files)],
            **{f"{g}_mean": sum(scores[g]) / len(files) for g in GEOMETRIES},
        }
        print(f"{seed_dir.name}: {len(files)} snapshots from episode {files[0][0]}: "
              + ", ".join(f"{g} {100 * out[seed_dir.name][f'{g}_mean']:.1f}%" for g in GEOMETRIES), flush=True)
    row = {f"{g}_mean": sum(s[f"{g}_mean"] for s in out.values()) / len(out) for g in GEOMETRIES}
    return {"seeds": out, "row": row}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", "--run", dest="run", required=True,
                    help="the variant directory (seed<k>/log.jsonl; the JSON goes here)")
    ap.add_argument("--snapshots", action="append", default=None,
                    help="a folder holding seed<k>/snapshots/; repeat it for a run trained in legs (default: --run)")
    ap.add_argument("--seed", "--seeds", dest="seeds", default=None,
                    help="score only these seeds, e.g. 3..4 (default: every seed<k> of --run)")
    ap.add_argument("--last-episodes", type=int, default=5000)
    ap.add_argument("--episodes", type=int, default=200, help="episodes per geometry and snapshot")
    ap.add_argument("--key", type=int, default=None, help="evaluation key (default: lfjax.evaluation.EVAL_KEY)")
    args = ap.parse_args(argv)
    run = Path(args.run)
    try:
        if args.episodes < 1 or args.last_episodes < 1:
            raise ValueError("--episodes and --last-episodes must be ints in [1, inf)")
        from lfjax.evaluation.evaluator import EVAL_KEY
        from lfjax.provenance import git_commit, host_cpu

        key = EVAL_KEY if args.key is None else args.key
        t0 = time.time()
        roots = [Path(d) for d in args.snapshots] if args.snapshots else [run]
        res = score_run(run, roots, args.last_episodes, args.episodes, key, pick_seeds(run, args.seeds))
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    record = {"command": "python scripts/score_snapshots.py " + " ".join(argv if argv is not None else sys.argv[1:]),
              "git_commit": git_commit(), "cpu": host_cpu(), "last_episodes": args.last_episodes, "episodes": args.episodes,
              "key": key, "wall_s": round(time.time() - t0, 1), **res}
    (run / "snapshots_eval.json").write_text(json.dumps(record, indent=1) + "\n")
    print("row: " + ", ".join(f"{g} {100 * v:.1f}%" for g, v in res["row"].items()) + f"; wrote {run / 'snapshots_eval.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
