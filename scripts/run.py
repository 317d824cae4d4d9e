#!/usr/bin/env python
"""Train one variant for one or more seeds (all seeds vmapped in one compiled program).

    python scripts/run.py                                   # the small default (≈10 min on 2 cores)
    python scripts/run.py --config configs/paper.yaml --seed 0..4 --out runs/full
    python scripts/run.py --config configs/paper.yaml --seed 0..4 --out runs/full --resume
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG = ROOT / "configs" / "quick.yaml"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(DEFAULT_CONFIG), help="YAML config (default: configs/quick.yaml)")
    ap.add_argument("--seed", default="0", help="'0..4' (inclusive), '0,2,5' or '3'")
    ap.add_argument("--episodes", type=int, default=None, help="override the episode budget per seed")
    ap.add_argument("--out", default=None, help="output directory (default: runs/<config name>)")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out from its latest checkpoint")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)

    from lfjax.config import load_config
    from lfjax.experiment import TrainingDiverged, parse_seeds, run_experiment

    try:
        seeds = parse_seeds(args.seed)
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
        print(f"finished: {result.chunks} chunks; policies in {out}/seed<k>/policy.msgpack")
    return 0


if __name__ == "__main__":
    sys.exit(main())
