"""What both adapters share: turning a geometry argument into a `GeometryDistribution`."""

from __future__ import annotations

import jax.numpy as jnp

from lfjax.env import geometry as geo

GeometrySpec = str | geo.EnvParams | geo.GeometryDistribution | None


def as_distribution(geometry: GeometrySpec) -> geo.GeometryDistribution:
    """The per-episode geometry distribution named by `geometry`:

    - `None` (default) or `"hard"`: the Hard evaluation geometry (gap 2.0, door 1.0, d_coll 0.50) with the
      start jitter only (strength 0);
    - `"easy"` / `"medium"`: those evaluation geometries, start jitter only;
    - `"generalization"`: Hard widths under full randomisation (strength 1), a fresh geometry every episode;
    - an `EnvParams`: that (validated) geometry with the start jitter;
    - a `GeometryDistribution`: used as it is.
    """
    if geometry is None:
        geometry = "hard"
    if isinstance(geometry, geo.GeometryDistribution):
        return _dist(geometry.base, geometry.strength)
    if isinstance(geometry, str):
        if geometry == "generalization":
            return _dist(geo.eval_params("hard"), 1.0)
        return _dist(geo.eval_params(geometry), 0.0)
    if isinstance(geometry, geo.EnvParams):
        return _dist(geo.validate_params(geometry), 0.0)
    raise ValueError(
        "geometry must be None, a name in "
        f"{sorted(geo.EVAL_WIDTHS)}, an EnvParams or a GeometryDistribution, got {type(geometry).__name__}"
    )


def _dist(base: geo.EnvParams, strength) -> geo.GeometryDistribution:
    # float32 arrays throughout, so every distribution traces to the same compiled program
    return geo.GeometryDistribution(geo.as_arrays(base), jnp.asarray(strength, jnp.float32))
