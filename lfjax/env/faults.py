"""Real-sensor and actuation faults (world.md §16): LiDAR noise, beam dropout, a scan offset, actuation
noise, wheel slip, command latency and odometry drift.

Off by default: `EnvConfig.faults.enabled = False` compiles none of this into the env step, so every nominal
number stays the same bit for bit. When enabled, the levels are traced (`EnvParams.faults`, a `FaultParams`),
so one compiled program serves a whole grid of fault levels; `FaultConfig.randomise` draws each episode's
levels uniformly below them (domain randomisation for training).

Where each fault acts (the env's ground truth stays exact: collisions, rewards and milestones use the true
pose and the true scan; only what the policy sees and what the wheels do are corrupted):
- `lidar_noise` σ (m): additive Gaussian noise on every observed range, clipped to [0, max_range];
- `beam_dropout` p: each observed beam is dropped with probability p; a dropped beam reads max range, or 0
  with probability `dropout_zero` (0 and 1 are the two modes a real driver shows);
- `scan_offset` (rad): the scan is taken at heading θ + offset (a mis-mounted sensor);
- `latency` L ∈ {0, …, 3} steps: the wheels execute the command the policy sent L steps ago (zeros before);
- `slip` s ∈ [0, 1): the executed forward speed is (1 − s)·v;
- `v_noise`, `omega_noise` σ: additive Gaussian noise on the executed (v, ω);
- `odom_drift` σ: the leader's pose estimate (x, y, θ) drifts as a random walk with per-step σ (m, m, rad);
  the observation is computed from the estimate, the follower still receives the true pose.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
from flax import struct

MAX_LATENCY = 3  # steps; the command buffer holds MAX_LATENCY + 1 commands
LEVELS = ("lidar_noise", "beam_dropout", "dropout_zero", "scan_offset", "v_noise", "omega_noise", "slip",
          "latency", "odom_drift")
# Allowed range of each level: (lo, hi, hi inclusive).
BOUNDS = {"lidar_noise": (0.0, 3.0, True), "beam_dropout": (0.0, 1.0, True), "dropout_zero": (0.0, 1.0, True),
          "scan_offset": (-math.pi / 4, math.pi / 4, True), "v_noise": (0.0, 1.0, True),
          "omega_noise": (0.0, 2.0, True), "slip": (0.0, 1.0, False), "latency": (0, MAX_LATENCY, True),
          "odom_drift": (0.0, 0.1, True)}


@struct.dataclass
class FaultParams:
    """This episode's fault levels (traced; world.md §16). All zero = the nominal world."""

    lidar_noise: jax.Array | float = 0.0  # σ of the range noise, m
    beam_dropout: jax.Array | float = 0.0  # probability a beam is dropped
    dropout_zero: jax.Array | float = 0.0  # probability a dropped beam reads 0 (else max range)
    scan_offset: jax.Array | float = 0.0  # rad added to the scan's heading
    v_noise: jax.Array | float = 0.0  # σ of the executed forward speed's noise, m/s
    omega_noise: jax.Array | float = 0.0  # σ of the executed turn rate's noise, rad/s
    slip: jax.Array | float = 0.0  # fraction of the forward speed lost, in [0, 1)
    latency: jax.Array | float = 0.0  # steps between a command and its execution, an integer in [0, 3]
    odom_drift: jax.Array | float = 0.0  # σ per step of the pose estimate's random walk (m in x, y; rad in θ)


@dataclasses.dataclass(frozen=True)
class FaultConfig:
    """The fault model's static switches and the training levels (the `env.faults` config section)."""

    enabled: bool = False  # compile the fault model into the env step (False: the nominal world, bit for bit)
    randomise: bool = False  # each episode draws every level uniformly in [0, level] (scan_offset: ±level)
    lidar_noise: float = 0.0  # the levels below are FaultParams' fields, used for training episodes
    beam_dropout: float = 0.0
    dropout_zero: float = 0.0
    scan_offset: float = 0.0
    v_noise: float = 0.0
    omega_noise: float = 0.0
    slip: float = 0.0
    latency: int = 0
    odom_drift: float = 0.0

    def __post_init__(self) -> None:
        for name in ("enabled", "randomise"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"EnvConfig.faults.{name} must be a bool, got {getattr(self, name)!r}")
        validate_levels({k: getattr(self, k) for k in LEVELS}, "EnvConfig.faults")

    def params(self) -> FaultParams:
        """The configured levels as float32 arrays."""
        return as_fault_params({k: getattr(self, k) for k in LEVELS})


