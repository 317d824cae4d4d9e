"""Parallel Q(λ) — PQN (Gallici et al. 2024, "Simplifying Deep Temporal Difference Learning") — on the
leader–follower task, top to bottom, as a second learner beside `lfjax.learners.dqn` (`algorithm: pqn`).

    learner = PQNLearner(config)          # config.algorithm == "pqn"
    carry = learner.init(key)             # pure, one seed
    carry, metrics = learner.chunk(carry) # pure: config.run.chunk_steps vector steps in one scan

One iteration (all inside the scan, nothing decided in Python):
    rollout: T vector steps over E auto-resetting envs, ε-greedy on the current network (ε from the
    seed's env-step counter), geometry from the curriculum stage of its episode count →
    targets: Q(λ) returns by a reverse scan, bootstrapping max_a Q(s′, a) from the true next observation
    (also at a time-out) →
    update: K epochs × M shuffled minibatches of ½·(Q(s, a) − G)², RAdam with global-norm clipping and a
    learning rate decayed linearly over all gradient steps (the optimizer's own step counter).
No replay buffer and no target network: LayerNorm in the torso is what keeps the bootstrapped targets
stable (the paper's result). The network is the same `QNetwork` as the DQN's, so the trained policy is
saved and evaluated exactly like a DQN policy.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import optax
from flax import struct

from lfjax.env.reward import REWARD_TERMS
from lfjax.env.wrappers import EpisodeStatsState
from lfjax.learners.base import LearnerBase, LearnerCarry, epsilon_greedy, linear_schedule, reward_sums
from lfjax.validation import check_int, check_real, fail

if TYPE_CHECKING:
    from lfjax.config import TrainConfig

MEAN_UPDATE_METRICS = ("loss", "q_mean", "td_abs", "grad_norm")  # an iteration's update metrics: means over steps
UPDATE_METRICS = (*MEAN_UPDATE_METRICS, "q_abs_max", "grad_norm_max")  # and maxima


@struct.dataclass
class PQNTrainState:
    params: dict
    opt_state: optax.OptState
    updates: jax.Array  # [] int32, gradient steps so far


@struct.dataclass
class PQNCarry(LearnerCarry):
    """Everything one seed's PQN training needs: the common fields (`train` a `PQNTrainState`) and, in a
    hyperparameter sweep, the member's own values of the swept fields (`PQNLearner.sweepable`)."""

    hparams: dict | None = None  # {"pqn.lr": [] float32, …}; None: every value is the config's


@struct.dataclass
class Rollout:
    """T vector steps of E envs (leading axes [T, E])."""

    obs: jax.Array  # [T, E, D] stacked observation the action was taken in
    action: jax.Array  # [T, E] int32
    reward: jax.Array  # [T, E]
    terminated: jax.Array  # [T, E] bool: success or collision, no bootstrap
    ended: jax.Array  # [T, E] bool: terminated or timed out; the λ-chain is cut here
    next_obs: jax.Array  # [T, E, D] the true next observation (the final one at an episode end)


def q_lambda_targets(reward: jax.Array, terminated: jax.Array, ended: jax.Array, next_value: jax.Array,
                     gamma: float, lam: float) -> jax.Array:
    """Q(λ) returns over a rollout, all [T, E] → [T, E]:

        G_t = r_t + γ·(1 − term_t)·v_{t+1}                          if the episode ends at t, or t = T − 1
        G_t = r_t + γ·(1 − term_t)·((1 − λ)·v_{t+1} + λ·G_{t+1})    otherwise
    with v_{t+1} = max_a Q(s′_t, a) on the true next observation. A time-out bootstraps from its final
    observation; a terminal does not; the λ-chain never crosses an episode end; the last step bootstraps.
    """
    cut = ended.at[-1].set(True)  # [T, E]

    def back(g_next: jax.Array, x: tuple) -> tuple[jax.Array, jax.Array]:
        r, term, c, v = x
        mixed = (1.0 - lam) * v + lam * g_next
        g = r + gamma * (1.0 - term.astype(jnp.float32)) * jnp.where(c, v, mixed)
        return g, g

    _, g = jax.lax.scan(back, next_value[-1], (reward, terminated, cut, next_value), reverse=True)
    return g


