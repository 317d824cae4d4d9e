"""Artificial potential field (Khatib 1986) on the 21 LiDAR returns, chasing the milestones in order."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lfjax.env.actions import golden_ratio_actions
from lfjax.env.kinematics import wrap_angle
from lfjax.env.lidar import beam_offsets
from lfjax.env.observation import ObsLayout


class APFController:
    """Attractive pull to the current milestone (from obs e_x, e_y) plus repulsion from every LiDAR return
    closer than `rho0`; the leader steers toward the net force and slows when it points away.
    Uses only the newest observation frame: `act(obs [B, 36·N]) -> [B]`."""

    privileged = False

    def __init__(self, actions: jax.Array | None = None, k_att: float = 1.0, eta: float = 0.25, rho0: float = 1.0,
                 k_omega: float = 2.0, num_beams: int = 21, fov: float = 2 * jnp.pi / 3, max_range: float = 3.0,
                 obs_pos_scale: float = 8.0, frame_stack: int = 1, follower_obs: str = "first"):
        self.actions = golden_ratio_actions() if actions is None else actions
        self.k_att, self.eta, self.rho0, self.k_omega = k_att, eta, rho0, k_omega
        self.offsets = beam_offsets(num_beams, fov)
        self.max_range, self.obs_pos_scale, self.frame_stack = max_range, obs_pos_scale, frame_stack
        self.layout = ObsLayout(num_beams, follower_obs)

    def _act_one(self, obs: jax.Array) -> jax.Array:
        target = obs[self.layout.target_error] * self.obs_pos_scale  # target in the leader frame
        ranges = obs[self.layout.lidar] * self.max_range  # [num_beams]
        dist = jnp.linalg.norm(target)
        f_att = self.k_att * target / jnp.maximum(dist, 1e-6) * jnp.minimum(dist, 1.0)
        near = ranges < self.rho0
        mag = jnp.where(near, self.eta * (1 / jnp.maximum(ranges, 1e-3) - 1 / self.rho0) / jnp.maximum(ranges, 1e-3) ** 2, 0.0)
        dirs = -jnp.stack([jnp.cos(self.offsets), jnp.sin(self.offsets)], -1)  # away from each return
        force = f_att + jnp.sum(mag[:, None] * dirs, 0)
        heading_err = wrap_angle(jnp.arctan2(force[1], force[0]))
        v_des = 0.5 * jnp.clip(jnp.cos(heading_err), 0.0, 1.0)
        omega_des = jnp.clip(self.k_omega * heading_err, -1.0, 1.0)
        cost = (self.actions[:, 0] - v_des) ** 2 / 0.25 + (self.actions[:, 1] - omega_des) ** 2
        return jnp.argmin(cost).astype(jnp.int32)

    def act(self, obs: jax.Array) -> jax.Array:
        return jax.vmap(self._act_one)(obs)
