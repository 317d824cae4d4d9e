"""`EnvConfig`: everything about the world that fixes shapes or is constant over training (world.md §2–18),
validated up front. What varies per episode is `EnvParams` (`lfjax.env.geometry`).
"""

from __future__ import annotations

import dataclasses
import math

from lfjax.env import dynamics as dyn
from lfjax.env import faults as flt
from lfjax.env.actions import ACTION_TABLES
from lfjax.env.observation import ObsLayout
from lfjax.env.reward import RewardConfig

MAX_FOLLOWERS = 8
TOPOLOGIES = ("leader", "predecessor")
FOLLOWER_LAWS = ("pd", "pd_predict", "cacc", "dcacc")
COOPERATIVE_LAWS = ("cacc", "dcacc")  # two links per follower: the leader's broadcast and the predecessor's
SUCCESS_MODES = ("leader", "platoon")
FOLLOWER_OBS = ("first", "first_and_last")
TRAIL_SPACING = 0.25  # × d_des, breadcrumb spacing of the leader topology's received path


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
    k_vp: float = 0.8  # eq. 4's PD gains (world.md §6): proportional on e_x, the error ahead,
    k_vd: float = 0.1  # derivative on e_x,
    k_wp: float = 1.4  # proportional on the bearing atan2(e_y, e_x),
    k_wd: float = 0.1  # derivative on the bearing
    follower_v_max: float = 0.45  # the follower's speed limit, m/s
    follower_omega_max: float = 1.0  # its turn-rate limit, rad/s
    action_table: str = "golden_ratio"
    collision_mode: str = "lidar"  # "lidar": min LiDAR < d_coll or a body touches; "body": bodies only
    target_mode: str = "milestones"  # "milestones": gap → door → goal; "goal": the final goal only
    obs_pos_scale: float = 8.0  # target errors and distance are divided by this (the world size)
    obs_dlf_scale: float = 2.0  # leader–follower distance is divided by this
    reward: RewardConfig = dataclasses.field(default_factory=RewardConfig)
    # Platoons (world.md §17)
    num_followers: int = 1  # N followers in a chain behind the leader
    # "predecessor": i tracks robot i−1; "leader": all track the leader; "auto": predecessor for one follower (the
    # paper's), leader for more (the string-stable choice, docs/platoons.md); read it as `topology`
    follower_topology: str = "auto"
    # "pd": eq. 4 on the newest message (the paper's); "pd_predict": eq. 4 on the sender's pose dead-reckoned
    # through lost messages (graceful degradation, §17; the same as "pd" while nothing is lost); "cacc": the
    # leader–predecessor cooperative law (§17): two links per follower (the leader's, the predecessor's), the
    # target's sender's speed as feed-forward and a gap law on the predecessor, dead-reckoned through losses;
    # "dcacc": "cacc" fused with each follower's own measurement of its predecessor, degrading to ACC on it when
    # the leader's messages go stale, and holding still at the start until the gap ahead opens (§17); "auto": pd
    # for one follower (the paper's, its bits unchanged), dcacc for more (the best measured); read it as `law`
    follower_law: str = "auto"
    cacc_k_ff: float = 1.0  # "cacc": gain on the target's sender's estimated speed added to eq. 4's v
    cacc_k_gap: float = 1.0  # "cacc": 1/s, the gap law's speed cap v_pred + k_gap·(gap − cacc_min_gap)
    cacc_min_gap: float = 0.7  # "cacc": m, the centre distance to the predecessor the gap law closes to
    dcacc_stale_steps: int = 10  # "dcacc": a leader message older than the largest delay + this many steps is stale
    dcacc_blend_rate: float = 0.2  # "dcacc": the most the ACC weight moves in a step (0 → 1 in 0.5 s)
    start_release_gap: float = 0.15  # "dcacc": m, a follower holds until the gap ahead exceeds d_des + this
    dcacc_lookahead: float = 0.3  # "dcacc": m, the ACC target lies d_des − this behind the predecessor
    sense_fov: float = 3 * math.pi / 2  # "dcacc": rad, a follower's range sensor's field of view (a 270° LiDAR)
    success_mode: str = "leader"  # "leader": the leader reaches the goal; "platoon": every robot is out
    follower_obs: str = "first"  # "first": 36 per frame (follower 1); "first_and_last": + 4 of follower N
    bursts: bool = False  # compile the Gilbert–Elliott loss chain (§17): EnvParams.burst_length then applies
    # compile a per-episode platoon size (§17): EnvParams.platoon_size of the N followers take part, the rest
    # are absent (never collide, need not get out, unseen)
    variable_platoon: bool = False
    velocity_obs: bool = False  # + 2 per frame: the leader's executed (v, ω) as odometry measures it (§18)
    faults: flt.FaultConfig = dataclasses.field(default_factory=flt.FaultConfig)  # world.md §16; off by default
    dynamics: dyn.DynamicsConfig = dataclasses.field(default_factory=dyn.DynamicsConfig)  # world.md §18; off

    def __post_init__(self) -> None:
        self.validate()

    @property
    def obs_layout(self) -> ObsLayout:
        """The frame layout of this config (`lfjax.env.observation`)."""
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
        return int(math.ceil(self.num_followers / TRAIL_SPACING)) + 2 if self.topology == "leader" else 0

    def _identity(self) -> tuple:
        """The fields with "auto" read as what it is for this N: configs of one world compare (and hash) equal,
        so a record that names the law is the config that said "auto"."""
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        values.update(follower_law=self.law, follower_topology=self.topology)
        return tuple(values.values())

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and self._identity() == other._identity()

    def __hash__(self) -> int:
        return hash(self._identity())

    @property
    def law(self) -> str:
        """The follower law in force: `follower_law`, with "auto" read as pd for one follower, dcacc for more."""
        if self.follower_law != "auto":
            return self.follower_law
        return "pd" if self.num_followers == 1 else "dcacc"

    @property
    def topology(self) -> str:
        """The topology in force: `follower_topology`, with "auto" read as predecessor for one follower, leader
        for more."""
        if self.follower_topology != "auto":
            return self.follower_topology
        return "predecessor" if self.num_followers == 1 else "leader"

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
                     "follower_omega_max", "obs_pos_scale", "obs_dlf_scale", "cacc_k_gap", "cacc_min_gap"):
            pos(name)
        for name in ("k_vp", "k_vd", "k_wp", "k_wd", "cacc_k_ff", "start_release_gap", "dcacc_lookahead"):
            nonneg(name)
        need("dcacc_stale_steps", isinstance(self.dcacc_stale_steps, int) and not isinstance(self.dcacc_stale_steps, bool)
             and self.dcacc_stale_steps >= 0, "an int in [0, inf)")
        need("dcacc_blend_rate", isinstance(self.dcacc_blend_rate, (int, float)) and 0 < self.dcacc_blend_rate <= 1,
             "in (0, 1]")
        need("max_steps", isinstance(self.max_steps, int) and self.max_steps >= 1, "an int in [1, inf)")
        need("num_beams", isinstance(self.num_beams, int) and self.num_beams >= 1, "an int in [1, inf)")
        need("tau_delay", isinstance(self.tau_delay, int) and self.tau_delay >= 0, "an int in [0, inf)")
        need("fov", isinstance(self.fov, (int, float)) and 0 < self.fov <= 2 * math.pi, "in (0, 2π]")
        need("sense_fov", isinstance(self.sense_fov, (int, float)) and 0 < self.sense_fov <= 2 * math.pi, "in (0, 2π]")
        need("action_table", self.action_table in ACTION_TABLES, f"one of {sorted(ACTION_TABLES)}")
        need("collision_mode", self.collision_mode in ("lidar", "body"), "one of ['body', 'lidar']")
        need("target_mode", self.target_mode in ("milestones", "goal"), "one of ['goal', 'milestones']")
        need("num_followers", isinstance(self.num_followers, int) and not isinstance(self.num_followers, bool)
             and 1 <= self.num_followers <= MAX_FOLLOWERS, f"an int in [1, {MAX_FOLLOWERS}]")
        need("follower_topology", self.follower_topology in TOPOLOGIES + ("auto",), f"one of {sorted(TOPOLOGIES + ('auto',))}")
        need("follower_law", self.follower_law in FOLLOWER_LAWS + ("auto",), f"one of {sorted(FOLLOWER_LAWS + ('auto',))}")
        need("success_mode", self.success_mode in SUCCESS_MODES, f"one of {sorted(SUCCESS_MODES)}")
        need("follower_obs", self.follower_obs in FOLLOWER_OBS, f"one of {sorted(FOLLOWER_OBS)}")
        need("velocity_obs", isinstance(self.velocity_obs, bool), "a bool")
        need("bursts", isinstance(self.bursts, bool), "a bool")
        need("variable_platoon", isinstance(self.variable_platoon, bool), "a bool")
        if not isinstance(self.reward, RewardConfig):
            raise ValueError(f"EnvConfig.reward must be a RewardConfig, got {type(self.reward).__name__}")
        self.reward.validate()
        if not isinstance(self.faults, flt.FaultConfig):
            raise ValueError(f"EnvConfig.faults must be a FaultConfig, got {type(self.faults).__name__}")
        if not isinstance(self.dynamics, dyn.DynamicsConfig):
            raise ValueError(f"EnvConfig.dynamics must be a DynamicsConfig, got {type(self.dynamics).__name__}")
        self.dynamics.check_lag(self.dt)
