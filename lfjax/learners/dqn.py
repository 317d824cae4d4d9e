"""The paper's learner, top to bottom: Dueling Double DQN + PER + frame stacking on the curriculum, as one
`jax.lax.scan` over vector steps, `vmap`-pable over seeds (`algorithm: dqn`).

    learner = DQNLearner(config)             # or lfjax.learners.make_learner(config), for any algorithm
    carry, metrics = learner.chunk(learner.init(key))   # pure; jax.vmap over seeds

One vector step (all inside the scan carry, nothing decided in Python):
    curriculum stage from the seed's global episode count → ε-greedy actions from the online network →
    12 env steps with auto-reset (new geometry drawn from the stage) → replay add (at max priority) →
    PER sample → Double-DQN update (Huber × importance weights, Adam, clip) → priority update →
    soft target update. The episode bookkeeping is the env stack's (`wrappers.EpisodeStats`).
The update: (Double-)Q targets, Huber loss weighted by importance weights, Adam with global-norm clipping,
soft (Polyak) or hard target updates; ε and β decay linearly over episodes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import optax
from flax import struct

from lfjax.learners.base import LearnerBase, LearnerCarry, epsilon_greedy, linear_schedule, reward_sums
from lfjax.learners.replay import Batch, NStepReplay, PrioritizedReplay, ReplayState, UniformReplay
from lfjax.validation import check_int, check_real, fail

if TYPE_CHECKING:
    from lfjax.config import TrainConfig

UPDATE_METRICS = ("loss", "q_mean", "q_abs_max", "td_abs", "grad_norm", "is_weight_min")


@struct.dataclass
class TrainState:
    params: dict
    target_params: dict
    opt_state: optax.OptState
    updates: jax.Array  # [] int32, gradient updates so far


def make_optimizer(lr: float, max_grad_norm: float) -> optax.GradientTransformation:
    return optax.chain(optax.clip_by_global_norm(max_grad_norm), optax.adam(lr))


def td_targets(q_next_online: jax.Array, q_next_target: jax.Array, reward: jax.Array, discount: jax.Array,
               gamma: float, double_q: bool) -> jax.Array:
    """y = r + γ·d·Q_target(s', a*) with a* = argmax Q_online(s') (Double-Q) or argmax Q_target(s') → [B]."""
    a_star = jnp.argmax(q_next_online if double_q else q_next_target, axis=-1)  # [B]
    q_star = jnp.take_along_axis(q_next_target, a_star[:, None], axis=-1)[:, 0]
    return reward + gamma * discount * q_star


def dqn_loss(params: dict, target_params: dict, batch: Batch, weights: jax.Array, apply_fn: Callable,
             gamma: float, double_q: bool, huber_delta: float, one_online_pass: bool = False) -> tuple[jax.Array, dict]:
    """Importance-weighted Huber loss on the TD error → (loss, aux with td [B] and Q statistics).

    `one_online_pass` runs the online network once over [s; s′] (2B rows) instead of twice over B
    (Double-Q only): the same values up to float summation order, measured in `scripts/bench_train.py`."""
    if double_q and one_online_pass:
        b = batch.obs.shape[0]
        both = apply_fn(params, jnp.concatenate([batch.obs, batch.next_obs], 0))  # [2B, A]
        q, q_next_online = both[:b], both[b:]
        q_next_target = apply_fn(target_params, batch.next_obs)  # [B, A]
    else:
        q = apply_fn(params, batch.obs)  # [B, A]
        q_next_target = apply_fn(target_params, batch.next_obs)  # [B, A]
        q_next_online = apply_fn(params, batch.next_obs) if double_q else q_next_target
    y = jax.lax.stop_gradient(td_targets(q_next_online, q_next_target, batch.reward, batch.discount, gamma, double_q))
    q_taken = jnp.take_along_axis(q, batch.action[:, None], axis=-1)[:, 0]  # [B]
    td = y - q_taken
    loss = jnp.mean(weights * optax.huber_loss(td, delta=huber_delta))
    return loss, {"td": td, "q_mean": jnp.mean(q_taken), "q_abs_max": jnp.max(jnp.abs(q))}


def update_target(ts: TrainState, mode: str, tau: float, hard_every: int) -> TrainState:
    """Soft: θ' ← τθ + (1−τ)θ' every update. Hard: θ' ← θ every `hard_every` updates."""
    if mode == "soft":
        target = optax.incremental_update(ts.params, ts.target_params, tau)
    else:
        copy = (ts.updates % hard_every) == 0
        target = jax.tree_util.tree_map(lambda p, t: jnp.where(copy, p, t), ts.params, ts.target_params)
    return ts.replace(target_params=target)


@struct.dataclass
class DQNCarry(LearnerCarry):
    """Everything one seed's DQN training needs: the common fields (`train` a `TrainState`) and the replay."""

    replay: ReplayState


def make_replay(config: TrainConfig) -> UniformReplay | NStepReplay:
    r = config.replay
    obs_dim = config.env.obs_dim * config.frame_stack
    if r.prioritized:
        base = PrioritizedReplay(r.capacity, obs_dim, config.env.obs_dim, r.alpha, r.priority_eps)
    else:
        base = UniformReplay(r.capacity, obs_dim, config.env.obs_dim)
    return base if r.n_step == 1 else NStepReplay(base, r.n_step, config.num_envs, config.agent.gamma)


def validate(cfg: TrainConfig) -> None:
    """The DQN's own fields: `episodes`, `agent`'s learning fields, `replay` (it fits the envs) and `exploration`."""
    a, r, e = cfg.agent, cfg.replay, cfg.exploration
    check_int("episodes", cfg.episodes, 1)
    check_int("agent.hard_update_every", a.hard_update_every, 1)
    check_real("agent.lr", a.lr, 0, 1, True, False)
    check_real("agent.max_grad_norm", a.max_grad_norm, 0, math.inf, True, True)
    check_real("agent.huber_delta", a.huber_delta, 0, math.inf, True, True)
    check_real("agent.tau", a.tau, 0, 1, True, False)
    if a.target_update not in ("soft", "hard"):
        fail("agent.target_update", "one of ['hard', 'soft']", a.target_update)
    check_int("replay.capacity", r.capacity, 1)
    check_int("replay.batch_size", r.batch_size, 1)
    if r.batch_size > r.capacity:
        fail("replay.batch_size", f"≤ replay.capacity = {r.capacity}", r.batch_size)
    check_int("replay.warmup", r.warmup, 0)
    if r.warmup > r.capacity:
        fail("replay.warmup", f"≤ replay.capacity = {r.capacity}", r.warmup)
    if cfg.num_envs > r.capacity:
        fail("num_envs", f"≤ replay.capacity = {r.capacity}", cfg.num_envs)
    check_int("replay.n_step", r.n_step, 1)
    if r.n_step * cfg.num_envs > r.capacity:
        fail("replay.n_step", f"≤ replay.capacity / num_envs = {r.capacity // cfg.num_envs}", r.n_step)
    check_real("replay.alpha", r.alpha, 0, 1, False, False)
    check_real("replay.beta_start", r.beta_start, 0, 1, False, False)
    check_real("replay.beta_end", r.beta_end, 0, 1, False, False)
    check_real("replay.priority_eps", r.priority_eps, 0, 1, True, False)
    check_real("exploration.eps_start", e.eps_start, 0, 1, False, False)
    check_real("exploration.eps_end", e.eps_end, 0, 1, False, False)
    if e.eps_end > e.eps_start:
        fail("exploration.eps_end", f"≤ exploration.eps_start = {e.eps_start} (the schedule decays)", e.eps_end)
    check_int("exploration.eps_decay_episodes", e.eps_decay_episodes, 1)


class DQNLearner(LearnerBase):
    """The pure pieces of DQN training for one config: `init(key)`, `step(carry)`, `chunk(carry)`."""

    budget_metric = "episodes"  # the chunk metric that counts progress towards `budget`
    ignored = {"pqn": None}
    validate = staticmethod(validate)

    def __init__(self, config: TrainConfig):
        super().__init__(config)
        self.replay = make_replay(config)
        self.optimizer = make_optimizer(config.agent.lr, config.agent.max_grad_norm)

    @property
    def budget(self) -> int:
        return self.config.episodes

    # -- schedules (functions of counters in the carry) ---------------------------------------------------
    def epsilon(self, episodes: jax.Array) -> jax.Array:
        e = self.config.exploration
        return linear_schedule(e.eps_start, e.eps_end, e.eps_decay_episodes, episodes)

    def beta(self, episodes: jax.Array) -> jax.Array:
        r = self.config.replay
        return linear_schedule(r.beta_start, r.beta_end, self.config.episodes, episodes)

    # -- init ---------------------------------------------------------------------------------------------
    def init(self, key: jax.Array) -> DQNCarry:
        params, env_state, key = self.init_common(key)
        ts = TrainState(params=params, target_params=params, opt_state=self.optimizer.init(params),
                        updates=jnp.zeros((), jnp.int32))
        return DQNCarry(train=ts, replay=self.replay.init(), env_state=env_state, key=key,
                     env_steps=jnp.zeros((), jnp.int32), finished=jnp.zeros((), bool))

    # -- one gradient update ------------------------------------------------------------------------------
    def update(self, ts: TrainState, replay: ReplayState, key: jax.Array, beta: jax.Array, apply: jax.Array
               ) -> tuple[TrainState, ReplayState, dict]:
        """Sample, DDQN step, priorities, target. `apply` [] bool gates the whole update (warm-up, finished).

        The gate is a `lax.cond`: a single seed skips the work outright; under `vmap` over seeds JAX turns it
        into a select of the two branches (the same values, so both execution shapes share this code)."""
        a = self.config.agent
        b = self.config.replay.batch_size

        def learn(ts: TrainState) -> tuple[TrainState, jax.Array, jax.Array, dict]:
            idx, batch, weights = self.replay.sample(replay, key, b, beta)
            grad_fn = jax.value_and_grad(dqn_loss, has_aux=True)
            (loss, aux), grads = grad_fn(ts.params, ts.target_params, batch, weights, self.network.apply,
                                         a.gamma, a.double_q, a.huber_delta)
            upd, opt_state = self.optimizer.update(grads, ts.opt_state, ts.params)
            new = ts.replace(params=optax.apply_updates(ts.params, upd), opt_state=opt_state, updates=ts.updates + 1)
            new = update_target(new, a.target_update, a.tau, a.hard_update_every)
            metrics = {"loss": loss, "q_mean": aux["q_mean"], "q_abs_max": aux["q_abs_max"],
                       "td_abs": jnp.mean(jnp.abs(aux["td"])), "grad_norm": optax.global_norm(grads),
                       "is_weight_min": jnp.min(weights)}
            return new, idx, jnp.abs(aux["td"]), metrics

        def skip(ts: TrainState) -> tuple[TrainState, jax.Array, jax.Array, dict]:
            zero = jnp.zeros((), jnp.float32)
            metrics = dict.fromkeys(UPDATE_METRICS, zero)
            # Slot `capacity` is out of range: the priority scatter below drops it (no buffer copy).
            return ts, jnp.full((b,), self.replay.capacity, jnp.int32), jnp.zeros((b,), jnp.float32), metrics

        ts, idx, td_abs, metrics = jax.lax.cond(apply, learn, skip, ts)
        # Outside the cond so that, under vmap, the select covers [B] indices rather than the [C] priorities.
        replay = self.replay.update_priorities(replay, idx, td_abs)
        return ts, replay, metrics

    # -- one vector step ----------------------------------------------------------------------------------
    def step(self, c: DQNCarry) -> tuple[DQNCarry, dict]:
        cfg = self.config
        live = ~c.finished
        key, k_act, k_env, k_upd = jax.random.split(c.key, 4)
        eps = self.epsilon(c.episodes)
        obs = c.env_state.obs  # [E, D]
        q = self.network.apply(c.train.params, obs)  # [E, A]
        action = epsilon_greedy(k_act, q, eps)
        # A finished seed's env stands still (the cond's other branch returns the state unchanged).
        nxt = jax.lax.cond(live, lambda s: self.env.step(k_env, s, action, self.distribution(c.episodes)),
                           lambda s: s, c.env_state)

        frame = cfg.env.obs_dim
        next_frame = nxt.info["final_obs"][:, :frame]  # [E, F]: the true next frame, also at a reset
        discount = 1.0 - nxt.terminated.astype(jnp.float32)  # time-outs bootstrap
        ended = nxt.terminated | nxt.truncated  # [E]
        replay = self.replay.add(c.replay, obs, next_frame, action, nxt.reward, discount, valid=live, last=ended)
        ready = live & (replay.size >= cfg.replay.warmup)
        ts, replay, upd_metrics = self.update(c.train, replay, k_upd, self.beta(c.episodes), ready)

        metrics = {
            **{k: jnp.where(live, v, 0) for k, v in nxt.step_sums.items()},  # a finished seed's env stood still
            "updated": ready.astype(jnp.int32),
            "live_steps": live.astype(jnp.int32),
            **{k: jnp.where(live, v, 0.0) for k, v in reward_sums(nxt.info).items()},
            **upd_metrics,
        }
        new = DQNCarry(
            train=ts, replay=replay, env_state=nxt,
            key=jnp.where(live, key, c.key),
            env_steps=c.env_steps + live * cfg.num_envs,
            finished=c.finished | (nxt.episodes >= cfg.episodes),
        )
        return new, metrics

    # -- one compiled chunk -------------------------------------------------------------------------------
    def chunk(self, c: DQNCarry) -> tuple[DQNCarry, dict]:
        """`chunk_steps` vector steps in one scan → (carry, metrics aggregated over the chunk)."""
        c, m = jax.lax.scan(lambda carry, _: self.step(carry), c, None, length=self.config.run.chunk_steps)
        n_upd = jnp.maximum(jnp.sum(m["updated"]), 1)
        out = self.episode_summary(m, extra=("updated",))
        for k in ("loss", "q_mean", "td_abs", "grad_norm"):
            out[k] = jnp.sum(m[k]) / n_upd
        out["q_abs_max"] = jnp.max(m["q_abs_max"])
        out["grad_norm_max"] = jnp.max(m["grad_norm"])
        out["is_weight_min"] = jnp.min(jnp.where(m["updated"] > 0, m["is_weight_min"], 1.0))
        # The stage of the last episode trained (not of the next one): a run that ends at a phase boundary logs the
        # phase it trained in.
        out.update(self.progress_summary(c, jnp.minimum(c.episodes, self.config.episodes - 1)),
                   epsilon=self.epsilon(c.episodes), beta=self.beta(c.episodes))
        return c, out
