"""The world's geometry: wall segments, milestones, closed-form sampling of `EnvParams` (`lfjax.env.params`),
their validation, the named evaluation geometries and the per-episode distributions.

Everything the curriculum changes lives in `EnvParams`, a pytree, so it can differ per env inside a vmap
and change inside a scan without recompiling. The box is fixed: 8×8 m, outer walls at x, y ∈ {0, 8}; an
inner horizontal wall at `wall_y` with one gap; an exit door in the right outer wall (x = 8).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lfjax.env.params import EnvParams, as_arrays

WORLD_SIZE = 8.0  # m, the square workspace
GOAL_OFFSET = 0.6  # m, the goal lies this far outside the door: (8.6, door_y)
NUM_SEGMENTS = 7

# Randomisation at strength s (world.md §10): half-ranges and the room that must stay free.
WALL_Y_RANGE = 1.0
GAP_X_RANGE = 2.0
DOOR_Y_RANGE = 1.0
GAP_SPARE = 0.5  # the gap keeps this much wall on each side
DOOR_ABOVE_WALL = 1.0  # the door's lower edge stays this far above the inner wall
DOOR_TOP_SPARE = 0.5  # and its upper edge this far below the top wall
START_XY_JITTER = (0.10, 0.40)  # ± (a + b·s) m
START_THETA_JITTER = (math.radians(5.0), math.radians(25.0))  # ± (a + b·s) rad


def _check(name: str, value: float, lo: float, hi: float, lo_open: bool = True, hi_open: bool = True) -> None:
    ok_lo = value > lo if lo_open else value >= lo
    ok_hi = value < hi if hi_open else value <= hi
    if not (np.isfinite(value) and ok_lo and ok_hi):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"EnvParams.{name} must be in {lb}{lo:g}, {hi:g}{rb}, got {value!r}")


def _check_burst(length: float, loss: float) -> None:
    """A mean burst length is 0 (independent losses) or in [1, 100] messages, and long enough for the loss
    rate (p ≤ L / (L + 1): shorter bursts cannot reach that rate)."""
    if length == 0:
        return
    _check("burst_length", length, 1.0, 100.0, lo_open=False, hi_open=False)
    if loss > length / (length + 1.0):
        raise ValueError(f"EnvParams.burst_length must be ≥ packet_loss / (1 − packet_loss) = "
                         f"{loss / max(1.0 - loss, 1e-9):g} for packet_loss {loss:g}, got {length!r}")


def validate_params(params: EnvParams, max_range: float = 3.0, tau_delay: int = 4) -> EnvParams:
    """Raise `ValueError` naming the field if a concrete (unbatched or batched) geometry is invalid; the
    channel's delays must be integers within the delay buffer's bound `tau_delay` (EnvConfig.tau_delay)."""
    for leaf in jax.tree_util.tree_leaves(params):
        if isinstance(leaf, jax.core.Tracer):
            raise ValueError("validate_params needs concrete values, not traced ones")
    arrays = {k: np.atleast_1d(np.asarray(v, dtype=np.float64)) for k, v in params.__dict__.items() if k != "faults"}
    n = max(a.shape[0] for a in arrays.values())
    for i in range(n):
        p = {k: float(a[i] if a.shape[0] > 1 else a[0]) for k, a in arrays.items()}
        _check("wall_y", p["wall_y"], 0.0, WORLD_SIZE)
        _check("gap_width", p["gap_width"], 0.0, WORLD_SIZE)
        _check("gap_x", p["gap_x"], p["gap_width"] / 2, WORLD_SIZE - p["gap_width"] / 2)
        _check("door_width", p["door_width"], 0.0, WORLD_SIZE - p["wall_y"])
        _check("door_y", p["door_y"], p["wall_y"] + p["door_width"] / 2, WORLD_SIZE - p["door_width"] / 2)
        _check("d_coll", p["d_coll"], 0.0, max_range, lo_open=False)
        _check("start_x", p["start_x"], 0.0, WORLD_SIZE)
        _check("start_y", p["start_y"], 0.0, p["wall_y"])
        _check("start_theta", p["start_theta"], -4 * math.pi, 4 * math.pi)
        for name, lo in (("delay_min", 0.0), ("delay_max", p["delay_min"])):
            if p[name] != round(p[name]):
                raise ValueError(f"EnvParams.{name} must be an int, got {p[name]!r}")
            _check(name, p[name], lo, float(tau_delay), lo_open=False, hi_open=False)
        _check("packet_loss", p["packet_loss"], 0.0, 1.0, lo_open=False, hi_open=False)
        _check_burst(p["burst_length"], p["packet_loss"])
        if p["platoon_size"] != round(p["platoon_size"]):
            raise ValueError(f"EnvParams.platoon_size must be an int, got {p['platoon_size']!r}")
        _check("platoon_size", p["platoon_size"], 0.0, 8.0, lo_open=False, hi_open=False)
    return params


def fixed_geometry(
    wall_y: float = 4.0,
    gap_x: float = 4.0,
    gap_width: float = 2.0,
    door_y: float = 6.5,
    door_width: float = 1.0,
    d_coll: float = 0.5,
    delay_min: int = 4,
    delay_max: int = 4,
    packet_loss: float = 0.0,
    burst_length: float = 0.0,
    platoon_size: int = 0,
) -> EnvParams:
    """A validated fixed geometry with the world.md §2 start pose (2.0, 1.7, π/2) and the given channel."""
    params = EnvParams(
        wall_y=float(wall_y),
        gap_x=float(gap_x),
        gap_width=float(gap_width),
        door_y=float(door_y),
        door_width=float(door_width),
        d_coll=float(d_coll),
        delay_min=int(delay_min),
        delay_max=int(delay_max),
        packet_loss=float(packet_loss),
        burst_length=float(burst_length),
        platoon_size=int(platoon_size),
    )
    return validate_params(params, tau_delay=max(4, int(delay_max)))


def wall_segments(params: EnvParams) -> jax.Array:
    """The walls as line segments (x0, y0, x1, y1) → [7, 4]: 4 outer walls (the right one split by the door)
    and the inner wall split by the gap."""
    p = as_arrays(params)
    s = jnp.float32(WORLD_SIZE)
    z = jnp.zeros_like(p.wall_y)
    door_lo = p.door_y - p.door_width / 2
    door_hi = p.door_y + p.door_width / 2
    gap_lo = p.gap_x - p.gap_width / 2
    gap_hi = p.gap_x + p.gap_width / 2
    rows = [
        (z, z, z + s, z),  # bottom
        (z, z, z, z + s),  # left
        (z, z + s, z + s, z + s),  # top
        (z + s, z, z + s, door_lo),  # right wall below the door
        (z + s, door_hi, z + s, z + s),  # right wall above the door
        (z, p.wall_y, gap_lo, p.wall_y),  # inner wall left of the gap
        (gap_hi, p.wall_y, z + s, p.wall_y),  # inner wall right of the gap
    ]
    return jnp.stack([jnp.stack(r, axis=-1) for r in rows], axis=-2)  # [..., 7, 4]


def gap_centre(params: EnvParams) -> jax.Array:
    """(gap_x, wall_y) → [2]."""
    return jnp.stack([jnp.asarray(params.gap_x, jnp.float32), jnp.asarray(params.wall_y, jnp.float32)], -1)


def door_centre(params: EnvParams) -> jax.Array:
    """(8, door_y) → [2]."""
    door_y = jnp.asarray(params.door_y, jnp.float32)
    return jnp.stack([jnp.full_like(door_y, WORLD_SIZE), door_y], -1)


def goal_position(params: EnvParams) -> jax.Array:
    """(8.6, door_y) → [2], just outside the door."""
    door_y = jnp.asarray(params.door_y, jnp.float32)
    return jnp.stack([jnp.full_like(door_y, WORLD_SIZE + GOAL_OFFSET), door_y], -1)


def sample_geometry(key: jax.Array, base: EnvParams, strength: jax.Array | float) -> EnvParams:
    """Randomise `base` at strength s ∈ [0, 1] in closed form (no rejection): wall_y ± 1.0·s, gap_x ± 2.0·s,
    door_y ± 1.0·s, start ± (0.10 + 0.40·s) in x and y, heading ± (5° + 25°·s); clipped so the gap keeps
    0.5 m of wall on each side and the door stays 1.0 m above the inner wall and 0.5 m below the top."""
    b = as_arrays(base)
    s = jnp.clip(jnp.asarray(strength, jnp.float32), 0.0, 1.0)
    u = jax.random.uniform(key, (6,), jnp.float32, -1.0, 1.0)
    # The wall must leave room above it for the door (only binds outside the curriculum's own schedule).
    wall_hi = WORLD_SIZE - DOOR_TOP_SPARE - b.door_width - DOOR_ABOVE_WALL
    wall_y = jnp.minimum(b.wall_y + WALL_Y_RANGE * s * u[0], wall_hi)
    half_gap = b.gap_width / 2
    gap_x = jnp.clip(b.gap_x + GAP_X_RANGE * s * u[1], GAP_SPARE + half_gap, WORLD_SIZE - GAP_SPARE - half_gap)
    half_door = b.door_width / 2
    door_lo = wall_y + DOOR_ABOVE_WALL + half_door
    door_hi = WORLD_SIZE - DOOR_TOP_SPARE - half_door
    door_y = jnp.clip(b.door_y + DOOR_Y_RANGE * s * u[2], door_lo, door_hi)
    xy_jit = START_XY_JITTER[0] + START_XY_JITTER[1] * s
    th_jit = START_THETA_JITTER[0] + START_THETA_JITTER[1] * s
    return b.replace(
        wall_y=wall_y,
        gap_x=gap_x,
        door_y=door_y,
        start_x=b.start_x + xy_jit * u[3],
        start_y=b.start_y + xy_jit * u[4],
        start_theta=b.start_theta + th_jit * u[5],
    )


# Named evaluation geometries (world.md §12): (gap_width, door_width), always d_coll = 0.50.
EVAL_WIDTHS = {"easy": (3.0, 2.0), "medium": (2.5, 1.5), "hard": (2.0, 1.0), "generalization": (2.0, 1.0)}
GEOMETRIES = tuple(EVAL_WIDTHS)  # every named setting, the one list of their names
SOLVED_GEOMETRIES = ("hard", "generalization")  # "solved": ≥ 99% greedy success on both (`lfjax.evaluate`)
EVAL_D_COLL = 0.5


def eval_params(name: str, key: jax.Array | None = None) -> EnvParams:
    """The named evaluation geometry `easy|medium|hard|generalization` (without the start jitter, which the
    evaluator adds per episode). `generalization` needs `key` and draws a full-strength randomised geometry."""
    if name not in EVAL_WIDTHS:
        raise ValueError(f"geometry name must be one of {sorted(EVAL_WIDTHS)}, got {name!r}")
    gap_width, door_width = EVAL_WIDTHS[name]
    base = fixed_geometry(gap_width=gap_width, door_width=door_width, d_coll=EVAL_D_COLL)
    if name != "generalization":
        return base
    if key is None:
        raise ValueError("eval_params('generalization') needs a PRNG key: it samples a randomised geometry")
    return sample_geometry(key, base, 1.0)


CHANNEL_SAMPLE_STREAM = 0x43484E4C  # folded into an episode's key for its channel draws (apart from the geometry's)


@struct.dataclass
class ChannelDistribution:
    """Per-episode channel ranges (world.md §17), each an inclusive (lo, hi) pair: delay_min uniform over the
    ints of `delay_min`, delay_max = max(delay_min, a uniform int of `delay_max`), packet_loss uniform in
    `packet_loss`, the mean burst length uniform in `burst_length` ((0, 0): independent losses), the platoon
    size uniform over the ints of `platoon_size` ((0, 0): all the followers)."""

    delay_min: jax.Array  # [2] int32
    delay_max: jax.Array  # [2] int32
    packet_loss: jax.Array  # [2] float32
    burst_length: jax.Array = struct.field(default_factory=lambda: jnp.zeros((2,), jnp.float32))  # [2] float32
    platoon_size: jax.Array = struct.field(default_factory=lambda: jnp.zeros((2,), jnp.int32))  # [2] int32

    @classmethod
    def make(cls, delay_min: tuple[int, int] = (4, 4), delay_max: tuple[int, int] = (4, 4),
             packet_loss: tuple[float, float] = (0.0, 0.0), tau_delay: int = 4,
             burst_length: tuple[float, float] = (0.0, 0.0), platoon_size: tuple[int, int] = (0, 0)
             ) -> ChannelDistribution:
        """Validated ranges (every delay within [0, tau_delay], loss within [0, 1], lo ≤ hi; a burst length
        range (0, 0) or within [1, 100] and long enough for the highest loss rate; a platoon size range (0, 0)
        or of ints within [1, 8])."""
        for name, pair, hi in (("delay_min", delay_min, tau_delay), ("delay_max", delay_max, tau_delay),
                               ("packet_loss", packet_loss, 1.0), ("burst_length", burst_length, 100.0)):
            lo_v, hi_v = pair
            if not (0 <= lo_v <= hi_v <= hi):
                raise ValueError(f"ChannelDistribution.{name} must be (lo, hi) with 0 <= lo <= hi <= {hi:g}, got {pair!r}")
        if tuple(platoon_size) != (0, 0) and not (all(isinstance(k, int) for k in platoon_size)
                                                  and 1 <= platoon_size[0] <= platoon_size[1] <= 8):
            raise ValueError(f"ChannelDistribution.platoon_size must be (0, 0) or (lo, hi) ints with 1 <= lo <= hi <= 8,"
                             f" got {tuple(platoon_size)!r}")
        if tuple(burst_length) != (0, 0):
            try:
                _check_burst(float(burst_length[0]), float(packet_loss[1]))
            except ValueError as err:
                raise ValueError(f"ChannelDistribution.burst_length {tuple(burst_length)!r}: {err}") from None
        return cls(jnp.asarray(delay_min, jnp.int32), jnp.asarray(delay_max, jnp.int32),
                   jnp.asarray(packet_loss, jnp.float32), jnp.asarray(burst_length, jnp.float32),
                   jnp.asarray(platoon_size, jnp.int32))

    def apply(self, key: jax.Array, params: EnvParams) -> EnvParams:
        """`params` with this episode's channel drawn from `key`."""
        k1, k2, k3 = jax.random.split(jax.random.fold_in(key, CHANNEL_SAMPLE_STREAM), 3)
        d_min = jax.random.randint(k1, (), self.delay_min[0], self.delay_min[1] + 1, jnp.int32)
        d_max = jnp.maximum(d_min, jax.random.randint(k2, (), self.delay_max[0], self.delay_max[1] + 1, jnp.int32))
        loss = jax.random.uniform(k3, (), jnp.float32, self.packet_loss[0], self.packet_loss[1])
        # its own stream: the draws above stay what they were before bursts existed
        k4 = jax.random.fold_in(key, CHANNEL_SAMPLE_STREAM + 1)
        burst = jax.random.uniform(k4, (), jnp.float32, self.burst_length[0], self.burst_length[1])
        k5 = jax.random.fold_in(key, CHANNEL_SAMPLE_STREAM + 2)  # its own stream too
        size = jax.random.randint(k5, (), self.platoon_size[0], self.platoon_size[1] + 1, jnp.int32)
        return params.replace(delay_min=d_min, delay_max=d_max, packet_loss=loss, burst_length=burst,
                              platoon_size=size)


