"""Functional replay buffers, one interface: `init / add / sample / update_priorities`, state is a pytree.

`PrioritizedReplay` is proportional PER (Schaul et al. 2016): P(i) ∝ p_i with p_i = (|δ_i| + ε)^α, new
transitions at the running max priority, stratified sampling, importance weights (N·P(i))^−β normalised by
their max over the batch. Sampling takes fresh cumulative sums of the priorities (two levels: blocks of ≈√C
slots, then inside the picked blocks) and binary searches every time: nothing is accumulated across updates,
so there is no sum-tree drift, an unfilled slot (priority 0) is never returned and the weights stay finite.
`UniformReplay` shares the state and interface (weights = 1).

Each transition is stored once: the stacked observation [D] and only the newest frame of the next
observation [F]; the next stack is rebuilt as [next_frame, obs[:-F]] (valid across auto-resets because the
stored next frame is the episode's final frame).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class ReplayState:
    obs: jax.Array  # [C, D] stacked observation
    next_frame: jax.Array  # [C, F] newest frame of the next observation
    action: jax.Array  # [C] int32
    reward: jax.Array  # [C]
    discount: jax.Array  # [C] 0 after a terminal transition, 1 otherwise (time-outs bootstrap)
    priority: jax.Array  # [C] p^α, 0 for unfilled slots
    max_priority: jax.Array  # []
    insert_pos: jax.Array  # [] int32
    size: jax.Array  # [] int32


@struct.dataclass
class Batch:
    obs: jax.Array  # [B, D]
    action: jax.Array  # [B]
    reward: jax.Array  # [B]
    discount: jax.Array  # [B]
    next_obs: jax.Array  # [B, D]


def next_obs_from(obs: jax.Array, next_frame: jax.Array) -> jax.Array:
    """Rebuild the stacked next observation: [next_frame, obs without its oldest frame] → [..., D]."""
    f = next_frame.shape[-1]
    return jnp.concatenate([next_frame, obs[..., : obs.shape[-1] - f]], axis=-1)


def _block_size(capacity: int) -> int:
    """The divisor of `capacity` closest to √capacity (the two-level search needs equal blocks)."""
    root = capacity**0.5
    divisors = [d for d in range(1, int(root) + 1) if capacity % d == 0]
    return min(divisors + [capacity // d for d in divisors], key=lambda d: abs(d - root))


class UniformReplay:
    """Uniform replay with the PER interface (priorities are ignored; weights are 1)."""

    prioritized = False

    def __init__(self, capacity: int, obs_dim: int, frame_dim: int):
        self.capacity, self.obs_dim, self.frame_dim = capacity, obs_dim, frame_dim

    def init(self) -> ReplayState:
        c = self.capacity
        return ReplayState(
            obs=jnp.zeros((c, self.obs_dim), jnp.float32), next_frame=jnp.zeros((c, self.frame_dim), jnp.float32),
            action=jnp.zeros((c,), jnp.int32), reward=jnp.zeros((c,), jnp.float32),
            discount=jnp.zeros((c,), jnp.float32), priority=jnp.zeros((c,), jnp.float32),
            max_priority=jnp.ones((), jnp.float32), insert_pos=jnp.zeros((), jnp.int32), size=jnp.zeros((), jnp.int32),
        )

    def add(self, state: ReplayState, obs: jax.Array, next_frame: jax.Array, action: jax.Array, reward: jax.Array,
            discount: jax.Array, valid: jax.Array | bool = True, last: jax.Array | None = None) -> ReplayState:
        """Write n transitions ([n, D], [n, F], [n], [n], [n]) at the ring position, at max priority.
        `valid=False` writes nothing (the scatter drops out-of-range slots, so no buffer is copied). `last`
        (episode ends) is only stored by `NStepReplay`."""
        del last
        n = obs.shape[0]
        valid = jnp.asarray(valid, bool)
        idx = self.write_slots(state, n, valid)  # [n]
        put = lambda buf, x: buf.at[idx].set(x, mode="drop")  # noqa: E731
        n_added = jnp.where(valid, n, 0).astype(jnp.int32)
        return state.replace(
            obs=put(state.obs, obs), next_frame=put(state.next_frame, next_frame),
            action=put(state.action, action.astype(jnp.int32)), reward=put(state.reward, reward),
            discount=put(state.discount, discount),
            priority=put(state.priority, jnp.broadcast_to(state.max_priority, (n,))),
            insert_pos=(state.insert_pos + n_added) % self.capacity,
            size=jnp.minimum(state.size + n_added, self.capacity),
        )

    def write_slots(self, state: ReplayState, n: int, valid: jax.Array | bool = True) -> jax.Array:
        """The ring slots the next `n` added transitions go to → [n]; `capacity` (dropped) when not valid."""
        idx = (state.insert_pos + jnp.arange(n, dtype=jnp.int32)) % self.capacity
        return jnp.where(jnp.asarray(valid, bool), idx, self.capacity)

    def _gather(self, state: ReplayState, idx: jax.Array) -> Batch:
        obs = state.obs[idx]
        return Batch(obs=obs, action=state.action[idx], reward=state.reward[idx], discount=state.discount[idx],
                     next_obs=next_obs_from(obs, state.next_frame[idx]))

    def sample(self, state: ReplayState, key: jax.Array, batch_size: int, beta: jax.Array) -> tuple[jax.Array, Batch, jax.Array]:
        """(indices [B], batch, importance weights [B]) drawn uniformly from the filled slots."""
        del beta
        idx = jax.random.randint(key, (batch_size,), 0, jnp.maximum(state.size, 1), jnp.int32)
        return idx, self._gather(state, idx), jnp.ones((batch_size,), jnp.float32)

    def update_priorities(self, state: ReplayState, idx: jax.Array, td_abs: jax.Array) -> ReplayState:
        del idx, td_abs
        return state


def _first_above(cum: jax.Array, t: jax.Array) -> jax.Array:
    """Index of the first entry of the non-decreasing `cum` [K] that exceeds t (shape of t), i.e. how many
    entries are ≤ t. `compare_all` is one fused comparison; the default binary search is a while loop whose
    per-iteration dispatch cost more than the ≤ 400 comparisons it saves (measured on CPU)."""
    return jnp.searchsorted(cum, t, side="right", method="compare_all")


class PrioritizedReplay(UniformReplay):
    """Proportional PER with stratified sampling over a fresh cumulative sum (drift-free)."""

    prioritized = True

    def __init__(self, capacity: int, obs_dim: int, frame_dim: int, alpha: float = 0.6, eps: float = 1e-6):
        super().__init__(capacity, obs_dim, frame_dim)
        self.alpha, self.eps = alpha, eps
        self.block = _block_size(capacity)

    def sample(self, state: ReplayState, key: jax.Array, batch_size: int, beta: jax.Array) -> tuple[jax.Array, Batch, jax.Array]:
        """Stratified proportional sampling: one draw per equal-mass stratum of the priority mass."""
        u = (jnp.arange(batch_size, dtype=jnp.float32) + jax.random.uniform(key, (batch_size,))) / batch_size
        idx = self._search(state, u)  # [B]
        prio = state.priority[idx]  # [B], > 0
        # w_i = (N·P(i))^−β, normalised by the batch's max. Normalising by the buffer-wide max instead differs
        # only by one scalar per batch (ratios within a batch are the same); a first version did that and Q
        # drifted to ≈690, the cause not isolated (README, "PER and β").
        weights = (jnp.min(prio) / prio) ** beta
        return idx, self._gather(state, idx), weights.astype(jnp.float32)

    def _search(self, state: ReplayState, u: jax.Array) -> jax.Array:
        """Slots holding the fractions u [B] ∈ [0, 1) of the priority mass → [B] int32, each with priority > 0.

        Two levels, both recomputed from the priorities on every call (nothing accumulates, so nothing drifts):
        the [C] priorities viewed as [C/K, K] blocks, K ≈ √C; a cumulative sum over the block sums picks each
        draw's block, a cumulative sum inside only the B picked blocks picks the slot. That reads the buffer
        once (the block sums) instead of a full-length prefix sum."""
        k = self.block
        blocks = state.priority.reshape(-1, k)  # [C/K, K]
        block_cum = jnp.cumsum(jnp.sum(blocks, axis=1))  # [C/K], non-decreasing: priorities are ≥ 0
        target = u * block_cum[-1]  # [B]
        bi = jnp.clip(_first_above(block_cum, target), 0, blocks.shape[0] - 1)  # [B]
        before = jnp.where(bi > 0, block_cum[jnp.maximum(bi - 1, 0)], 0.0)  # [B] mass of the earlier blocks
        inner = jnp.cumsum(blocks[bi], axis=1)  # [B, K]
        # side='right' returns the first slot whose cumulative mass exceeds the target, so its own priority is
        # > 0; the target is kept strictly below the block's own total (rounding differs between the levels).
        rest = jnp.clip(target - before, 0.0, jnp.nextafter(inner[:, -1], 0.0))  # [B]
        j = jax.vmap(_first_above)(inner, rest)  # [B]
        idx = (bi * k + jnp.minimum(j, k - 1)).astype(jnp.int32)
        # Only reachable through rounding at a block edge: fall back to the newest slot (max priority, > 0).
        newest = (state.insert_pos - 1) % self.capacity
        return jnp.where(state.priority[idx] > 0, idx, newest)

    def update_priorities(self, state: ReplayState, idx: jax.Array, td_abs: jax.Array) -> ReplayState:
        """p_i = (|δ_i| + ε)^α for the sampled slots; the running max follows. Slots ≥ capacity are dropped
        (how a gated update writes nothing)."""
        prio = (jnp.abs(td_abs) + self.eps) ** self.alpha
        written = jnp.where(idx < self.capacity, prio, 0.0)
        return state.replace(priority=state.priority.at[idx].set(prio, mode="drop"),
                             max_priority=jnp.maximum(state.max_priority, jnp.max(written)))


@struct.dataclass
class NStepReplayState(ReplayState):
    last: jax.Array  # [C] bool: the transition ended its episode (terminal or time-out)


class NStepReplay:
    """A replay (uniform or PER) with n-step targets; same interface. A sampled transition's return runs over
    the next n − 1 transitions of the same env, cut at its episode's end and at the newest data.

    The learner adds one transition per env per vector step in env order, so env e's next transition sits
    `num_envs` slots later in the ring (also across the wrap-around). The batch's `reward` is the n-step
    return Σ_{k<m} γ^k r_k over the m ≤ n transitions used, `next_obs` the m-th one's next observation and
    `discount` its discount × γ^(m−1), so the one-step target r + γ·d·Q(s') becomes the n-step target.
    Priorities and importance weights are the base replay's. As in Rainbow, the n-step returns of replayed
    (off-policy) data are not importance-corrected."""

    def __init__(self, base: UniformReplay, n: int, num_envs: int, gamma: float):
        self.base, self.n, self.num_envs, self.gamma = base, n, num_envs, gamma
        self.capacity, self.prioritized = base.capacity, base.prioritized

    def init(self) -> NStepReplayState:
        s = self.base.init()
        return NStepReplayState(**{f: getattr(s, f) for f in s.__dataclass_fields__},
                                last=jnp.zeros((self.capacity,), bool))

    def add(self, state: NStepReplayState, obs: jax.Array, next_frame: jax.Array, action: jax.Array,
            reward: jax.Array, discount: jax.Array, valid: jax.Array | bool = True,
            last: jax.Array | None = None) -> NStepReplayState:
        """`base.add` plus `last` [n] bool (the transition ended its episode)."""
        if last is None:
            raise ValueError("NStepReplay.add needs last= (which transitions ended their episode)")
        idx = self.base.write_slots(state, obs.shape[0], valid)  # the slots base.add writes
        new = self.base.add(state, obs, next_frame, action, reward, discount, valid)
        return new.replace(last=state.last.at[idx].set(jnp.asarray(last, bool), mode="drop"))

    def sample(self, state: NStepReplayState, key: jax.Array, batch_size: int, beta: jax.Array
               ) -> tuple[jax.Array, Batch, jax.Array]:
        idx, _, weights = self.base.sample(state, key, batch_size, beta)  # its one-step batch is dead code
        return idx, self._gather(state, idx), weights

    def update_priorities(self, state: NStepReplayState, idx: jax.Array, td_abs: jax.Array) -> NStepReplayState:
        return self.base.update_priorities(state, idx, td_abs)

    def _gather(self, state: NStepReplayState, idx: jax.Array) -> Batch:
        c, e = self.capacity, self.num_envs
        k = jnp.arange(self.n, dtype=jnp.int32)  # [n]
        slots = (idx[:, None] + e * k) % c  # [B, n]: the same env's next n transitions
        newer = (state.insert_pos - 1 - idx) % c  # [B] slots written after idx
        last = state.last[slots].astype(jnp.int32)  # [B, n]
        ended_before = jnp.cumsum(last, axis=1) - last  # [B, n] episode ends among transitions 0..k−1
        use = (e * k <= newer[:, None]) & (ended_before == 0)  # [B, n]; k = 0 always used
        m = jnp.sum(use, axis=1)  # [B] in [1, n]
        powers = self.gamma ** k.astype(jnp.float32)  # [n]
        ret = jnp.sum(jnp.where(use, state.reward[slots] * powers, 0.0), axis=1)  # [B]
        end = jnp.take_along_axis(slots, (m - 1)[:, None], axis=1)[:, 0]  # [B] the last transition used
        return Batch(obs=state.obs[idx], action=state.action[idx], reward=ret,
                     discount=state.discount[end] * powers[m - 1],
                     next_obs=next_obs_from(state.obs[end], state.next_frame[end]))
