"""The platoon's chain (world.md §17): the followers' start poses, what each link carries, and where each
follower's virtual target lies under the `predecessor` or the `leader` topology."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lfjax.env import follower as fol
from lfjax.env import geometry as geo
from lfjax.env.config import COOPERATIVE_LAWS, TRAIL_SPACING, EnvConfig

START_WALL_MARGIN = 0.5  # m, a folded start chain turns this far from the side wall (world.md §17)


def start_chain(cfg: EnvConfig, leader: jax.Array, present: jax.Array | None = None) -> jax.Array:
    """The followers' start poses [N, 3] behind the leader pose [3] (world.md §17).

    Follower 1 sits d_des behind the leader along its heading (world.md §2). Two in a straight line do not
    fit below the inner wall, so the chain folds: from follower 1 it runs along the row y = y_1 towards the
    side wall with more room, each d_des from the last, turns up one row (d_des) START_WALL_MARGIN from that
    wall, and runs back. Each follower k < N faces the one in front from its successor's side (so the one
    behind sits exactly d_des behind it along its heading, eq. 4's target); the last faces its predecessor.
    With `present` [N] (a per-episode platoon size) the last present follower is the last: the first k
    followers start where a k-follower chain starts."""
    first = leader - jnp.stack([cfg.d_des * jnp.cos(leader[2]), cfg.d_des * jnp.sin(leader[2]), 0.0])  # [3]
    n = cfg.num_followers
    if n == 1:
        return first[None]
    d = cfg.d_des
    sx = jnp.where(first[0] <= geo.WORLD_SIZE / 2, 1.0, -1.0)
    room = jnp.where(sx > 0, geo.WORLD_SIZE - START_WALL_MARGIN - first[0], first[0] - START_WALL_MARGIN)
    n1 = jnp.floor(room / d)  # links that fit along the first row
    j = jnp.arange(1, n, dtype=jnp.float32)  # [N-1] links behind follower 1
    along = jnp.where(j <= n1, j, jnp.where(j == n1 + 1, n1, 2 * n1 + 1 - j))
    up = (j > n1).astype(jnp.float32)
    pts = jnp.concatenate([first[None, :2], first[None, :2] + d * jnp.stack([sx * along, up], -1)])  # [N, 2]
    ahead = jnp.concatenate([pts[:-1] - pts[1:], (pts[-2] - pts[-1])[None]])  # [N, 2] towards the front
    poses = jnp.concatenate([pts, jnp.arctan2(ahead[:, 1], ahead[:, 0])[:, None]], -1)
    if present is None:
        return poses
    last = jnp.sum(present.astype(jnp.int32)) - 1
    to_front = pts[jnp.maximum(last - 1, 0)] - pts[last]  # the last present one faces its predecessor
    heading = jnp.where(last == 0, first[2], jnp.arctan2(to_front[1], to_front[0]))  # alone: the paper's pose
    return poses.at[last, 2].set(heading)


def present(cfg: EnvConfig, platoon_size: jax.Array) -> jax.Array | None:
    """Which followers take part in this episode [N] bool: the first `platoon_size` (all at 0); None unless
    `variable_platoon` (then every follower always does)."""
    if not cfg.variable_platoon:
        return None
    n = cfg.num_followers
    size = jnp.where(platoon_size > 0, jnp.minimum(platoon_size, n), n)
    return jnp.arange(n) < size


def seen(followers: jax.Array, clear: jax.Array, present: jax.Array | None) -> tuple[jax.Array, jax.Array]:
    """The rows the observation reads (follower 1 first, the platoon's last follower last): the followers
    [N, 3] and their clearances [N] as they are, or follower 1 and the last present one ([2, 3], [2])."""
    if present is None:
        return followers, clear
    last = jnp.sum(present.astype(jnp.int32)) - 1
    return jnp.stack([followers[0], followers[last]]), jnp.stack([clear[0], clear[last]])


def chain_path(leader: jax.Array, followers: jax.Array) -> jax.Array:
    """The start chain as a polyline leader → follower 1 → … → follower N → [N + 1, 2]."""
    return jnp.concatenate([leader[None, :2], followers[:, :2]])


def trail_spacing(cfg: EnvConfig) -> float:
    """Breadcrumb spacing of the leader topology's received path, m."""
    return TRAIL_SPACING * cfg.d_des


def arcs(cfg: EnvConfig) -> jax.Array:
    """Arc length of each follower's target behind the received leader pose (leader topology) → [N]."""
    return cfg.d_des * jnp.arange(1, cfg.num_followers + 1, dtype=jnp.float32)


def num_links(cfg: EnvConfig) -> int:
    """Links M: one per follower, two under "cacc" and "dcacc" (the leader's broadcast and the predecessor's)."""
    return 2 * cfg.num_followers if cfg.law in COOPERATIVE_LAWS else cfg.num_followers


def senders(cfg: EnvConfig, leader: jax.Array, followers: jax.Array) -> jax.Array:
    """The pose each link carries [M, 3]: robot i − 1 for follower i (predecessor), or the leader; under
    "cacc" and "dcacc" the leader's for every follower (rows 0..N−1), then each one's predecessor's (rows
    N..2N−1)."""
    lead = jnp.broadcast_to(leader, followers.shape)
    pred = jnp.concatenate([leader[None], followers[:-1]])
    if cfg.law in COOPERATIVE_LAWS:
        return jnp.concatenate([lead, pred])
    return lead if cfg.topology == "leader" else pred


def reference(cfg: EnvConfig, links: jax.Array) -> jax.Array:
    """The rows [N, ...] of a per-link array [M, ...] that the topology's targets come from."""
    if cfg.law not in COOPERATIVE_LAWS:
        return links
    n = cfg.num_followers
    return links[:n] if cfg.topology == "leader" else links[n:]


def targets(cfg: EnvConfig, received: jax.Array, trail: jax.Array | None) -> jax.Array:
    """Each follower's virtual target [N, 2] from its received pose [N, 3] (and trail [N, K, 2])."""
    if cfg.topology == "predecessor":
        return jax.vmap(fol.virtual_target, in_axes=(0, None))(received, cfg.d_des)
    paths = jnp.concatenate([received[:, None, :2], trail], 1)  # [N, K + 1, 2]
    return jax.vmap(fol.point_along_path)(paths, arcs(cfg))


def start_trail(cfg: EnvConfig, leader: jax.Array, followers: jax.Array) -> jax.Array | None:
    """The leader topology's first trail [N, K, 2]: crumbs every trail spacing along the start chain; None
    under the predecessor topology (an empty leaf would do, but orbax cannot checkpoint zero-size arrays)."""
    if cfg.topology != "leader":
        return None
    at = trail_spacing(cfg) * jnp.arange(1, cfg.trail_length + 1, dtype=jnp.float32)
    path = jax.vmap(fol.point_along_path, in_axes=(None, 0))(chain_path(leader, followers), at)
    return jnp.broadcast_to(path, (cfg.num_followers, cfg.trail_length, 2))
