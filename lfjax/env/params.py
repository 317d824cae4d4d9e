"""`EnvParams`: one episode's world as a pytree of scalars (the geometry, the follower links' channel, the fault
levels), traced, so it can differ per env inside a vmap and change inside a scan without recompiling. Its ranges
are checked by `lfjax.env.geometry.validate_params`; its sampling is `geometry.sample_geometry`."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from flax import struct

from lfjax.env.faults import FaultParams


@struct.dataclass
class EnvParams:
    """Per-episode geometry (all scalars, m / rad). Batched along a leading axis inside a vmap."""

    wall_y: jax.Array | float = 4.0
    gap_x: jax.Array | float = 4.0
    gap_width: jax.Array | float = 2.0
    door_y: jax.Array | float = 6.5
    door_width: jax.Array | float = 1.0
    d_coll: jax.Array | float = 0.5
    start_x: jax.Array | float = 2.0
    start_y: jax.Array | float = 1.7
    start_theta: jax.Array | float = math.pi / 2
    # The channel of every leader/predecessor → follower link (world.md §17): each message's delay in steps is
    # uniform in [delay_min, delay_max] (int32, ≤ EnvConfig.tau_delay), each is lost with `packet_loss`.
    delay_min: jax.Array | int = 4
    delay_max: jax.Array | int = 4
    packet_loss: jax.Array | float = 0.0
    # With EnvConfig.bursts, losses come in runs (a Gilbert–Elliott chain per link, world.md §17) of this mean
    # length in messages, at the same loss rate `packet_loss`; 0: every message is lost independently.
    burst_length: jax.Array | float = 0.0
    # With EnvConfig.variable_platoon, this episode's followers (int32, the first k of the N in the state; world.md
    # §17); 0: all N.
    platoon_size: jax.Array | int = 0
    faults: FaultParams = struct.field(default_factory=FaultParams)  # sensor/actuation faults (world.md §16)


INT_FIELDS = ("delay_min", "delay_max", "platoon_size")  # EnvParams leaves that stay int32 (everything else is float32)


def as_arrays(params: EnvParams) -> EnvParams:
    """Every leaf as a float32 array, the channel delays as int32 (so Python-number and array params trace
    to one program)."""
    floats = jax.tree_util.tree_map(lambda x: jnp.asarray(x, jnp.float32), params)
    return floats.replace(**{k: jnp.asarray(getattr(params, k), jnp.int32) for k in INT_FIELDS})
