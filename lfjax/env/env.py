"""`LeaderFollowerEnv`: gymnax-style functional API over a static `EnvConfig` and a traced `EnvParams`.

    env = LeaderFollowerEnv(EnvConfig())
    state = env.reset(key, params)
    state = env.step(key, state, action, params)   # action: int index into the action table

The state is a pytree (Brax-style `struct.dataclass`) carrying poses, the follower's delay ring buffer,
previous command, breach flags, step count, `obs`, `reward`, `terminated`, `truncated`, and `info` (the
reward broken down by term and the outcome label). No auto-reset here: see `wrappers.AutoReset`.
Out-of-range action indices are clipped into [0, num_actions − 1] (documented and tested).

A step is a short sequence of named stages, each in its own module where it is more than a few lines:
    leader command (the platoon autopilot; the fault model's actuation)  →  links (channel, `follower.py`)
    →  follower commands (eq. 4, `follower.py`, `chain.py`)  →  motion (`kinematics.py` or `dynamics.py`)
    →  sensing (`lidar.py`)  →  contacts (`collision.py`)  →  progress (`progress.py`)  →  ending
    (`outcome.py`)  →  reward (`reward.py`)  →  observation (`observation.py`).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from flax import struct

from lfjax.env import chain
from lfjax.env import degrade as dg
from lfjax.env import dynamics as dyn
from lfjax.env import faults as flt
from lfjax.env import follower as fol
from lfjax.env import geometry as geo
from lfjax.env import progress as prg
from lfjax.env.actions import OMEGA_MAX, V_MAX, action_table
from lfjax.env.collision import Contacts, detect
from lfjax.env.config import COOPERATIVE_LAWS, EnvConfig
from lfjax.env.kinematics import unicycle_step, wrap_angle
from lfjax.env.lidar import clearance, lidar_scan
from lfjax.env.observation import in_leader_frame, observe, ratio
from lfjax.env.outcome import Ending, resolve
from lfjax.env.params import EnvParams, as_arrays
from lfjax.env.reductions import first_true, length, smallest
from lfjax.env.reward import REWARD_TERMS, reward_terms, total_reward

LEADER_ONLY_TERMS = ("r_prog", "r_orient", "r_vel", "r_check", "r_smooth", "r_lidar")  # off on autopilot


@struct.dataclass
class EnvState:
    """One env's state; every leaf is an array (batched along a leading axis inside a vmap). N followers,
    M = `chain.num_links` links (N; 2N under "cacc", "dcacc"), L = tau_delay + 1 buffer slots, K = `EnvConfig.trail_length`
    breadcrumbs."""

    leader: jax.Array  # [3] (x, y, θ)
    follower: jax.Array  # [N, 3] follower i at row i − 1
    delay_buffer: jax.Array  # [M, L, 3] the last L messages sent on each link (ring buffer)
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
    delay_arrival: jax.Array  # [M, L] int32 step at which each buffered message arrives (NEVER: lost)
    received: jax.Array  # [M, 3] the newest message each link has delivered
    received_step: jax.Array  # [M] int32 the step it was sent
    trail: jax.Array | None  # [N, K, 2] breadcrumbs of the received leader path, newest first (leader topology)
    leader_arrived: jax.Array  # [] bool, the leader has reached the goal (platoon mode: autopilot)
    # Robot dynamics (world.md §18); None unless EnvConfig.dynamics is enabled. R = N + 1 robots, leader first.
    velocity: jax.Array | None = None  # [R, 2] each robot's executed (v, ω)
    command_history: jax.Array | None = None  # [R, MAX_LAG_STEPS + 1, 2] each robot's commands, newest first
    robot_dynamics: dyn.RobotDynamics | None = None  # this episode's [R] limits, lags and time constants
    link_bad: jax.Array | None = None  # [M] bool, each link's Gilbert–Elliott state (EnvConfig.bursts; §17)
    # every law but "pd" (§17; None with "pd"): the message before the newest, and the sender poses used
    received_prev: jax.Array | None = None  # [M, 3]
    received_prev_step: jax.Array | None = None  # [M] int32
    link_estimate: jax.Array | None = None  # [M, 3] each link's estimate of its sender's pose
    sensing: dg.SensingState | None = None  # "dcacc" (§17): each follower's measurements of its predecessor


class Command(NamedTuple):
    """The leader's command this step and what its wheels execute."""

    v: jax.Array  # [] commanded (the action, or the autopilot's once the platoon's leader has arrived)
    omega: jax.Array  # []
    v_exec: jax.Array  # [] executed (the fault model's latency, slip and noise; = v without faults)
    omega_exec: jax.Array  # []
    commands: jax.Array  # [4, 2] the latency buffer
    drift: jax.Array  # [3] the odometry estimate's error
    k_scan: jax.Array | None  # the fault model's key for this step's observed scan (None: faults off)


