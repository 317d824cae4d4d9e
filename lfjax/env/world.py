"""The next episode's world, assembled in one place: which geometry (a named setting, a fixed `EnvParams`,
or a curriculum stage's randomised distribution), which channel on the follower links (the geometry's own,
fixed values, or a fresh draw per episode), and which fault levels. Training (`lfjax.env.curriculum`, read by
every learner through `LearnerBase.distribution`), `lfjax.evaluate` and the platoon grid all build their
`GeometryDistribution` here.

The robot dynamics and the platoon size are not here: they fix shapes or compiled branches, so they are
`EnvConfig` fields (`dynamics`, `num_followers`); each episode's dynamics are drawn in `env.reset` from the
config's ranges.
"""

from __future__ import annotations

from collections.abc import Mapping

import jax

from lfjax.env import geometry as geo
from lfjax.env.faults import FaultParams, as_fault_params
from lfjax.env.params import EnvParams, as_arrays

CHANNEL_FIELDS = ("delay_min", "delay_max", "packet_loss", "burst_length")  # a fixed channel, as EnvParams holds it


def compose(base: EnvParams, strength: jax.Array | float, faults: FaultParams | None = None,
            channel: geo.ChannelDistribution | None = None) -> geo.GeometryDistribution:
    """`base` randomised at `strength`, every episode at the fault levels `faults` (None: the base's), and a
    fresh channel per episode from `channel` (None: the base's channel)."""
    if faults is not None:
        base = base.replace(faults=faults)
    return geo.GeometryDistribution(base, strength, channel)


def world_distribution(geometry: geo.GeometrySpec, faults: FaultParams | Mapping | None = None,
                       channel: geo.ChannelDistribution | Mapping | None = None,
                       tau_delay: int = 4) -> geo.GeometryDistribution:
    """The distribution of a setting's episodes.

    geometry  a name in `geometry.GEOMETRIES`, an `EnvParams` or a `GeometryDistribution` (`as_distribution`)
    faults    a `FaultParams` or a mapping of levels (`{"lidar_noise": 0.05}`): every episode at exactly
              these levels (world.md §16); None: the geometry's (none)
    channel   a mapping of `CHANNEL_FIELDS` (a fixed channel, validated against `tau_delay`), or a
              `ChannelDistribution` (a fresh channel per episode, world.md §17); None: the geometry's
    """
    dist = geo.as_distribution(geometry)
    if isinstance(channel, Mapping):
        unknown = sorted(set(channel) - set(CHANNEL_FIELDS))
        if unknown:
            raise ValueError(f"channel takes {list(CHANNEL_FIELDS)}, got {unknown}")
        base = dist.base.replace(**channel)
        geo.validate_params(jax.device_get(base), tau_delay=tau_delay)
        dist = geo.GeometryDistribution(as_arrays(base), dist.strength, dist.channel)
        channel = None
    fault_levels = None if faults is None else as_fault_params(faults)
    return compose(dist.base, dist.strength, fault_levels, channel if channel is not None else dist.channel)
