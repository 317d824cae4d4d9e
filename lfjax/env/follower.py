"""The follower: a ring buffer that delays the leader's pose by `tau_delay` steps, and the PD law (eq. 4)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lfjax.env.kinematics import unicycle_step, wrap_angle


def init_delay_buffer(leader_pose: jax.Array, tau_delay: int) -> tuple[jax.Array, jax.Array]:
    """A buffer [tau_delay + 1, 3] filled with the initial leader pose, and its write head (int32)."""
    return jnp.tile(leader_pose[None, :], (tau_delay + 1, 1)), jnp.zeros((), jnp.int32)


def push_and_read(buffer: jax.Array, head: jax.Array, leader_pose: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Write the current leader pose, read the one from `tau_delay` steps ago (the oldest entry).

    Returns (buffer [L, 3], new head, delayed pose [3]), L = tau_delay + 1.
    """
    length = buffer.shape[0]
    buffer = buffer.at[head].set(leader_pose)
    delayed = buffer[(head + 1) % length]
    return buffer, (head + 1) % length, delayed


# Below this distance to its target the follower's angle error is 0 (world.md §6): atan2(e_y, e_x) is undefined
# at zero error, and float32 residues of ~1e-8 m would otherwise turn the follower by up to 0.4 rad in 4 steps.
HEADING_DEADBAND = 1e-4  # m


def target_errors(follower_pose: jax.Array, delayed_leader: jax.Array, d_des: float) -> jax.Array:
    """(e_x, e_y, e_θ) of the virtual target `d_des` behind the delayed leader, in the follower frame → [3]
    (`point_errors` of `virtual_target`)."""
    return point_errors(follower_pose, virtual_target(delayed_leader, d_des))


def pd_command(
    errors: jax.Array,
    prev_errors: jax.Array,
    dt: float,
    k_vp: float,
    k_vd: float,
    k_wp: float,
    k_wd: float,
    v_max: float,
    omega_max: float,
) -> tuple[jax.Array, jax.Array]:
    """Eq. 4: v = k_vp·e_x + k_vd·ė_x ∈ [0, v_max], ω = k_wp·atan2(e_y, e_x) + k_wd·ė_θ ∈ [−ω_max, ω_max];
    derivatives by finite difference over dt. errors, prev_errors: [3] of (e_x, e_y, e_θ)."""
    de_x = (errors[0] - prev_errors[0]) / dt
    de_theta = wrap_angle(errors[2] - prev_errors[2]) / dt
    v = jnp.clip(k_vp * errors[0] + k_vd * de_x, 0.0, v_max)
    omega = jnp.clip(k_wp * errors[2] + k_wd * de_theta, -omega_max, omega_max)
    return v, omega


# ------------------------------------------------------------------------------------------------------
# Platoons (world.md §17): a lossy, jittered channel per link, and path-following for the leader topology.

CHANNEL_STREAM = 0x4C4E4B  # folded into the step key for the channel's draws (apart from anything else)
NEVER = 2**30  # arrival step of a lost message


def virtual_target(pose: jax.Array, d_des: float | jax.Array) -> jax.Array:
    """The point `d_des` behind a pose (x, y, θ) along its heading → [2] (eq. 4's target)."""
    return jnp.stack([pose[0] - d_des * jnp.cos(pose[2]), pose[1] - d_des * jnp.sin(pose[2])])


def point_errors(follower_pose: jax.Array, target: jax.Array) -> jax.Array:
    """(e_x, e_y, e_θ) of a target point [2] in the follower frame → [3]; e_θ = atan2(e_y, e_x), and 0 within
    `HEADING_DEADBAND` of the target. The one error function of every follower law, at reset and at every step."""
    c, s = jnp.cos(follower_pose[2]), jnp.sin(follower_pose[2])
    rx, ry = target[0] - follower_pose[0], target[1] - follower_pose[1]
    e_x = c * rx + s * ry
    e_y = -s * rx + c * ry
    near = e_x * e_x + e_y * e_y < HEADING_DEADBAND * HEADING_DEADBAND
    return jnp.stack([e_x, e_y, jnp.where(near, 0.0, jnp.arctan2(e_y, e_x))])


def channel_draws(key: jax.Array, num_links: int, delay_min: jax.Array, delay_max: jax.Array,
                  packet_loss: jax.Array) -> tuple[jax.Array, jax.Array]:
    """This step's message delay [N] int32, uniform in [delay_min, delay_max], and lost flags [N] bool."""
    bits = jax.random.bits(jax.random.fold_in(key, CHANNEL_STREAM), (2, num_links), jnp.uint32)
    span = jnp.maximum(delay_max - delay_min + 1, 1).astype(jnp.uint32)
    delay = delay_min + (bits[0] % span).astype(jnp.int32)
    u = (bits[1] >> 8).astype(jnp.float32) * (2.0**-24)  # uniform in [0, 1), 24 bits
    return delay, u < packet_loss


