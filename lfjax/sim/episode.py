"""One MuJoCo episode driven as a robot drives an exported policy: every 0.1 s the leader's `LeaderPolicy.act`
gets the LiDAR scan, its pose, the follower's relative pose and the mission; each follower runs the PD law
(`lfjax_runtime.FollowerLaw`) on its predecessor's pose received `delay` steps late; both commands go through
the robots' actuators; 50 physics steps of 2 ms run in between.

Outcomes are physical: success when the leader is within the goal radius (0.30 m) of the goal, a collision when
MuJoCo reports a touching contact (leader–wall, follower–wall, robot–robot), a timeout after 500 control
steps. Beside them, lfjax's training rules (world.md §9) are checked on every step and reported, without
ending the episode: a **margin breach** when the leader's minimum LiDAR range over the 21 beams of ±60° the
JAX world measures (walls only, noiseless, ray-cast in MuJoCo) falls below d_coll = 0.50 m, or when a body's
clearance to the walls (centre to the nearest segment) falls below 0.25 m, or two robots' centres come within
0.50 m. Success under the training rules is success with no breach before it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from lfjax_runtime import (
    FollowerLaw,
    LaserScan,
    LeaderPolicy,
    Mission,
    PathFollowerLaw,
    SafetyShield,
    ShieldConfig,
    relative_pose,
)
from lfjax_runtime.observation import clearance

from lfjax.env import geometry as geo
from lfjax.env.params import EnvParams
from lfjax.sim import lidar
from lfjax.sim.model import RobotClass
from lfjax.sim.mujoco_world import SUBSTEPS, MujocoWorld
from lfjax.sim.start import start_poses

FOLLOWER_LAWS = {"pd": FollowerLaw, "path": PathFollowerLaw}  # path: on the leader's received path (world.md §17)
BODY_RADIUS = 0.25  # m, world.md §3
GOAL_RADIUS = 0.30  # m, world.md §9
CONTACT_LABELS = {"leader_wall": "collision_leader", "follower_wall": "collision_follower",
                  "robot_robot": "collision_robots"}
BREACH_LABELS = {"lidar_margin": "collision_leader", "leader_clearance": "collision_leader",
                 "follower_clearance": "collision_follower", "robot_distance": "collision_robots"}
PRECEDENCE = ("collision_leader", "collision_follower", "collision_robots", "success", "timeout")  # world.md §9


@dataclasses.dataclass(frozen=True)
class EpisodeConfig:
    """How an episode is run: robot class, the LiDAR fed to the policy, followers and their channel."""

    dynamics: str | RobotClass = "ideal"  # a robot class (a name in lfjax.env.dynamics.PRESETS), every robot's
    lidar: str = "full"  # the scan layout the policy gets (`lidar.LAYOUTS`)
    lidar_noise: float = 0.01  # m, σ of the Gaussian range noise
    beam_dropout: float = 0.0  # probability a ray is dropped (the fault model's, world.md §16): reads 0 or +inf
    see_robots: bool = True  # the policy's LiDAR sees the other robots (the JAX world's sees only walls)
    num_followers: int = 1
    delay: int = 4  # control steps between a pose being sent and used (world.md §6: 4, fixed, lossless)
    max_steps: int = 500
    shield: bool = False  # pass the leader's command through lfjax_runtime.SafetyShield
    follower_law: str = "pd"  # "pd": the paper's law (FollowerLaw); "path": the same on the leader's path


@dataclasses.dataclass
class EpisodeResult:
    """What one episode did (distances in m; steps are control steps of 0.1 s)."""

    outcome: str  # physical: success, collision_leader / _follower / _robots (contacts), timeout
    steps: int
    contacts: list[str]  # the contact kinds on the final step
    training_outcome: str  # the outcome under lfjax's rules (the first breach ends it)
    training_steps: int
    first_breach: str | None  # the first training rule broken (`BREACH_LABELS`), None if none was
    breach_step: int | None
    lidar_min: float  # the leader's smallest 21-beam range, walls only
    leader_clearance_min: float
    follower_clearance_min: float
    robot_distance_min: float
    actions: list[int]  # the policy's action index per step
    shield_reasons: dict[str, int]  # how often the shield decided each way (empty without the shield)
    trajectory: np.ndarray | None = None  # [steps + 1, N + 1, 3] poses when recorded

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    @property
    def training_success(self) -> bool:
        return self.training_outcome == "success"


def mission_of(params: EnvParams) -> Mission:
    """The runtime's `Mission` of one geometry: gap, door (and the goal 0.6 m beyond it), their widths, walls."""
    f = lambda v: float(np.asarray(v))  # noqa: E731
    return Mission.from_centres(gap_centre=(f(params.gap_x), f(params.wall_y)), door_centre=(geo.WORLD_SIZE,
                                f(params.door_y)), gap_width=f(params.gap_width), door_width=f(params.door_width),
                                world_size=geo.WORLD_SIZE, goal_offset=geo.GOAL_OFFSET, goal_radius=GOAL_RADIUS)


