"""The whole learner, top to bottom: Dueling Double DQN + PER + frame stacking on the curriculum, as one
`jax.lax.scan` over vector steps, `vmap`-pable over seeds.

    learner = Learner(config)                # or lfjax.learner.make_learner(config), for any algorithm
    carry, metrics = learner.chunk(learner.init(key))   # pure; jax.vmap over seeds

One vector step (all inside the scan carry, nothing decided in Python):
    curriculum stage from the seed's global episode count → ε-greedy actions from the online network →
    12 env steps with auto-reset (new geometry drawn from the stage) → replay add (at max priority) →
    PER sample → Double-DQN update (Huber × importance weights, Adam, clip) → priority update →
    soft target update. The episode bookkeeping is the env stack's (`wrappers.EpisodeStats`).
The host-side loop (chunks, logs, checkpoints, resume) lives in `lfjax.experiment`; `lfjax.learner.make_train`
runs any learner to its budget in one program.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax
from flax import struct

from lfjax.agent.dqn import TrainState, dqn_loss, epsilon_greedy, linear_schedule, make_optimizer, update_target
from lfjax.agent.networks import QNetwork, network_from_config
from lfjax.agent.replay import NStepReplay, PrioritizedReplay, ReplayState, UniformReplay
from lfjax.config import TrainConfig
from lfjax.env import curriculum as cur
from lfjax.env.geometry import GeometryDistribution
from lfjax.env.reward import REWARD_TERMS
from lfjax.env.wrappers import EPISODE_METRICS, EpisodeStatsState, formation_log, make_training_env


@struct.dataclass
class Carry:
    """Everything one seed's training needs; checkpointed whole."""

    train: TrainState
    replay: ReplayState
    env_state: EpisodeStatsState  # batched over num_envs, with the episode bookkeeping
    key: jax.Array
    env_steps: jax.Array  # [] int32 transitions collected
    finished: jax.Array  # [] bool: budget reached, the carry no longer changes

    episodes = property(lambda self: self.env_state.episodes)  # [] int32; drives the curriculum


def make_replay(config: TrainConfig) -> UniformReplay | NStepReplay:
    r = config.replay
    obs_dim = config.env.obs_dim * config.frame_stack
    if r.prioritized:
        base = PrioritizedReplay(r.capacity, obs_dim, config.env.obs_dim, r.alpha, r.priority_eps)
    else:
        base = UniformReplay(r.capacity, obs_dim, config.env.obs_dim)
    return base if r.n_step == 1 else NStepReplay(base, r.n_step, config.num_envs, config.agent.gamma)


class Learner:
    """The pure pieces of training for one config: `init(key)`, `step(carry)`, `chunk(carry)`."""

    def __init__(self, config: TrainConfig):
        self.config = config
        self.env = make_training_env(config.env, config.frame_stack, config.num_envs, config.success_window)
        self.network: QNetwork = network_from_config(config.agent, config.env.num_actions)
        self.replay = make_replay(config)
        self.optimizer = make_optimizer(config.agent.lr, config.agent.max_grad_norm)
        self.obs_dim = config.env.obs_dim * config.frame_stack

    # -- what the host loop reads -------------------------------------------------------------------------
    budget_metric = "episodes"  # the chunk metric that counts progress towards `budget`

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

    def distribution(self, episodes: jax.Array) -> GeometryDistribution:
        c = self.config
        return cur.distribution(c.curriculum, episodes, c.env.faults.params(), c.channel.distribution(c.env.tau_delay))

    # -- init ---------------------------------------------------------------------------------------------
    def init(self, key: jax.Array) -> Carry:
        k_net, k_env, key = jax.random.split(key, 3)
        params = self.network.init(k_net, jnp.zeros((1, self.obs_dim), jnp.float32))
        ts = TrainState(params=params, target_params=params, opt_state=self.optimizer.init(params),
                        updates=jnp.zeros((), jnp.int32))
        env_state = self.env.reset(k_env, self.distribution(jnp.zeros((), jnp.int32)))
        return Carry(train=ts, replay=self.replay.init(), env_state=env_state, key=key,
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
            metrics = dict.fromkeys(("loss", "q_mean", "q_abs_max", "td_abs", "grad_norm", "is_weight_min"), zero)
            # Slot `capacity` is out of range: the priority scatter below drops it (no buffer copy).
            return ts, jnp.full((b,), self.replay.capacity, jnp.int32), jnp.zeros((b,), jnp.float32), metrics

        ts, idx, td_abs, metrics = jax.lax.cond(apply, learn, skip, ts)
        # Outside the cond so that, under vmap, the select covers [B] indices rather than the [C] priorities.
        replay = self.replay.update_priorities(replay, idx, td_abs)
        return ts, replay, metrics

    # -- one vector step ----------------------------------------------------------------------------------
    def step(self, c: Carry) -> tuple[Carry, dict]:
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
            **{f"{k}_sum": jnp.where(live, jnp.sum(nxt.info[k]), 0.0) for k in REWARD_TERMS},
            **upd_metrics,
        }
        new = Carry(
            train=ts, replay=replay, env_state=nxt,
            key=jnp.where(live, key, c.key),
            env_steps=c.env_steps + live * cfg.num_envs,
            finished=c.finished | (nxt.episodes >= cfg.episodes),
        )
        return new, metrics

    # -- one compiled chunk -------------------------------------------------------------------------------
    def chunk(self, c: Carry) -> tuple[Carry, dict]:
        """`chunk_steps` vector steps in one scan → (carry, metrics aggregated over the chunk)."""
        c, m = jax.lax.scan(lambda carry, _: self.step(carry), c, None, length=self.config.chunk_steps)
        n_upd = jnp.maximum(jnp.sum(m["updated"]), 1)
        steps = jnp.maximum(jnp.sum(m["live_steps"]), 1) * self.config.num_envs
        out = {k: jnp.sum(m[k]) for k in (*EPISODE_METRICS, "updated", "live_steps")}
        for k in ("loss", "q_mean", "td_abs", "grad_norm"):
            out[k] = jnp.sum(m[k]) / n_upd
        out["q_abs_max"] = jnp.max(m["q_abs_max"])
        out["grad_norm_max"] = jnp.max(m["grad_norm"])
        out["is_weight_min"] = jnp.min(jnp.where(m["updated"] > 0, m["is_weight_min"], 1.0))
        out.update(formation_log(m["spacing_sq"], steps))
        for k in REWARD_TERMS:
            out[k] = jnp.sum(m[f"{k}_sum"]) / steps  # mean per env step
        # The stage of the last episode trained (not of the next one): a run that ends at a phase boundary logs the
        # phase it trained in.
        st = cur.stage(self.config.curriculum, jnp.minimum(c.episodes, self.config.episodes - 1))
        out.update(
            episodes=c.episodes, env_steps=c.env_steps, updates=c.train.updates, phase=st.phase,
            gap_width=st.gap_width, door_width=st.door_width, strength=st.strength,
            epsilon=self.epsilon(c.episodes), beta=self.beta(c.episodes),
            **self.env.window_metrics(c.env_state), finished=c.finished,
        )
        return c, out
