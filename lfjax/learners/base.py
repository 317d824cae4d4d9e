"""What every learner shares, written once: the env stack and network built from the config, the next
episode's world, initialisation, ε-greedy acting, and the chunk metrics every learner reports.

A learner subclasses `LearnerBase` and adds its own carry, its update and its `chunk`; the host loop
(`lfjax.experiment`) reads only `init`, `chunk`, `network`, `budget` and `budget_metric`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
from flax import struct

from lfjax.env import curriculum as cur
from lfjax.env.geometry import GeometryDistribution
from lfjax.env.reward import REWARD_TERMS
from lfjax.env.wrappers import EPISODE_METRICS, EpisodeStatsState, formation_log, make_training_env
from lfjax.learners.networks import QNetwork, network_from_config

if TYPE_CHECKING:
    from lfjax.config import TrainConfig


@struct.dataclass
class LearnerCarry:
    """The carry fields every learner has; a learner's own carry subclasses it (and is checkpointed whole)."""

    train: Any  # the learner's train state: at least `params` (what the policy saves) and `updates` [] int32
    env_state: EpisodeStatsState  # batched over num_envs, with the episode bookkeeping
    key: jax.Array
    env_steps: jax.Array  # [] int32 transitions collected
    finished: jax.Array  # [] bool: budget reached, the carry no longer changes

    episodes = property(lambda self: self.env_state.episodes)  # [] int32; drives the curriculum


def linear_schedule(start: float, end: float, duration: float, t: jax.Array) -> jax.Array:
    """start → end linearly over `duration` (counted in whatever t counts), then end. Any of start, end and
    duration may be traced (a swept hyperparameter)."""
    duration = max(duration, 1e-9) if isinstance(duration, (int, float)) else jnp.maximum(duration, 1e-9)
    frac = jnp.clip(jnp.asarray(t, jnp.float32) / duration, 0.0, 1.0)
    return start + (end - start) * frac


def epsilon_greedy(key: jax.Array, q: jax.Array, epsilon: jax.Array) -> jax.Array:
    """Greedy on q [B, A] with probability 1 − ε, uniform otherwise → [B] int32."""
    k_explore, k_action = jax.random.split(key)
    greedy = jnp.argmax(q, axis=-1).astype(jnp.int32)
    random = jax.random.randint(k_action, greedy.shape, 0, q.shape[-1], jnp.int32)
    return jnp.where(jax.random.uniform(k_explore, greedy.shape) < epsilon, random, greedy)


def reward_sums(info: dict) -> dict[str, jax.Array]:
    """One vector step's reward terms summed over the envs → {"<term>_sum": []}."""
    return {f"{k}_sum": jnp.sum(info[k]) for k in REWARD_TERMS}


class LearnerBase:
    """The parts of a learner that do not depend on the algorithm. Subclasses set `budget_metric`, `budget`,
    `init` and `chunk` (the `lfjax.learners.Learner` protocol)."""

    budget_metric = "env_steps"  # the chunk metric that counts progress towards `budget`
    # Config fields (dotted; a section covers its fields) this learner does not read, each with what to set
    # instead (None: it has no such knob): `--set` refuses them, a run's config record leaves them out.
    ignored: dict[str, str | None] = {}

    @staticmethod
    def validate(config: TrainConfig) -> None:
        """Check this learner's own config fields (name each bad field and its range); the shared ones are
        `lfjax.validation`'s. Raises ValueError."""

    def __init__(self, config: TrainConfig):
        self.config = config
        self.env = make_training_env(config.env, config.frame_stack, config.num_envs, config.run.success_window)
        self.network: QNetwork = network_from_config(config.agent, config.env.num_actions)
        self.obs_dim = config.env.obs_dim * config.frame_stack

    def distribution(self, episodes: jax.Array) -> GeometryDistribution:
        """The world the next episode is drawn from, at this seed's episode count [] int32."""
        c = self.config
        return cur.distribution(c.curriculum, episodes, c.env.faults.params(), c.channel.distribution(c.env.tau_delay))

    def init_common(self, key: jax.Array) -> tuple[Any, EpisodeStatsState, jax.Array]:
        """(fresh network parameters, the envs reset into the first stage's world, the carry's key)."""
        k_net, k_env, key = jax.random.split(key, 3)
        params = self.network.init(k_net, jnp.zeros((1, self.obs_dim), jnp.float32))
        env_state = self.env.reset(k_env, self.distribution(jnp.zeros((), jnp.int32)))
        return params, env_state, key

    def episode_summary(self, m: dict, extra: tuple[str, ...] = ()) -> dict[str, jax.Array]:
        """A chunk's per-step sums `m` (leading axis: steps) → episode counts, `live_steps` and `extra` summed,
        the formation log and each reward term's mean per env step."""
        steps = jnp.maximum(jnp.sum(m["live_steps"]), 1) * self.config.num_envs
        out = {k: jnp.sum(m[k]) for k in (*EPISODE_METRICS, *extra, "live_steps")}
        out.update(formation_log(m["spacing_sq"], steps))
        for k in REWARD_TERMS:
            out[k] = jnp.sum(m[f"{k}_sum"]) / steps  # mean per env step
        return out

    def progress_summary(self, c: Any, stage_episodes: jax.Array) -> dict[str, jax.Array]:
        """Counters, the curriculum stage at `stage_episodes` and the success window at a chunk's end."""
        st = cur.stage(self.config.curriculum, stage_episodes)
        return dict(episodes=c.episodes, env_steps=c.env_steps, updates=c.train.updates, phase=st.phase,
                    gap_width=st.gap_width, door_width=st.door_width, strength=st.strength,
                    **self.env.window_metrics(c.env_state), finished=c.finished)
