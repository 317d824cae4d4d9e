"""Record golden single-follower trajectories of the env, for the bit-identity test of N = 1.

    PYTHONPATH=. .venv/bin/python scripts/record_golden_env.py [--out tests/data/golden_env_n1.npz]

Recorded from the env as it was before followers became a chain (commit 4045bb8): jitted `reset` and
`step`, several episodes (Hard with its start jitter, and full-strength randomised geometries), each driven
by a fixed pseudo-random action sequence for `STEPS` steps whatever the outcome (the env does not stop by
itself, so post-terminal steps are recorded too). Every `EnvState` leaf (obs, reward, info included) at
every step, keyed `ep{e}/<leaf path>` with a leading time axis [STEPS + 1, ...]; `ep{e}/actions` [STEPS].
`tests/test_env.py::test_n1_matches_golden` replays the actions and compares exactly.
"""

from __future__ import annotations

import argparse
import pathlib

import jax
import jax.numpy as jnp
import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.params import EnvParams

ROOT = pathlib.Path(__file__).resolve().parents[1]
STEPS = 300
SEED = 18


def episode_setups() -> list[tuple[str, EnvParams]]:
    """(name, concrete geometry) of every recorded episode."""
    keys = jax.random.split(jax.random.PRNGKey(SEED), 6)
    hard = geo.as_distribution("hard")
    gen = geo.as_distribution("generalization")
    out = [(f"hard{k}", hard.sample(keys[k])) for k in range(3)]
    out += [(f"generalization{k}", gen.sample(keys[3 + k])) for k in range(3)]
    return out


def action_sequence(index: int, num_actions: int = 40) -> np.ndarray:
    """A fixed pseudo-random sequence [STEPS]: each random action held for 1–8 steps (so the robots travel)."""
    rng = np.random.default_rng(1000 + index)
    out: list[int] = []
    while len(out) < STEPS:
        out += [int(rng.integers(0, num_actions))] * int(rng.integers(1, 9))
    return np.asarray(out[:STEPS], np.int32)


def leaf_name(path) -> str:
    return "/".join(str(getattr(p, "name", getattr(p, "key", p))) for p in path)


def record(env: LeaderFollowerEnv, params: EnvParams, actions: np.ndarray) -> dict[str, np.ndarray]:
    """Every state leaf over the episode → {leaf path: [STEPS + 1, ...]}."""
    reset, step = jax.jit(env.reset), jax.jit(env.step)
    key = jax.random.PRNGKey(0)
    s = reset(key, params)
    states = [s]
    for t, a in enumerate(actions):
        s = step(jax.random.fold_in(key, t), s, jnp.int32(a), params)
        states.append(s)
    flat = [jax.tree_util.tree_flatten_with_path(x)[0] for x in jax.device_get(states)]
    return {leaf_name(path): np.stack([np.asarray(f[i][1]) for f in flat]) for i, (path, _) in enumerate(flat[0])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "tests" / "data" / "golden_env_n1.npz"))
    args = ap.parse_args()
    env = LeaderFollowerEnv(EnvConfig())
    arrays: dict[str, np.ndarray] = {}
    for e, (name, params) in enumerate(episode_setups()):
        actions = action_sequence(e)
        for k, v in record(env, params, actions).items():
            arrays[f"ep{e}/{k}"] = v
        arrays[f"ep{e}/actions"] = actions
        for field, value in params.__dict__.items():
            arrays[f"ep{e}/params/{field}"] = np.asarray(value)
        print(name, "outcomes seen:", sorted(set(arrays[f"ep{e}/info/outcome"].tolist())))
    path = pathlib.Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **arrays)
    print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB, {len(arrays)} arrays)")


if __name__ == "__main__":
    main()
