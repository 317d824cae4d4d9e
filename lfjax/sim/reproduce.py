"""The reproduction check: the MuJoCo world under the `ideal` robot class, a noiseless scan of exactly the
JAX world's 21 beams (walls only), against the JAX world's own greedy episode of the same policy on the same
geometry: the nominal JAX world (exact (v, ω)), or the JAX world with the same robot class (world.md §18).
Compared: the action sequences (the share of steps identical before the first divergence) and the outcome
(lfjax's label vs the MuJoCo episode's outcome under the training rules)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from lfjax_runtime import LeaderPolicy

import lfjax
from lfjax.env.dynamics import DynamicsConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.faults import FaultConfig, as_fault_params
from lfjax.env.outcome import OUTCOMES
from lfjax.env.params import EnvParams
from lfjax.env.wrappers import FrameStack
from lfjax.resources import repository_root
from lfjax.sim.episode import EpisodeConfig, EpisodeResult, run_episode

REPRODUCTION = EpisodeConfig(dynamics="ideal", lidar="beams", lidar_noise=0.0, see_robots=False)


def source_policy(folder: str | Path) -> lfjax.Policy:
    """The trained run behind an exported folder (its policy.json's `source.policy_file`, in this clone)."""
    meta = json.loads((Path(folder) / "policy.json").read_text())
    path = Path(meta["source"]["policy_file"])
    root = repository_root()
    if not path.is_absolute() and root is not None:
        path = root / path
    return lfjax.load_policy(path)


class JaxEpisodes:
    """Greedy episodes of a trained policy in the JAX world, nominal or with robot `dynamics` and LiDAR noise σ
    `lidar_noise` (the fault model's, world.md §16), one compiled step reused."""

    def __init__(self, policy: lfjax.Policy, dynamics: DynamicsConfig | None = None, lidar_noise: float = 0.0):
        cfg = dataclasses.replace(policy.env_config, faults=FaultConfig(enabled=lidar_noise > 0),
                                  dynamics=dynamics or DynamicsConfig())
        self.env = FrameStack(LeaderFollowerEnv(cfg), policy.frame_stack)
        self.max_steps = cfg.max_steps
        self.policy = policy
        self.faults = as_fault_params({"lidar_noise": lidar_noise})
        net, env = policy.network, self.env

        def step(p: Any, state: Any, params: EnvParams, key: jax.Array) -> tuple[Any, jax.Array]:
            a = jnp.argmax(net.apply(p, state.obs[None]), -1)[0].astype(jnp.int32)
            return env.step(key, state, a, params), a

        self._reset = jax.jit(env.reset)
        self._step = jax.jit(step)

    def run(self, params: EnvParams, seed: int = 0) -> dict[str, Any]:
        """One episode → {"actions": [T] ints, "outcome": label, "steps": T}; `seed` keys its noise draws (the
        nominal world draws nothing that matters: no faults, a lossless channel, fixed dynamics)."""
        params = params.replace(faults=self.faults)
        key = jax.random.PRNGKey(seed)
        state, actions = self._reset(key, params), []
        for t in range(self.max_steps):
            state, a = self._step(self.policy.params, state, params, jax.random.fold_in(key, t + 1))
            actions.append(int(a))
            if bool(state.terminated | state.truncated):
                break
        return {"actions": actions, "outcome": OUTCOMES[int(state.info["outcome"])], "steps": len(actions)}


def compare(jax_ep: dict[str, Any], sim: EpisodeResult) -> dict[str, Any]:
    """One episode's agreement: identical steps before the first divergence, and the outcomes."""
    a, b = jax_ep["actions"], sim.actions
    n = min(len(a), len(b))
    diverge = next((i for i in range(n) if a[i] != b[i]), None)
    prefix = n if diverge is None else diverge
    return {"jax_steps": len(a), "sim_steps": sim.steps, "identical_prefix": prefix,
            "identical_share": prefix / len(a), "first_divergence": None if diverge is None else diverge + 1,
            "jax_outcome": jax_ep["outcome"], "sim_outcome": sim.outcome, "sim_training_outcome": sim.training_outcome,
            "sim_training_steps": sim.training_steps, "outcome_agrees": jax_ep["outcome"] == sim.training_outcome}


def reproduce(folder: str | Path, geometries: list[EnvParams], cfg: EpisodeConfig = REPRODUCTION,
              jax_dynamics: DynamicsConfig | None = None) -> list[dict[str, Any]]:
    """`compare` for every geometry: the exported folder in MuJoCo against its source run in JAX (nominal, or
    under `jax_dynamics`)."""
    runtime_policy = LeaderPolicy.load(folder)
    jax_episodes = JaxEpisodes(source_policy(folder), jax_dynamics)
    return [compare(jax_episodes.run(p), run_episode(runtime_policy, p, cfg)) for p in geometries]


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Totals over episodes: the share of JAX steps reproduced before the first divergence (Σ identical prefix /
    Σ JAX steps), the step of the first divergence (median, min), episodes identical to the end, outcome
    agreement (lfjax's label = the MuJoCo episode's under the training rules)."""
    steps = sum(r["jax_steps"] for r in rows)
    first = [r["first_divergence"] for r in rows if r["first_divergence"] is not None]
    return {"episodes": len(rows), "jax_steps": steps,
            "first_divergence_median": float(np.median(first)) if first else None,
            "first_divergence_min": min(first) if first else None,
            "identical_step_share": sum(r["identical_prefix"] for r in rows) / steps,
            "identical_share_mean": float(np.mean([r["identical_share"] for r in rows])),
            "episodes_identical": sum(r["first_divergence"] is None and r["jax_steps"] == r["sim_training_steps"]
                                      for r in rows),
            "outcome_agreement": sum(r["outcome_agrees"] for r in rows) / len(rows)}
