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
from flax import struct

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
OBS_DIM = 15  # + num_beams LiDAR readings; 36 with the default 21 beams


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
    tau_delay: int = 4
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
    faults: flt.FaultConfig = dataclasses.field(default_factory=flt.FaultConfig)  # world.md §16; off by default

    def __post_init__(self) -> None:
        self.validate()

    @property
    def obs_dim(self) -> int:
        return OBS_DIM + self.num_beams

    @property
    def num_actions(self) -> int:
        return 40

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
        if not isinstance(self.reward, RewardConfig):
            raise ValueError(f"EnvConfig.reward must be a RewardConfig, got {type(self.reward).__name__}")
        self.reward.validate()
        if not isinstance(self.faults, flt.FaultConfig):
            raise ValueError(f"EnvConfig.faults must be a FaultConfig, got {type(self.faults).__name__}")


@struct.dataclass
class EnvState:
    """One env's state; every leaf is an array (batched along a leading axis inside a vmap)."""

    leader: jax.Array  # [3] (x, y, θ)
    follower: jax.Array  # [3]
    delay_buffer: jax.Array  # [tau_delay + 1, 3] past leader poses (ring buffer)
    delay_head: jax.Array  # [] int32, next write slot
    follower_errors: jax.Array  # [3] previous (e_x, e_y, e_θ) for the PD derivative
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
    info: dict  # reward terms, "outcome" [] int32, "lidar_min", "follower_clearance", "goal_distance"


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