class Links(NamedTuple):
    """The follower links after this step's messages (world.md §6, §17)."""

    buffer: jax.Array  # [M, L, 3]
    head: jax.Array  # []
    arrival: jax.Array  # [M, L]
    received: jax.Array  # [M, 3]
    received_step: jax.Array  # [M]
    trail: jax.Array | None  # [N, K, 2]
    targets: jax.Array  # [N, 2] each follower's virtual target
    link_bad: jax.Array | None  # [M] bool, the burst chain's states (None without bursts)
    prev: jax.Array | None  # [M, 3] the message before the newest ("pd_predict", "cacc")
    prev_step: jax.Array | None  # [M]
    estimate: jax.Array | None  # [M, 3] the sender poses the targets come from ("pd_predict", "cacc")
    feed: tuple | None  # "cacc": the reference sender's speed [N], each predecessor's pose [N, 3] and speed [N]
    sensing: dg.SensingState | None = None  # "dcacc"


class Motion(NamedTuple):
    leader: jax.Array  # [3]
    follower: jax.Array  # [N, 3]
    errors: jax.Array  # [N, 3] the followers' (e_x, e_y, e_θ) for the next PD derivative
    velocity: jax.Array | None  # [R, 2] executed (v, ω) (dynamics)
    history: jax.Array | None  # [R, H, 2] commands, newest first (dynamics)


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

    def default_params(self) -> EnvParams:
        return geo.fixed_geometry()

    def _scan(self, pose: jax.Array, segments: jax.Array) -> jax.Array:
        cfg = self.config
        return lidar_scan(pose[:2], pose[2], segments, cfg.num_beams, cfg.fov, cfg.max_range)

    def follower_targets(self, state: EnvState) -> jax.Array:
        """The points [N, 2] the followers chased on the last step (at reset: their start positions)."""
        senders = state.received if state.link_estimate is None else state.link_estimate
        return chain.targets(self.config, chain.reference(self.config, senders), state.trail)

    def _observed_scan(self, key: jax.Array, leader: jax.Array, segments: jax.Array, f: flt.FaultParams) -> jax.Array:
        """What the faulty LiDAR reports: a scan at heading θ + scan_offset, with noise and dropout → [N]."""
        return flt.corrupt_scan(key, self._scan(leader.at[2].add(f.scan_offset), segments), f, self.config.max_range)

    # -- reset --------------------------------------------------------------------------------------------
    def reset(self, key: jax.Array, params: EnvParams) -> EnvState:
        """Start an episode at the pose in `params` (the start jitter comes from the geometry sampler; the key
        only drives the fault model and the robot dynamics, when they are enabled)."""
        cfg = self.config
        n, m, length_ = cfg.num_followers, chain.num_links(cfg), cfg.tau_delay + 1
        params = as_arrays(params)
        leader = jnp.stack([params.start_x, params.start_y, wrap_angle(params.start_theta)])
        present = chain.present(cfg, params.platoon_size)  # [N] bool, or None: every follower
        follower = chain.start_chain(cfg, leader, present)  # [N, 3]
        sent = chain.senders(cfg, leader, follower)  # [M, 3]
        buffer, head = jax.vmap(fol.init_delay_buffer, in_axes=(0, None))(sent, cfg.tau_delay)
        trail = chain.start_trail(cfg, leader, follower)
        errors = jax.vmap(fol.point_errors)(follower, chain.targets(cfg, chain.reference(cfg, sent), trail))
        segments = geo.wall_segments(params)
        ranges = self._scan(leader, segments)
        f_clear = jax.vmap(clearance, in_axes=(0, None))(follower[:, :2], segments)  # [N]
        seen, seen_clear = chain.seen(follower, f_clear, present)
        false = jnp.zeros((), bool)
        target, d_geo = prg.target_and_dgeo(cfg, leader[:2], params, false, false)
        prev_action = jnp.zeros((2,), jnp.float32)
        faults, obs_ranges = self._start_faults(key, leader, segments, params.faults, ranges)
        obs = observe(cfg, leader, seen, target, obs_ranges, prev_action, false, false, seen_clear, prev_action)
        velocity = history = robot_dynamics = None
        if cfg.dynamics.enabled:  # fold_in(key, 3): its own stream beside the sampler's and the faults'
            robot_dynamics = dyn.sample(jax.random.fold_in(key, 3), cfg.dynamics, n + 1)
            velocity, history = jnp.zeros((n + 1, 2), jnp.float32), dyn.init_history(n + 1)
        # fold_in(key, 4): the burst chain's first states, apart from the faults' and the dynamics' streams
        link_bad = fol.burst_start(jax.random.fold_in(key, 4), m, params.packet_loss) if cfg.bursts else None
        info = {k: jnp.zeros((), jnp.float32) for k in REWARD_TERMS}
        info.update(
            outcome=jnp.zeros((), jnp.int32), lidar_min=smallest(ranges), follower_clearance=f_clear[0],
            goal_distance=length(geo.goal_position(params) - leader[:2]), follower_clearances=f_clear,
            spacing_error=jnp.zeros((n,), jnp.float32), follower_collided=jnp.zeros((n,), bool),
            collided_follower=jnp.full((), -1, jnp.int32),
        )
        return EnvState(
            leader=leader, follower=follower, delay_buffer=buffer, delay_head=head[0], follower_errors=errors,
            prev_action=prev_action, gap_passed=false, door_passed=false, d_geo=d_geo,
            step_count=jnp.zeros((), jnp.int32), faults=faults, commands=flt.init_commands(),
            drift=jnp.zeros((3,), jnp.float32), obs=obs, reward=jnp.zeros((), jnp.float32),
            terminated=false, truncated=false, info=info,
            delay_arrival=jnp.zeros((m, length_), jnp.int32),  # the start fill counts as received at step 0
            received=sent, received_step=jnp.zeros((m,), jnp.int32), trail=trail, leader_arrived=false,
            velocity=velocity, command_history=history, robot_dynamics=robot_dynamics, link_bad=link_bad,
            sensing=dg.start(cfg, leader, follower) if cfg.law == "dcacc" else None,
            **self._start_estimate(sent),
        )

    def _start_estimate(self, sent: jax.Array) -> dict:
        """The graceful-degradation law's state at reset: the start fill as both messages (no motion)."""
        if self.config.law == "pd":
            return {}
        zero = jnp.zeros(sent.shape[:1], jnp.int32)
        return dict(received_prev=sent, received_prev_step=zero, link_estimate=sent)

    def _start_faults(self, key: jax.Array, leader: jax.Array, segments: jax.Array, faults: flt.FaultParams,
                      ranges: jax.Array) -> tuple[flt.FaultParams, jax.Array]:
        """This episode's fault levels (drawn below the configured ones with `randomise`) and the first
        observed scan (the true one without faults)."""
        if not self.config.faults.enabled:
            return faults, ranges
        k_levels, k_scan = jax.random.split(jax.random.fold_in(key, 1))  # fold_in: the sampler uses `key`
        if self.config.faults.randomise:
            faults = flt.sample_levels(k_levels, faults)
        return faults, self._observed_scan(k_scan, leader, segments, faults)

    # -- step, in named stages ----------------------------------------------------------------------------
    def step(self, key: jax.Array, state: EnvState, action: jax.Array, params: EnvParams) -> EnvState:
        """Advance one dt. `action` is an index into the action table (clipped into range). `key` draws the
        channel's delays and losses (in effect unused under the default fixed, lossless channel) and drives
        the fault model, when it is enabled."""
        cfg = self.config
        params = as_arrays(params)
        cmd = self._leader_command(key, state, action)
        segments = geo.wall_segments(params)
        links = self._links(key, state, params, segments)
        motion = self._move(state, cmd, links)
        ranges = self._scan(motion.leader, segments)  # [num_beams], the truth
        present = chain.present(cfg, params.platoon_size)  # [N] bool, or None: every follower
        contacts = detect(cfg, segments, params.d_coll, ranges, state.leader, motion.leader, state.follower,
                          motion.follower, present)
        progress = prg.advance(cfg, params, state.gap_passed, state.door_passed, motion.leader, motion.follower,
                               present)
        t = state.step_count + 1
        ending = resolve(t >= cfg.max_steps, progress.reached, contacts)
        terms = self._reward(state, cmd, motion, progress, contacts, ending, present)
        obs = self._observe(state, cmd, motion, progress, contacts, segments, ranges, present)
        gap_to_target = links.targets - motion.follower[:, :2]  # [N, 2]
        spacing = jnp.sqrt(gap_to_target[:, 0] ** 2 + gap_to_target[:, 1] ** 2)
        spacing = spacing if present is None else jnp.where(present, spacing, 0.0)
        info = {k: terms[k].astype(jnp.float32) for k in REWARD_TERMS}
        info.update(outcome=ending.outcome, lidar_min=contacts.lidar_min,
                    follower_clearance=contacts.follower_clear[0], goal_distance=progress.goal_distance,
                    follower_clearances=contacts.follower_clear,
                    spacing_error=spacing,
                    follower_collided=contacts.follower_collided,
                    collided_follower=first_true(contacts.follower_collided))
        return EnvState(
            **self._moved(links, motion), prev_action=jnp.stack([cmd.v, cmd.omega]),
            gap_passed=progress.gap_passed, door_passed=progress.door_passed, d_geo=progress.d_geo,
            step_count=t, faults=state.faults, commands=cmd.commands, drift=cmd.drift, obs=obs,
            reward=total_reward(terms), terminated=ending.terminated, truncated=ending.truncated, info=info,
            leader_arrived=state.leader_arrived | (progress.at_goal & (cfg.success_mode == "platoon")),
            robot_dynamics=state.robot_dynamics,
        )

    @staticmethod
    def _moved(links: Links, motion: Motion) -> dict:
        """The state fields a step's links and motion set."""
        return dict(leader=motion.leader, follower=motion.follower, follower_errors=motion.errors,
                    velocity=motion.velocity, command_history=motion.history, delay_buffer=links.buffer,
                    delay_head=links.head, delay_arrival=links.arrival, received=links.received,
                    received_step=links.received_step, trail=links.trail, link_bad=links.link_bad,
                    received_prev=links.prev, received_prev_step=links.prev_step, link_estimate=links.estimate,
                    sensing=links.sensing)

    def drive(self, key: jax.Array, state: EnvState, v: jax.Array, omega: jax.Array, params: EnvParams
              ) -> EnvState:
        """Move the platoon one dt with the leader's (v, ω) given directly and nothing else: no walls, sensing,
        score or ending (open ground, for string-stability experiments: `lfjax.evaluation.string_stability`)."""
        params = as_arrays(params)
        cmd = Command(v, omega, v, omega, state.commands, state.drift, None)
        links = self._links(key, state, params, jnp.zeros((0, 4), jnp.float32))  # open ground: nothing occludes
        return state.replace(**self._moved(links, self._move(state, cmd, links)), step_count=state.step_count + 1)

    def _leader_command(self, key: jax.Array, state: EnvState, action: jax.Array) -> Command:
        """The action's (v, ω) (the autopilot's once a platoon's leader is at the goal) and what the wheels
        execute under the fault model."""
        cfg = self.config
        a = jnp.clip(jnp.asarray(action, jnp.int32), 0, self.num_actions - 1)
        v, omega = self.actions[a, 0], self.actions[a, 1]  # the command; the wheels may execute another
        if cfg.success_mode == "platoon":  # once at the goal the leader drives on, turning towards +x
            auto_omega = jnp.clip(-2.0 * wrap_angle(state.leader[2]), -OMEGA_MAX, OMEGA_MAX)
            v = jnp.where(state.leader_arrived, V_MAX, v)
            omega = jnp.where(state.leader_arrived, auto_omega, omega)
        if not cfg.faults.enabled:
            return Command(v, omega, v, omega, state.commands, state.drift, None)
        k_act, k_scan, k_drift = jax.random.split(jax.random.fold_in(key, 2), 3)
        commands, v_exec, omega_exec = flt.actuate(k_act, state.commands, v, omega, state.faults)
        return Command(v, omega, v_exec, omega_exec, commands, flt.drift_step(k_drift, state.drift, state.faults),
                       k_scan)

    def _links(self, key: jax.Array, state: EnvState, params: EnvParams, segments: jax.Array) -> Links:
        """Every link sends its robot's pose of s_{t−1} through the channel; each follower's target comes from
        the newest message it has received (Convention 1: all robots move from s_{t−1}); under "dcacc" also
        from its own measurement of its predecessor past the walls `segments` [S, 4]."""
        cfg = self.config
        delay, lost = fol.channel_draws(key, chain.num_links(cfg), params.delay_min, params.delay_max,
                                        params.packet_loss)
        link_bad = state.link_bad
        if cfg.bursts:  # losses in runs; burst_length 0 keeps the independent draws above
            link_bad = fol.burst_step(key, state.link_bad, params.packet_loss, params.burst_length)
            lost = jnp.where(params.burst_length > 0, link_bad, lost)
        buffer, head, arrival, received, received_step = fol.channel_step(
            state.delay_buffer, state.delay_head, state.delay_arrival, state.received, state.received_step,
            chain.senders(cfg, state.leader, state.follower), state.step_count + 1, delay, lost)
        trail = state.trail
        if cfg.topology == "leader":
            trail = jax.vmap(fol.trail_push, in_axes=(0, 0, None))(trail, chain.reference(cfg, received)[:, :2],
                                                                   chain.trail_spacing(cfg))
        prev, prev_step, estimate, senders = state.received_prev, state.received_prev_step, None, received
        if cfg.law != "pd":  # both other laws dead-reckon every link through lost messages
            prev, prev_step = fol.shift_history(state.received, state.received_step, received_step, prev, prev_step)
            estimate = senders = fol.dead_reckon(received, received_step, prev, prev_step, state.step_count + 1,
                                                 params.delay_max, cfg.dt)
        feed, sensed, n = None, None, cfg.num_followers
        targets = chain.targets(cfg, chain.reference(cfg, senders), trail)
        if cfg.law in COOPERATIVE_LAWS:  # the target sender's speed; each predecessor's pose and speed
            v, _ = fol.sender_velocity(received, received_step, prev, prev_step, cfg.dt)  # [2N]
            feed = (chain.reference(cfg, v), estimate[n:], v[n:])
        if cfg.law == "dcacc":  # fused with the on-board measurement, ACC once the reference is stale
            t = state.step_count + 1
            sent_at = chain.reference(cfg, received_step)  # [N] the reference link's newest message
            stale = t - sent_at > params.delay_max + cfg.dcacc_stale_steps
            faults = state.faults if cfg.faults.enabled else None
            sensed, targets, feed = dg.step(cfg, state.sensing, key, state.leader, state.follower, segments, faults,
                                            t, stale, sent_at > 0, targets, *feed)
        return Links(buffer, head, arrival, received, received_step, trail, targets, link_bad, prev, prev_step,
                     estimate, feed, sensed)

    def _move(self, state: EnvState, cmd: Command, links: Links) -> Motion:
        """The followers' commands towards their targets (eq. 4's PD, or the "cacc" law), then every robot
        moves one dt: exact arcs, or through each robot's lag, time constant and limits with dynamics (§18)."""
        cfg = self.config
        errors = jax.vmap(fol.point_errors)(state.follower, links.targets)  # [N, 3]
        gains = (cfg.dt, cfg.k_vp, cfg.k_vd, cfg.k_wp, cfg.k_wd, cfg.follower_v_max, cfg.follower_omega_max)
        if cfg.law in COOPERATIVE_LAWS:
            law = lambda e, e_prev, pose, *feed: fol.cacc_command(  # noqa: E731
                e, e_prev, pose, *feed, *gains, cfg.cacc_k_ff, cfg.cacc_k_gap, cfg.cacc_min_gap)
            v_f, omega_f = jax.vmap(law)(errors, state.follower_errors, state.follower, *links.feed)
            if links.sensing is not None:  # "dcacc": a follower holds still until the gap ahead has opened
                v_f, omega_f = (jnp.where(links.sensing.released, x, 0.0) for x in (v_f, omega_f))
        else:
            v_f, omega_f = jax.vmap(lambda e, e_prev: fol.pd_command(e, e_prev, *gains))(errors, state.follower_errors)
        if not cfg.dynamics.enabled:
            leader = unicycle_step(state.leader, cmd.v_exec, cmd.omega_exec, cfg.dt)
            follower = jax.vmap(unicycle_step, in_axes=(0, 0, 0, None))(state.follower, v_f, omega_f, cfg.dt)
            return Motion(leader, follower, errors, state.velocity, state.command_history)
        commands_all = jnp.concatenate([jnp.stack([cmd.v_exec, cmd.omega_exec])[None], jnp.stack([v_f, omega_f], -1)])
        poses, velocity, history = dyn.advance(
            jnp.concatenate([state.leader[None], state.follower]), state.velocity, state.command_history,
            commands_all, state.robot_dynamics, cfg.dt, cfg.dynamics.substeps)
        return Motion(poses[0], poses[1:], errors, velocity, history)

    def _reward(self, state: EnvState, cmd: Command, motion: Motion, progress: prg.Progress, contacts: Contacts,
                ending: Ending, present: jax.Array | None) -> dict[str, jax.Array]:
        """The reward terms (world.md §8) of this step's transition."""
        cfg = self.config
        leader = motion.leader
        # cos ψ = cos(atan2(rel) − θ) = (rel · heading) / |rel|; at |rel| = 0, atan2 gives 0, so cos(−θ).
        c_th = jnp.cos(leader[2])
        chain_clear = contacts.follower_clear  # r_safety watches the whole chain (the followers present)
        chain_clear = chain_clear if present is None else jnp.where(present, chain_clear, jnp.inf)
        ahead, _, dist = in_leader_frame(c_th, jnp.sin(leader[2]), progress.target - leader[:2])
        terms = reward_terms(
            cfg.reward, state.d_geo, progress.d_geo, ratio(ahead, dist, c_th), cmd.v, cmd.omega,
            state.prev_action[1],
            (progress.gap_passed & ~state.gap_passed).astype(jnp.float32),
            (progress.door_passed & ~state.door_passed).astype(jnp.float32),
            contacts.lidar_min, smallest(chain_clear),
            ending.success.astype(jnp.float32), ending.collision.astype(jnp.float32),
        )
        if cfg.success_mode == "platoon":  # on autopilot the leader's own terms no longer apply
            for k in LEADER_ONLY_TERMS:
                terms[k] = jnp.where(state.leader_arrived, 0.0, terms[k])
        return terms

    def _observe(self, state: EnvState, cmd: Command, motion: Motion, progress: prg.Progress, contacts: Contacts,
                 segments: jax.Array, ranges: jax.Array, present: jax.Array | None) -> jax.Array:
        """What the policy sees next: the truth, or the drifted pose and the faulty scan with faults."""
        cfg = self.config
        obs_pose, obs_ranges = motion.leader, ranges
        if cfg.faults.enabled:
            obs_pose = motion.leader + cmd.drift
            obs_ranges = self._observed_scan(cmd.k_scan, motion.leader, segments, state.faults)
        measured = motion.velocity[0] if cfg.dynamics.enabled else jnp.stack([cmd.v_exec, cmd.omega_exec])
        seen, seen_clear = chain.seen(motion.follower, contacts.follower_clear, present)
        return observe(cfg, obs_pose, seen, progress.target, obs_ranges, jnp.stack([cmd.v, cmd.omega]),
                       progress.gap_passed, progress.door_passed, seen_clear, measured)
