# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A tour of the leader–follower world
#
# `lfjax` reproduces the paper's narrow-passage task in pure JAX: an 8×8 m box, an inner wall with one gap
# and an exit door in the right wall. The **leader** (L) is the learning agent: 40 discrete (v, ω) actions, a
# 21-beam ±60° LiDAR. The **follower** (F) is not learned: a PD controller (eq. 4) chases a virtual target
# $d_{des}$ = 0.90 m behind the leader's pose of **4 steps ago**. This notebook walks through
#
# 1. the geometry and the three curriculum phases (the paper's Fig. 2),
# 2. one LiDAR scan,
# 3. the follower's 4-step delay,
# 4. the privileged waypoint controller: one rollout and its scores on every named geometry.
#
# It runs in well under a minute on two CPU cores; `N_EPISODES` below sets the evaluation size.

# %%
# On Colab: clone the repository and install it (elsewhere: run from a clone after `pip install -e .`).
import os
import subprocess
import sys

LFJAX_REPO = os.environ.get("LFJAX_REPO", "https://github.com/lfjax/lfjax")  # the one place to change the URL
if "google.colab" in sys.modules:
    if not os.path.isdir("lfjax"):
        subprocess.run(["git", "clone", "--depth", "1", LFJAX_REPO, "lfjax"], check=True)
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "-e", "lfjax"], check=True)
    sys.path.insert(0, os.path.abspath("lfjax"))  # this kernel started before the install

# %%
# ruff: noqa: E402
import math
import os
import time

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from lfjax import viz
from lfjax.baselines.waypoint import WaypointController
from lfjax.env import CurriculumConfig, EnvConfig, LeaderFollowerEnv, curriculum, eval_params, fixed_geometry
from lfjax.env import geometry as geo
from lfjax.env.actions import golden_ratio_actions
from lfjax.env.lidar import beam_offsets, lidar_scan
from lfjax.evaluation.evaluator import episode_distribution, evaluate

N_EPISODES = int(os.environ.get("LFJAX_TOUR_EPISODES", "50"))  # episodes per geometry in the evaluation table
SEED = 0
T_START = time.perf_counter()

config = EnvConfig()
env = LeaderFollowerEnv(config)
controller = WaypointController()
run_waypoint = viz.make_rollout(env, controller)  # one compiled episode rollout, reused below

# %% [markdown]
# ## 1. Geometry and the three curriculum phases
#
# Everything the curriculum changes lives in `EnvParams` (wall height, gap position and width, door position
# and width, the LiDAR collision margin $d_{coll}$, the start pose). `curriculum.stage(cfg, episode)` maps the
# global episode count to the phase; `sample_episode_params(key, stage)` draws one episode's geometry:
# phase 1 only jitters the start pose, phase 2 randomises at strength λ, phase 3 at full strength.

# %%
cfg = CurriculumConfig()
rows = ["| episode | phase | gap (m) | door (m) | d_coll (m) | randomisation |", "|---:|---:|---:|---:|---:|---:|"]
for ep in (0, 5_000, 10_000, 20_000, 30_000, 35_000):
    st = curriculum.stage(cfg, ep)
    rows.append(f"| {ep:,} | {int(st.phase)} | {float(st.gap_width):.2f} | {float(st.door_width):.2f} | "
                f"{float(st.d_coll):.2f} | {float(st.strength):.2f} |")
display(Markdown("\n".join(rows)))

# %% [markdown]
# The figure below is `scripts/render_phases.py` (it writes `docs/figures/phases.png`): each panel draws one
# sampled geometry with leader and follower at the start pose, the follower's virtual target (at reset it
# sits exactly on the follower), the LiDAR rays, the $d_{coll}$ arc, and the waypoint controller's path.

# %%
fig, panels = viz.plot_phases(jax.random.PRNGKey(2), run=run_waypoint)
plt.show()
for p in panels:
    print(f"phase {p['phase']}: wall y={p['wall_y']:.2f}, gap {p['gap_width']:.2f} at x={p['gap_x']:.2f}, "
          f"door {p['door_width']:.2f} at y={p['door_y']:.2f} -> waypoint {p['outcome']} in {p['time']:.1f} s")

