"""Evaluation: many greedy episodes vmapped in one compiled rollout → metrics with 95% intervals.

    metrics = lfjax.evaluate(policy, "hard", num_episodes=500, key=jax.random.PRNGKey(0))

`policy` is anything with the policy interface: an object with `act(obs) -> [B]` (a learned policy) or a
privileged controller with `act_with_state(obs, env_state, params, key) -> [B]`; `frame_stack` and
`actions` attributes are read when present. `params` is an `EnvParams` (a fixed geometry; each episode
gets the world.md §12 start jitter) or a geometry name (`easy|medium|hard|generalization`; generalization draws
a fresh full-strength randomised geometry per episode from the key).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lfjax.env import geometry as geo
from lfjax.env.actions import ACTION_TABLES, golden_ratio_actions, uniform_actions
from lfjax.env.config import EnvConfig
from lfjax.env.dynamics import DynamicsConfig, preset
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.faults import FaultConfig, FaultParams
from lfjax.env.outcome import COLLISION_FOLLOWER, COLLISION_LEADER, COLLISION_ROBOTS, SUCCESS, TIMEOUT
from lfjax.env.params import EnvParams, as_arrays
from lfjax.env.world import world_distribution
from lfjax.env.wrappers import FrameStack
from lfjax.policy import Policy

EVAL_KEY = 20_240_601  # the default fixed evaluation key (the test set)
VALIDATION_KEY = 7_001  # a different fixed key for choosing among policies (scripts/select_policy.py)
CLEAN_TEST_KEY = 31_337_2026  # used for nothing but the README's headline rows (never for choosing a config)
# The project's one definition of "solved": greedy success ≥ SOLVED_SUCCESS on Hard and on fresh geometries,
# SOLVED_EPISODES episodes each, under the evaluation key.
SOLVED_SUCCESS = 0.99
SOLVED_EPISODES = 500
SOLVED_GEOMETRIES = geo.SOLVED_GEOMETRIES


def is_solved(success: dict[str, float]) -> bool:
    """Whether greedy success rates by geometry name meet the definition of solved (both geometries ≥ 99%)."""
    return all(success[g] >= SOLVED_SUCCESS for g in SOLVED_GEOMETRIES)


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95% Wilson score interval for a binomial rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


episode_distribution = world_distribution  # an evaluation setting's episodes (`lfjax.env.world`)


def _action_table_name(policy: Any) -> str:
    actions = getattr(policy, "actions", None)
    if actions is None:
        return "golden_ratio"
    for name, fn in (("golden_ratio", golden_ratio_actions), ("uniform", uniform_actions)):
        table = fn()
        if actions.shape == table.shape and bool(jnp.allclose(actions, table)):
            return name
    raise ValueError(f"policy.actions matches none of the action tables {sorted(ACTION_TABLES)}")


def _policy_program(policy: Any) -> tuple[Any, Callable, Any]:
    """(cache key, act(policy_params, obs, env_state, params, key) -> [B], policy_params) for a policy.

    A learned `Policy` is keyed by its network's shape and passes its parameters as an argument, so every
    policy of one architecture shares one compiled rollout. Anything else (controllers, custom objects) is
    keyed by the object itself (the cache holds it, so the key stays unique)."""
    if isinstance(policy, Policy):
        net = policy.network
        return (("q_network", net), lambda p, obs, state, params, k: jnp.argmax(net.apply(p, obs), -1).astype(jnp.int32),
                policy.params)
    if bool(getattr(policy, "privileged", False)):
        return ("object", policy), lambda p, obs, state, params, k: policy.act_with_state(obs, state.inner, params, k), None
    return ("object", policy), lambda p, obs, state, params, k: policy.act(obs), None


_TRACES = [0]  # how many rollout programs have been traced (the compile-cache test reads it)


@functools.lru_cache(maxsize=32)
def _compiled_rollout(policy_key: Any, act: Callable, frame_stack: int, env_config: EnvConfig, num_episodes: int,
                      record_steps: int = 0) -> Callable:
    """One jitted rollout per (policy architecture, frame stack, env config, episode count); the policy's
    parameters, the geometry distribution and the keys are its arguments. `act` rides along uncompared:
    within one key every `act` computes the same function of its arguments.

    `record_steps` > 0 records: exactly that many steps run (a scan, not a while-loop, so the trace has one
    shape) and the result adds "states", the bare env's state before the first step and after each (leaves
    [record_steps + 1, n, ...]), and "actions" [record_steps, n]. The per-episode values are the same as the
    while-loop's: a step after an episode's end changes none of them."""
    del policy_key  # only the cache compares it
    with jax.ensure_compile_time_eval():  # the env's constant tables stay concrete if called under a trace
        env = FrameStack(LeaderFollowerEnv(env_config), frame_stack)
    n = num_episodes

    @jax.jit
    def run(policy_params, dist, geo_key, act_key):
        _TRACES[0] += 1  # runs at trace time only
        params = jax.vmap(dist.sample)(jax.random.split(geo_key, n))
        state = jax.vmap(env.reset)(jax.random.split(geo_key, n), params)
        carry0 = _start_tally(state, act_key, n, env_config.num_followers)

        def cond(c):
            return (c["t"] < env_config.max_steps) & ~jnp.all(c["done"])

        def advance(c):
            return _advance(env, act, policy_params, params, c)

        keep = ("outcome", "steps", "final_distance", "ret", "spacing_sq", "spacing_max", "follower_collided")
        if not record_steps:
            c = jax.lax.while_loop(cond, lambda c: advance(c)[0], carry0)
            return {k: c[k] for k in keep} | {"params": params}

        def record(c, _):
            c, a = advance(c)
            return c, (c["state"].inner, a)

        c, (states, actions) = jax.lax.scan(record, carry0, length=record_steps)
        states = jax.tree_util.tree_map(lambda s0, s: jnp.concatenate([s0[None], s]), state.inner, states)
        return {k: c[k] for k in keep} | {"params": params, "states": states, "actions": actions}

    return run


def _start_tally(state: Any, act_key: jax.Array, n: int, num_followers: int) -> dict:
    """The rollout's loop carry at reset: the n envs' state, the step, the key and each episode's tallies."""
    return dict(
        state=state, t=jnp.zeros((), jnp.int32), key=act_key,
        done=jnp.zeros((n,), bool), outcome=jnp.zeros((n,), jnp.int32),
        steps=jnp.zeros((n,), jnp.int32), final_distance=state.info["goal_distance"],
        ret=jnp.zeros((n,), jnp.float32),
        spacing_sq=jnp.zeros((n, num_followers), jnp.float32),  # Σ_t e_i(t)² per episode
        spacing_max=jnp.zeros((n, num_followers), jnp.float32),
        follower_collided=jnp.zeros((n, num_followers), bool),
    )


