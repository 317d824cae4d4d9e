"""Small reductions written out elementwise. Why: `jnp.linalg.norm`, `jnp.min` and friends lower to
reductions, which XLA's CPU backend runs as a separate library call per use (several per env step), where
these chains of elementwise operations fuse into the step's loops."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def length(v: jax.Array) -> jax.Array:
    """Euclidean length of a 2-vector [2] → []."""
    return jnp.sqrt(v[0] * v[0] + v[1] * v[1])


def smallest(values: jax.Array) -> jax.Array:
    """min over [N] → [], as a chain of elementwise minimums."""
    best = values[0]
    for k in range(1, values.shape[0]):
        best = jnp.minimum(best, values[k])
    return best


def any_of(flags: jax.Array) -> jax.Array:
    """Logical or over [N] bool → [], as a chain of ors."""
    out = flags[0]
    for k in range(1, flags.shape[0]):
        out = out | flags[k]
    return out


def first_true(flags: jax.Array) -> jax.Array:
    """Index [] int32 of the first True in flags [N] (−1 when none), as a chain of wheres."""
    idx = jnp.full((), -1, jnp.int32)
    for k in range(flags.shape[0] - 1, -1, -1):
        idx = jnp.where(flags[k], jnp.int32(k), idx)
    return idx
