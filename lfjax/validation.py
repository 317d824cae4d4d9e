"""The one validator of a `TrainConfig`: every field's range, and the rules that tie sections together
(the replay fits the envs, a PQN chunk is whole rollouts, bursts need the chain compiled). Every error names
its field (dotted path) and the allowed range, raised before anything is compiled or written."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from lfjax.env.geometry import ChannelDistribution

if TYPE_CHECKING:
    from lfjax.config import TrainConfig


def _fail(field: str, allowed: str, value: Any) -> None:
    raise ValueError(f"{field} must be {allowed}, got {value!r}")


def _int(field: str, v: Any, lo: int) -> None:
    if not (isinstance(v, int) and not isinstance(v, bool) and v >= lo):
        _fail(field, f"an int in [{lo}, inf)", v)


def _real(field: str, v: Any, lo: float, hi: float, lo_open: bool, hi_open: bool) -> None:
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    ok = ok and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        _fail(field, f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}", v)


def validate(cfg: TrainConfig) -> None:
    a, r, e = cfg.agent, cfg.replay, cfg.exploration
    _int("num_envs", cfg.num_envs, 1)
    _int("frame_stack", cfg.frame_stack, 1)
    _int("episodes", cfg.episodes, 1)
    _int("run.chunk_steps", cfg.run.chunk_steps, 1)
    _int("run.checkpoint_every", cfg.run.checkpoint_every, 1)
    _int("run.snapshot_every", cfg.run.snapshot_every, 0)
    _int("run.success_window", cfg.run.success_window, 1)
    _int("run.validate_every", cfg.run.validate_every, 0)
    _int("run.validate_episodes", cfg.run.validate_episodes, 1)
    _real("run.validate_min_success", cfg.run.validate_min_success, 0, 1, False, False)
    _real("run.stop_success", cfg.run.stop_success, 0.99, 1, False, False)
    _int("run.confirm_episodes", cfg.run.confirm_episodes, 0)
    if not isinstance(cfg.run.stop_when_solved, bool):
        _fail("run.stop_when_solved", "a bool", cfg.run.stop_when_solved)
    if cfg.run.stop_when_solved and not cfg.run.validate_every:
        _fail("run.stop_when_solved", "false while run.validate_every = 0 (it stops on a validation)", True)
    _int("agent.hidden", a.hidden, 1)
    _int("agent.num_layers", a.num_layers, 0)
    _int("agent.head_hidden", a.head_hidden, 1)
    _int("agent.hard_update_every", a.hard_update_every, 1)
    _real("agent.lr", a.lr, 0, 1, True, False)
    _real("agent.max_grad_norm", a.max_grad_norm, 0, math.inf, True, True)
    _real("agent.gamma", a.gamma, 0, 1, False, False)
    _real("agent.huber_delta", a.huber_delta, 0, math.inf, True, True)
    _real("agent.tau", a.tau, 0, 1, True, False)
    if a.target_update not in ("soft", "hard"):
        _fail("agent.target_update", "one of ['hard', 'soft']", a.target_update)
    _int("replay.capacity", r.capacity, 1)
    _int("replay.batch_size", r.batch_size, 1)
    if r.batch_size > r.capacity:
        _fail("replay.batch_size", f"≤ replay.capacity = {r.capacity}", r.batch_size)
    _int("replay.warmup", r.warmup, 0)
    if r.warmup > r.capacity:
        _fail("replay.warmup", f"≤ replay.capacity = {r.capacity}", r.warmup)
    if cfg.num_envs > r.capacity:
        _fail("num_envs", f"≤ replay.capacity = {r.capacity}", cfg.num_envs)
    _int("replay.n_step", r.n_step, 1)
    if r.n_step * cfg.num_envs > r.capacity:
        _fail("replay.n_step", f"≤ replay.capacity / num_envs = {r.capacity // cfg.num_envs}", r.n_step)
    _real("replay.alpha", r.alpha, 0, 1, False, False)
    _real("replay.beta_start", r.beta_start, 0, 1, False, False)
    _real("replay.beta_end", r.beta_end, 0, 1, False, False)
    _real("replay.priority_eps", r.priority_eps, 0, 1, True, False)
    _real("exploration.eps_start", e.eps_start, 0, 1, False, False)
    _real("exploration.eps_end", e.eps_end, 0, 1, False, False)
    if e.eps_end > e.eps_start:
        _fail("exploration.eps_end", f"≤ exploration.eps_start = {e.eps_start} (the schedule decays)", e.eps_end)
    _int("exploration.eps_decay_episodes", e.eps_decay_episodes, 1)
    from lfjax.learners import REGISTRY  # here: the learners import this module

    if cfg.algorithm not in REGISTRY:
        _fail("algorithm", f"one of {sorted(REGISTRY)}", cfg.algorithm)
    _validate_pqn(cfg)
    _validate_channel(cfg)
    for name in ("name", "label", "group"):
        if not isinstance(getattr(cfg.run, name), str):
            _fail(f"run.{name}", "a str", getattr(cfg.run, name))


def _validate_channel(cfg: TrainConfig) -> None:
    c = cfg.channel
    if not isinstance(c.randomise, bool):
        _fail("channel.randomise", "a bool", c.randomise)
    try:  # the ranges are checked even when off, so a config never carries an invalid one
        ChannelDistribution.make(tuple(c.delay_min), tuple(c.delay_max), tuple(c.packet_loss), cfg.env.tau_delay,
                                 tuple(c.burst_length), tuple(c.platoon_size))
    except (ValueError, TypeError) as err:
        raise ValueError(f"channel: {err}") from None
    if tuple(c.burst_length) != (0, 0) and not cfg.env.bursts:
        _fail("channel.burst_length", "(0, 0) unless env.bursts is true (the burst chain is compiled only then)",
              c.burst_length)
    if tuple(c.platoon_size) != (0, 0) and not (cfg.env.variable_platoon and c.platoon_size[1] <= cfg.env.num_followers):
        _fail("channel.platoon_size", f"(0, 0) unless env.variable_platoon is true, and within [1, env.num_followers = "
              f"{cfg.env.num_followers}]", c.platoon_size)


def _validate_pqn(cfg: TrainConfig) -> None:
    p = cfg.pqn
    _int("pqn.rollout_steps", p.rollout_steps, 1)
    _int("pqn.epochs", p.epochs, 1)
    _int("pqn.minibatches", p.minibatches, 1)
    rollout = cfg.num_envs * p.rollout_steps
    if rollout % p.minibatches:
        _fail("pqn.minibatches", f"a divisor of num_envs · pqn.rollout_steps = {rollout}", p.minibatches)
    _int("pqn.total_env_steps", p.total_env_steps, 1)
    if p.total_env_steps >= 2**31 - rollout:
        _fail("pqn.total_env_steps", f"< 2^31 − num_envs · pqn.rollout_steps = {2**31 - rollout} (int32 counters)",
              p.total_env_steps)
    _real("pqn.lam", p.lam, 0, 1, False, False)
    if p.optimizer not in ("adam", "radam"):
        _fail("pqn.optimizer", "one of ['adam', 'radam']", p.optimizer)
    _real("pqn.lr", p.lr, 0, 1, True, False)
    _real("pqn.lr_final", p.lr_final, 0, p.lr, False, False)
    _real("pqn.max_grad_norm", p.max_grad_norm, 0, math.inf, True, True)
    _real("pqn.eps_start", p.eps_start, 0, 1, False, False)
    _real("pqn.eps_end", p.eps_end, 0, p.eps_start, False, False)
    _real("pqn.eps_decay_fraction", p.eps_decay_fraction, 0, 1, True, False)
    if cfg.algorithm == "pqn" and cfg.run.chunk_steps % p.rollout_steps:
        _fail("run.chunk_steps", f"a multiple of pqn.rollout_steps = {p.rollout_steps} (a chunk is whole rollouts)",
              cfg.run.chunk_steps)