# %% [markdown]
# ## 2. One LiDAR scan
#
# 21 beams evenly over ±60° of the heading, range 3 m, computed in closed form against the 7 wall segments
# (no occupancy grid). An episode ends in a leader collision as soon as the minimum reading drops below
# $d_{coll}$ (0.50 m on the evaluation geometries); the reward's quartic LiDAR penalty starts at
# $d_{saf}$ = 0.65 m.

# %%
hard = eval_params("hard")
pose = np.array([3.35, 3.15, 1.2])  # approaching the 2.0 m gap from the lower left
ranges = np.asarray(lidar_scan(jnp.asarray(pose[:2]), jnp.asarray(pose[2]), geo.wall_segments(hard)))
offsets = np.asarray(beam_offsets(config.num_beams, config.fov))
print(f"min range {ranges.min():.2f} m on beam {ranges.argmin()} ({math.degrees(offsets[ranges.argmin()]):+.0f}°);"
      f" d_coll = {float(hard.d_coll):.2f} -> {'collision' if ranges.min() < float(hard.d_coll) else 'safe'}")

fig = plt.figure(figsize=(10, 4.2))
ax = fig.add_subplot(1, 2, 1)
viz.draw_world(ax, hard)
viz.LidarArtist(ax, pose, ranges, config.fov, config.max_range)
viz.draw_d_coll(ax, pose, float(hard.d_coll), config.fov)
viz.RobotArtist(ax, pose, config.body_radius, viz.COLORS["leader"], "L")
ax.set_xlim(0.5, 7.0)
ax.set_ylim(1.0, 6.0)
ax.set_title("rays to their hit points (Hard geometry)", fontsize=9)
pax = fig.add_subplot(1, 2, 2, projection="polar")
pax.set_theta_zero_location("N")  # the heading points up, positive offsets (to the left) counter-clockwise
pax.plot(offsets, ranges, "o-", color=viz.COLORS["beam"], ms=3, lw=1, label="range")
grid = np.linspace(offsets[0], offsets[-1], 100)
for r, name, ls in ((float(hard.d_coll), "$d_{coll}$", "--"), (0.65, "$d_{saf}$", ":"),
                    (config.max_range, "max range", "-")):
    pax.plot(grid, np.full_like(grid, r), ls=ls, lw=1, color="0.4" if name == "max range" else "k", label=name)
pax.set_thetamin(-90)
pax.set_thetamax(90)
pax.set_rmax(3.1)
pax.set_title("range per beam (polar, heading up)", fontsize=9)
pax.legend(loc="lower left", fontsize=7, bbox_to_anchor=(-0.1, -0.05))
fig.tight_layout()
plt.show()

# %% [markdown]
# ## 3. The follower's 4-step delay
#
# Each step the leader's pose is pushed into a ring buffer of length $\tau$ + 1 = 5; the follower's virtual
# target is $d_{des}$ behind the **oldest** entry, i.e. the leader's pose 4 steps (0.4 s) ago. We drive the
# leader with a fixed action sequence — east, a sharp left turn, a short straight, a sharp right turn, east
# again, then (nearly) stop — and compare the follower with and without the delay. There is no ω = 0 action,
# so "straight" alternates ω = ±φ⁻³ and "stop" is v = 0 with the same alternation.

# %%
table = np.asarray(golden_ratio_actions())
act = {name: int(np.argmin(np.abs(table[:, 0] - v) + np.abs(table[:, 1] - w)))
       for name, (v, w) in {"fwd_l": (0.5, 0.236), "fwd_r": (0.5, -0.236), "left": (0.5, 1.0),
                            "right": (0.5, -1.0), "stop_l": (0.0, 0.236), "stop_r": (0.0, -0.236)}.items()}