def pqn_loss(params: dict, apply_fn, obs: jax.Array, action: jax.Array, target: jax.Array) -> tuple[jax.Array, dict]:
    """½ mean (Q(s, a) − G)² over a minibatch ([B, D], [B], [B]) → (loss, aux)."""
    q = apply_fn(params, obs)  # [B, A]
    q_taken = jnp.take_along_axis(q, action[:, None], axis=-1)[:, 0]  # [B]
    td = target - q_taken
    return 0.5 * jnp.mean(td * td), {"q_mean": jnp.mean(q_taken), "q_abs_max": jnp.max(jnp.abs(q)),
                                     "td_abs": jnp.mean(jnp.abs(td))}


def validate(cfg: TrainConfig) -> None:
    """PQN's own section: its ranges, minibatches that divide a rollout, a chunk of whole rollouts."""
    p = cfg.pqn
    check_int("pqn.rollout_steps", p.rollout_steps, 1)
    check_int("pqn.epochs", p.epochs, 1)
    check_int("pqn.minibatches", p.minibatches, 1)
    rollout = cfg.num_envs * p.rollout_steps
    if rollout % p.minibatches:
        fail("pqn.minibatches", f"a divisor of num_envs · pqn.rollout_steps = {rollout}", p.minibatches)
    check_int("pqn.total_env_steps", p.total_env_steps, 1)
    if p.total_env_steps >= 2**31 - rollout:
        fail("pqn.total_env_steps", f"< 2^31 − num_envs · pqn.rollout_steps = {2**31 - rollout} (int32 counters)",
              p.total_env_steps)
    check_real("pqn.lam", p.lam, 0, 1, False, False)
    if p.optimizer not in ("adam", "radam"):
        fail("pqn.optimizer", "one of ['adam', 'radam']", p.optimizer)
    check_real("pqn.lr", p.lr, 0, 1, True, False)
    check_real("pqn.lr_final", p.lr_final, 0, p.lr, False, False)
    check_real("pqn.max_grad_norm", p.max_grad_norm, 0, math.inf, True, True)
    check_real("pqn.eps_start", p.eps_start, 0, 1, False, False)
    check_real("pqn.eps_end", p.eps_end, 0, p.eps_start, False, False)
    check_real("pqn.eps_decay_fraction", p.eps_decay_fraction, 0, 1, True, False)
    if cfg.run.chunk_steps % p.rollout_steps:
        fail("run.chunk_steps", f"a multiple of pqn.rollout_steps = {p.rollout_steps} (a chunk is whole rollouts)",
              cfg.run.chunk_steps)


