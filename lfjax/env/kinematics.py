"""Exact-arc unicycle integration."""

from __future__ import annotations

import jax
import jax.numpy as jnp

OMEGA_EPS = 1e-4  # rad/s; below it the arc formula loses precision, so the midpoint rule is used


def wrap_angle(a: jax.Array) -> jax.Array:
    """Angle wrapped to [−π, π)."""
    return (a + jnp.pi) % (2 * jnp.pi) - jnp.pi


def unicycle_step(pose: jax.Array, v: jax.Array, omega: jax.Array, dt: float) -> jax.Array:
    """Advance pose (x, y, θ) [3] by constant (v, ω) for dt along the exact arc → [3] (θ wrapped)."""
    x, y, theta = pose[0], pose[1], pose[2]
    theta_new = theta + omega * dt
    straight = jnp.abs(omega) < OMEGA_EPS
    safe_omega = jnp.where(straight, 1.0, omega)
    arc_x = v / safe_omega * (jnp.sin(theta_new) - jnp.sin(theta))
    arc_y = -v / safe_omega * (jnp.cos(theta_new) - jnp.cos(theta))
    mid = theta + omega * dt / 2
    dx = jnp.where(straight, v * dt * jnp.cos(mid), arc_x)
    dy = jnp.where(straight, v * dt * jnp.sin(mid), arc_y)
    return jnp.stack([x + dx, y + dy, wrap_angle(theta_new)])
