"""The `dcacc` follower law's own stage (world.md §17): CACC on the messages, degrading gracefully to ACC on each
follower's own measurement of its predecessor (`lfjax.env.sensing`) when the leader's messages go stale, in the
spirit of Ploeg et al.'s dCACC; and the unfolding hold at the start.

Per follower, every step:
- it measures its predecessor and keeps the measured positions as a breadcrumb trail (its footsteps);
- its link to the leader is stale once the newest message is older than the channel's largest delay plus
  `dcacc_stale_steps`; an ACC weight w moves towards 1 while stale and back towards 0 once messages return, by
  at most `dcacc_blend_rate` a step (a smooth hand-over both ways);
- its target blends the CACC target on the leader's path (weight 1 − w) with the ACC target, the point `d_des`
  behind its predecessor's newest measured position along those footsteps (weight w); the feed-forward speed
  blends the leader's estimated speed with the predecessor's measured one; the gap law takes the measured gap
  and speed whenever there is a measurement, the dead-reckoned message otherwise;
- it holds still until the gap ahead has opened to `d_des + start_release_gap` once (a platoon at a green
  light), so the folded start chain unfolds one robot at a time.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from flax import struct

from lfjax.env import faults as flt
from lfjax.env import follower as fol
from lfjax.env import sensing
from lfjax.env.config import TRAIL_SPACING, EnvConfig


@struct.dataclass
class SensingState:
    """What each of the N followers keeps of its predecessor under `dcacc`."""

    trail: jax.Array  # [N, K, 2] the predecessor's measured positions, newest first (its footsteps)
    last: jax.Array  # [N, 2] the newest measured position
    last_step: jax.Array  # [N] int32 the step it was measured
    speed: jax.Array  # [N] the predecessor's speed from the measurements, m/s
    weight: jax.Array  # [N] the ACC weight w: 0 on the messages, 1 on the sensor alone
    released: jax.Array  # [N] bool: the gap ahead has opened since the start
    valid: jax.Array  # [N] bool: this step's measurement exists


class Feed(NamedTuple):
    """What `fol.cacc_command` takes besides the errors, per follower."""

    reference_speed: jax.Array  # [N]
    predecessor: jax.Array  # [N, 3]
    predecessor_speed: jax.Array  # [N]


def footsteps(cfg: EnvConfig) -> int:
    """Breadcrumbs K of a follower's measured footsteps: the leader topology's trail length, or (predecessor
    topology, which keeps no trail) enough to cover d_des."""
    return cfg.trail_length or int(1 / TRAIL_SPACING) + 2


def start(cfg: EnvConfig, leader: jax.Array, followers: jax.Array) -> SensingState:
    """At reset: the footsteps run from each predecessor's start position through the follower's own (so the
    ACC target is where the follower stands), nothing is stale, nobody is released."""
    ahead = sensing.predecessors(leader, followers)  # [N, 3]
    at = TRAIL_SPACING * cfg.d_des * jnp.arange(1, footsteps(cfg) + 1, dtype=jnp.float32)  # [K]
    line = jnp.stack([ahead[:, :2], followers[:, :2]], 1)  # [N, 2, 2]
    trail = jax.vmap(lambda pts: jax.vmap(fol.point_along_path, in_axes=(None, 0))(pts, at))(line)  # [N, K, 2]
    n = cfg.num_followers
    return SensingState(trail=trail, last=ahead[:, :2], last_step=jnp.zeros((n,), jnp.int32),
                        speed=jnp.zeros((n,), jnp.float32), weight=jnp.zeros((n,), jnp.float32),
                        released=jnp.zeros((n,), bool), valid=jnp.ones((n,), bool))


def step(cfg: EnvConfig, s: SensingState, key: jax.Array, leader: jax.Array, followers: jax.Array,
         segments: jax.Array, faults: flt.FaultParams | None, t: jax.Array, stale: jax.Array, live: jax.Array,
         t_cacc: jax.Array,
         v_reference: jax.Array, predecessor_estimate: jax.Array, v_predecessor: jax.Array
         ) -> tuple[SensingState, jax.Array, Feed]:
    """One step from the poses of s_{t−1} → (the new state, the targets [N, 2], the law's feed). `stale` [N]
    bool: each follower's leader link is stale; `live` [N] bool: it has delivered a message sent after the start
    (then the CACC target moves with the leader and the follower need not hold); `t_cacc` [N, 2] the CACC
    targets; the message estimates of the
    leader's speed [N] and of each predecessor's pose [N, 3] and speed [N]."""
    m = sensing.measure(followers, sensing.predecessors(leader, followers), segments, cfg.max_range, cfg.sense_fov)
    if faults is not None:
        m = sensing.corrupt(key, m, faults, cfg.max_range)
    seen = sensing.position(followers, m)  # [N, 2]
    span = jnp.maximum(t - s.last_step, 1).astype(jnp.float32) * cfg.dt
    moved = seen - s.last
    inst = jnp.sqrt(moved[:, 0] ** 2 + moved[:, 1] ** 2) / span
    speed = jnp.where(m.valid, 0.5 * s.speed + 0.5 * inst, s.speed)
    last = jnp.where(m.valid[:, None], seen, s.last)
    pushed = jax.vmap(fol.trail_push, in_axes=(0, 0, None))(s.trail, seen, TRAIL_SPACING * cfg.d_des)
    trail = jnp.where(m.valid[:, None, None], pushed, s.trail)
    weight = s.weight + jnp.clip(stale.astype(jnp.float32) - s.weight, -cfg.dcacc_blend_rate, cfg.dcacc_blend_rate)
    paths = jnp.concatenate([last[:, None], trail], 1)  # [N, K + 1, 2]
    t_acc = jax.vmap(fol.point_along_path, in_axes=(0, None))(paths, cfg.d_des - cfg.dcacc_lookahead)  # [N, 2]
    targets = (1.0 - weight)[:, None] * t_cacc + weight[:, None] * t_acc
    rel = predecessor_estimate[:, :2] - followers[:, :2]
    gap = jnp.where(m.valid, m.range, jnp.sqrt(rel[:, 0] ** 2 + rel[:, 1] ** 2))
    released = s.released | (gap > cfg.d_des + cfg.start_release_gap) | live
    predecessor = jnp.where(m.valid[:, None], jnp.concatenate([seen, predecessor_estimate[:, 2:]], -1),
                            predecessor_estimate)
    feed = Feed((1.0 - weight) * v_reference + weight * speed, predecessor,
                jnp.where(m.valid, speed, v_predecessor))
    new = SensingState(trail=trail, last=last, last_step=jnp.where(m.valid, t, s.last_step), speed=speed,
                       weight=weight, released=released, valid=m.valid)
    return new, targets, feed
