"""Validation inside training, for every learner: every `run.validate_every` chunks each member's greedy
policy plays `run.validate_episodes` episodes on each of the solved geometries (Hard and fresh), on the
validation key, and the member's best parameters so far are kept (`ValidationState`, checkpointed with the
carry). A validation passes when both rates reach `run.stop_success` (at least the solved standard, 99%) and,
with `run.confirm_episodes`, a second set of other episodes reaches it too (played only after a pass on the
first: a pass on a lucky draw is not taken). `run.stop_when_solved` freezes a member (its carry's `finished`) at
its first pass; the others train on in the same program.

    v = Validator(config, learner.network)        # one member's pure pieces; the host loop lifts them to [M]
    vstate = v.init(params)                       # best = the initial parameters, success −1
    vstate, stop = v.step((vstate, params, chunk, progress, member))   # validate, keep the best, stop if solved

The validation episodes are the same at every validation (a fixed validation set: two validations of one
member differ only by its parameters), drawn from `lfjax.evaluation.VALIDATION_KEY` (never the evaluation key
or the clean key; `validation_keys`). "Best" is a pass before any validation that did not pass, then the
highest lowest-geometry success on the first set, ties broken by the higher mean, then by the earlier
validation. Every choice is made on device with `jnp.where`, so a kept
parameter is a bit-exact copy and a resume is bit-identical.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lfjax import distributed
from lfjax.batch import over_seeds, place
from lfjax.config import TrainConfig
from lfjax.env.dynamics import DynamicsConfig
from lfjax.env.faults import FaultConfig
from lfjax.env.outcome import SUCCESS
from lfjax.env.world import world_distribution
from lfjax.evaluation.evaluator import SOLVED_GEOMETRIES, SOLVED_SUCCESS, VALIDATION_KEY, _compiled_rollout, _Uncompared

VALIDATION_FIELDS = tuple(f"val_{g}" for g in SOLVED_GEOMETRIES)  # the log's per-geometry validation success


@struct.dataclass
class ValidationState:
    """One member's validation record (every leaf gains a leading [M] member axis in a run)."""

    best_params: Any  # the parameters of the best validation so far (the initial ones before any)
    best_success: jax.Array  # [G] float32 success per solved geometry at the best; -1 before any validation
    best_passed: jax.Array  # [] bool: the best validation passed (confirmed, with run.confirm_episodes)
    best_chunk: jax.Array  # [] int32 chunk of the best validation (0: none yet)
    best_progress: jax.Array  # [] int32 the learner's budget metric (env steps, episodes) at the best
    last_success: jax.Array  # [G] float32 at the latest validation
    solved: jax.Array  # [] bool: some validation passed (run.stop_success on every geometry, confirmed)
    solved_chunk: jax.Array  # [] int32 the first such chunk (0: not solved)
    solved_progress: jax.Array  # [] int32 the budget metric then
    count: jax.Array  # [] int32 validations so far


def validation_keys(num_sets: int = len(SOLVED_GEOMETRIES)) -> list[jax.Array]:
    """The keys of the validation episodes: `VALIDATION_KEY` folded by 0..n−1 (the validation set: one per solved
    geometry; the next as many: the confirmation set)."""
    root = jax.random.PRNGKey(VALIDATION_KEY)
    return [jax.random.fold_in(root, i) for i in range(num_sets)]


def better(success: jax.Array, passed: jax.Array, best: jax.Array, best_passed: jax.Array) -> jax.Array:
    """Whether a validation (success [G], passed []) beats the best (best [G], best_passed []): a pass beats no
    pass; then a higher minimum; then, at the same minimum, a higher mean."""
    lo, best_lo = jnp.min(success), jnp.min(best)
    by_rates = (lo > best_lo) | ((lo == best_lo) & (jnp.mean(success) > jnp.mean(best)))
    return (passed & ~best_passed) | ((passed == best_passed) & by_rates)


