"""Platoon evaluation grids (world.md §17): one policy over N followers × channel × topology × success mode.

    rows = platoon_grid({"waypoint": WaypointController()}, geometries=("hard",), num_followers=(1, 3),
                        packet_losses=(0.0, 0.1), num_episodes=100)

Every cell is one `lfjax.evaluate` call; the channel is part of the geometry distribution (traced), so a
policy compiles once per (N, topology, success mode) and reuses that program for every geometry and loss.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterable, Mapping
from typing import Any

import jax

from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.outcome import OUTCOMES
from lfjax.env.world import world_distribution
from lfjax.evaluation.evaluator import _action_table_name, evaluate, record_episode

ROW_METRICS = ("success_rate", "success_ci95", "collision_rate", "collision_leader_rate", "collision_follower_rate",
               "collision_robots_rate", "timeout_rate", "time_to_goal_mean", "time_to_last_out_mean",
               "spacing_rmse", "spacing_max", "string_gain", "string_gain_max", "follower_collision_rate",
               "return_mean", "num_episodes")


def channel_distribution(geometry: str, packet_loss: float = 0.0, delay_min: int = 4, delay_max: int = 4,
                         tau_delay: int = 4, burst_length: float = 0.0) -> geo.GeometryDistribution:
    """The named evaluation geometry's distribution (`easy|medium|hard|generalization`) with this channel
    (losses in bursts of mean `burst_length` messages, which needs `EnvConfig.bursts`; 0: independent)."""
    channel = {"delay_min": delay_min, "delay_max": delay_max, "packet_loss": packet_loss,
               "burst_length": burst_length}
    return world_distribution(geometry, channel=channel, tau_delay=tau_delay)


def base_env_config(policy: Any) -> EnvConfig:
    """The env config a policy was trained with (a learned policy's own, else the default with its table)."""
    return getattr(policy, "env_config", None) or EnvConfig(action_table=_action_table_name(policy))


def platoon_grid(policies: Mapping[str, Any], geometries: Iterable[str] = geo.SOLVED_GEOMETRIES,
                 num_followers: Iterable[int] = range(1, 7), packet_losses: Iterable[float] = (0.0, 0.1, 0.3),
                 topologies: Iterable[str] = ("predecessor", "leader"),
                 success_modes: Iterable[str] = ("leader", "platoon"), num_episodes: int = 200,
                 key: jax.Array | None = None, progress: Any = None,
                 burst_lengths: Iterable[float] = (0.0,), follower_laws: Iterable[str] = ("pd",)
                 ) -> list[dict[str, Any]]:
    """Evaluate every policy in every cell → one row per cell: the cell's coordinates and `ROW_METRICS`.
    Every cell uses the same evaluation key (common random numbers across cells). `burst_lengths` > 0 loses
    each cell's `packet_loss` in bursts of that mean length (Gilbert–Elliott, world.md §17); a lossless cell
    is run once, at 0. `follower_laws` are `EnvConfig.follower_law`s (world.md §17)."""
    rows = []
    cells = itertools.product(policies.items(), num_followers, topologies, success_modes, geometries,
                              packet_losses, burst_lengths, follower_laws)
    for (name, policy), n, topology, mode, geometry, loss, burst, law in cells:
        if burst > 0 and loss == 0:
            continue
        # the burst chain is compiled only where it is used: burst-free cells run today's program
        cfg = dataclasses.replace(base_env_config(policy), num_followers=int(n), follower_topology=topology,
                                  success_mode=mode, bursts=burst > 0, follower_law=law)
        dist = channel_distribution(geometry, float(loss), tau_delay=cfg.tau_delay, burst_length=float(burst))
        m = evaluate(policy, dist, num_episodes=num_episodes, key=key, env_config=cfg)
        row = {"policy": name, "geometry": geometry, "num_followers": int(n), "packet_loss": float(loss),
               "burst_length": float(burst), "topology": topology, "success_mode": mode, "follower_law": law}
        row.update({k: m[k] for k in ROW_METRICS})
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows


def robot_contacts(policy: Any, geometry: str, env_config: EnvConfig, packet_loss: float, burst_length: float,
                   num_episodes: int, key: jax.Array) -> list[dict[str, Any]]:
    """When and between whom robots first touch: every episode (the evaluator's draw of `geometry` with this
    channel, episode k on `fold_in(key, k)`) recorded step by step; for each that ends in a robot–robot
    collision, the time (s) and the closest pair's robot indices (0 the leader, k follower k)."""
    import numpy as np

    dist = channel_distribution(geometry, packet_loss, tau_delay=env_config.tau_delay, burst_length=burst_length)
    out = []
    for k in range(num_episodes):
        k_geo, k_run = jax.random.split(jax.random.fold_in(key, k))
        rec = record_episode(policy, dist.sample(k_geo), k_run, env_config=env_config)
        if OUTCOMES[int(rec["outcome"])] != "collision_robots":
            continue
        t = int(rec["steps"])
        s = rec["states"]
        robots = np.concatenate([np.asarray(s.leader[t])[None, :2], np.asarray(s.follower[t])[:, :2]])
        d = np.linalg.norm(robots[:, None] - robots[None], axis=-1) + np.eye(len(robots)) * 1e9
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        out.append({"episode": k, "t_s": round(t * env_config.dt, 1), "pair": [int(min(i, j)), int(max(i, j))]})
    return out
