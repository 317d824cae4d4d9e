"""Benchmark the training env stack against a bare LiDAR scan.

    .venv/bin/python scripts/bench_env.py [--out results/bench_env.json] [--steps 200] [--batches 12 4096]

Measures, on the default JAX device:
- env steps/s of `make_training_env(EnvConfig(), frame_stack=3, num_envs=B)` (EpisodeStats ∘ VmapEnv ∘ FrameStack
  ∘ AutoReset; `results/bench_env.json` predates EpisodeStats, whose bookkeeping was in the learner's step then)
  stepped with uniformly random actions under the curriculum stage of episode 20,000, inside one jitted
  `lax.scan` of K steps (steps/s = B·K / time, best of `--repeats` after a warm-up compile); the actions and
  per-step keys are drawn before the scan, so only the env stack is timed;
- the same K-step scan of a bare vmapped `lidar_scan` over B = 4096 poses on the hard geometry (segments passed
  as traced arguments, one copy per pose, like the env's per-episode geometry; the poses move every step and
  every beam is accumulated, so XLA can neither hoist nor prune the scan), and the ratio
  time(env step) / time(LiDAR scan);
- with `--breakdown`, the time per batched step of the stack with parts removed (AutoReset's reset, FrameStack,
  both), to show where the time goes;
- with `--trig-bound`, the bare step and the full stack traced with `jnp.sin/cos/arctan2/sinc` each replaced
  by one cheap elementwise op (wrong physics, otherwise the same program): a lower bound on what a
  trigonometry-free formulation (heading carried as (cos, sin), rotations by precomputed or polynomial
  factors) could cost. Not an env anyone should run; it sizes a redesign before anyone builds it.
Writes the numbers with the jax version, device, CPU count, date and git commit to `--out`.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import sys

import jax

from lfjax.provenance import git_commit, host_cpu, package_dirty
from lfjax.tools.bench_env import ROOT, bench_env, bench_lidar, breakdown, trig_bound


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "bench_env.json"))
    ap.add_argument("--steps", type=int, default=200, help="K, env steps per jitted scan")
    ap.add_argument("--batches", type=int, nargs="+", default=[12, 4096])
    ap.add_argument("--lidar-batch", type=int, default=4096)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--breakdown", action="store_true", help="also time the stack with parts removed")
    ap.add_argument("--trig-bound", action="store_true", help="also time bare step and stack with free trigonometry")
    args = ap.parse_args()

    envs = []
    for b in args.batches:
        r = bench_env(b, args.steps, args.repeats)
        envs.append(r)
        print(f"env   B={b:5d}: {r['steps_per_s'] / 1e6:8.3f} M steps/s  ({r['us_per_batched_step']:.1f} us per step)")
    lid = bench_lidar(args.lidar_batch, args.steps, args.repeats)
    print(f"lidar B={args.lidar_batch:5d}: {lid['scans_per_s'] / 1e6:8.3f} M scans/s "
          f"({lid['us_per_batched_scan']:.1f} us per scan)")
    same = [r for r in envs if r["num_envs"] == args.lidar_batch]
    ratio = same[0]["us_per_batched_step"] / lid["us_per_batched_scan"] if same else None
    if ratio is not None:
        print(f"env step / bare LiDAR scan at B={args.lidar_batch}: {ratio:.2f}x")
    parts = None
    if args.breakdown:
        parts = breakdown(args.lidar_batch, args.steps, args.repeats)
        for k, v in parts["us_per_batched_step"].items():
            print(f"  time per batched step, {k:24s} {v:9.1f} us")
    bound = None
    if args.trig_bound:
        bound = trig_bound(args.lidar_batch, args.steps, args.repeats)
        for k, v in bound["us_per_batched_step"].items():
            print(f"  {k:14s} real {v['real_us']:8.1f} us ({v['real_us'] / lid['us_per_batched_scan']:.2f}x the scan), "
                  f"trigonometry free {v['trig_free_us']:8.1f} us ({v['trig_free_us'] / lid['us_per_batched_scan']:.2f}x)")
    out = {
        "env": envs,
        "breakdown": parts,
        "trig_free_bound": bound,
        "lidar": lid,
        "env_step_over_lidar": ratio,
        "targets": {"steps_per_s_at_4096": 5e5, "env_step_over_lidar_max": 3.0},
        "jax_version": jax.__version__,
        "device": str(jax.devices()[0]),
        "platform": jax.default_backend(),
        "cpu_count": os.cpu_count(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": "python scripts/bench_env.py " + " ".join(sys.argv[1:]), "git_commit": git_commit(), "cpu": host_cpu(),
        "git_dirty_lfjax": package_dirty(),  # uncommitted changes to the package
    }
    path = pathlib.Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
