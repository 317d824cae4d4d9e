"""Robot dynamics (world.md §18): a first-order velocity response with acceleration limits and an actuation lag.

Off by default: `EnvConfig.dynamics.enabled = False` compiles none of this into the env step, so every nominal
number stays the same bit for bit (the robots execute (v, ω) exactly, world.md §3). When enabled, every robot
(the leader and each follower) has a velocity state (v, ω) that follows its command through

    u(t)   = the command sent `lag` seconds earlier (the robot stands still before its first command)
    v̇      = clip((u_v − v) / tau, −accel, accel),   ω̇ = clip((u_ω − ω) / tau, −alpha, alpha)

integrated over `substeps` equal parts of dt (the pose along the exact arc of each part). Each episode draws
each robot's (accel, alpha, lag, tau) from the configured ranges: log-uniform for the two limits (they span
two orders of magnitude), uniform for the lag and the time constant; min = max fixes a robot class (`PRESETS`).
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
from flax import struct

from lfjax.env.kinematics import unicycle_step

MAX_LAG_STEPS = 2  # the command history holds MAX_LAG_STEPS + 1 commands: lag ≤ MAX_LAG_STEPS · dt
RANGES = ("accel", "alpha", "lag", "tau")

# Robot classes (min = max); the proving ground (`lfjax.sim`) builds its actuators from the same numbers.
# ideal: near-kinematic, 20 m/s² and 50 rad/s² reach any commanded speed within one substep;
# pioneer: a Pioneer 3-AT-class base (0.75 m/s², 2.5 rad/s², a 50 ms velocity loop);
# sluggish: a heavy, soft-driven base (0.3 m/s², 1 rad/s², a 0.1 s actuation lag).
PRESETS = {
    "ideal": dict(accel=20.0, alpha=50.0, lag=0.0, tau=0.0),
    "pioneer": dict(accel=0.75, alpha=2.5, lag=0.0, tau=0.05),
    "sluggish": dict(accel=0.3, alpha=1.0, lag=0.1, tau=0.05),
}


@struct.dataclass
class RobotDynamics:
    """One episode's dynamics, one entry per robot (row 0 the leader, row k follower k) → each [N + 1]."""

    accel: jax.Array  # linear acceleration limit, m/s²
    alpha: jax.Array  # angular acceleration limit, rad/s²
    lag: jax.Array  # actuation lag, s
    tau: jax.Array  # velocity-loop time constant, s (0: the limit alone)


@dataclasses.dataclass(frozen=True)
class DynamicsConfig:
    """The `env.dynamics` config section: whether robots have dynamics, and the range each episode draws from."""

    enabled: bool = False  # compile the dynamics into the env step (False: exact (v, ω), bit for bit)
    substeps: int = 5  # integration steps per dt
    accel_min: float = 0.3  # m/s², linear acceleration limit (log-uniform in [min, max])
    accel_max: float = 0.3
    alpha_min: float = 1.0  # rad/s², angular acceleration limit (log-uniform in [min, max])
    alpha_max: float = 1.0
    lag_min: float = 0.0  # s, actuation lag (uniform), at most MAX_LAG_STEPS · dt
    lag_max: float = 0.0
    tau_min: float = 0.05  # s, velocity-loop time constant (uniform)
    tau_max: float = 0.05
    followers: bool = True  # the followers have dynamics too (each its own draw); False: only the leader

    def __post_init__(self) -> None:
        for name in ("enabled", "followers"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"EnvConfig.dynamics.{name} must be a bool, got {getattr(self, name)!r}")
        s = self.substeps
        if not (isinstance(s, int) and not isinstance(s, bool) and 1 <= s <= 50):
            raise ValueError(f"EnvConfig.dynamics.substeps must be an int in [1, 50], got {s!r}")
        for q, lo, allowed in (("accel", 1e-3, "in [0.001, inf)"), ("alpha", 1e-3, "in [0.001, inf)"),
                               ("lag", 0.0, "in [0, inf)"), ("tau", 0.0, "in [0, inf)")):
            a, b = getattr(self, f"{q}_min"), getattr(self, f"{q}_max")
            for name, v in ((f"{q}_min", a), (f"{q}_max", b)):
                if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= lo):
                    raise ValueError(f"EnvConfig.dynamics.{name} must be {allowed}, got {v!r}")
            if b < a:
                raise ValueError(f"EnvConfig.dynamics.{q}_max must be ≥ {q}_min = {a}, got {b!r}")

    def check_lag(self, dt: float) -> None:
        """Raise `ValueError` if the lag range does not fit the command history at this dt."""
        if self.lag_max > MAX_LAG_STEPS * dt + 1e-9:
            raise ValueError(f"EnvConfig.dynamics.lag_max must be in [0, {MAX_LAG_STEPS * dt:g}] "
                             f"(MAX_LAG_STEPS · dt), got {self.lag_max!r}")


