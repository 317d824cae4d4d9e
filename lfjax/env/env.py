"""`LeaderFollowerEnv`: gymnax-style functional API over a static `EnvConfig` and a traced `EnvParams`.

    env = LeaderFollowerEnv(EnvConfig())
    state = env.reset(key, params)
    state = env.step(key, state, action, params)   # action: int index into the action table

The state is a pytree (Brax-style `struct.dataclass`) carrying poses, the follower's delay ring buffer,
previous command, breach flags, step count, `obs`, `reward`, `terminated`, `truncated`, and `info` (the
reward broken down by term and the outcome label). No auto-reset here: see `wrappers.AutoReset`.
Out-of-range action indices are clipped into [0, num_actions − 1] (documented and tested).
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lfjax.env import dynamics as dyn
from lfjax.env import faults as flt
from lfjax.env import follower as fol
from lfjax.env import geometry as geo
from lfjax.env.actions import ACTION_TABLES, action_table
from lfjax.env.kinematics import unicycle_step, wrap_angle
from lfjax.env.lidar import clearance, crosses_any, lidar_scan
from lfjax.env.reward import REWARD_TERMS, RewardConfig, reward_terms, total_reward

# Outcome labels (world.md §9); 0 while the episode runs.
RUNNING, SUCCESS, COLLISION_LEADER, COLLISION_FOLLOWER, COLLISION_ROBOTS, TIMEOUT = range(6)
OUTCOMES = ("running", "success", "collision_leader", "collision_follower", "collision_robots", "timeout")
OBS_DIM = 15  # head entries of the default layout; + num_beams LiDAR readings = 36 with the default 21 beams
MAX_FOLLOWERS = 8
START_WALL_MARGIN = 0.5  # m, a folded start chain turns this far from the side wall (world.md §17)
TRAIL_SPACING = 0.25  # × d_des, breadcrumb spacing of the leader topology's received path
LEADER_V_MAX, LEADER_OMEGA_MAX = 0.5, 1.0  # the action tables' maxima (world.md §5), used by the autopilot
TOPOLOGIES = ("leader", "predecessor")
SUCCESS_MODES = ("leader", "platoon")
FOLLOWER_OBS = ("first", "first_and_last")

# One frame's head (world.md §7): entry names in order, the default 15; "first_and_last" appends 4.
HEAD_NAMES = ("e_x", "e_y", "d_target", "d_lf", "sin_theta", "cos_theta", "sin_psi", "cos_psi", "gap_passed",
              "door_passed", "v_prev", "omega_prev", "sin_beta", "cos_beta", "follower_clearance")
LAST_FOLLOWER_NAMES = ("d_last", "sin_beta_last", "cos_beta_last", "last_follower_clearance")
VELOCITY_NAMES = ("v_meas", "omega_meas")  # velocity_obs: the leader's executed (v, ω) over the last step


@dataclasses.dataclass(frozen=True)
class ObsLayout:
    """Where everything sits in one observation frame (gymnax's get_obs / observation_space in one place).

    Named slices into a frame: `target_error` (e_x, e_y), `target_distance`, `follower_distance`,
    `heading` (sin, cos θ_L), `target_bearing` (sin, cos ψ), `milestones` (gap_passed, door_passed),
    `prev_action` (v, ω), `follower_bearing` (sin, cos β), `follower_clearance`, `last_follower` (empty
    unless follower_obs = "first_and_last": d_last, sin, cos β_last, clearance), `velocity` (empty unless
    velocity: v_meas, ω_meas), `lidar`."""

    num_beams: int = 21
    follower_obs: str = "first"
    velocity: bool = False

    @property
    def head_names(self) -> tuple[str, ...]:
        last = LAST_FOLLOWER_NAMES if self.follower_obs == "first_and_last" else ()
        return HEAD_NAMES + last + (VELOCITY_NAMES if self.velocity else ())

    @property
    def head_dim(self) -> int:
        return len(self.head_names)

    @property
    def dim(self) -> int:
        return self.head_dim + self.num_beams

    def index(self, name: str) -> int:
        """Position of a head entry by its name (`HEAD_NAMES`, `LAST_FOLLOWER_NAMES`)."""
        return self.head_names.index(name)

    target_error = property(lambda self: slice(0, 2))
    target_distance = property(lambda self: slice(2, 3))
    follower_distance = property(lambda self: slice(3, 4))
    heading = property(lambda self: slice(4, 6))
    target_bearing = property(lambda self: slice(6, 8))
    milestones = property(lambda self: slice(8, 10))
    prev_action = property(lambda self: slice(10, 12))
    follower_bearing = property(lambda self: slice(12, 14))
    follower_clearance = property(lambda self: slice(14, 15))
    last_follower = property(lambda self: slice(OBS_DIM, self.head_dim - 2 * self.velocity))
    measured_velocity = property(lambda self: slice(self.head_dim - 2 * self.velocity, self.head_dim))
    lidar = property(lambda self: slice(self.head_dim, self.dim))

    def bounds(self, cfg: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
        """Finite per-entry (low, high) of one frame → two float32 [dim] arrays: LiDAR, flags, sin/cos and the
        previous command in their natural ranges, distances within what max_steps of travel can reach."""
        travel = (LEADER_V_MAX + cfg.follower_v_max) * cfg.dt * cfg.max_steps
        reach = geo.WORLD_SIZE * math.sqrt(2.0) + geo.GOAL_OFFSET + cfg.num_followers * cfg.d_des + travel
        pos, dlf = reach / cfg.obs_pos_scale, reach / cfg.obs_dlf_scale
        lo = [-pos, -pos, 0.0, 0.0, -1, -1, -1, -1, 0, 0, 0, -1, -1, -1, 0]
        hi = [pos, pos, pos, dlf, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
        if self.follower_obs == "first_and_last":
            lo, hi = lo + [0.0, -1, -1, 0], hi + [dlf, 1, 1, 1]
        if self.velocity:  # fault noise may push the executed (v, ω) past the commanded range
            lo, hi = lo + [-2.0, -3.0], hi + [2.0, 3.0]
        return (np.array(lo + [0.0] * self.num_beams, np.float32), np.array(hi + [1.0] * self.num_beams, np.float32))


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Everything that fixes shapes or is constant over training (units m, s, rad)."""

    dt: float = 0.1
    max_steps: int = 500
    num_beams: int = 21
    fov: float = 2 * math.pi / 3
    max_range: float = 3.0
    body_radius: float = 0.25
    goal_radius: float = 0.30
    d_des: float = 0.90
    tau_delay: int = 4  # the delay buffer's size − 1: the bound on EnvParams.delay_max
    k_vp: float = 0.8
    k_vd: float = 0.1
    k_wp: float = 1.4
    k_wd: float = 0.1
    follower_v_max: float = 0.45
    follower_omega_max: float = 1.0
    action_table: str = "golden_ratio"
    collision_mode: str = "lidar"  # "lidar": min LiDAR < d_coll or a body touches; "body": bodies only
    target_mode: str = "milestones"  # "milestones": gap → door → goal; "goal": the final goal only
    obs_pos_scale: float = 8.0  # target errors and distance are divided by this (the world size)
    obs_dlf_scale: float = 2.0  # leader–follower distance is divided by this
    reward: RewardConfig = dataclasses.field(default_factory=RewardConfig)
    # Platoons (world.md §17)
    num_followers: int = 1  # N followers in a chain behind the leader
    follower_topology: str = "predecessor"  # "predecessor": i tracks robot i−1; "leader": all track the leader
    success_mode: str = "leader"  # "leader": the leader reaches the goal; "platoon": every robot is out
    follower_obs: str = "first"  # "first": 36 per frame (follower 1); "first_and_last": + 4 of follower N
    velocity_obs: bool = False  # + 2 per frame: the leader's executed (v, ω) as odometry measures it (§18)
    faults: flt.FaultConfig = dataclasses.field(default_factory=flt.FaultConfig)  # world.md §16; off by default
    dynamics: dyn.DynamicsConfig = dataclasses.field(default_factory=dyn.DynamicsConfig)  # world.md §18; off

    def __post_init__(self) -> None:
        self.validate()

    @property
    def obs_layout(self) -> ObsLayout:
        return ObsLayout(self.num_beams, self.follower_obs, self.velocity_obs)

    @property
    def obs_dim(self) -> int:
        return self.obs_layout.dim

    @property
    def num_actions(self) -> int:
        return 40

    @property
    def trail_length(self) -> int:
        """Breadcrumbs per follower in the leader topology (enough for N·d_des of path), 0 otherwise."""
        return int(math.ceil(self.num_followers / TRAIL_SPACING)) + 2 if self.follower_topology == "leader" else 0

    def validate(self) -> None:
        """Raise `ValueError` naming the field and its allowed range."""

        def need(name: str, ok: bool, allowed: str) -> None:
            if not ok:
                raise ValueError(f"EnvConfig.{name} must be {allowed}, got {getattr(self, name)!r}")

        def pos(name: str) -> None:
            v = getattr(self, name)
            need(name, isinstance(v, (int, float)) and math.isfinite(v) and v > 0, "in (0, inf)")

        def nonneg(name: str) -> None:
            v = getattr(self, name)
            need(name, isinstance(v, (int, float)) and math.isfinite(v) and v >= 0, "in [0, inf)")

        for name in ("dt", "max_range", "body_radius", "goal_radius", "d_des", "follower_v_max",
                     "follower_omega_max", "obs_pos_scale", "obs_dlf_scale"):
            pos(name)
        for name in ("k_vp", "k_vd", "k_wp", "k_wd"):
            nonneg(name)
        need("max_steps", isinstance(self.max_steps, int) and self.max_steps >= 1, "an int in [1, inf)")
        need("num_beams", isinstance(self.num_beams, int) and self.num_beams >= 1, "an int in [1, inf)")
        need("tau_delay", isinstance(self.tau_delay, int) and self.tau_delay >= 0, "an int in [0, inf)")
        need("fov", isinstance(self.fov, (int, float)) and 0 < self.fov <= 2 * math.pi, "in (0, 2π]")
        need("action_table", self.action_table in ACTION_TABLES, f"one of {sorted(ACTION_TABLES)}")
        need("collision_mode", self.collision_mode in ("lidar", "body"), "one of ['body', 'lidar']")
        need("target_mode", self.target_mode in ("milestones", "goal"), "one of ['goal', 'milestones']")
        need("num_followers", isinstance(self.num_followers, int) and not isinstance(self.num_followers, bool)
             and 1 <= self.num_followers <= MAX_FOLLOWERS, f"an int in [1, {MAX_FOLLOWERS}]")
        need("follower_topology", self.follower_topology in TOPOLOGIES, f"one of {sorted(TOPOLOGIES)}")
        need("success_mode", self.success_mode in SUCCESS_MODES, f"one of {sorted(SUCCESS_MODES)}")
        need("follower_obs", self.follower_obs in FOLLOWER_OBS, f"one of {sorted(FOLLOWER_OBS)}")
        need("velocity_obs", isinstance(self.velocity_obs, bool), "a bool")
        if not isinstance(self.reward, RewardConfig):
            raise ValueError(f"EnvConfig.reward must be a RewardConfig, got {type(self.reward).__name__}")
        self.reward.validate()
        if not isinstance(self.faults, flt.FaultConfig):
            raise ValueError(f"EnvConfig.faults must be a FaultConfig, got {type(self.faults).__name__}")
        if not isinstance(self.dynamics, dyn.DynamicsConfig):
            raise ValueError(f"EnvConfig.dynamics must be a DynamicsConfig, got {type(self.dynamics).__name__}")
        self.dynamics.check_lag(self.dt)


@struct.dataclass
class EnvState:
    """One env's state; every leaf is an array (batched along a leading axis inside a vmap). N followers,
    L = tau_delay + 1 buffer slots, K = `EnvConfig.trail_length` breadcrumbs."""

    leader: jax.Array  # [3] (x, y, θ)
    follower: jax.Array  # [N, 3] follower i at row i − 1
    delay_buffer: jax.Array  # [N, L, 3] the last L messages sent on each link (ring buffer)
    delay_head: jax.Array  # [] int32, next write slot
    follower_errors: jax.Array  # [N, 3] previous (e_x, e_y, e_θ) for the PD derivative
    prev_action: jax.Array  # [2] previous (v, ω) of the leader
    gap_passed: jax.Array  # [] bool
    door_passed: jax.Array  # [] bool
    d_geo: jax.Array  # [] distance to the goal through the remaining milestones
    step_count: jax.Array  # [] int32
    faults: flt.FaultParams  # this episode's fault levels (all zero unless EnvConfig.faults is enabled)
    commands: jax.Array  # [4, 2] the leader's last commands, newest first (the latency buffer)
    drift: jax.Array  # [3] the odometry estimate's error (dx, dy, dθ)
    obs: jax.Array  # [obs_dim]
    reward: jax.Array  # []
    terminated: jax.Array  # [] bool (success or collision)
    truncated: jax.Array  # [] bool (time-out)
    info: dict  # reward terms, "outcome" [] int32, "lidar_min", "follower_clearance", "goal_distance", ...
    delay_arrival: jax.Array  # [N, L] int32 step at which each buffered message arrives (NEVER: lost)
    received: jax.Array  # [N, 3] the newest message each follower has received
    received_step: jax.Array  # [N] int32 the step it was sent
    trail: jax.Array | None  # [N, K, 2] breadcrumbs of the received leader path, newest first (leader topology)
    leader_arrived: jax.Array  # [] bool, the leader has reached the goal (platoon mode: autopilot)
    # Robot dynamics (world.md §18); None unless EnvConfig.dynamics is enabled. R = N + 1 robots, leader first.
    velocity: jax.Array | None = None  # [R, 2] each robot's executed (v, ω)
    command_history: jax.Array | None = None  # [R, MAX_LAG_STEPS + 1, 2] each robot's commands, newest first
    robot_dynamics: dyn.RobotDynamics | None = None  # this episode's [R] limits, lags and time constants


def start_chain(cfg: EnvConfig, leader: jax.Array) -> jax.Array:
    """The followers' start poses [N, 3] behind the leader pose [3] (world.md §17).

    Follower 1 sits d_des behind the leader along its heading (world.md §2). Two in a straight line do not
    fit below the inner wall, so the chain folds: from follower 1 it runs along the row y = y_1 towards the
    side wall with more room, each d_des from the last, turns up one row (d_des) START_WALL_MARGIN from that
    wall, and runs back. Each follower k < N faces the one in front from its successor's side (so the one
    behind sits exactly d_des behind it along its heading, eq. 4's target); the last faces its predecessor."""
    first = leader - jnp.stack([cfg.d_des * jnp.cos(leader[2]), cfg.d_des * jnp.sin(leader[2]), 0.0])  # [3]
    n = cfg.num_followers
    if n == 1:
        return first[None]
    d = cfg.d_des
    sx = jnp.where(first[0] <= geo.WORLD_SIZE / 2, 1.0, -1.0)
    room = jnp.where(sx > 0, geo.WORLD_SIZE - START_WALL_MARGIN - first[0], first[0] - START_WALL_MARGIN)
    n1 = jnp.floor(room / d)  # links that fit along the first row
    j = jnp.arange(1, n, dtype=jnp.float32)  # [N-1] links behind follower 1
    along = jnp.where(j <= n1, j, jnp.where(j == n1 + 1, n1, 2 * n1 + 1 - j))
    up = (j > n1).astype(jnp.float32)
    pts = jnp.concatenate([first[None, :2], first[None, :2] + d * jnp.stack([sx * along, up], -1)])  # [N, 2]
    ahead = jnp.concatenate([pts[:-1] - pts[1:], (pts[-2] - pts[-1])[None]])  # [N, 2] towards the front
    return jnp.concatenate([pts, jnp.arctan2(ahead[:, 1], ahead[:, 0])[:, None]], -1)


def _chain_path(leader: jax.Array, followers: jax.Array) -> jax.Array:
    """The start chain as a polyline leader → follower 1 → … → follower N → [N + 1, 2]."""
    return jnp.concatenate([leader[None, :2], followers[:, :2]])


def _target_and_dgeo(
    cfg: EnvConfig, pos: jax.Array, params: geo.EnvParams, gap_passed: jax.Array, door_passed: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """Current target point [2] and d_geo [] (goal distance through the remaining milestones)."""
    gap, door, goal = geo.gap_centre(params), geo.door_centre(params), geo.goal_position(params)
    if cfg.target_mode == "goal":
        return goal, _length(goal - pos)
    door_to_goal = _length(goal - door)
    d_before_gap = _length(gap - pos) + _length(door - gap) + door_to_goal
    d_before_door = _length(door - pos) + door_to_goal
    d_after = _length(goal - pos)
    target = jnp.where(door_passed, goal, jnp.where(gap_passed, door, gap))
    d_geo = jnp.where(door_passed, d_after, jnp.where(gap_passed, d_before_door, d_before_gap))
    return target, d_geo


def _length(v: jax.Array) -> jax.Array:
    """Euclidean length of a 2-vector [2] → [], written out: `jnp.linalg.norm` lowers to a reduction, which
    XLA's CPU backend runs as a separate library call per use (eight per step), where this fuses."""
    return jnp.sqrt(v[0] * v[0] + v[1] * v[1])


def _smallest(ranges: jax.Array) -> jax.Array:
    """min over the beams [N] → [], as a chain of elementwise minimums (same reason as `_length`)."""
    best = ranges[0]
    for k in range(1, ranges.shape[0]):
        best = jnp.minimum(best, ranges[k])
    return best


def _in_leader_frame(c: jax.Array, s: jax.Array, rel: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """A world-frame offset rel [2] in the leader's frame (heading cos c, sin s) → (x ahead, y left, |rel|)."""
    return c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], _length(rel)


def _ratio(a: jax.Array, d: jax.Array, at_zero: jax.Array | float) -> jax.Array:
    """a / d clipped to [−1, 1] for a component a of a vector of length d; `at_zero` where d = 0."""
    return jnp.where(d > 0, jnp.clip(a / jnp.where(d > 0, d, 1.0), -1.0, 1.0), at_zero)


def _sin_cos(y: jax.Array, x: jax.Array, d: jax.Array) -> tuple[jax.Array, jax.Array]:
    # sin/cos of a bearing straight from its frame coordinates: the same numbers as sin(atan2(y, x)) and
    # cos(atan2(y, x)) without three transcendentals per bearing (atan2(0, 0) = 0 → (0, 1) at distance 0);
    # clipped because the rounded ratio can exceed 1 by an ulp.
    return _ratio(y, d, 0.0), _ratio(x, d, 1.0)


def _observe(
    cfg: EnvConfig,
    leader: jax.Array,
    followers: jax.Array,
    target: jax.Array,
    ranges: jax.Array,
    prev_action: jax.Array,
    gap_passed: jax.Array,
    door_passed: jax.Array,
    follower_clear: jax.Array,
    velocity: jax.Array | None = None,
) -> jax.Array:
    """The single-frame observation → [obs_layout.dim] (world.md §7, §17; every distance over a fixed
    scale). followers [N, 3], follower_clear [N]: follower 1 always, follower N with "first_and_last";
    velocity [2] the leader's executed (v, ω), read with velocity_obs."""
    c, s = jnp.cos(leader[2]), jnp.sin(leader[2])
    e_x, e_y, dist = _in_leader_frame(c, s, target - leader[:2])  # target bearing ψ = atan2(e_y, e_x)
    f_x, f_y, dist_f = _in_leader_frame(c, s, followers[0, :2] - leader[:2])  # follower bearing β
    sin_psi, cos_psi = _sin_cos(e_y, e_x, dist)
    sin_beta, cos_beta = _sin_cos(f_y, f_x, dist_f)
    head = [
        e_x / cfg.obs_pos_scale,
        e_y / cfg.obs_pos_scale,
        dist / cfg.obs_pos_scale,
        dist_f / cfg.obs_dlf_scale,
        s, c,
        sin_psi, cos_psi,
        gap_passed.astype(jnp.float32), door_passed.astype(jnp.float32),
        prev_action[0] / 0.5, prev_action[1] / 1.0,
        sin_beta, cos_beta,
        jnp.minimum(follower_clear[0] / cfg.max_range, 1.0),
    ]
    if cfg.follower_obs == "first_and_last":
        l_x, l_y, dist_l = _in_leader_frame(c, s, followers[-1, :2] - leader[:2])
        head += [dist_l / cfg.obs_dlf_scale, *_sin_cos(l_y, l_x, dist_l),
                 jnp.minimum(follower_clear[-1] / cfg.max_range, 1.0)]
    if cfg.velocity_obs:
        head += [velocity[0] / LEADER_V_MAX, velocity[1] / LEADER_OMEGA_MAX]
    return jnp.concatenate([jnp.stack(head), ranges / cfg.max_range]).astype(jnp.float32)


def _pairs(num_robots: int) -> list[tuple[int, int]]:
    """Every pair (i, j), i < j, of robot indices (0 = the leader, k = follower k)."""
    return [(i, j) for i in range(num_robots) for j in range(i + 1, num_robots)]


def _first_true(flags: jax.Array) -> jax.Array:
    """Index [] int32 of the first True in flags [N] (−1 when none), as a chain of wheres."""
    idx = jnp.full((), -1, jnp.int32)
    for k in range(flags.shape[0] - 1, -1, -1):
        idx = jnp.where(flags[k], jnp.int32(k), idx)
    return idx


class LeaderFollowerEnv:
    """The leader–follower world of the paper (world.md §2–9). Stateless object; all state is in `EnvState`."""

    def __init__(self, config: EnvConfig | None = None):
        self.config = config if config is not None else EnvConfig()
        self.actions = action_table(self.config.action_table)  # [40, 2]

    @property
    def obs_dim(self) -> int:
        return self.config.obs_dim

    @property
    def num_actions(self) -> int:
        return self.actions.shape[0]

    def default_params(self) -> geo.EnvParams:
        return geo.fixed_geometry()

    def _scan(self, pose: jax.Array, segments: jax.Array) -> jax.Array:
        cfg = self.config
        return lidar_scan(pose[:2], pose[2], segments, cfg.num_beams, cfg.fov, cfg.max_range)

    def _trail_spacing(self) -> float:
        return TRAIL_SPACING * self.config.d_des

    def _arc(self) -> jax.Array:
        """Arc length of each follower's target behind the received leader pose (leader topology) → [N]."""
        return self.config.d_des * jnp.arange(1, self.config.num_followers + 1, dtype=jnp.float32)

    def _senders(self, leader: jax.Array, followers: jax.Array) -> jax.Array:
        """The pose each link carries [N, 3]: robot i − 1 for follower i (predecessor), or the leader."""
        if self.config.follower_topology == "leader":
            return jnp.broadcast_to(leader, followers.shape)
        return jnp.concatenate([leader[None], followers[:-1]])

    def _targets(self, received: jax.Array, trail: jax.Array | None) -> jax.Array:
        """Each follower's virtual target [N, 2] from its received pose [N, 3] (and trail [N, K, 2])."""
        cfg = self.config
        if cfg.follower_topology == "predecessor":
            return jax.vmap(fol.virtual_target, in_axes=(0, None))(received, cfg.d_des)
        paths = jnp.concatenate([received[:, None, :2], trail], 1)  # [N, K + 1, 2]
        return jax.vmap(fol.point_along_path)(paths, self._arc())

    def follower_targets(self, state: EnvState) -> jax.Array:
        """The points [N, 2] the followers chased on the last step (at reset: their start positions)."""
        return self._targets(state.received, state.trail)

    def _observed_scan(self, key: jax.Array, leader: jax.Array, segments: jax.Array, f: flt.FaultParams) -> jax.Array:
        """What the faulty LiDAR reports: a scan at heading θ + scan_offset, with noise and dropout → [N]."""
        return flt.corrupt_scan(key, self._scan(leader.at[2].add(f.scan_offset), segments), f, self.config.max_range)

    def reset(self, key: jax.Array, params: geo.EnvParams) -> EnvState:
        """Start an episode at the pose in `params` (the start jitter comes from the geometry sampler; the key
        only drives the fault model, when it is enabled)."""
        cfg = self.config
        n, length = cfg.num_followers, cfg.tau_delay + 1
        params = geo.as_arrays(params)
        leader = jnp.stack([params.start_x, params.start_y, wrap_angle(params.start_theta)])
        follower = start_chain(cfg, leader)  # [N, 3]
        sent = self._senders(leader, follower)  # [N, 3]
        buffer, head = jax.vmap(fol.init_delay_buffer, in_axes=(0, None))(sent, cfg.tau_delay)
        head = head[0]
        arrival = jnp.zeros((n, length), jnp.int32)  # the start fill counts as received at step 0
        received_step = jnp.zeros((n,), jnp.int32)
        if cfg.follower_topology == "leader":  # crumbs every TRAIL_SPACING·d_des along the start chain
            arcs = self._trail_spacing() * jnp.arange(1, cfg.trail_length + 1, dtype=jnp.float32)
            path = jax.vmap(fol.point_along_path, in_axes=(None, 0))(_chain_path(leader, follower), arcs)
            trail = jnp.broadcast_to(path, (n, cfg.trail_length, 2))
        else:
            trail = None  # (an empty leaf would do, but orbax cannot checkpoint zero-size arrays)
        errors = jax.vmap(fol.point_errors)(follower, self._targets(sent, trail))
        segments = geo.wall_segments(params)
        ranges = self._scan(leader, segments)
        f_clear = jax.vmap(clearance, in_axes=(0, None))(follower[:, :2], segments)  # [N]
        false = jnp.zeros((), bool)
        target, d_geo = _target_and_dgeo(cfg, leader[:2], params, false, false)
        prev_action = jnp.zeros((2,), jnp.float32)
        faults, obs_ranges = params.faults, ranges
        if cfg.faults.enabled:
            k_levels, k_scan = jax.random.split(jax.random.fold_in(key, 1))  # fold_in: the sampler uses `key`
            if cfg.faults.randomise:
                faults = flt.sample_levels(k_levels, faults)
            obs_ranges = self._observed_scan(k_scan, leader, segments, faults)
        obs = _observe(cfg, leader, follower, target, obs_ranges, prev_action, false, false, f_clear, prev_action)
        velocity = history = robot_dynamics = None
        if cfg.dynamics.enabled:  # fold_in(key, 3): its own stream beside the sampler's and the faults'
            robot_dynamics = dyn.sample(jax.random.fold_in(key, 3), cfg.dynamics, n + 1)
            velocity, history = jnp.zeros((n + 1, 2), jnp.float32), dyn.init_history(n + 1)
        info = {k: jnp.zeros((), jnp.float32) for k in REWARD_TERMS}
        info.update(
            outcome=jnp.zeros((), jnp.int32),
            lidar_min=_smallest(ranges),
            follower_clearance=f_clear[0],
            goal_distance=_length(geo.goal_position(params) - leader[:2]),
            follower_clearances=f_clear,
            spacing_error=jnp.zeros((n,), jnp.float32),
            follower_collided=jnp.zeros((n,), bool),
            collided_follower=jnp.full((), -1, jnp.int32),
        )
        return EnvState(
            leader=leader, follower=follower, delay_buffer=buffer, delay_head=head, follower_errors=errors,
            prev_action=prev_action, gap_passed=false, door_passed=false, d_geo=d_geo,
            step_count=jnp.zeros((), jnp.int32), faults=faults, commands=flt.init_commands(),
            drift=jnp.zeros((3,), jnp.float32), obs=obs, reward=jnp.zeros((), jnp.float32),
            terminated=false, truncated=false, info=info, delay_arrival=arrival, received=sent,
            received_step=received_step, trail=trail, leader_arrived=false,
            velocity=velocity, command_history=history, robot_dynamics=robot_dynamics,
        )

    def step(self, key: jax.Array, state: EnvState, action: jax.Array, params: geo.EnvParams) -> EnvState:
        """Advance one dt. `action` is an index into the action table (clipped into range). `key` draws the
        channel's delays and losses (in effect unused under the default fixed, lossless channel) and drives
        the fault model, when it is enabled."""
        cfg = self.config
        n = cfg.num_followers
        params = geo.as_arrays(params)
        a = jnp.clip(jnp.asarray(action, jnp.int32), 0, self.num_actions - 1)
        v, omega = self.actions[a, 0], self.actions[a, 1]  # the command; the wheels may execute another
        if cfg.success_mode == "platoon":  # once at the goal the leader drives on, turning towards +x
            auto_omega = jnp.clip(-2.0 * wrap_angle(state.leader[2]), -LEADER_OMEGA_MAX, LEADER_OMEGA_MAX)
            v = jnp.where(state.leader_arrived, LEADER_V_MAX, v)
            omega = jnp.where(state.leader_arrived, auto_omega, omega)
        commands, drift, v_exec, omega_exec = state.commands, state.drift, v, omega
        if cfg.faults.enabled:
            k_act, k_scan, k_drift = jax.random.split(jax.random.fold_in(key, 2), 3)
            commands, v_exec, omega_exec = flt.actuate(k_act, state.commands, v, omega, state.faults)
            drift = flt.drift_step(k_drift, state.drift, state.faults)

        # Followers: every link sends its robot's pose of s_{t−1}; each follower runs eq. 4 on the newest
        # message it has received (Convention 1: all robots move from s_{t−1}).
        t = state.step_count + 1
        delay, lost = fol.channel_draws(key, n, params.delay_min, params.delay_max, params.packet_loss)
        buffer, head, arrival, received, received_step = fol.channel_step(
            state.delay_buffer, state.delay_head, state.delay_arrival, state.received, state.received_step,
            self._senders(state.leader, state.follower), t, delay, lost)
        trail = state.trail
        if cfg.follower_topology == "leader":
            trail = jax.vmap(fol.trail_push, in_axes=(0, 0, None))(trail, received[:, :2], self._trail_spacing())
        targets = self._targets(received, trail)  # [N, 2]
        errors = jax.vmap(fol.point_errors)(state.follower, targets)  # [N, 3]
        pd = lambda e, e_prev: fol.pd_command(e, e_prev, cfg.dt, cfg.k_vp, cfg.k_vd, cfg.k_wp, cfg.k_wd,  # noqa: E731
                                              cfg.follower_v_max, cfg.follower_omega_max)
        v_f, omega_f = jax.vmap(pd)(errors, state.follower_errors)  # [N], [N]
        velocity, history = state.velocity, state.command_history
        if cfg.dynamics.enabled:  # the commands pass through each robot's lag, time constant and limits
            commands_all = jnp.concatenate([jnp.stack([v_exec, omega_exec])[None], jnp.stack([v_f, omega_f], -1)])
            poses, velocity, history = dyn.advance(
                jnp.concatenate([state.leader[None], state.follower]), velocity, history, commands_all,
                state.robot_dynamics, cfg.dt, cfg.dynamics.substeps)
            leader, follower = poses[0], poses[1:]
        else:
            leader = unicycle_step(state.leader, v_exec, omega_exec, cfg.dt)
            follower = jax.vmap(unicycle_step, in_axes=(0, 0, 0, None))(state.follower, v_f, omega_f, cfg.dt)

        segments = geo.wall_segments(params)
        ranges = self._scan(leader, segments)  # [num_beams]
        lidar_min = _smallest(ranges)
        l_clear = clearance(leader[:2], segments)
        f_clear = jax.vmap(clearance, in_axes=(0, None))(follower[:, :2], segments)  # [N]
        leader_hit = (l_clear < cfg.body_radius) | crosses_any(state.leader[:2], leader[:2], segments)
        if cfg.collision_mode == "lidar":
            leader_hit = leader_hit | (lidar_min < params.d_coll)
        f_cross = jax.vmap(crosses_any, in_axes=(0, 0, None))(state.follower[:, :2], follower[:, :2], segments)
        wall_hit = (f_clear < cfg.body_radius) | f_cross  # [N]
        follower_hit = wall_hit[0]
        for k in range(1, n):
            follower_hit = follower_hit | wall_hit[k]
        # Every pair of robots (0 = the leader); a follower is "involved" if it hit a wall or another robot.
        robots = jnp.concatenate([leader[None, :2], follower[:, :2]])  # [N + 1, 2]
        involved = [wall_hit[k] for k in range(n)]
        robots_hit = jnp.zeros((), bool)
        for i, j in _pairs(n + 1):
            touch = _length(robots[i] - robots[j]) < 2 * cfg.body_radius
            robots_hit = robots_hit | touch
            for r in (i, j):
                if r > 0:
                    involved[r - 1] = involved[r - 1] | touch
        follower_collided = jnp.stack(involved)  # [N]

        gap_passed = state.gap_passed | (leader[1] > params.wall_y)
        door_passed = state.door_passed | (leader[0] > geo.WORLD_SIZE)
        target, d_geo = _target_and_dgeo(cfg, leader[:2], params, gap_passed, door_passed)
        goal_distance = _length(geo.goal_position(params) - leader[:2])
        at_goal = goal_distance < cfg.goal_radius
        if cfg.success_mode == "platoon":  # success once every robot is beyond the door line
            all_out = leader[0] > geo.WORLD_SIZE
            for k in range(n):
                all_out = all_out & (follower[k, 0] > geo.WORLD_SIZE)
            reached = all_out
        else:
            reached = at_goal
        step_count = t
        # The outcome first, then every flag from it: a collision beats reaching the goal, and a time-out counts
        # only if nothing else ended the episode (the later `where` wins). Why this shape: with the flags read
        # from one outcome, XLA stops fusing (= recomputing) the swept-collision and clearance tests into each
        # consumer (it did, ≈ 3×); and a `where` chain vectorises, where `jnp.select` reduced over a stacked
        # [6] axis in scalar code (−15% of the bare step at 4096 envs).
        outcome = jnp.full((), RUNNING, jnp.int32)
        for hit, label in ((step_count >= cfg.max_steps, TIMEOUT), (reached, SUCCESS),
                           (robots_hit, COLLISION_ROBOTS), (follower_hit, COLLISION_FOLLOWER),
                           (leader_hit, COLLISION_LEADER)):
            outcome = jnp.where(hit, jnp.int32(label), outcome)
        success = outcome == SUCCESS
        collision = (outcome >= COLLISION_LEADER) & (outcome <= COLLISION_ROBOTS)
        terminated = success | collision
        truncated = outcome == TIMEOUT

        # cos ψ = cos(atan2(rel) − θ) = (rel · heading) / |rel|; at |rel| = 0, atan2 gives 0, so cos(−θ).
        c_th = jnp.cos(leader[2])
        ahead, _, dist = _in_leader_frame(c_th, jnp.sin(leader[2]), target - leader[:2])
        cos_psi = _ratio(ahead, dist, c_th)
        min_clear = f_clear[0]
        for k in range(1, n):
            min_clear = jnp.minimum(min_clear, f_clear[k])  # r_safety watches the whole chain
        terms = reward_terms(
            cfg.reward, state.d_geo, d_geo, cos_psi, v, omega, state.prev_action[1],
            (gap_passed & ~state.gap_passed).astype(jnp.float32),
            (door_passed & ~state.door_passed).astype(jnp.float32),
            lidar_min, min_clear, success.astype(jnp.float32), collision.astype(jnp.float32),
        )
        if cfg.success_mode == "platoon":  # on autopilot the leader's own terms no longer apply
            for k in ("r_prog", "r_orient", "r_vel", "r_check", "r_smooth", "r_lidar"):
                terms[k] = jnp.where(state.leader_arrived, 0.0, terms[k])
        prev_action = jnp.stack([v, omega])
        obs_pose, obs_ranges = leader, ranges  # what the policy sees: the truth unless faults are enabled
        if cfg.faults.enabled:
            obs_pose, obs_ranges = leader + drift, self._observed_scan(k_scan, leader, segments, state.faults)
        measured = velocity[0] if cfg.dynamics.enabled else jnp.stack([v_exec, omega_exec])  # odometry's (v, ω)
        obs = _observe(cfg, obs_pose, follower, target, obs_ranges, prev_action, gap_passed, door_passed, f_clear,
                       measured)
        info = {k: terms[k].astype(jnp.float32) for k in REWARD_TERMS}
        gap_to_target = targets - follower[:, :2]  # [N, 2]
        info.update(outcome=outcome, lidar_min=lidar_min, follower_clearance=f_clear[0], goal_distance=goal_distance,
                    follower_clearances=f_clear,
                    spacing_error=jnp.sqrt(gap_to_target[:, 0] ** 2 + gap_to_target[:, 1] ** 2),
                    follower_collided=follower_collided, collided_follower=_first_true(follower_collided))
        return EnvState(
            leader=leader, follower=follower, delay_buffer=buffer, delay_head=head, follower_errors=errors,
            prev_action=prev_action, gap_passed=gap_passed, door_passed=door_passed, d_geo=d_geo,
            step_count=step_count, faults=state.faults, commands=commands, drift=drift, obs=obs,
            reward=total_reward(terms), terminated=terminated,
            truncated=truncated, info=info, delay_arrival=arrival, received=received,
            received_step=received_step, trail=trail,
            leader_arrived=state.leader_arrived | (at_goal & (cfg.success_mode == "platoon")),
            velocity=velocity, command_history=history, robot_dynamics=state.robot_dynamics,
        )
