#!/usr/bin/env python
"""Benchmark the learners. DQN: compile time, bare DDQN update, fused vector step, PER overhead, env-steps/s
for 1 seed (the unbatched program `run_experiment` uses for one seed; a vmapped [1] batch is reported beside
it) and 5 vmapped seeds, and an extrapolation to the paper's 40k episodes. PQN: env-steps/s of one whole
iteration (rollout + Q(λ) targets + updates) for one seed and its split between the three. Prints and writes
JSON.

    python scripts/bench_train.py [--out results/bench_train.json] [--config configs/paper.yaml]
                                  [--pqn-config configs/pqn.yaml] [--only dqn|pqn]

The timers live in `lfjax.tools.bench_train`.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import jax

from lfjax.config import load_config
from lfjax.provenance import git_commit, host_cpu
from lfjax.tools.bench_train import ROOT, _repo_path, bench_dqn, bench_pqn


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--config", default=str(ROOT / "configs" / "paper.yaml"))
    ap.add_argument("--out", default=str(ROOT / "results" / "bench_train.json"))
    ap.add_argument("--chunk-steps", type=int, default=200, help="vector steps per timed chunk")
    ap.add_argument("--repeats", type=int, default=10, help="interleaved timing rounds (the fastest counts)")
    ap.add_argument("--pqn-config", default=str(ROOT / "configs" / "pqn.yaml"))
    ap.add_argument("--only", choices=("dqn", "pqn"), default=None, help="benchmark one learner only")
    ap.add_argument("--pqn-policy", default=None, help="a trained policy of --pqn-config's network: its validation "
                                                       "is timed too (a solved policy's episodes end sooner)")
    args = ap.parse_args()
    meta = {"command": "python scripts/bench_train.py " + " ".join(sys.argv[1:]),
            "jax": jax.__version__, "device": str(jax.devices()[0]), "cpu_count": os.cpu_count(),
            "platform": platform.platform(), "git_commit": git_commit(), "cpu": host_cpu(),
            "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    pqn = {}
    if args.only != "dqn":
        from lfjax.policy import load_policy

        trained = None if args.pqn_policy is None else load_policy(args.pqn_policy).params
        pqn = {**bench_pqn(load_config(args.pqn_config), args.repeats, trained),
               "pqn_config_file": _repo_path(args.pqn_config)}
    if args.only == "pqn":
        out = {**pqn, "repeats": args.repeats, **meta}
    else:
        config = load_config(args.config, {"run": {"chunk_steps": args.chunk_steps}})
        out = {**bench_dqn(config, args.chunk_steps, args.repeats),
               "config": _repo_path(args.config), "chunk_steps": args.chunk_steps, "repeats": args.repeats, **pqn, **meta}
    print(json.dumps(out, indent=1))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
