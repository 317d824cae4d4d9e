#!/usr/bin/env python
"""Train one variant for one or more seeds (all seeds vmapped in one compiled program).

    python scripts/run.py                                   # the default: PQN solves the task (≈ 2 min on 2 cores)
    python scripts/run.py --config configs/quick.yaml       # the DQN's small run (≈ 10 min)
    python scripts/run.py --config configs/paper.yaml --seed 0..4 --out runs/full
    python scripts/run.py --config configs/paper.yaml --seed 0..4 --out runs/full --resume
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG = ROOT / "configs" / "pqn.yaml"
EVAL_GEOMETRIES = ("hard", "generalization")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(DEFAULT_CONFIG), help="YAML config (default: configs/pqn.yaml)")
    ap.add_argument("--seed", default="0", help="'0..4' (inclusive), '0,2,5' or '3'")
    ap.add_argument("--episodes", type=int, default=None, help="override the episode budget per seed")
    ap.add_argument("--out", default=None, help="output directory (default: runs/<config name>)")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out from its latest checkpoint")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--eval-episodes", type=int, default=500,
                    help="greedy episodes per seed on Hard and fresh geometries once training ends (0: none)")
    args = ap.parse_args(argv)

    from lfjax.config import load_config
    from lfjax.experiment import TrainingDiverged, parse_seeds, run_experiment

    try:
        seeds = parse_seeds(args.seed)
        if args.eval_episodes < 0:
            raise ValueError(f"--eval-episodes must be an int in [0, inf), got {args.eval_episodes}")
        overrides = {}
        if args.episodes is not None:
            if args.episodes <= 0:
                raise ValueError(f"--episodes must be an int in [1, inf), got {args.episodes}")
            overrides["episodes"] = args.episodes
        config = load_config(args.config, overrides)
        out = Path(args.out) if args.out else ROOT / "runs" / config.name
        command = "python scripts/run.py " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
        result = run_experiment(config, seeds, out, resume=args.resume, progress=not args.no_progress,
                                command=command)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except TrainingDiverged as err:
        print(f"error: {err}", file=sys.stderr)
        return 3
    if result.status == "interrupted":
        print(f"interrupted after chunk {result.chunks}; checkpoint saved. Continue with --resume --out {out}")
    else:
        print(f"finished: {result.chunks} chunks in {out}")
        report(out, seeds, args.eval_episodes)
    return 0


def report(out: Path, seeds: list[int], episodes: int) -> None:
    """Each seed's final training success and policy file; with `episodes`, its greedy success on Hard and
    fresh geometries (the evaluation key, written to <out>/eval_final.json); the command that evaluates more."""
    import json

    results = {}
    if episodes:
        import jax

        import lfjax
        from lfjax.evaluate import EVAL_KEY
        from lfjax.provenance import git_commit

        key = jax.random.PRNGKey(EVAL_KEY)
        for s in seeds:
            policy = lfjax.load_policy(out / f"seed{s}")
            results[f"seed{s}"] = {g: lfjax.evaluate(policy, g, num_episodes=episodes, key=key) for g in EVAL_GEOMETRIES}
        (out / "eval_final.json").write_text(json.dumps(
            {"command": "python scripts/run.py (end of run)", "git_commit": git_commit(), "episodes": episodes,
             "key": EVAL_KEY, "results": results}, indent=1) + "\n")
    geoms = EVAL_GEOMETRIES if results else ()
    head = f"{'seed':<6} {'training success':>16}" + "".join(f" {g + ' (greedy)':>24}" for g in geoms)
    print(head)
    for s in seeds:
        summary = json.loads((out / f"seed{s}" / "summary.json").read_text())
        row = f"{s:<6} {100 * summary['success_window']:>15.1f}%"
        for g in geoms:
            m = results[f"seed{s}"][g]
            lo, hi = m["success_ci95"]
            row += f" {100 * m['success_rate']:>9.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"
        print(row + f"   {out / f'seed{s}' / 'policy.msgpack'}")
    if results:
        print(f"(training success: the last ε-greedy training episodes; greedy: {episodes} episodes per seed and "
              f"geometry, 95% Wilson intervals, written to {out / 'eval_final.json'})")
    print(f"evaluate further: python scripts/evaluate.py --run {out} --geometry all --episodes 500")


if __name__ == "__main__":
    sys.exit(main())
