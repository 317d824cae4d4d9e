"""The follower: a ring buffer that delays the leader's pose by `tau_delay` steps, and the PD law (eq. 4)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lfjax.env.kinematics import wrap_angle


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
    """(e_x, e_y, e_θ) of the virtual target `d_des` behind the delayed leader, in the follower frame → [3];
    e_θ = atan2(e_y, e_x), and 0 within `HEADING_DEADBAND` of the target."""
    tx = delayed_leader[0] - d_des * jnp.cos(delayed_leader[2])
    ty = delayed_leader[1] - d_des * jnp.sin(delayed_leader[2])
    c, s = jnp.cos(follower_pose[2]), jnp.sin(follower_pose[2])
    rx, ry = tx - follower_pose[0], ty - follower_pose[1]
    e_x = c * rx + s * ry
    e_y = -s * rx + c * ry
    near = e_x * e_x + e_y * e_y < HEADING_DEADBAND * HEADING_DEADBAND
    return jnp.stack([e_x, e_y, jnp.where(near, 0.0, jnp.arctan2(e_y, e_x))])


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