def preset(name: str, **overrides) -> DynamicsConfig:
    """The enabled `DynamicsConfig` of one robot class in `PRESETS` (min = max), with optional field overrides."""
    if name not in PRESETS:
        raise ValueError(f"dynamics preset must be one of {sorted(PRESETS)}, got {name!r}")
    fields = {f"{q}_{end}": v for q, v in PRESETS[name].items() for end in ("min", "max")}
    return DynamicsConfig(enabled=True, **{**fields, **overrides})


def sample(key: jax.Array, cfg: DynamicsConfig, num_robots: int) -> RobotDynamics:
    """Each robot's dynamics for one episode → `RobotDynamics` of [num_robots] arrays (followers = False: the
    followers get the `ideal` class)."""
    u = jax.random.uniform(key, (len(RANGES), num_robots), jnp.float32)

    def log_uniform(i: int, lo: float, hi: float) -> jax.Array:
        return jnp.exp(math.log(lo) + u[i] * (math.log(hi) - math.log(lo)))

    def uniform(i: int, lo: float, hi: float) -> jax.Array:
        return lo + u[i] * (hi - lo)

    drawn = RobotDynamics(accel=log_uniform(0, cfg.accel_min, cfg.accel_max),
                          alpha=log_uniform(1, cfg.alpha_min, cfg.alpha_max),
                          lag=uniform(2, cfg.lag_min, cfg.lag_max), tau=uniform(3, cfg.tau_min, cfg.tau_max))
    if cfg.followers or num_robots == 1:
        return drawn
    ideal = PRESETS["ideal"]
    leader = jnp.arange(num_robots) == 0  # [R]
    return RobotDynamics(**{q: jnp.where(leader, getattr(drawn, q), jnp.float32(ideal[q])) for q in RANGES})


def init_history(num_robots: int) -> jax.Array:
    """The command history at reset: zeros (every robot stands still) → [R, MAX_LAG_STEPS + 1, 2]."""
    return jnp.zeros((num_robots, MAX_LAG_STEPS + 1, 2), jnp.float32)


def _lagged(history: jax.Array, lag: jax.Array, elapsed: float, dt: float) -> jax.Array:
    """The command in force `elapsed` seconds into this step for a robot with this lag: history [H, 2] newest
    first → [2]. It was sent k = ⌈(lag − elapsed) / dt⌉ steps ago (k = 0: this step's command)."""
    k = jnp.ceil((lag - elapsed) / dt - 1e-5)  # 1e-5: a lag of exactly one dt is one whole step
    return history[jnp.clip(k, 0, history.shape[0] - 1).astype(jnp.int32)]


def advance(
    poses: jax.Array, velocity: jax.Array, history: jax.Array, commands: jax.Array, d: RobotDynamics,
    dt: float, substeps: int,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """One dt for every robot: poses [R, 3], velocity [R, 2], history [R, H, 2], this step's commands [R, 2]
    → (poses [R, 3], velocity [R, 2], history [R, H, 2])."""
    history = jnp.concatenate([commands[:, None], history[:, :-1]], 1)  # newest first
    h = dt / substeps
    rate = jnp.where(d.tau > h, h / jnp.maximum(d.tau, h), 1.0)  # [R] share of the error closed per substep
    limit = jnp.stack([d.accel, d.alpha], -1) * h  # [R, 2] the most (v, ω) may change per substep
    for j in range(substeps):  # unrolled: substeps is small and static
        u = jax.vmap(_lagged, in_axes=(0, 0, None, None))(history, d.lag, j * h, dt)  # [R, 2]
        velocity = velocity + jnp.clip((u - velocity) * rate[:, None], -limit, limit)
        poses = jax.vmap(unicycle_step, in_axes=(0, 0, 0, None))(poses, velocity[:, 0], velocity[:, 1], h)
    return poses, velocity, history