def _observe(
    cfg: EnvConfig,
    leader: jax.Array,
    follower: jax.Array,
    target: jax.Array,
    ranges: jax.Array,
    prev_action: jax.Array,
    gap_passed: jax.Array,
    door_passed: jax.Array,
    follower_clear: jax.Array,
) -> jax.Array:
    """The single-frame observation → [15 + num_beams] (world.md §7; every distance over a fixed scale)."""
    c, s = jnp.cos(leader[2]), jnp.sin(leader[2])
    e_x, e_y, dist = _in_leader_frame(c, s, target - leader[:2])  # target bearing ψ = atan2(e_y, e_x)
    f_x, f_y, dist_f = _in_leader_frame(c, s, follower[:2] - leader[:2])  # follower bearing β
    # sin/cos of the bearings straight from the frame coordinates: the same numbers as sin(atan2(y, x)) and
    # cos(atan2(y, x)) without three transcendentals per bearing (atan2(0, 0) = 0 → (0, 1) at distance 0);
    # clipped because the rounded ratio can exceed 1 by an ulp.
    sin_cos = lambda y, x, d: (_ratio(y, d, 0.0), _ratio(x, d, 1.0))  # noqa: E731
    sin_psi, cos_psi = sin_cos(e_y, e_x, dist)
    sin_beta, cos_beta = sin_cos(f_y, f_x, dist_f)
    head = jnp.stack([
        e_x / cfg.obs_pos_scale,
        e_y / cfg.obs_pos_scale,
        dist / cfg.obs_pos_scale,
        dist_f / cfg.obs_dlf_scale,
        s, c,
        sin_psi, cos_psi,
        gap_passed.astype(jnp.float32), door_passed.astype(jnp.float32),
        prev_action[0] / 0.5, prev_action[1] / 1.0,
        sin_beta, cos_beta,
        jnp.minimum(follower_clear / cfg.max_range, 1.0),
    ])
    return jnp.concatenate([head, ranges / cfg.max_range]).astype(jnp.float32)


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

    def _observed_scan(self, key: jax.Array, leader: jax.Array, segments: jax.Array, f: flt.FaultParams) -> jax.Array:
        """What the faulty LiDAR reports: a scan at heading θ + scan_offset, with noise and dropout → [N]."""
        return flt.corrupt_scan(key, self._scan(leader.at[2].add(f.scan_offset), segments), f, self.config.max_range)

    def reset(self, key: jax.Array, params: geo.EnvParams) -> EnvState:
        """Start an episode at the pose in `params` (the start jitter comes from the geometry sampler; the key
        only drives the fault model, when it is enabled)."""
        cfg = self.config
        params = geo.as_arrays(params)
        leader = jnp.stack([params.start_x, params.start_y, wrap_angle(params.start_theta)])
        follower = leader - jnp.stack([cfg.d_des * jnp.cos(leader[2]), cfg.d_des * jnp.sin(leader[2]), 0.0])
        buffer, head = fol.init_delay_buffer(leader, cfg.tau_delay)
        errors = fol.target_errors(follower, leader, cfg.d_des)
        segments = geo.wall_segments(params)
        ranges = self._scan(leader, segments)
        f_clear = clearance(follower[:2], segments)
        false = jnp.zeros((), bool)
        target, d_geo = _target_and_dgeo(cfg, leader[:2], params, false, false)
        prev_action = jnp.zeros((2,), jnp.float32)
        faults, obs_ranges = params.faults, ranges
        if cfg.faults.enabled:
            k_levels, k_scan = jax.random.split(jax.random.fold_in(key, 1))  # fold_in: the sampler uses `key`
            if cfg.faults.randomise:
                faults = flt.sample_levels(k_levels, faults)
            obs_ranges = self._observed_scan(k_scan, leader, segments, faults)
        obs = _observe(cfg, leader, follower, target, obs_ranges, prev_action, false, false, f_clear)
        info = {k: jnp.zeros((), jnp.float32) for k in REWARD_TERMS}
        info.update(
            outcome=jnp.zeros((), jnp.int32),
            lidar_min=_smallest(ranges),
            follower_clearance=f_clear,
            goal_distance=_length(geo.goal_position(params) - leader[:2]),
        )
        return EnvState(
            leader=leader, follower=follower, delay_buffer=buffer, delay_head=head, follower_errors=errors,
            prev_action=prev_action, gap_passed=false, door_passed=false, d_geo=d_geo,
            step_count=jnp.zeros((), jnp.int32), faults=faults, commands=flt.init_commands(),
            drift=jnp.zeros((3,), jnp.float32), obs=obs, reward=jnp.zeros((), jnp.float32),
            terminated=false, truncated=false, info=info,
        )

    def step(self, key: jax.Array, state: EnvState, action: jax.Array, params: geo.EnvParams) -> EnvState:
        """Advance one dt. `action` is an index into the action table (clipped into range). The key only
        drives the fault model, when it is enabled."""
        cfg = self.config
        params = geo.as_arrays(params)
        a = jnp.clip(jnp.asarray(action, jnp.int32), 0, self.num_actions - 1)
        v, omega = self.actions[a, 0], self.actions[a, 1]  # the command; the wheels may execute another
        commands, drift, v_exec, omega_exec = state.commands, state.drift, v, omega
        if cfg.faults.enabled:
            k_act, k_scan, k_drift = jax.random.split(jax.random.fold_in(key, 2), 3)
            commands, v_exec, omega_exec = flt.actuate(k_act, state.commands, v, omega, state.faults)
            drift = flt.drift_step(k_drift, state.drift, state.faults)

        # Follower: PD on the target behind the leader pose from tau_delay steps ago.
        buffer, head, delayed = fol.push_and_read(state.delay_buffer, state.delay_head, state.leader)
        errors = fol.target_errors(state.follower, delayed, cfg.d_des)
        v_f, omega_f = fol.pd_command(errors, state.follower_errors, cfg.dt, cfg.k_vp, cfg.k_vd, cfg.k_wp,
                                      cfg.k_wd, cfg.follower_v_max, cfg.follower_omega_max)
        leader = unicycle_step(state.leader, v_exec, omega_exec, cfg.dt)
        follower = unicycle_step(state.follower, v_f, omega_f, cfg.dt)

        segments = geo.wall_segments(params)
        ranges = self._scan(leader, segments)  # [num_beams]
        lidar_min = _smallest(ranges)
        l_clear = clearance(leader[:2], segments)
        f_clear = clearance(follower[:2], segments)
        leader_hit = (l_clear < cfg.body_radius) | crosses_any(state.leader[:2], leader[:2], segments)
        if cfg.collision_mode == "lidar":
            leader_hit = leader_hit | (lidar_min < params.d_coll)
        follower_hit = (f_clear < cfg.body_radius) | crosses_any(state.follower[:2], follower[:2], segments)
        robots_hit = _length(leader[:2] - follower[:2]) < 2 * cfg.body_radius

        gap_passed = state.gap_passed | (leader[1] > params.wall_y)
        door_passed = state.door_passed | (leader[0] > geo.WORLD_SIZE)
        target, d_geo = _target_and_dgeo(cfg, leader[:2], params, gap_passed, door_passed)
        goal_distance = _length(geo.goal_position(params) - leader[:2])
        step_count = state.step_count + 1
        # The outcome first, then every flag from it: a collision beats reaching the goal, and a time-out counts
        # only if nothing else ended the episode (the later `where` wins). Why this shape: with the flags read
        # from one outcome, XLA stops fusing (= recomputing) the swept-collision and clearance tests into each
        # consumer (it did, ≈ 3×); and a `where` chain vectorises, where `jnp.select` reduced over a stacked
        # [6] axis in scalar code (−15% of the bare step at 4096 envs).
        outcome = jnp.full((), RUNNING, jnp.int32)
        for hit, label in ((step_count >= cfg.max_steps, TIMEOUT), (goal_distance < cfg.goal_radius, SUCCESS),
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
        terms = reward_terms(
            cfg.reward, state.d_geo, d_geo, cos_psi, v, omega, state.prev_action[1],
            (gap_passed & ~state.gap_passed).astype(jnp.float32),
            (door_passed & ~state.door_passed).astype(jnp.float32),
            lidar_min, f_clear, success.astype(jnp.float32), collision.astype(jnp.float32),
        )
        prev_action = jnp.stack([v, omega])
        obs_pose, obs_ranges = leader, ranges  # what the policy sees: the truth unless faults are enabled
        if cfg.faults.enabled:
            obs_pose, obs_ranges = leader + drift, self._observed_scan(k_scan, leader, segments, state.faults)
        obs = _observe(cfg, obs_pose, follower, target, obs_ranges, prev_action, gap_passed, door_passed, f_clear)
        info = {k: terms[k].astype(jnp.float32) for k in REWARD_TERMS}
        info.update(outcome=outcome, lidar_min=lidar_min, follower_clearance=f_clear, goal_distance=goal_distance)
        return EnvState(
            leader=leader, follower=follower, delay_buffer=buffer, delay_head=head, follower_errors=errors,
            prev_action=prev_action, gap_passed=gap_passed, door_passed=door_passed, d_geo=d_geo,
            step_count=step_count, faults=state.faults, commands=commands, drift=drift, obs=obs,
            reward=total_reward(terms), terminated=terminated,
            truncated=truncated, info=info,
        )