def _advance(env: FrameStack, act: Callable, policy_params: Any, params: EnvParams, c: dict
             ) -> tuple[dict, jax.Array]:
    """One greedy step of every env; an episode's tallies stop at its end → (carry, actions [n])."""
    n = c["done"].shape[0]
    k, k_act = jax.random.split(c["key"])
    a = act(policy_params, c["state"].obs, c["state"], params, k_act)
    # One env key per episode (the channel's draws, the faults); the shared k stays the act/loop stream.
    s = jax.vmap(env.step)(jax.random.split(k, n), c["state"], a, params)
    live = ~c["done"]
    ended = live & (s.terminated | s.truncated)
    e = s.info["spacing_error"]  # [n, N]
    return dict(
        state=s, t=c["t"] + 1, key=k, done=c["done"] | ended,
        outcome=jnp.where(ended, s.info["outcome"], c["outcome"]),
        steps=c["steps"] + live.astype(jnp.int32),
        final_distance=jnp.where(live, s.info["goal_distance"], c["final_distance"]),
        ret=c["ret"] + jnp.where(live, s.reward, 0.0),
        spacing_sq=c["spacing_sq"] + jnp.where(live[:, None], e * e, 0.0),
        spacing_max=jnp.maximum(c["spacing_max"], jnp.where(live[:, None], e, 0.0)),
        follower_collided=jnp.where(ended[:, None], s.info["follower_collided"], c["follower_collided"]),
    ), a