def record(state: ValidationState, params: Any, success: jax.Array, chunk: jax.Array, progress: jax.Array,
           passed: jax.Array | None = None) -> ValidationState:
    """`state` after a validation of `params` with success [G] at `chunk` / `progress` (one member). `passed`: it
    meets the solved standard (every rate ≥ `run.stop_success`, confirmed on a second set where one is played);
    None: every rate ≥ 99%."""
    solved_now = jnp.all(success >= SOLVED_SUCCESS) if passed is None else passed
    take = better(success, solved_now, state.best_success, state.best_passed)
    first = solved_now & ~state.solved
    pick = lambda new, old: jnp.where(take, new, old)  # noqa: E731
    return ValidationState(
        best_params=jax.tree_util.tree_map(pick, params, state.best_params),
        best_success=pick(success, state.best_success), best_passed=pick(solved_now, state.best_passed),
        best_chunk=pick(chunk, state.best_chunk),
        best_progress=pick(progress, state.best_progress), last_success=success,
        solved=state.solved | solved_now, solved_chunk=jnp.where(first, chunk, state.solved_chunk),
        solved_progress=jnp.where(first, progress, state.solved_progress), count=state.count + 1)


def init_state(params: Any, num_geometries: int = len(SOLVED_GEOMETRIES)) -> ValidationState:
    """One member's record before any validation: best = `params` (copied), success −1."""
    zero = jnp.zeros((), jnp.int32)
    return ValidationState(best_params=jax.tree_util.tree_map(jnp.copy, params),
                           best_success=-jnp.ones((num_geometries,), jnp.float32),
                           best_passed=jnp.zeros((), bool), best_chunk=zero,
                           best_progress=zero, last_success=-jnp.ones((num_geometries,), jnp.float32),
                           solved=jnp.zeros((), bool), solved_chunk=zero, solved_progress=zero, count=zero)


class Validator:
    """The pure per-member pieces of a run's validation (the host loop lifts them to the [M] member axis and
    compiles them once, as it does a learner's `init` and `chunk`)."""

    def __init__(self, config: TrainConfig, network: Any):
        self.config = config
        env_config = dataclasses.replace(config.env, faults=FaultConfig(), dynamics=DynamicsConfig())  # nominal
        act = lambda p, obs, state, params, k: jnp.argmax(network.apply(p, obs), -1).astype(jnp.int32)  # noqa: E731
        rollout = lambda n: _compiled_rollout(("q_network", network), _Uncompared(act), config.frame_stack,  # noqa: E731
                                              env_config, n)
        self._rollout = rollout(config.run.validate_episodes)
        self._confirm = rollout(config.run.confirm_episodes) if config.run.confirm_episodes else None
        # The training channel's draws, when it randomises them (a platoon leader is validated over its sizes and
        # channels); else each geometry's own channel.
        channel = config.channel.distribution(config.env.tau_delay)
        self._dists = [world_distribution(g, channel=channel) for g in SOLVED_GEOMETRIES]
        g = len(SOLVED_GEOMETRIES)
        keys = [tuple(jax.random.split(k)) for k in validation_keys(2 * g)]  # (geometry, act) keys, as evaluate
        self._keys, self._confirm_keys = keys[:g], keys[g:]  # the validation set, the confirmation set

    def init(self, params: Any) -> ValidationState:
        """One member's record before any validation."""
        return init_state(params, len(SOLVED_GEOMETRIES))

    def success(self, params: Any, chunk: jax.Array, member: jax.Array) -> jax.Array:
        """Greedy success [G] of one member's `params` on each solved geometry's validation episodes. `chunk` and
        `member` (its row in the run) do not enter it: they let a test script a validation history."""
        del chunk, member
        return self._rates(self._rollout, self._keys, params)

    def confirmation(self, params: Any, chunk: jax.Array, member: jax.Array) -> jax.Array:
        """Greedy success [G] on the confirmation set (`run.confirm_episodes` other episodes per geometry), played
        only after a validation passed. `chunk` and `member` as in `success`."""
        del chunk, member
        return self._rates(self._confirm, self._confirm_keys, params)

    def _rates(self, rollout: Any, keys: list, params: Any) -> jax.Array:
        rates = []
        for dist, (k_geo, k_act) in zip(self._dists, keys):
            out = rollout(params, dist, k_geo, k_act)
            rates.append(jnp.mean((out["outcome"] == SUCCESS).astype(jnp.float32)))
        return jnp.stack(rates)  # [G]

    def step(self, args: tuple) -> tuple[ValidationState, jax.Array]:
        """(state, params, chunk [], progress [], member []) of one member → (state after validating `params`,
        stop []): stop is a member that has met the solved standard, when `run.stop_when_solved`."""
        state, params, chunk, progress, member = args
        threshold = self.config.run.stop_success
        screen = self.success(params, chunk, member)  # [G]
        passed = jnp.all(screen >= threshold)
        if self._confirm is not None:  # a pass on the validation set is confirmed on episodes it has not seen
            confirm = jax.lax.cond(passed, lambda: self.confirmation(params, chunk, member),
                                   lambda: jnp.zeros_like(screen))
            passed = passed & jnp.all(confirm >= threshold)
        state = record(state, params, screen, chunk, progress, passed)
        return state, state.solved & jnp.bool_(self.config.run.stop_when_solved)