@struct.dataclass
class GeometryDistribution:
    """Where a new episode's geometry comes from: `base` randomised at `strength` (0 = start jitter only);
    with `channel` (default None = off) also a fresh channel per episode, else the base's channel."""

    base: EnvParams
    strength: jax.Array | float = 0.0
    channel: ChannelDistribution | None = None

    def sample(self, key: jax.Array) -> EnvParams:
        params = sample_geometry(key, self.base, self.strength)
        return params if self.channel is None else self.channel.apply(key, params)


GeometrySpec = str | EnvParams | GeometryDistribution | None  # what `as_distribution` accepts


def as_distribution(geometry: GeometrySpec) -> GeometryDistribution:
    """The per-episode geometry distribution named by `geometry`:

    - `None` (default) or `"hard"`: the Hard evaluation geometry (gap 2.0, door 1.0, d_coll 0.50) with the
      start jitter only (strength 0);
    - `"easy"` / `"medium"`: those evaluation geometries, start jitter only;
    - `"generalization"`: Hard widths under full randomisation (strength 1), a fresh geometry every episode;
    - an `EnvParams`: that (validated) geometry with the start jitter;
    - a `GeometryDistribution`: used as it is.
    """
    if geometry is None:
        geometry = "hard"
    if isinstance(geometry, GeometryDistribution):
        return _dist(geometry.base, geometry.strength, geometry.channel)
    if isinstance(geometry, str):
        if geometry == "generalization":
            return _dist(eval_params("hard"), 1.0)
        return _dist(eval_params(geometry), 0.0)
    if isinstance(geometry, EnvParams):
        return _dist(validate_params(geometry), 0.0)
    raise ValueError(
        "geometry must be None, a name in "
        f"{sorted(EVAL_WIDTHS)}, an EnvParams or a GeometryDistribution, got {type(geometry).__name__}"
    )


def _dist(base: EnvParams, strength, channel: ChannelDistribution | None = None) -> GeometryDistribution:
    # float32 arrays throughout, so every distribution traces to the same compiled program
    return GeometryDistribution(as_arrays(base), jnp.asarray(strength, jnp.float32), channel)