def first_label(labels: set[str]) -> str | None:
    """The label that decides a step (world.md §9's precedence: a collision beats the goal), None if none."""
    return next((label for label in PRECEDENCE if label in labels), None)


class Followers:
    """The followers' PD laws and their channel: follower i chases robot i − 1's pose sent `delay` steps ago."""

    def __init__(self, num_followers: int, delay: int, law: str = "pd"):
        if law not in FOLLOWER_LAWS:
            raise ValueError(f"follower_law must be one of {sorted(FOLLOWER_LAWS)}, got {law!r}")
        self.laws = [FOLLOWER_LAWS[law]() for _ in range(num_followers)]
        self.delay = delay
        self.sent: list[np.ndarray] = []  # the robots' poses of s_0, s_1, … → each [N + 1, 3]

    def commands(self, t: int, poses: np.ndarray) -> np.ndarray:
        """Step t's commands (v, ω) [N, 2] from the poses of s_{t−1} [N + 1, 3] (world.md §6, Convention 1: the
        pose used was sent at step t − delay, i.e. it is that of s_{max(t − 1 − delay, 0)})."""
        self.sent.append(poses.copy())
        received = self.sent[max(t - 1 - self.delay, 0)]
        return np.array([law.step(poses[i + 1], received[i]) for i, law in enumerate(self.laws)])


def breaches(world: MujocoWorld, d_coll: float) -> tuple[list[str], dict[str, float]]:
    """lfjax's collision rules on the current state → (the rules broken, the measured distances)."""
    poses = world.poses()
    walls = world.segments
    beams = world.scan(0, "beams", see_robots=False)  # [21] the JAX world's lidar_min
    clear = [clearance(p[:2], walls) for p in poses]  # [N + 1]
    pair = [math.dist(poses[i, :2], poses[j, :2]) for i in range(len(poses)) for j in range(i + 1, len(poses))]
    m = {"lidar_min": float(beams.min()), "leader_clearance": clear[0], "follower_clearance": min(clear[1:]),
         "robot_distance": min(pair)}
    broken = [name for name, hit in (("lidar_margin", m["lidar_min"] < d_coll),
                                     ("leader_clearance", m["leader_clearance"] < BODY_RADIUS),
                                     ("follower_clearance", m["follower_clearance"] < BODY_RADIUS),
                                     ("robot_distance", m["robot_distance"] < 2 * BODY_RADIUS)) if hit]
    return broken, m


def leader_scan(world: MujocoWorld, cfg: EpisodeConfig, rng: np.random.Generator | None) -> LaserScan:
    """The scan the leader's policy gets: the configured layout, noised and clipped."""
    _, angle_min, inc = lidar.layout_angles(cfg.lidar)
    ranges = lidar.noisy(world.scan(0, cfg.lidar, cfg.see_robots), cfg.lidar_noise, rng)
    ranges = lidar.dropped(ranges, cfg.beam_dropout, rng)
    return LaserScan(ranges=ranges, angle_min=angle_min, angle_increment=inc, range_max=lidar.RANGE_MAX)


StepHook = Callable[[int, MujocoWorld, LaserScan], None]


class _Tracker:
    """What an episode accumulates: the smallest distances, the first breach, the training-rule outcome."""

    def __init__(self) -> None:
        self.mins = {"lidar_min": math.inf, "leader_clearance": math.inf, "follower_clearance": math.inf,
                     "robot_distance": math.inf}
        self.first_breach: str | None = None
        self.breach_step: int | None = None
        self.training: tuple[str, int] | None = None
        self.actions: list[int] = []
        self.reasons: dict[str, int] = {}
        self.poses: list[np.ndarray] = []

    def measure(self, t: int, broken: list[str], m: dict[str, float], labels: set[str]) -> None:
        """Fold in step t's distances, broken rules and (physical and goal/timeout) labels."""
        self.mins = {k: min(v, m[k]) for k, v in self.mins.items()}
        if broken and self.first_breach is None:
            self.first_breach, self.breach_step = broken[0], t
        label = first_label(labels | {BREACH_LABELS[b] for b in broken})
        if label is not None and self.training is None:
            self.training = (label, t)