class _Uncompared:
    """Wraps a callable so that the cache key ignores it (equal to any other `_Uncompared`)."""

    def __init__(self, fn: Callable):
        self.fn = fn

    def __call__(self, *args):
        return self.fn(*args)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Uncompared)

    def __hash__(self) -> int:
        return 0


def rollout_episodes(
    policy: Any, dist: geo.GeometryDistribution, num_episodes: int, key: jax.Array, env_config: EnvConfig
) -> dict[str, jax.Array]:
    """Run `num_episodes` episodes to their end in one compiled while-loop → per-episode arrays. The program
    is compiled once per policy architecture, env config and episode count, then reused."""
    frame_stack = int(getattr(policy, "frame_stack", 1))
    policy_key, act, policy_params = _policy_program(policy)
    run = _compiled_rollout(policy_key, _Uncompared(act), frame_stack, env_config, num_episodes)
    geo_key, act_key = jax.random.split(key)
    return run(policy_params, dist, geo_key, act_key)


@struct.dataclass
class _Exactly:
    """A geometry distribution of one geometry, with no start jitter: every episode on exactly `params`."""

    params: EnvParams

    def sample(self, key: jax.Array) -> EnvParams:
        del key
        return self.params


def record_episode(policy: Any, params: EnvParams, key: jax.Array | None = None,
                   env_config: EnvConfig | None = None, num_steps: int | None = None) -> dict[str, Any]:
    """One episode of `policy` on exactly `params` (no start jitter: the geometry as given), every step kept.

    Returns `rollout_episodes`' per-episode values of that episode as scalars ("outcome", "steps",
    "final_distance", "ret", ...), "states": the bare env's `EnvState` before the first step and after each
    (leaves [num_steps + 1, ...]) and "actions" [num_steps]. `num_steps` (default: the episode limit) steps
    always run; the states after the episode's end (at "steps") are the env stepping on. `env_config`
    (default: the policy's, as in `evaluate`) is used as given. `key` (default PRNGKey(0)) drives the policy,
    the channel, the faults and the dynamics. Compiled once per policy architecture (a controller: per
    object), frame stack, env config and num_steps; the geometry and the key are arguments."""
    if env_config is None:
        env_config = getattr(policy, "env_config", None) or EnvConfig(action_table=_action_table_name(policy))
    n = env_config.max_steps if num_steps is None else int(num_steps)
    if n < 1:
        raise ValueError(f"num_steps must be an int in [1, inf), got {num_steps!r}")
    policy_key, act, policy_params = _policy_program(policy)
    run = _compiled_rollout(policy_key, _Uncompared(act), int(getattr(policy, "frame_stack", 1)), env_config, 1, n)
    geo_key, act_key = jax.random.split(jax.random.PRNGKey(0) if key is None else key)
    out = run(policy_params, _Exactly(as_arrays(params)), geo_key, act_key)
    first = lambda tree: jax.tree_util.tree_map(lambda x: x[0], tree)  # noqa: E731  (the one episode)
    per_step = lambda tree: jax.tree_util.tree_map(lambda x: x[:, 0], tree)  # noqa: E731
    return {k: first(v) for k, v in out.items() if k not in ("states", "actions")} | {
        "states": per_step(out["states"]), "actions": per_step(out["actions"])}


@functools.lru_cache(maxsize=16)
def _compiled_batch(policy_key: Any, act: Callable, frame_stack: int, env_config: EnvConfig, num_episodes: int
                    ) -> Callable:
    """`_compiled_rollout` vmapped over the policy parameters (the same episodes for every policy)."""
    run = _compiled_rollout(policy_key, act, frame_stack, env_config, num_episodes)
    return jax.jit(jax.vmap(run, in_axes=(0, None, None, None)))


