#!/usr/bin/env python
"""Time-to-solve per seed, as a user sees it: each seed trained alone by `scripts/run.py` in a fresh process,
one after another. Its time to solve is that process's wall clock (start-up, compile, training, the export);
its greedy evaluation on Hard and fresh geometries (the evaluation key) is timed apart. JAX's persistent
compile cache starts empty (`--cache fresh`): the first seed compiles, the others load the program, as a
user's second run does. Prints a table and writes JSON.

    python scripts/bench_solve.py --config configs/pqn.yaml --seed 0..7 --out results/pqn_solve.json \\
        --runs results/runs/pqn
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lfjax.tools.bench_solve import ROOT, _cache_env, _evaluate, _median


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(ROOT / "configs" / "pqn.yaml"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a config override passed on to scripts/run.py (repeatable), e.g. run.snapshot_every=2")
    ap.add_argument("--seed", default="0..4", help="'0..4', '0,2,5' or '3'")
    ap.add_argument("--episodes", type=int, default=500, help="greedy episodes per seed and geometry (solved: 500)")
    ap.add_argument("--limit-s", type=float, default=120.0, help="wall-clock limit per seed (time to solve)")
    ap.add_argument("--cache", default="fresh", help="JAX's compile cache for the runs: fresh (a new empty folder: "
                                                     "the first seed compiles, the others load), off, or a folder")
    ap.add_argument("--runs", default=None, help="keep each seed's run here as seed<k>/ (default: a temporary dir)")
    ap.add_argument("--out", required=True, help="JSON output")
    args = ap.parse_args(argv)

    from lfjax.evaluation.evaluator import SOLVED_EPISODES, SOLVED_SUCCESS, is_solved
    from lfjax.experiment import parse_seeds
    from lfjax.monitor import read_log
    from lfjax.provenance import command_line, stamp

    try:
        seeds = parse_seeds(args.seed)
        if args.episodes < 1:
            raise ValueError(f"--episodes must be an int in [1, inf), got {args.episodes}")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    runs = Path(args.runs) if args.runs else Path(tempfile.mkdtemp(prefix="bench_solve_"))
    env, cache_state = _cache_env(args.cache)
    rows = {}
    print(f"{'seed':<5} {'solve s':>8} {'loop s':>7} {'eval s':>7} {'hard':>7} {'fresh':>7}  solved  cache")
    for s in seeds:
        out = runs / f"seed{s}_run"
        shutil.rmtree(out, ignore_errors=True)
        cmd = [sys.executable, str(ROOT / "scripts" / "run.py"), "--config", args.config, "--seed", str(s),
               "--out", str(out), "--no-progress", "--eval-episodes", "0"]
        cmd += [a for kv in args.set for a in ("--set", kv)]
        cache = cache_state()
        t = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
        solve_s = time.perf_counter() - t  # the training process: start-up, compile, training, export
        if res.returncode != 0:
            print(res.stderr[-3000:], file=sys.stderr)
            return 1
        t = time.perf_counter()
        ev = _evaluate(out / f"seed{s}", args.episodes)
        eval_s = time.perf_counter() - t
        last = read_log(out / f"seed{s}")[-1]
        hard, fresh = ev["hard"]["success_rate"], ev["generalization"]["success_rate"]
        # the project's definition of solved (lfjax.evaluation.is_solved), at its episode count
        solved = args.episodes >= SOLVED_EPISODES and is_solved({"hard": hard, "generalization": fresh})
        rows[f"seed{s}"] = {"time_to_solve_s": round(solve_s, 1), "wall_s": round(solve_s + eval_s, 1),
                            "eval_s": round(eval_s, 1), "training_loop_wall_s": last["wall_s"], "compile_cache": cache,
                            "env_steps": last["env_steps"], "episodes": last["episodes"],
                            "hard": ev["hard"], "generalization": ev["generalization"], "solved": solved,
                            "within_limit_s": solve_s <= args.limit_s}
        trained = json.loads((out / f"seed{s}" / "summary.json").read_text())
        if "validation" in trained:  # validated inside training: where the kept policy and the solve came
            rows[f"seed{s}"]["validation"] = trained["validation"]
        print(f"{s:<5} {solve_s:>8.1f} {last['wall_s']:>7.1f} {eval_s:>7.1f} {100 * hard:>6.1f}% {100 * fresh:>6.1f}%  "
              f"{str(solved):<6}  {cache}")
        if args.runs:  # keep the policy, log and evaluation under <runs>/seed<k>/ as a normal run's seed dir
            keep = runs / f"seed{s}"
            shutil.rmtree(keep, ignore_errors=True)
            shutil.copytree(out / f"seed{s}", keep)
            (keep / "eval_final.json").write_text(json.dumps({**stamp(command_line("python scripts/bench_solve.py", argv)),
                                                              "episodes": args.episodes, "results": {f"seed{s}": ev}},
                                                             indent=1) + "\n")
            shutil.copy(out / "run.json", keep / "run.json")
        shutil.rmtree(out)
    walls, solves = [r["wall_s"] for r in rows.values()], [r["time_to_solve_s"] for r in rows.values()]
    summary = {
        "seeds": len(rows), "solved": sum(r["solved"] for r in rows.values()),
        "time_to_solve_s_median": round(float(np.median(solves)), 1), "time_to_solve_s_max": max(solves),
        "time_to_solve_s_median_warm_cache": _median([r["time_to_solve_s"] for r in rows.values()
                                                      if r["compile_cache"] == "warm"]),
        "wall_s_max": max(walls),
        "wall_s_mean": round(sum(walls) / len(walls), 1), "wall_s_median": round(float(np.median(walls)), 1),
        "training_loop_wall_s_median": round(float(np.median([r["training_loop_wall_s"] for r in rows.values()])), 1),
        "hard_min": min(r["hard"]["success_rate"] for r in rows.values()),
        "generalization_min": min(r["generalization"]["success_rate"] for r in rows.values()),
    }
    payload = {**stamp(command_line("python scripts/bench_solve.py", argv)), "config": args.config,
               "overrides": args.set, "episodes": args.episodes, "compile_cache": args.cache,
               "time_to_solve_means": "the training process's wall clock: start-up, compile, training and the "
                                      "policy's export; the final evaluation aside (eval_s; wall_s = both)",
               "solved_means": f"greedy Hard and fresh geometries both >= {SOLVED_SUCCESS:.0%}, "
               f"{SOLVED_EPISODES} episodes each, evaluation key", "limit_s": args.limit_s, "summary": summary,
               "per_seed": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(payload, indent=1) + "\n")
    print(json.dumps(summary))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