straight = lambda n: [act["fwd_l"], act["fwd_r"]] * (n // 2)  # noqa: E731
seq = (straight(20) + [act["left"]] * 16 + straight(10) + [act["right"]] * 16 + straight(20)
       + [act["stop_l"], act["stop_r"]] * 20)
open_world = fixed_geometry(gap_width=3.0, door_width=2.0, d_coll=0.35).replace(start_x=1.5, start_y=1.5,
                                                                                 start_theta=0.0)

trajs = {}
for tau in (4, 0):
    cfg_tau = EnvConfig(tau_delay=tau)
    trajs[tau] = viz.make_rollout(LeaderFollowerEnv(cfg_tau), viz.action_sequence_policy(seq), len(seq))(open_world)
    print(f"tau_delay={tau}: {trajs[tau].outcome} after {trajs[tau].steps} steps")
tr = trajs[4]

# The virtual target is d_des behind the leader's pose 4 steps earlier (before the first 4 steps: the start pose).
lag = config.tau_delay
delayed = tr.leader[np.maximum(np.arange(tr.steps + 1) - lag, 0)]
expected = delayed[:, :2] - config.d_des * np.stack([np.cos(delayed[:, 2]), np.sin(delayed[:, 2])], -1)
print("target == leader(t-4) - d_des * heading(t-4):", np.allclose(tr.target, expected, atol=1e-5))

# %%
t = np.arange(tr.steps + 1) * config.dt
fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.0), gridspec_kw={"width_ratios": [1.35, 1, 1]})
ax = axes[0]
ax.plot(tr.leader[:, 0], tr.leader[:, 1], color=viz.COLORS["leader"], lw=1.6, label="leader")
ax.plot(tr.target[:, 0], tr.target[:, 1], color=viz.COLORS["target"], lw=1, ls="--", label="virtual target (τ=4)")
ax.plot(tr.follower[:, 0], tr.follower[:, 1], color=viz.COLORS["follower"], lw=1.6, label="follower (τ=4)")
ax.plot(trajs[0].follower[:, 0], trajs[0].follower[:, 1], color="0.5", lw=1, ls=":", label="follower (τ=0)")
for k in range(0, tr.steps + 1, 12):  # simultaneous positions joined: L(t) – target(t) – F(t)
    pts = np.stack([tr.leader[k, :2], tr.target[k], tr.follower[k, :2]])
    ax.plot(pts[:, 0], pts[:, 1], color="0.75", lw=0.6, zorder=0)
    ax.plot(*tr.leader[k, :2], "o", ms=3, color=viz.COLORS["leader"])
    ax.plot(*tr.follower[k, :2], "o", ms=3, color=viz.COLORS["follower"])
ax.set_aspect("equal")
ax.set_title("paths (grey: same instant, every 1.2 s)", fontsize=9)
ax.legend(fontsize=7, loc="upper left")
ax = axes[1]
ax.plot(t, np.unwrap(tr.leader[:, 2]), color=viz.COLORS["leader"], label="θ leader(t)")
ax.plot(t, np.unwrap(delayed[:, 2]), color=viz.COLORS["target"], ls="--", label="θ leader(t − 4 steps) = target")
ax.plot(t, np.unwrap(tr.follower[:, 2]), color=viz.COLORS["follower"], label="θ follower(t)")
ax.set_xlabel("time (s)")
ax.set_ylabel("heading (rad)")
ax.set_title("headings: the target lags the leader by 0.4 s", fontsize=9)
ax.legend(fontsize=7)
ax = axes[2]
for tau, ls in ((4, "-"), (0, ":")):
    d = np.hypot(*(trajs[tau].leader[:, :2] - trajs[tau].follower[:, :2]).T)
    ax.plot(t[: len(d)], d, ls=ls, color=viz.COLORS["follower"] if tau else "0.5", label=f"|L − F|, τ = {tau}")
ax.axhline(config.d_des, color="k", lw=0.8, ls="--", label="$d_{des}$")
ax.set_xlabel("time (s)")
ax.set_ylabel("distance (m)")
ax.set_title("leader–follower distance", fontsize=9)
ax.legend(fontsize=7)
fig.tight_layout()
plt.show()
d4 = np.hypot(*(tr.leader[:, :2] - tr.follower[:, :2]).T)
moving = slice(lag, len(seq) - 40)
print(f"while the leader moves at 0.5 m/s: |L-F| = {d4[moving].mean():.2f} m on average (max {d4[moving].max():.2f});"
      f" after it stops: {d4[-1]:.2f} m (d_des = {config.d_des})")