class PQNLearner(LearnerBase):
    """The pure pieces of PQN training for one config: `init(key)`, `iteration(carry)`, `chunk(carry)`."""

    budget_metric = "env_steps"  # the chunk metric that counts progress towards `budget`
    # Fields a sweep may give each member its own value of (traced, so every member shares one program)
    sweepable = ("pqn.lr", "pqn.lr_final", "pqn.lam", "pqn.eps_start", "pqn.eps_end", "pqn.eps_decay_fraction")
    ignored = {"episodes": "pqn.total_env_steps", "replay": None,
               "exploration": "pqn.eps_start / pqn.eps_end / pqn.eps_decay_fraction", "agent.lr": "pqn.lr",
               "agent.max_grad_norm": "pqn.max_grad_norm", "agent.double_q": None, "agent.huber_delta": None,
               "agent.target_update": None, "agent.tau": None, "agent.hard_update_every": None}
    validate = staticmethod(validate)

    def __init__(self, config: TrainConfig):
        super().__init__(config)
        p = config.pqn
        self.rollout_size = config.num_envs * p.rollout_steps  # transitions per iteration
        self.num_iterations = math.ceil(p.total_env_steps / self.rollout_size)
        self.budget_env_steps = self.num_iterations * self.rollout_size
        self.minibatch_size = self.rollout_size // p.minibatches
        self.total_updates = self.num_iterations * p.epochs * p.minibatches
        lr = optax.linear_schedule(p.lr, p.lr_final, self.total_updates)  # of the optimizer's step count
        opt = optax.radam(lr) if p.optimizer == "radam" else optax.adam(lr)
        self.optimizer = optax.chain(optax.clip_by_global_norm(p.max_grad_norm), opt)
        self._lr = lr

    @property
    def budget(self) -> int:
        return self.budget_env_steps

    # -- hyperparameters and schedules (functions of counters in the carry) -------------------------------
    def hp(self, c: PQNCarry, field: str) -> float | jax.Array:
        """A swept field's value for this member (traced), else the config's (a constant of the program)."""
        if c.hparams is not None and field in c.hparams:
            return c.hparams[field]
        section, name = field.split(".")
        return getattr(getattr(self.config, section), name)

    def epsilon(self, c: PQNCarry) -> jax.Array:
        decay = self.hp(c, "pqn.eps_decay_fraction") * self.budget_env_steps
        return linear_schedule(self.hp(c, "pqn.eps_start"), self.hp(c, "pqn.eps_end"), decay, c.env_steps)

    def lr(self, c: PQNCarry) -> optax.Schedule:
        """The learning rate of the optimizer's step count: the config's, or the member's swept endpoints."""
        if c.hparams is None or not {"pqn.lr", "pqn.lr_final"} & set(c.hparams):
            return self._lr
        return optax.linear_schedule(self.hp(c, "pqn.lr"), self.hp(c, "pqn.lr_final"), self.total_updates)

    def optimizer_of(self, c: PQNCarry) -> optax.GradientTransformation:
        """`self.optimizer`, or its twin on the member's swept learning rate (the same state layout)."""
        lr = self.lr(c)
        if lr is self._lr:
            return self.optimizer
        opt = optax.radam(lr) if self.config.pqn.optimizer == "radam" else optax.adam(lr)
        return optax.chain(optax.clip_by_global_norm(self.config.pqn.max_grad_norm), opt)

    # -- init ---------------------------------------------------------------------------------------------
    def init(self, key: jax.Array, hparams: dict | None = None) -> PQNCarry:
        params, env_state, key = self.init_common(key)
        ts = PQNTrainState(params=params, opt_state=self.optimizer.init(params), updates=jnp.zeros((), jnp.int32))
        return PQNCarry(train=ts, env_state=env_state, key=key, env_steps=jnp.zeros((), jnp.int32),
                        finished=jnp.zeros((), bool), hparams=hparams)

    # -- 1. rollout ---------------------------------------------------------------------------------------
    def rollout(self, params: dict, env_state: EpisodeStatsState, key: jax.Array, eps: jax.Array
                ) -> tuple[EpisodeStatsState, Rollout, dict]:
        """T ε-greedy vector steps → (env state, the rollout, per-step sums [T] of episode and reward terms)."""

        def one(state: EpisodeStatsState, k: jax.Array):
            k_act, k_env = jax.random.split(k)
            obs = state.obs  # [E, D]
            action = epsilon_greedy(k_act, self.network.apply(params, obs), eps)  # [E]
            nxt = self.env.step(k_env, state, action, self.distribution(state.episodes))
            tr = Rollout(obs=obs, action=action, reward=nxt.reward, terminated=nxt.terminated,
                         ended=nxt.terminated | nxt.truncated, next_obs=nxt.info["final_obs"])
            sums = {**nxt.step_sums, **reward_sums(nxt.info)}
            return nxt, (tr, sums)

        env_state, (traj, sums) = jax.lax.scan(one, env_state, jax.random.split(key, self.config.pqn.rollout_steps))
        return env_state, traj, sums

    # -- 2. targets ---------------------------------------------------------------------------------------
    def targets(self, params: dict, traj: Rollout, lam: float | jax.Array) -> jax.Array:
        """Q(λ) returns [T, E] under the rollout's network (one batched pass over the true next observations)."""
        t, e = traj.reward.shape
        q_next = self.network.apply(params, traj.next_obs.reshape(t * e, -1))  # [T·E, A]
        next_value = jnp.max(q_next, axis=-1).reshape(t, e)
        return q_lambda_targets(traj.reward, traj.terminated, traj.ended, next_value, self.config.agent.gamma, lam)

    # -- 3. update ----------------------------------------------------------------------------------------
    def update(self, ts: PQNTrainState, traj: Rollout, target: jax.Array, key: jax.Array,
               optimizer: optax.GradientTransformation) -> tuple[PQNTrainState, dict]:
        """K epochs × M shuffled minibatches of the rollout → (train state, metrics averaged over the steps)."""
        p = self.config.pqn
        n, m = self.rollout_size, p.minibatches
        obs = traj.obs.reshape(n, -1)  # [N, D]
        action, target = traj.action.reshape(n), target.reshape(n)  # [N]
        grad_fn = jax.value_and_grad(pqn_loss, has_aux=True)

        def minibatch(ts: PQNTrainState, idx: jax.Array):
            (loss, aux), grads = grad_fn(ts.params, self.network.apply, obs[idx], action[idx], target[idx])
            upd, opt_state = optimizer.update(grads, ts.opt_state, ts.params)
            ts = ts.replace(params=optax.apply_updates(ts.params, upd), opt_state=opt_state, updates=ts.updates + 1)
            return ts, {"loss": loss, **aux, "grad_norm": optax.global_norm(grads)}

        def epoch(ts: PQNTrainState, k: jax.Array):
            order = jax.random.permutation(k, n).reshape(m, self.minibatch_size)  # [M, B]
            return jax.lax.scan(minibatch, ts, order)

        ts, metrics = jax.lax.scan(epoch, ts, jax.random.split(key, p.epochs))  # metrics [K, M]
        out = {k: jnp.mean(metrics[k]) for k in MEAN_UPDATE_METRICS}
        out.update(q_abs_max=jnp.max(metrics["q_abs_max"]), grad_norm_max=jnp.max(metrics["grad_norm"]))
        return ts, out

    # -- one iteration: rollout → targets → update --------------------------------------------------------
    def iteration(self, c: PQNCarry) -> tuple[PQNCarry, dict]:
        t = self.config.pqn.rollout_steps

        def work(c: PQNCarry) -> tuple[PQNCarry, dict]:
            key, k_roll, k_upd = jax.random.split(c.key, 3)
            env_state, traj, sums = self.rollout(c.train.params, c.env_state, k_roll, self.epsilon(c))
            target = self.targets(c.train.params, traj, self.hp(c, "pqn.lam"))
            ts, upd = self.update(c.train, traj, target, k_upd, self.optimizer_of(c))
            env_steps = c.env_steps + self.rollout_size
            new = PQNCarry(train=ts, env_state=env_state, key=key, env_steps=env_steps,
                           finished=env_steps >= self.budget_env_steps, hparams=c.hparams)
            return new, {**{k: jnp.sum(v, 0) for k, v in sums.items()}, **upd, "live_steps": jnp.int32(t)}

        def skip(c: PQNCarry) -> tuple[PQNCarry, dict]:  # a finished seed stands still
            # work's metrics as zeros, built without tracing work a second time (cond checks the structure)
            zero = jnp.zeros((), jnp.float32)
            sums = {**jax.tree_util.tree_map(jnp.zeros_like, c.env_state.step_sums),
                    **{f"{k}_sum": zero for k in REWARD_TERMS}}
            return c, {**sums, **dict.fromkeys(UPDATE_METRICS, zero), "live_steps": jnp.int32(0)}

        return jax.lax.cond(c.finished, skip, work, c)

    # -- one compiled chunk -------------------------------------------------------------------------------
    def chunk(self, c: PQNCarry) -> tuple[PQNCarry, dict]:
        """`chunk_steps / rollout_steps` iterations in one scan → (carry, metrics aggregated over the chunk)."""
        cfg = self.config
        n_iter = cfg.run.chunk_steps // cfg.pqn.rollout_steps
        c, m = jax.lax.scan(lambda carry, _: self.iteration(carry), c, None, length=n_iter)
        live = m["live_steps"] > 0  # [n_iter]
        n_live = jnp.maximum(jnp.sum(live), 1)
        out = self.episode_summary(m)
        out["updated"] = jnp.sum(live) * cfg.pqn.epochs * cfg.pqn.minibatches
        for k in MEAN_UPDATE_METRICS:
            out[k] = jnp.sum(m[k]) / n_live
        out["q_abs_max"] = jnp.max(m["q_abs_max"])
        out["grad_norm_max"] = jnp.max(m["grad_norm_max"])
        out.update(self.progress_summary(c, c.episodes), epsilon=self.epsilon(c), lr=self.lr(c)(c.train.updates))
        return c, out