BURST_STREAM = 0x42525354  # folded into the step key for the Gilbert–Elliott chain's draws
MAX_BURST_LENGTH = 100.0  # the largest mean burst length accepted, messages


def burst_probabilities(packet_loss: jax.Array, burst_length: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The Gilbert–Elliott chain's per-message transition probabilities (good → bad, bad → good) for a
    stationary loss rate p and a mean burst length L ≥ 1: bad → good = 1/L, good → bad = p / (L·(1 − p)),
    clipped to 1 (a loss rate above L / (L + 1) cannot have bursts that short)."""
    length = jnp.maximum(burst_length, 1.0)
    to_good = 1.0 / length
    to_bad = jnp.minimum(packet_loss / (length * jnp.maximum(1.0 - packet_loss, 1e-6)), 1.0)
    return to_bad, to_good


def burst_start(key: jax.Array, num_links: int, packet_loss: jax.Array) -> jax.Array:
    """Each link's first state [N] bool (bad: its messages are lost), drawn from the stationary law (bad with
    probability p)."""
    return jax.random.uniform(jax.random.fold_in(key, BURST_STREAM), (num_links,)) < packet_loss


def burst_step(key: jax.Array, bad: jax.Array, packet_loss: jax.Array, burst_length: jax.Array) -> jax.Array:
    """One message's step of every link's Gilbert–Elliott chain → the new states [N] bool; a message sent in
    the bad state is lost, in the good state it is not (losses come in runs of mean `burst_length`)."""
    to_bad, to_good = burst_probabilities(packet_loss, burst_length)
    u = jax.random.uniform(jax.random.fold_in(key, BURST_STREAM), bad.shape)
    return jnp.where(bad, u >= to_good, u < to_bad)


def shift_history(old: jax.Array, old_step: jax.Array, new_step: jax.Array, prev: jax.Array,
                  prev_step: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The message before the newest, per link: the old newest [N, 3] (sent at old_step [N]) where a newer one
    arrived (new_step > old_step), else the one kept (prev, prev_step)."""
    moved = new_step > old_step  # [N]
    return jnp.where(moved[:, None], old, prev), jnp.where(moved, old_step, prev_step)


def sender_velocity(received: jax.Array, received_step: jax.Array, prev: jax.Array, prev_step: jax.Array,
                    dt: float) -> tuple[jax.Array, jax.Array]:
    """Each link's estimate of its sender's (v [N], ω [N]) from its last two messages [N, 3] (sent at
    received_step, prev_step [N]): the displacement along the older pose's heading and the wrapped heading
    change, each over the time between them; (0, 0) before two distinct messages have arrived."""
    span = (received_step - prev_step).astype(jnp.float32) * dt  # [N] s between the two messages
    ok = span > 0
    span = jnp.where(ok, span, 1.0)
    d = received[:, :2] - prev[:, :2]  # [N, 2]
    v = jnp.where(ok, (d[:, 0] * jnp.cos(prev[:, 2]) + d[:, 1] * jnp.sin(prev[:, 2])) / span, 0.0)
    omega = jnp.where(ok, wrap_angle(received[:, 2] - prev[:, 2]) / span, 0.0)
    return v, omega


def dead_reckon(received: jax.Array, received_step: jax.Array, prev: jax.Array, prev_step: jax.Array,
                t: jax.Array, delay_max: jax.Array, dt: float) -> jax.Array:
    """Each link's estimate [N, 3] of its sender's pose, for the graceful-degradation law (world.md §17): the
    newest message, moved on at the sender's (v, ω) estimated from the last two messages, by as many steps as
    it is older than the channel's largest delay (0 while nothing is lost: then the message itself)."""
    v, omega = sender_velocity(received, received_step, prev, prev_step, dt)
    gap = jnp.maximum(t - received_step - delay_max, 0).astype(jnp.float32) * dt  # [N] s beyond the delay
    moved = jax.vmap(unicycle_step)(received, v, omega, gap)  # exact arcs of `gap` s
    return jnp.where((gap > 0)[:, None], moved, received)  # the message itself, bit for bit, while none is lost


def channel_step(buffer: jax.Array, head: jax.Array, arrival: jax.Array, received: jax.Array,
                 received_step: jax.Array, sent: jax.Array, t: jax.Array, delay: jax.Array, lost: jax.Array
                 ) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array, jax.Array]:
    """Send one message per link at step t and deliver the newest one that has arrived.

    buffer [N, L, 3] the last L sent poses (ring, shared write head), arrival [N, L] int32 the step each
    arrives (NEVER if lost), received [N, 3] / received_step [N] the newest message delivered so far and
    its send step; sent [N, 3] this step's messages, delay [N] in [0, L − 1], lost [N].
    Returns (buffer, head, arrival, received, received_step). With delay ≡ L − 1 and no loss this is
    `push_and_read`: step t delivers the pose sent at step t − (L − 1)."""
    length = buffer.shape[1]
    buffer = buffer.at[:, head].set(sent)
    arrival = arrival.at[:, head].set(jnp.where(lost, NEVER, t + jnp.clip(delay, 0, length - 1)))
    # The newest arrived message newer than the one held; oldest age first, so a newer one overwrites.
    best_age = jnp.full(received_step.shape, length, jnp.int32)
    pose = received
    for age in range(length - 1, -1, -1):
        slot = (head - age) % length
        ok = (arrival[:, slot] <= t) & (t - age > received_step)  # [N]
        best_age = jnp.where(ok, age, best_age)
        pose = jnp.where(ok[:, None], buffer[:, slot], pose)
    got = best_age < length
    return buffer, (head + 1) % length, arrival, pose, jnp.where(got, t - best_age, received_step)