# %% [markdown]
# The follower's speed is capped at 0.45 m/s while the leader's top speed is 0.5 m/s, and the PD law needs an
# along-track error of about 0.56 m to command that cap. So when the leader drives at full speed the distance
# grows well beyond $d_{des}$ (delay: about 0.2 m more; speed cap: about 0.05 m per second), and it only
# settles back towards $d_{des}$ once the leader slows down.

# %% [markdown]
# ## 4. The waypoint controller
#
# `WaypointController` is privileged: it reads the geometry and the leader pose, heads for a pursuit point on
# the gap → door → goal centre line, and picks the table action whose 4-step rollout ends nearest it, ruling
# out rollouts that end with the LiDAR under 0.56 m or too close to the follower. It exists to show every
# evaluation geometry is solvable with the 40 actions under our collision rule. One episode on Hard, with the
# evaluator's start jitter (`scripts/rollout.py` animates the same episode as a GIF):

# %%
params = episode_distribution("hard").sample(jax.random.PRNGKey(SEED))
traj = run_waypoint(params)
print(f"{traj.outcome} after {traj.steps} steps ({traj.time:.1f} s); min LiDAR {traj.lidar_min[1:].min():.3f} m, "
      f"final goal distance {traj.final_goal_distance:.2f} m")

fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.4), gridspec_kw={"width_ratios": [1, 1.1]})
viz.draw_world(ax, params)
viz.draw_trajectory(ax, traj)
for k in range(0, traj.steps, 40):  # earlier poses, faint
    for pose_k, colour in ((traj.leader[k], viz.COLORS["leader"]), (traj.follower[k], viz.COLORS["follower"])):
        ax.add_patch(plt.Circle(tuple(pose_k[:2]), config.body_radius, fc=colour, alpha=0.25, ec="none"))
viz.draw_scene(ax, traj, traj.steps, params, config, d_coll=False)
ax.set_title(f"Hard, seed {SEED}: {traj.outcome} in {traj.time:.1f} s", fontsize=9)
tt = np.arange(traj.steps + 1) * config.dt
ax2.plot(tt[1:], traj.lidar_min[1:], color=viz.COLORS["beam"], label="leader: min LiDAR")
ax2.plot(tt, traj.follower_clearance, color=viz.COLORS["follower"], label="follower: wall clearance")
ax2.axhline(float(params.d_coll), color=viz.COLORS["beam"], ls="--", lw=0.8, label="$d_{coll}$ = 0.50")
ax2.axhline(0.65, color="k", ls=":", lw=0.8, label="$d_{saf}$ = 0.65")
ax2.set_xlabel("time (s)")
ax2.set_ylabel("m")
ax2.set_ylim(0, 3.1)
ax2.legend(fontsize=7)
ax2.set_title("clearances along the episode", fontsize=9)
fig.tight_layout()
plt.show()

# %% [markdown]
# ### Scores on the named geometries
#
# `lfjax.evaluation.evaluate` runs `N_EPISODES` greedy episodes per geometry in one compiled, vmapped rollout
# (fixed evaluation key; the start jitter of world.md §12 on the fixed geometries, a fresh full-strength
# randomised geometry per episode for *generalization*).

# %%
rows = ["| geometry | gap / door (m) | episodes | success | collision | timeout | time to goal (s) | final dist (m) |",
        "|---|---|---:|---:|---:|---:|---:|---:|"]
for name in ("easy", "medium", "hard", "generalization"):
    m = evaluate(controller, name, num_episodes=N_EPISODES)
    gap, door = geo.EVAL_WIDTHS[name]
    lo, hi = m["success_ci95"]
    ttg = "–" if m["time_to_goal_mean"] is None else f"{m['time_to_goal_mean']:.1f} ± {m['time_to_goal_std']:.1f}"
    rows.append(f"| {name} | {gap:.1f} / {door:.1f} | {m['num_episodes']} | {100 * m['success_rate']:.0f}% "
                f"[{100 * lo:.0f}, {100 * hi:.0f}] | {100 * m['collision_rate']:.0f}% | "
                f"{100 * m['timeout_rate']:.0f}% | {ttg} | "
                f"{m['final_distance_mean']:.2f} ± {m['final_distance_std']:.2f} |")
display(Markdown("\n".join(rows)))
print(f"notebook ran in {time.perf_counter() - T_START:.0f} s")
