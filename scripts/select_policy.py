#!/usr/bin/env python
"""Pick each seed's policy snapshot by validation, never by the test evaluation.

A run trained with `run.snapshot_every > 0` keeps `seed<k>/snapshots/ep<E>.msgpack`. Every snapshot (and the final
policy) is rolled out greedily on the validation settings, Hard and Generalization, with the validation key
(`lfjax.evaluation.VALIDATION_KEY`, a different key from the test key, so the validation geometries and start
jitter are not the ones `scripts/evaluate.py` reports). Score = mean of the two validation success rates; a tie
goes to the later snapshot. The chosen file is copied to `OUT/seed<k>/policy.msgpack` with
`selection.json` (every snapshot's validation scores), so `scripts/evaluate.py --run OUT` and
`scripts/make_figures.py` treat OUT as one more variant.

    python scripts/select_policy.py --run runs/robust_select --out results/runs/robust_select_val [--episodes 200]
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.outcome import SUCCESS
from lfjax.evaluation.evaluator import VALIDATION_KEY, episode_distribution, rollout_episodes
from lfjax.experiment import SNAPSHOT_DIR
from lfjax.monitor import log_file
from lfjax.policy import POLICY_FILE, Policy, load_policy
from lfjax.provenance import stamp

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = geo.SOLVED_GEOMETRIES


def validation_metrics(policies: list[Policy], setting: str, episodes: int) -> dict[str, np.ndarray]:
    """Success rate and mean return of each policy ([P] each) on `episodes` validation episodes of `setting`, in
    one compiled program: the params are an argument (vmapped over policies), not constants baked into it."""
    ref = policies[0]
    dist = episode_distribution(setting)
    stacked = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *[p.params for p in policies])

    def one(params):
        policy = Policy(params=params, network=ref.network, frame_stack=ref.frame_stack, env_config=ref.env_config)
        out = rollout_episodes(policy, dist, episodes, jax.random.PRNGKey(VALIDATION_KEY), ref.env_config)
        return {"success": jnp.mean(out["outcome"] == SUCCESS), "return": jnp.mean(out["ret"])}

    return jax.tree_util.tree_map(np.asarray, jax.jit(jax.vmap(one))(stacked))


def select_seed(seed_dir: Path, episodes: int) -> dict:
    files = sorted((seed_dir / SNAPSHOT_DIR).glob("ep*.msgpack"))
    if (seed_dir / POLICY_FILE).is_file():
        files.append(seed_dir / POLICY_FILE)
    if not files:
        raise ValueError(f"{seed_dir}: no snapshots (train with run.snapshot_every > 0 or --snapshot-every) and no {POLICY_FILE}")
    policies = [load_policy(f) for f in files]
    val = {s: validation_metrics(policies, s, episodes) for s in SETTINGS}
    score = np.mean([val[s]["success"] for s in SETTINGS], axis=0)
    best = int(np.flatnonzero(score == score.max())[-1])  # the latest of the best
    return {
        "selected": files[best].name,
        "score": float(score[best]),
        "validation": {f.name: {s: float(val[s]["success"][i]) for s in SETTINGS}
                       | {f"{s}_return": float(val[s]["return"][i]) for s in SETTINGS} for i, f in enumerate(files)},
        "files": files,
        "best": best,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", "--run", dest="run", required=True, help="a training output directory (with seed<k>/snapshots/)")
    ap.add_argument("--out", required=True, help="where the selected policies go (a variant directory)")
    ap.add_argument("--episodes", type=int, default=200, help="validation episodes per setting and snapshot")
    args = ap.parse_args()
    if args.episodes < 1:
        raise SystemExit(f"--episodes must be an int in [1, inf), got {args.episodes}")
    run, out = Path(args.run), Path(args.out)
    seed_dirs = sorted(p for p in run.glob("seed*") if p.is_dir())
    if not seed_dirs:
        raise SystemExit(f"--run {run}: no seed<k>/ directories")
    provenance = stamp(f"python scripts/select_policy.py --run {args.run} --out {args.out} --episodes {args.episodes}")
    for seed_dir in seed_dirs:
        sel = select_seed(seed_dir, args.episodes)
        dst = out / seed_dir.name
        dst.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(sel["files"][sel["best"]], dst / POLICY_FILE)
        # The training curve is the source run's; its summary.json is not copied (it describes the final params).
        if (log := log_file(seed_dir)) is not None:
            shutil.copyfile(log, dst / log.name)
        record = {k: sel[k] for k in ("selected", "score", "validation")}
        record.update(episodes=args.episodes, validation_key=VALIDATION_KEY, settings=list(SETTINGS),
                      rule="max mean validation success over settings; ties → latest", source=str(seed_dir),
                      **provenance)
        (dst / "selection.json").write_text(json.dumps(record, indent=1) + "\n")
        v = sel["validation"][sel["selected"]]
        print(f"{seed_dir.name}: {sel['selected']} of {len(sel['files'])} "
              f"(validation hard {100 * v['hard']:.1f}%, generalization {100 * v['generalization']:.1f}%)")
    for extra in ("config.yaml", "run.json"):
        if (run / extra).is_file():
            shutil.copyfile(run / extra, out / extra)


if __name__ == "__main__":
    main()
