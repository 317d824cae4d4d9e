"""Reward eq. 5, every term returned separately: r = r_prog + r_orient + r_vel + r_check − r_smooth − r_lidar
− r_safety + r_terminal. Coefficients live in `RewardConfig` (world.md §8)."""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp

REWARD_TERMS = ("r_prog", "r_orient", "r_vel", "r_check", "r_smooth", "r_lidar", "r_safety", "r_terminal")


@dataclasses.dataclass(frozen=True)
class RewardConfig:
    """Coefficients of eq. 5 (all D in world.md §8 except the checkpoint bonuses, d_saf and the quartic form)."""

    progress: float = 10.0  # k_prog, per m of path length gained (r_prog)
    orient: float = 0.1  # k_or, times the cosine of the bearing to the current target (r_orient)
    vel_bonus: float = 0.05  # paid while the commanded v > 0 (r_vel)
    stall_penalty: float = 0.1  # charged while the commanded v <= 0 (r_vel)
    gap_bonus: float = 10.0  # on the step the leader first passes the gap (r_check)
    door_bonus: float = 20.0  # on the step it first passes the door (r_check)
    smooth: float = 0.05  # k_sm, times the squared change of the commanded ω (r_smooth)
    lidar: float = 2.0  # k_li, times the quartic LiDAR proximity below d_saf (r_lidar)
    d_saf: float = 0.65  # the safety distance, m, of r_lidar and r_safety
    safety: float = 1.0  # k_sa, charged while the follower's wall clearance < d_saf (r_safety)
    success: float = 100.0  # on reaching the goal (r_terminal)
    collision: float = 100.0  # charged on any collision (r_terminal)

    def validate(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"RewardConfig.{f.name} must be a finite number in [0, inf), got {value!r}")
        if self.d_saf <= 0:
            raise ValueError(f"RewardConfig.d_saf must be in (0, inf), got {self.d_saf!r}")


def reward_terms(
    cfg: RewardConfig,
    d_geo_prev: jax.Array,
    d_geo: jax.Array,
    cos_psi: jax.Array,
    v: jax.Array,
    omega: jax.Array,
    omega_prev: jax.Array,
    newly_gap: jax.Array,
    newly_door: jax.Array,
    lidar_min: jax.Array,
    follower_clearance: jax.Array,
    success: jax.Array,
    collision: jax.Array,
) -> dict[str, jax.Array]:
    """Each term of eq. 5 with its sign applied, so `sum(terms.values())` is the reward. All inputs are []."""
    closeness = jnp.clip((cfg.d_saf - lidar_min) / cfg.d_saf, 0.0, None)
    return {
        "r_prog": cfg.progress * (d_geo_prev - d_geo),
        "r_orient": cfg.orient * cos_psi,
        "r_vel": jnp.where(v > 0, cfg.vel_bonus, -cfg.stall_penalty),
        "r_check": cfg.gap_bonus * newly_gap + cfg.door_bonus * newly_door,
        "r_smooth": -cfg.smooth * (omega - omega_prev) ** 2,
        "r_lidar": -cfg.lidar * closeness**4,
        "r_safety": -cfg.safety * (follower_clearance < cfg.d_saf),
        "r_terminal": cfg.success * success - cfg.collision * collision,
    }


def total_reward(terms: dict[str, jax.Array]) -> jax.Array:
    """Sum of the (signed) terms in a fixed order, so the float sum is reproducible."""
    return sum((terms[k].astype(jnp.float32) for k in REWARD_TERMS), jnp.zeros((), jnp.float32))