def _setting(policy: Any, params: EnvParams | str, num_episodes: int, key: jax.Array | None,
             env_config: EnvConfig | None, faults: FaultParams | dict | None,
             dynamics: DynamicsConfig | str | None = None) -> tuple[geo.GeometryDistribution, EnvConfig, jax.Array]:
    """Validated (distribution, env config, key) of an evaluation (see `evaluate`)."""
    if not (isinstance(num_episodes, int) and num_episodes >= 1):
        raise ValueError(f"num_episodes must be an int in [1, inf), got {num_episodes!r}")
    dist = world_distribution(params, faults)  # the levels ride in the traced params: one program for a grid
    if env_config is None:
        env_config = getattr(policy, "env_config", None) or EnvConfig(action_table=_action_table_name(policy))
    env_config = dataclasses.replace(env_config, faults=FaultConfig(enabled=faults is not None),
                                     dynamics=dynamics_config(dynamics))
    key = jax.random.PRNGKey(EVAL_KEY) if key is None else key
    return dist, env_config, key


def dynamics_config(dynamics: DynamicsConfig | str | None) -> DynamicsConfig:
    """The robot dynamics an evaluation runs under: None → none (exact (v, ω)), a `PRESETS` name → that robot
    class, a `DynamicsConfig` → itself."""
    if dynamics is None:
        return DynamicsConfig()
    if isinstance(dynamics, str):
        return preset(dynamics)
    if not isinstance(dynamics, DynamicsConfig):
        raise ValueError(f"dynamics must be None, a preset name or a DynamicsConfig, got {type(dynamics).__name__}")
    return dynamics


def _metrics(res: dict, params: EnvParams | str, env_config: EnvConfig) -> dict[str, Any]:
    out = summarize(np.asarray(res["outcome"]), np.asarray(res["steps"]), np.asarray(res["final_distance"]),
                    env_config.dt)
    out["return_mean"] = float(np.mean(res["ret"]))
    out.update(formation_metrics(np.asarray(res["outcome"]), np.asarray(res["steps"]), np.asarray(res["spacing_sq"]),
                                 np.asarray(res["spacing_max"]), np.asarray(res["follower_collided"])))
    # In platoon mode an episode succeeds when the last robot is out, so its time to goal is that time.
    out["time_to_last_out_mean"] = out["time_to_goal_mean"] if env_config.success_mode == "platoon" else None
    out["geometry"] = params if isinstance(params, str) else "fixed"
    return out


def summarize(outcome: np.ndarray, steps: np.ndarray, final_distance: np.ndarray, dt: float) -> dict[str, Any]:
    """Rates (with Wilson intervals), time to goal over successes and final distance."""
    n = int(outcome.shape[0])
    out: dict[str, Any] = {"num_episodes": n}
    for name, code in (("success", SUCCESS), ("timeout", TIMEOUT), ("collision_leader", COLLISION_LEADER),
                       ("collision_follower", COLLISION_FOLLOWER), ("collision_robots", COLLISION_ROBOTS)):
        k = int(np.sum(outcome == code))
        out[f"{name}_rate"] = k / n
        out[f"{name}_ci95"] = list(wilson_interval(k, n))
    k_coll = int(np.sum(np.isin(outcome, [COLLISION_LEADER, COLLISION_FOLLOWER, COLLISION_ROBOTS])))
    out["collision_rate"] = k_coll / n
    out["collision_ci95"] = list(wilson_interval(k_coll, n))
    t_goal = steps[outcome == SUCCESS] * dt
    out["time_to_goal_mean"] = float(np.mean(t_goal)) if t_goal.size else None
    out["time_to_goal_std"] = float(np.std(t_goal)) if t_goal.size else None
    out["final_distance_mean"] = float(np.mean(final_distance))
    out["final_distance_std"] = float(np.std(final_distance))
    return out


