"""Drawing helpers for the leader–follower world (matplotlib), shared by `scripts/render_phases.py`,
`scripts/rollout.py` and `notebooks/01_environment_tour.py`.

    traj = rollout(LeaderFollowerEnv(), WaypointController(), params)   # one jitted episode → numpy
    fig, ax = plt.subplots()
    draw_world(ax, params)                      # walls, gap / door widths, goal
    draw_trajectory(ax, traj)                   # dashed leader path, dotted follower path
    draw_scene(ax, traj, 0, params, config)     # robots, heading arrows, LiDAR rays, virtual target, d_coll

Nothing here is traced except the rollout; everything else takes concrete arrays. The package does not pick
a matplotlib backend: scripts choose `Agg` before importing pyplot, notebooks use their inline backend.
Modules: `trajectory` (one recorded episode → `Trajectory`), `draw` (world, robots, LiDAR, paths), `phases`
(the paper's Fig. 2); every name is importable from `lfjax.viz` itself.
"""

from lfjax.viz.draw import (
    COLORS,
    LidarArtist,
    RobotArtist,
    arrow_polygon,
    beam_segments,
    draw_d_coll,
    draw_scene,
    draw_trajectory,
    draw_world,
    param_floats,
    save_figure,
    setup_axes,
    world_segments,
)
from lfjax.viz.phases import PHASE_EPISODES, phase_params, phase_title, plot_phases
from lfjax.viz.trajectory import StepPolicy, Trajectory, action_sequence_policy, make_rollout, rollout

__all__ = [
    "COLORS", "PHASE_EPISODES", "LidarArtist", "RobotArtist", "Trajectory", "action_sequence_policy", "arrow_polygon",
    "beam_segments", "StepPolicy", "draw_d_coll", "draw_scene", "draw_trajectory", "draw_world",
    "make_rollout", "param_floats", "phase_params", "phase_title", "plot_phases", "rollout", "save_figure", "setup_axes",
    "world_segments",
]