def trail_push(trail: jax.Array, position: jax.Array, spacing: float) -> jax.Array:
    """Add `position` [2] at the front of the breadcrumb trail [K, 2] (newest first) once it is `spacing`
    from the newest crumb (so K crumbs cover at least K·spacing of path however slowly the leader moves)."""
    d = position - trail[0]
    far = d[0] * d[0] + d[1] * d[1] >= spacing * spacing
    return jnp.where(far, jnp.concatenate([position[None], trail[:-1]], 0), trail)


def point_along_path(points: jax.Array, s: jax.Array | float) -> jax.Array:
    """The point [2] at arc length s along the polyline points [M, 2] (from points[0]); past its end, on the
    straight extension of the last segment."""
    seg = points[1:] - points[:-1]  # [M-1, 2]
    length = jnp.sqrt(jnp.sum(seg * seg, -1))  # [M-1]
    end = jnp.cumsum(length)  # arc length at each segment's end
    start = jnp.concatenate([jnp.zeros((1,), end.dtype), end[:-1]])  # (not end − length: the intervals must tile)
    frac = (s - start) / jnp.where(length > 0, length, 1.0)
    last = jnp.arange(seg.shape[0]) == seg.shape[0] - 1
    inside = ((s >= start) & (s < end)) | (last & (s >= end))  # the last segment also takes the extension
    frac = jnp.where(last, jnp.maximum(frac, 0.0), jnp.clip(frac, 0.0, 1.0))
    cand = points[:-1] + frac[:, None] * seg  # [M-1, 2]
    pick = inside & ~jnp.concatenate([jnp.zeros((1,), bool), jnp.cumsum(inside)[:-1] > 0])  # the first one
    return jnp.where(s <= 0, points[0], jnp.sum(jnp.where(pick[:, None], cand, 0.0), 0))


def cacc_command(errors: jax.Array, prev_errors: jax.Array, follower_pose: jax.Array, reference_speed: jax.Array,
                 predecessor: jax.Array, predecessor_speed: jax.Array, dt: float, k_vp: float, k_vd: float,
                 k_wp: float, k_wd: float, v_max: float, omega_max: float, k_ff: float, k_gap: float,
                 min_gap: float) -> tuple[jax.Array, jax.Array]:
    """The leader–predecessor cooperative law (world.md §17) for one follower: eq. 4 towards its target with
    the estimated speed v_r of the robot the target comes from (the leader, or the predecessor under the
    `predecessor` topology) as feed-forward, v = k_vp·e_x + k_vd·ė_x + k_ff·v_r·max(cos e_θ, 0), capped
    by a gap law on the predecessor's estimated pose [3] and speed while it is ahead,
    v ≤ v_pred + k_gap·(‖p_pred − p‖ − min_gap); v ∈ [0, v_max], ω is eq. 4's. errors, prev_errors: [3]."""
    _, omega = pd_command(errors, prev_errors, dt, k_vp, k_vd, k_wp, k_wd, v_max, omega_max)
    de_x = (errors[0] - prev_errors[0]) / dt
    v = k_vp * errors[0] + k_vd * de_x + k_ff * reference_speed * jnp.maximum(jnp.cos(errors[2]), 0.0)
    ahead = point_errors(follower_pose, predecessor[:2])  # the predecessor in the follower frame
    gap = jnp.sqrt(ahead[0] * ahead[0] + ahead[1] * ahead[1])
    cap = jnp.where(ahead[0] > 0, jnp.maximum(predecessor_speed, 0.0) + k_gap * (gap - min_gap), v_max)
    # no faster than the arc to the target allows at ω_max (curvature 2·sin e_θ / distance): a follower whose
    # target swings round a corner turns towards it first, rather than swinging wide at the leader's speed
    dist = jnp.sqrt(errors[0] * errors[0] + errors[1] * errors[1])
    v = jnp.minimum(jnp.clip(v, 0.0, v_max), omega_max * dist / jnp.maximum(2.0 * jnp.abs(jnp.sin(errors[2])), 1e-6))
    # a capped follower slows along the curve it was on (ω scaled with v), rather than turning tighter
    scale = jnp.where(v > cap, jnp.maximum(cap, 0.0) / jnp.maximum(v, 1e-6), 1.0)
    return v * scale, omega * scale