def formation_metrics(outcome: np.ndarray, steps: np.ndarray, spacing_sq: np.ndarray, spacing_max: np.ndarray,
                      follower_collided: np.ndarray) -> dict[str, Any]:
    """Per-follower formation metrics over E episodes of N followers (world.md §17); arrays [E], [E], [E, N].

    spacing_rmse[i]: sqrt(Σ_episodes Σ_t e_i(t)² / Σ_episodes steps), e_i the distance of follower i to its
    virtual target after each step; spacing_max[i]: the mean over episodes of the episode's max e_i;
    string_gain[i − 2] (i ≥ 2): ‖e_i‖₂ / ‖e_{i−1}‖₂ over all steps of all episodes, string_gain_max its
    maximum down the chain (≤ 1: string-stable; None for N = 1); follower_collision_rate[i]: the share of
    episodes that ended in a collision with follower i involved (a wall, or touching another robot)."""
    total = max(int(np.sum(steps)), 1)
    sq = np.sum(spacing_sq.astype(np.float64), 0)  # [N]
    gains = [float(np.sqrt(sq[i] / sq[i - 1])) if sq[i - 1] > 0 else None for i in range(1, sq.shape[0])]
    ended_in_collision = np.isin(outcome, [COLLISION_LEADER, COLLISION_FOLLOWER, COLLISION_ROBOTS])[:, None]
    finite = [g for g in gains if g is not None]
    return {
        "num_followers": int(sq.shape[0]),
        "spacing_rmse": np.sqrt(sq / total).tolist(),
        "spacing_max": np.mean(spacing_max.astype(np.float64), 0).tolist(),
        "string_gain": gains,
        "string_gain_max": max(finite) if finite else None,
        "follower_collision_rate": np.mean(follower_collided & ended_in_collision, 0).tolist(),
    }


def evaluate(
    policy: Any,
    params: EnvParams | str = "hard",
    num_episodes: int = 500,
    key: jax.Array | None = None,
    env_config: EnvConfig | None = None,
    faults: FaultParams | dict | None = None,
    dynamics: DynamicsConfig | str | None = None,
) -> dict[str, Any]:
    """Greedy evaluation of `policy` on a fixed geometry or a named setting → metrics dict (world.md §12).

    `faults` (a `FaultParams` or a mapping of its levels, e.g. `{"lidar_noise": 0.05}`) runs every episode at
    exactly those sensor/actuation fault levels (world.md §16); None evaluates the nominal world, also for a
    policy trained with randomised faults. `dynamics` (a preset name of `lfjax.env.dynamics.PRESETS` such as
    "sluggish", or a `DynamicsConfig`) gives every robot those dynamics (world.md §18); None: exact (v, ω),
    also for a policy trained with dynamics."""
    dist, env_config, key = _setting(policy, params, num_episodes, key, env_config, faults, dynamics)
    res = jax.device_get(rollout_episodes(policy, dist, num_episodes, key, env_config))
    return _metrics(res, params, env_config)


def evaluate_many(
    policies: list[Policy],
    params: EnvParams | str = "hard",
    num_episodes: int = 500,
    key: jax.Array | None = None,
    *,
    faults: FaultParams | dict | None = None,
    dynamics: DynamicsConfig | str | None = None,
) -> list[dict[str, Any]]:
    """`evaluate` for several learned policies of one architecture (seeds, snapshots) on the same episodes, in
    one compiled program vmapped over their parameters → one metrics dict per policy. The arguments are
    `evaluate`'s; the env config is the policies' own (they share one), and faults and dynamics are named."""
    if not policies or not all(isinstance(p, Policy) for p in policies):
        raise ValueError("evaluate_many needs a non-empty list of Policy objects")
    ref = policies[0]
    nominal = lambda p: dataclasses.replace(p.env_config, faults=FaultConfig(), dynamics=DynamicsConfig())  # noqa: E731
    if any(p.network != ref.network or p.frame_stack != ref.frame_stack or nominal(p) != nominal(ref)
           for p in policies):
        raise ValueError("evaluate_many needs policies of one architecture (network, frame_stack, env config)")
    dist, env_config, key = _setting(ref, params, num_episodes, key, None, faults, dynamics)
    policy_key, act, _ = _policy_program(ref)
    run = _compiled_batch(policy_key, _Uncompared(act), ref.frame_stack, env_config, num_episodes)
    stacked = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *[p.params for p in policies])
    geo_key, act_key = jax.random.split(key)
    res = jax.device_get(run(stacked, dist, geo_key, act_key))
    return [_metrics({k: np.ascontiguousarray(v[i]) for k, v in res.items() if k != "params"}, params, env_config)
            for i in range(len(policies))]