def validate_levels(levels: dict, where: str = "faults") -> None:
    """Raise `ValueError` naming the level and its allowed range for a concrete mapping of fault levels."""
    unknown = sorted(set(levels) - set(LEVELS))
    if unknown:
        raise ValueError(f"unknown fault level(s) {unknown}; allowed: {list(LEVELS)}")
    for name, v in levels.items():
        lo, hi, hi_in = BOUNDS[name]
        if name == "latency":
            ok = isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi
            allowed = f"an int in [{lo}, {hi}]"
        else:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            ok = ok and lo <= v and (v <= hi if hi_in else v < hi)
            allowed = f"in [{lo:g}, {hi:g}{']' if hi_in else ')'}"
        if not ok:
            raise ValueError(f"{where}.{name} must be {allowed}, got {v!r}")


def as_fault_params(faults: FaultParams | dict | None) -> FaultParams:
    """A validated `FaultParams` of float32 arrays from a mapping of levels, a `FaultParams` or None (none)."""
    if faults is None:
        faults = {}
    if isinstance(faults, FaultParams):
        faults = {k: getattr(faults, k) for k in LEVELS}
        faults = {k: (int(v) if k == "latency" and float(v).is_integer() else float(v)) for k, v in faults.items()}
    if not isinstance(faults, dict):
        raise ValueError(f"faults must be a FaultParams, a mapping of levels or None, got {type(faults).__name__}")
    validate_levels(faults)
    return jax.tree_util.tree_map(lambda x: jnp.asarray(x, jnp.float32), FaultParams(**faults))


def sample_levels(key: jax.Array, top: FaultParams) -> FaultParams:
    """Domain randomisation: each level uniform in [0, top] (scan_offset in ±top, latency an integer)."""
    u = jax.random.uniform(key, (len(LEVELS),), jnp.float32)
    drawn = {k: u[i] * getattr(top, k) for i, k in enumerate(LEVELS)}
    drawn["scan_offset"] = (2 * u[LEVELS.index("scan_offset")] - 1) * top.scan_offset
    drawn["latency"] = jnp.floor(u[LEVELS.index("latency")] * (top.latency + 1))
    return FaultParams(**drawn)


def ramp_levels(top: FaultParams, scale: jax.Array) -> FaultParams:
    """The levels `top` scaled by `scale` ∈ [0, 1] (a training ramp): every level × scale, latency rounded down
    to an integer, `dropout_zero` (a mode's share, not a severity) unchanged."""
    out = {k: getattr(top, k) * scale for k in LEVELS}
    out["latency"] = jnp.floor(top.latency * scale + 1e-6)  # 1e-6: scale 1 gives exactly top.latency
    out["dropout_zero"] = top.dropout_zero
    return FaultParams(**out)


def init_commands() -> jax.Array:
    """The command buffer at reset: MAX_LATENCY + 1 zero commands (the robot stands still) → [4, 2]."""
    return jnp.zeros((MAX_LATENCY + 1, 2), jnp.float32)


def actuate(key: jax.Array, commands: jax.Array, v: jax.Array, omega: jax.Array, f: FaultParams
            ) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Push the command (v, ω); return (buffer [4, 2], executed v, executed ω) after latency, slip, noise."""
    commands = jnp.concatenate([jnp.stack([v, omega])[None], commands[:-1]], 0)  # newest first
    late = commands[jnp.clip(f.latency.astype(jnp.int32), 0, MAX_LATENCY)]  # [2]
    n = jax.random.normal(key, (2,), jnp.float32)
    return commands, late[0] * (1.0 - f.slip) + f.v_noise * n[0], late[1] + f.omega_noise * n[1]


def corrupt_scan(key: jax.Array, ranges: jax.Array, f: FaultParams, max_range: float) -> jax.Array:
    """Range noise, then beam dropout (to max range, or to 0) on an observed scan [N] → [N]."""
    k_noise, k_drop, k_zero = jax.random.split(key, 3)
    n = ranges.shape[0]
    noisy = jnp.clip(ranges + f.lidar_noise * jax.random.normal(k_noise, (n,), jnp.float32), 0.0, max_range)
    dropped = jax.random.uniform(k_drop, (n,)) < f.beam_dropout
    reads_zero = jax.random.uniform(k_zero, (n,)) < f.dropout_zero
    return jnp.where(dropped, jnp.where(reads_zero, 0.0, max_range), noisy)


def drift_step(key: jax.Array, drift: jax.Array, f: FaultParams) -> jax.Array:
    """One step of the odometry error's random walk (dx, dy, dθ) [3] → [3]."""
    return drift + f.odom_drift * jax.random.normal(key, (3,), jnp.float32)
