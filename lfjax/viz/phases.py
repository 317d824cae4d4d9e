"""The paper's Fig. 2: the world in each curriculum phase, with the waypoint controller's path."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax

from lfjax.env.config import EnvConfig
from lfjax.env.curriculum import CurriculumConfig, sample_episode_params, stage
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.params import EnvParams
from lfjax.viz.draw import COLORS, draw_scene, draw_trajectory, draw_world, param_floats
from lfjax.viz.trajectory import Trajectory, make_rollout

# Fig. 2: the three curriculum phases, drawn at these global episode counts (phase 1, mid phase 2, phase 3).
PHASE_EPISODES = (0, 20_000, 35_000)


def phase_params(key: jax.Array, cfg: CurriculumConfig | None = None,
                 episodes: tuple[int, ...] = PHASE_EPISODES) -> list[tuple[int, Any, EnvParams]]:
    """(episode, stage, geometry) per phase: `sample_episode_params` under `stage(cfg, episode)`, one key each."""
    cfg = CurriculumConfig() if cfg is None else cfg
    keys = jax.random.split(key, len(episodes))
    out = []
    for k, ep in zip(keys, episodes, strict=True):
        st = stage(cfg, ep)
        out.append((ep, st, sample_episode_params(k, st)))
    return out


def phase_title(episode: int, st: Any) -> str:
    phase, strength = int(st.phase), float(st.strength)
    rand = {1: "no randomisation", 3: "full randomisation"}.get(phase, f"randomisation λ = {strength:.2f}")
    return f"Phase {phase} (episode {episode:,}): {rand}"


def plot_phases(key: jax.Array | None = None, *, controller: Any = None, config: EnvConfig | None = None,
                cfg: CurriculumConfig | None = None, episodes: tuple[int, ...] = PHASE_EPISODES,
                figsize: tuple[float, float] = (13.5, 5.0),
                run: Callable[..., Trajectory] | None = None) -> tuple[Any, list[dict[str, Any]]]:
    """The paper's Fig. 2: a 1×N panel of the world in each curriculum phase, with the waypoint controller's
    leader path per panel. `run` (a `make_rollout` function over `config`) reuses an already compiled
    rollout. Returns (figure, per-panel summaries)."""
    import matplotlib.pyplot as plt  # here, so importing lfjax.viz never selects a backend

    from lfjax.baselines.waypoint import WaypointController

    key = jax.random.PRNGKey(2) if key is None else key
    config = EnvConfig() if config is None else config
    controller = WaypointController() if controller is None else controller
    if run is None:
        run = make_rollout(LeaderFollowerEnv(config), controller)
    panels = phase_params(key, cfg, episodes)
    fig, axes = plt.subplots(1, len(panels), figsize=figsize, squeeze=False)
    summaries = []
    for ax, (ep, st, params) in zip(axes[0], panels, strict=True):
        traj = run(params)
        draw_world(ax, params)
        draw_trajectory(ax, traj)
        draw_scene(ax, traj, 0, params, config, d_des=True)
        ax.set_title(phase_title(ep, st), fontsize=9)
        p = param_floats(params)
        result = (f"waypoint controller: {traj.outcome.replace('_', ' ')} in {traj.time:.1f} s\n"
                  f"min LiDAR on the way {traj.lidar_min[1:].min():.2f} m")
        ax.text(0.3, 7.7, result, fontsize=7, va="top", ha="left", color=COLORS["leader"],
                bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.8", "alpha": 0.9}, zorder=11)
        summaries.append({"episode": ep, "phase": int(st.phase), "strength": float(st.strength), **p,
                          "outcome": traj.outcome, "time": traj.time, "lidar_min": float(traj.lidar_min[1:].min())})
    handles, labels = axes[0, 0].get_legend_handles_labels()
    handles += [plt.Line2D([], [], color=COLORS["beam"], lw=0.8, marker="o", ms=2.5, label="LiDAR rays (21, ±60°)"),
                plt.Line2D([], [], color=COLORS["d_coll"], lw=1.6, ls=(0, (2, 1.2)), label="$d_{coll}$ margin"),
                plt.Line2D([], [], color=COLORS["goal"], marker="*", ms=9, mec="k", mew=0.5, ls="none", label="goal")]
    labels = [h.get_label() for h in handles]
    fig.legend(handles, labels, loc="lower center", ncol=len(handles), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.suptitle("Leader (L) and follower (F) at the start pose; F trails at $d_{des}$ = 0.90 m "
                 "behind the leader's pose of $\\tau$ = 4 steps ago", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    return fig, summaries
