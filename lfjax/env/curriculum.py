"""Three-phase geometric curriculum (paper §3, world.md §10) as pure functions of the global episode count.

Phase 1 [0, phase1_end): gap 3.0, door 2.0, d_coll 0.35, strength 0.
Phase 2 [phase1_end, phase2_end): λ rises 0 → 1; gap 3.0 → 2.0, door 2.0 → 1.0, d_coll 0.50, strength λ.
Phase 3 [phase2_end, ∞): gap 2.0, door 1.0, d_coll 0.50, strength 1.
`enabled=False` (the No-Curriculum ablation) puts every episode under phase-3 conditions.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
from flax import struct

from lfjax.env import geometry as geo
from lfjax.env.faults import FaultParams, ramp_levels
from lfjax.env.params import EnvParams, as_arrays
from lfjax.env.world import compose


@dataclasses.dataclass(frozen=True)
class CurriculumConfig:
    enabled: bool = True
    phase1_end: int = 10_000
    phase2_end: int = 30_000
    gap_width: tuple[float, float] = (3.0, 2.0)  # (start, end)
    door_width: tuple[float, float] = (2.0, 1.0)
    d_coll: tuple[float, float] = (0.35, 0.50)  # (phase 1, phases 2–3)
    final_strength: float = 1.0  # randomisation strength reached at the end of phase 2 and kept in phase 3
    # The training fault levels (env.faults, world.md §16) grow linearly from 0 to their configured values over
    # the first fault_ramp_episodes episodes (latency through its integers); 0: full levels from the start.
    # Independent of `enabled`.
    fault_ramp_episodes: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.phase1_end, int) and self.phase1_end >= 0):
            raise ValueError(f"curriculum.phase1_end must be an int in [0, inf), got {self.phase1_end!r}")
        if not (isinstance(self.phase2_end, int) and self.phase2_end >= self.phase1_end):
            raise ValueError(
                f"curriculum.phase2_end must be an int in [phase1_end={self.phase1_end}, inf), got {self.phase2_end!r}"
            )
        for name in ("gap_width", "door_width", "d_coll"):
            pair = getattr(self, name)
            if len(pair) != 2 or not all(isinstance(x, (int, float)) and 0 < x < geo.WORLD_SIZE for x in pair):
                raise ValueError(f"curriculum.{name} must be two numbers in (0, {geo.WORLD_SIZE:g}), got {pair!r}")
        if not (0.0 <= self.final_strength <= 1.0):
            raise ValueError(f"curriculum.final_strength must be in [0, 1], got {self.final_strength!r}")
        r = self.fault_ramp_episodes
        if not (isinstance(r, int) and not isinstance(r, bool) and r >= 0):
            raise ValueError(f"curriculum.fault_ramp_episodes must be an int in [0, inf), got {r!r}")


@struct.dataclass
class CurriculumStage:
    """What the curriculum prescribes for the next episode (all [] arrays)."""

    phase: jax.Array  # int32 in {1, 2, 3}
    gap_width: jax.Array
    door_width: jax.Array
    d_coll: jax.Array
    strength: jax.Array


def phase_progress(cfg: CurriculumConfig, episode: jax.Array) -> jax.Array:
    """λ ∈ [0, 1]: 0 up to phase1_end, linear through phase 2, 1 after."""
    span = max(cfg.phase2_end - cfg.phase1_end, 1)
    return jnp.clip((jnp.asarray(episode, jnp.float32) - cfg.phase1_end) / span, 0.0, 1.0)


def stage(cfg: CurriculumConfig, episode: jax.Array) -> CurriculumStage:
    """The curriculum stage for global episode count `episode`."""
    episode = jnp.asarray(episode, jnp.int32)
    if not cfg.enabled:
        one = jnp.ones((), jnp.float32)
        return CurriculumStage(
            phase=jnp.full((), 3, jnp.int32), gap_width=one * cfg.gap_width[1], door_width=one * cfg.door_width[1],
            d_coll=one * cfg.d_coll[1], strength=one * cfg.final_strength,
        )
    lam = phase_progress(cfg, episode)
    phase = jnp.where(episode < cfg.phase1_end, 1, jnp.where(episode < cfg.phase2_end, 2, 3)).astype(jnp.int32)
    lerp = lambda pair: pair[0] + (pair[1] - pair[0]) * lam  # noqa: E731
    return CurriculumStage(
        phase=phase,
        gap_width=lerp(cfg.gap_width),
        door_width=lerp(cfg.door_width),
        d_coll=jnp.where(phase == 1, cfg.d_coll[0], cfg.d_coll[1]).astype(jnp.float32),
        strength=(lam * cfg.final_strength).astype(jnp.float32),
    )


def stage_base(st: CurriculumStage) -> EnvParams:
    """The un-randomised geometry of a stage (default positions, the stage's widths and d_coll)."""
    return as_arrays(EnvParams(gap_width=st.gap_width, door_width=st.door_width, d_coll=st.d_coll))


def sample_episode_params(key: jax.Array, st: CurriculumStage) -> EnvParams:
    """A geometry for one new episode under the stage: its widths, randomised at its strength."""
    return geo.sample_geometry(key, stage_base(st), st.strength)


def distribution(cfg: CurriculumConfig, episode: jax.Array, faults: FaultParams | None = None,
                 channel: geo.ChannelDistribution | None = None) -> geo.GeometryDistribution:
    """Where the next training episode's geometry comes from at global episode count `episode`; `faults` are
    the training fault levels (world.md §16; ignored unless the env config enables the fault model) and
    `channel` the per-episode channel sampler (world.md §17; None: the default channel)."""
    st = stage(cfg, episode)
    if faults is not None and cfg.fault_ramp_episodes:
        ramp = jnp.clip(jnp.asarray(episode, jnp.float32) / cfg.fault_ramp_episodes, 0.0, 1.0)
        faults = ramp_levels(faults, ramp)
    return compose(stage_base(st), st.strength, faults, channel)