@dataclasses.dataclass(frozen=True)
class Programs:
    """A run's compiled validation over its [M] members."""

    init: Any  # params [M, ...] → ValidationState [M]
    step: Any  # (state, (params, chunk, progress, member: [M] each)) → (state, stop [M]); the state is donated
    freeze: Any  # (finished [M], stop [M]) → finished [M]


@functools.lru_cache(maxsize=8)
def programs(config: TrainConfig, network: Any, num_members: int, sharding: Any) -> Programs:
    """The validation programs of `num_members` members, built once per process and (config, network, count)."""
    v = Validator(config, network)
    lifted = over_seeds(v.step, num_members)
    return Programs(
        init=jax.jit(over_seeds(v.init, num_members), out_shardings=sharding),
        step=jax.jit(lambda state, rest: lifted((state, *rest)), donate_argnums=0, out_shardings=(sharding, sharding)),
        freeze=jax.jit(lambda finished, stop: finished | stop, out_shardings=sharding))


def validate(progs: Programs, budget_metric: str, carry: Any, state: ValidationState, chunk: int, sharding: Any
             ) -> tuple[Any, ValidationState, dict]:
    """Validate every member after `chunk`, keep each one's best, freeze the solved ones (`run.stop_when_solved`)
    → (carry, validation state, the log's validation fields, [M] each)."""
    progress = getattr(carry, budget_metric)  # [M] env steps or episodes
    n = progress.shape[0]
    chunks, member = place(np.full(n, chunk, np.int32), sharding), place(np.arange(n, dtype=np.int32), sharding)
    state, stop = progs.step(state, (carry.train.params, chunks, progress.astype(jnp.int32), member))
    carry = carry.replace(finished=progs.freeze(carry.finished, stop))
    got = jax.device_get(distributed.gather({"last": state.last_success, "best": state.best_success,
                                             "solved": state.solved, "stop": stop}))
    val = {name: got["last"][:, g] for g, name in enumerate(VALIDATION_FIELDS)}
    return carry, state, {**val, "val_best": np.min(got["best"], axis=1), "val_solved": got["solved"],
                          "val_stop": got["stop"]}


def due(config: TrainConfig, chunk: int, all_finished: bool, training_success: Any) -> bool:
    """Whether the host loop validates after `chunk`: every `run.validate_every` chunks once some member's
    running training success ([M]) reaches `run.validate_min_success` (before, a validation would find nothing
    and cost the most: unsolved episodes run to their time limit), and always at the end."""
    run = config.run
    if not run.validate_every:
        return False
    return all_finished or (chunk % run.validate_every == 0
                            and bool(np.max(training_success) >= run.validate_min_success))


def summary(state: ValidationState, i: int, config: TrainConfig, budget_metric: str, log: list[dict]) -> dict:
    """Member i's validation record for its summary.json; wall times read from its log lines."""

    wall = {r["chunk"]: r.get("wall_s") for r in log}
    rates = lambda x: {g: float(v) for g, v in zip(SOLVED_GEOMETRIES, np.asarray(x)[i])}  # noqa: E731
    best_chunk, solved_chunk = int(state.best_chunk[i]), int(state.solved_chunk[i])
    out = {"every_chunks": config.run.validate_every, "episodes": config.run.validate_episodes,
           "confirm_episodes": config.run.confirm_episodes, "stop_success": config.run.stop_success,
           "key": VALIDATION_KEY, "geometries": list(SOLVED_GEOMETRIES), "validations": int(state.count[i]),
           "best": {"chunk": best_chunk, budget_metric: int(state.best_progress[i]), "wall_s": wall.get(best_chunk),
                    "passed": bool(state.best_passed[i]),
                    "success": rates(state.best_success)},
           "last": {"success": rates(state.last_success)},
           "solved": None, "stop_when_solved": config.run.stop_when_solved}
    if bool(state.solved[i]):
        out["solved"] = {"chunk": solved_chunk, budget_metric: int(state.solved_progress[i]),
                         "wall_s": wall.get(solved_chunk)}
    return out


__all__ = ["VALIDATION_FIELDS", "Programs", "ValidationState", "Validator", "better", "due", "init_state", "programs",
           "record", "summary", "validate", "validation_keys"]