def _leader_command(policy: LeaderPolicy, scan: LaserScan, poses: np.ndarray, velocity: np.ndarray, mission: Mission,
                    shield: SafetyShield | None, tracker: _Tracker) -> tuple[float, float]:
    """The leader's command from the policy (through the shield, if any), recording the action and reason.
    velocity: the leader's measured (v, ω) [2], given to a policy that observes it (as odometry's twist)."""
    measured = {"velocity": velocity} if getattr(policy.obs_config, "velocity", False) else {}
    v, omega = policy.act(scan, poses[0], relative_pose(poses[0], poses[1]), mission, **measured)
    tracker.actions.append(int(policy.last_action))
    if shield is None:
        return v, omega
    d = shield.filter(v, omega, scan.ranges, scan.angle_min, scan.angle_increment, scan.range_max,
                      range_min=lidar.RANGE_MIN)
    tracker.reasons[d.reason] = tracker.reasons.get(d.reason, 0) + 1
    return d.v, d.omega


def robot_shield(robot: RobotClass) -> ShieldConfig:
    """The shield of a robot of this class: its rate limits are the robot's acceleration limits (the ideal
    class's are so high that they never bind), the rest the defaults."""
    return ShieldConfig(accel_v=robot.accel, accel_omega=robot.alpha)


def run_episode(policy: LeaderPolicy, params: EnvParams, cfg: EpisodeConfig = EpisodeConfig(),
                rng: np.random.Generator | None = None, record: bool = False, hook: StepHook | None = None
                ) -> EpisodeResult:
    """One episode of `policy` in the MuJoCo world of `params` → `EpisodeResult`. `rng` draws the LiDAR noise
    (default: a fresh generator seeded 0); `record` keeps the poses of every step; `hook(t, world, scan)` is
    called on each state s_t the policy sees (and on the final state)."""
    rng = np.random.default_rng(0) if rng is None else rng
    world = MujocoWorld(params, cfg.num_followers, cfg.dynamics)
    world.set_poses(start_poses(params, cfg.num_followers))
    mission, d_coll = mission_of(params), float(np.asarray(params.d_coll))
    policy.reset()
    followers = Followers(cfg.num_followers, cfg.delay, cfg.follower_law)
    shield = SafetyShield(robot_shield(world.robot)) if cfg.shield else None
    if shield is not None:
        shield.reset()
    tracker, outcome, contacts, t = _Tracker(), "timeout", [], 0
    tracker.poses.append(world.poses())
    for t in range(1, cfg.max_steps + 1):
        poses = world.poses()  # s_{t−1}
        scan = leader_scan(world, cfg, rng)
        if hook is not None:
            hook(t - 1, world, scan)
        v, omega = _leader_command(policy, scan, poses, world.velocities()[0], mission, shield, tracker)
        world.command(np.concatenate([[[v, omega]], followers.commands(t, poses)]))
        kinds = world.advance(SUBSTEPS)  # → s_t
        tracker.poses.append(world.poses())
        labels = {CONTACT_LABELS[k] for k in kinds}
        if math.dist(world.poses()[0, :2], mission.goal) < GOAL_RADIUS:
            labels.add("success")
        if t >= cfg.max_steps:
            labels.add("timeout")
        tracker.measure(t, *breaches(world, d_coll), labels)
        if (label := first_label(labels)) is not None:
            outcome, contacts = label, sorted(kinds)
            break
    if hook is not None:
        hook(t, world, leader_scan(world, cfg, rng))
    training, training_steps = tracker.training or (outcome, t)
    return EpisodeResult(
        outcome=outcome, steps=t, contacts=contacts, training_outcome=training, training_steps=training_steps,
        first_breach=tracker.first_breach, breach_step=tracker.breach_step, lidar_min=tracker.mins["lidar_min"],
        leader_clearance_min=tracker.mins["leader_clearance"],
        follower_clearance_min=tracker.mins["follower_clearance"], robot_distance_min=tracker.mins["robot_distance"],
        actions=tracker.actions, shield_reasons=tracker.reasons,
        trajectory=np.stack(tracker.poses) if record else None)
