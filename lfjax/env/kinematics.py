"""Exact-arc unicycle integration."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def wrap_angle(a: jax.Array) -> jax.Array:
    """Angle wrapped to [−π, π)."""
    return (a + jnp.pi) % (2 * jnp.pi) - jnp.pi


def unicycle_step(pose: jax.Array, v: jax.Array, omega: jax.Array, dt: float) -> jax.Array:
    """Advance pose (x, y, θ) [3] by constant (v, ω) for dt along the exact arc → [3] (θ wrapped).

    Written in chord form: the arc's chord has length v·dt·sinc(ω·dt/2) and direction θ + ω·dt/2, which is
    the exact arc for every ω and, unlike v/ω·(sin θ' − sin θ), does not cancel catastrophically in float32
    for small |ω| (at ω = 0 it is the straight line)."""
    x, y, theta = pose[0], pose[1], pose[2]
    half = omega * dt / 2
    chord = v * dt * jnp.sinc(half / jnp.pi)  # jnp.sinc(x) = sin(πx) / (πx)
    mid = theta + half
    return jnp.stack([x + chord * jnp.cos(mid), y + chord * jnp.sin(mid), wrap_angle(theta + omega * dt)])
