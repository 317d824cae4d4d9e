"""The member axis of a run: every leaf of a carry gains a leading [M] axis (one row per seed or sweep member),
sharded over the visible devices. The host loop (`lfjax.experiment`) and the in-training validation
(`lfjax.validator`) lift their per-member functions to it the same way."""

from __future__ import annotations

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec


def seed_mesh(num_seeds: int) -> NamedSharding:
    """Shard the seed axis over the largest number of visible devices that divides the seed count."""
    devices = jax.devices()
    n = max(d for d in range(1, len(devices) + 1) if num_seeds % d == 0)
    mesh = Mesh(np.array(devices[:n]), ("seed",))
    return NamedSharding(mesh, PartitionSpec("seed"))


def over_seeds(fn, num_seeds: int):
    """`fn` (one seed's pytree → pytree) lifted to a leading [S] seed axis: `vmap` for several seeds, the
    unbatched `fn` between a free squeeze and expand for one (checkpoints and logs keep the [1, ...] axis)."""
    if num_seeds > 1:
        return jax.vmap(fn)

    def one(x):
        out = fn(jax.tree_util.tree_map(lambda a: a[0], x))
        return jax.tree_util.tree_map(lambda a: a[None], out)

    return one


def place(host: np.ndarray, sharding: NamedSharding) -> jax.Array:
    """A host array [M, ...] on the devices by `sharding` (over several processes: each its own shards)."""
    return jax.make_array_from_callback(host.shape, sharding, lambda index: host[index])


__all__ = ["over_seeds", "place", "seed_mesh"]
