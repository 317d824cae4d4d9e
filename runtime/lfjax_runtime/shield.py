"""A safety shield between the policy and the motors: it limits each (v, ω) command using the raw laser scan.

    shield = SafetyShield()                          # ShieldConfig(): the trained robot (docs/world.md §3)
    shield.reset()                                   # at the start of every run (the next command ramps up from 0)
    d = shield.filter(v, omega, msg.ranges, msg.angle_min, msg.angle_increment, msg.range_max,
                      range_min=msg.range_min, age=now - scan_stamp)
    send_to_motors(d.v, d.omega)                     # d.reason says what the shield did (`REASONS`)

One call per control period (`dt`, 0.1 s). What it does, in order (the first that applies decides):

1. inputs older than `stale_after` → (0, 0), "stop_stale";
2. a scan it cannot use (see `SafetyShield.filter`) → (0, 0), "stop_invalid_scan";
3. a non-finite command → (0, 0), "stop_invalid_command";
4. otherwise v is clipped to [0, v_max] (the policy has no reverse), ω to ±omega_max; v rises by at most
   accel_v·dt and ω changes by at most accel_omega·dt per call; v falls at once, down to the limit the clearance
   ahead sets: 0 at ≤ stop_distance ("stop_obstacle"), v_max at ≥ slow_distance, linear between ("slow").

It is a last line of defence for a policy trained only in simulation, not a certified safety system: it sees
only what the LiDAR sees, in the LiDAR's plane, and only ahead (see runtime/README.md, "Safety shield").
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any, NamedTuple

import numpy as np

TWO_PI = 2.0 * math.pi
# The decision reasons, most severe first: `filter` reports the first that applies.
REASONS = (
    "stop_error",  # (0, 0): an unexpected internal error (never seen in testing; the shield stops rather than raise)
    "stop_stale",  # (0, 0): age is NaN or |age| > stale_after
    "stop_invalid_scan",  # (0, 0): the scan cannot be used (see SafetyShield.filter)
    "stop_invalid_command",  # (0, 0): v or ω is not a finite real number
    "stop_obstacle",  # v = 0: the clearance ahead is ≤ stop_distance (reported even if v = 0 was asked); ω as below
    "slow",  # v lowered below the asked (and rate-limited) v by the clearance ahead
    "rate_limited",  # v's rise or ω's change was limited to accel·dt
    "clipped",  # v clipped to [0, v_max] or ω to ±omega_max, nothing else changed
    "ok",  # passed unchanged
)
STOPS = frozenset(r for r in REASONS if r.startswith("stop_") and r != "stop_obstacle")  # those that return (0, 0)


@dataclasses.dataclass(frozen=True)
class ShieldConfig:
    """The robot and the shield's margins. Defaults: the robot lfjax trains (docs/world.md §3) on a Pioneer-class
    base. Distances in metres from the robot's centre unless said otherwise; the LiDAR is taken to sit at the
    centre facing ahead, as in training."""

    # The disc lfjax trains with (`env.body_radius`, docs/world.md §3: about half a Pioneer 3-AT's width). For a
    # body that is not round, use the radius of the circle enclosing its footprint.
    body_radius: float = 0.25
    # Forward motion stops at this clearance ahead (scan range − body_radius). In training the leader never gets
    # nearer: its ±60° beams must read ≥ d_coll = 0.50 m from the centre, which puts every point of the corridor
    # ahead (|y| ≤ 0.30 m) at a clearance ≥ 0.15 m; so the stop does not fire on trained behaviour.
    stop_distance: float = 0.10
    # v is scaled linearly from 0 at stop_distance to v_max here. The gap, slow − stop = 0.40 m, keeps the
    # braking the ramp asks for within accel_v (at v_max it asks v_max²/(slow − stop) = 0.63 ≤ 0.75 m/s²) and
    # is more than a step at v_max (0.05 m), so a robot that follows the ramp never crosses the stop line.
    slow_distance: float = 0.50
    # Half-width of the swept corridor that counts as "ahead": the body plus 5 cm. The trained policy crosses
    # the 1.0 m door within ±0.067 m of its centre (docs/world.md §9), which keeps the jambs (0.5 m from the
    # centre line) out of a 0.30 m corridor.
    corridor_half_width: float = 0.30
    v_max: float = 0.5  # m/s, the leader's top speed in training (the action tables' largest v)
    omega_max: float = 1.0  # rad/s, the action tables' largest |ω|
    accel_v: float = 0.75  # m/s², limit on the rise of v (Pioneer-class)
    accel_omega: float = 2.5  # rad/s², limit on the change of ω
    dt: float = 0.1  # s, the control period: one `filter` call per period
    stale_after: float = 0.5  # s: inputs older than this (or stamped this far in the future) stop the robot
    # The scan must cover ±required_fov/2 around the heading (every direction within half an increment of a
    # ray) and hold at least one usable reading there; 120° = the trained field of view, which sees the whole
    # corridor ahead from 0.30/tan 60° = 0.17 m on, i.e. all of it in front of the body.
    required_fov: float = 2.0 * math.pi / 3.0
    # Coarsest angular resolution accepted (rad): the trained beams' 6° spacing.
    max_increment: float = math.radians(6.0)
    # A negative angle_increment (rays clockwise) is taken as a corrupt header unless this is set (some
    # upside-down mounts publish one; `resample_scan` handles it).
    allow_negative_increment: bool = False

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name != "allow_negative_increment" and not (isinstance(value, numbers.Real) and math.isfinite(value)):
                raise ValueError(f"ShieldConfig.{f.name} must be a finite number, got {value!r}")
        positive = ("body_radius", "v_max", "omega_max", "accel_v", "accel_omega", "dt", "stale_after", "max_increment")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"ShieldConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if not 0 <= self.stop_distance < self.slow_distance:
            raise ValueError(f"ShieldConfig needs 0 ≤ stop_distance < slow_distance, got {self.stop_distance!r}, "
                             f"{self.slow_distance!r}")
        if not self.corridor_half_width >= self.body_radius:
            raise ValueError(f"ShieldConfig.corridor_half_width ({self.corridor_half_width!r}) must be ≥ body_radius "
                             f"({self.body_radius!r})")
        if not 0 <= self.required_fov <= TWO_PI:
            raise ValueError(f"ShieldConfig.required_fov must be in [0, 2π], got {self.required_fov!r}")


class ShieldDecision(NamedTuple):
    """The command to send (v m/s in [0, v_max], ω rad/s in ±omega_max, both finite) and why (`REASONS`)."""

    v: float
    omega: float
    reason: str


def _real(x: Any) -> float | None:
    """x as a float if it is a real number (Python or numpy scalar, or a 0-d numeric array), else None."""
    if isinstance(x, np.ndarray):
        if x.ndim != 0 or x.dtype.kind not in "iuf":
            return None
        x = x.item()
    if isinstance(x, bool) or not isinstance(x, numbers.Real):  # str, None, bool, complex, sequences, ...
        return None
    try:
        return float(x)
    except (OverflowError, TypeError, ValueError):  # e.g. an int beyond float's range
        return None


def _ranges(ranges: Any) -> np.ndarray | None:
    """The ranges as a float64 [N ≥ 1] array, or None if they are not a non-empty 1-D sequence of real numbers."""
    if ranges is None or isinstance(ranges, (str, bytes)):
        return None
    try:
        r = np.asarray(ranges)
        if r.dtype.kind == "O":  # e.g. a list holding None: None → NaN (an invalid ray); strings fail here
            r = np.asarray(ranges, dtype=np.float64)
    except Exception:  # whatever cannot be read as numbers is not a scan (ragged lists, odd objects, warnings as errors)
        return None
    if r.ndim != 1 or r.size == 0 or r.dtype.kind not in "iuf":  # bool and complex are not ranges
        return None
    return r.astype(np.float64)


class SafetyShield:
    """Filters (v, ω) commands: stops on stale or unusable input, limits v by the clearance ahead, limits
    acceleration. Keeps the last command it returned (for the rate limits); `reset()` forgets it."""

    def __init__(self, config: ShieldConfig = ShieldConfig()):
        self.config = config
        self.reset()

    def reset(self) -> None:
        """Forget the previous command: the next one ramps up from (0, 0)."""
        self.prev_command = (0.0, 0.0)
        self.last_clearance = math.nan  # m, the clearance ahead the last call saw (inf: nothing ahead; nan: no scan)

    def filter(self, v: float, omega: float, ranges: Any, angle_min: float, angle_increment: float, range_max: float,
               range_min: float = 0.0, age: float = 0.0, angle_max: float | None = None) -> ShieldDecision:
        """The command (v, ω) the policy asks for, made safe → a `ShieldDecision`. Never raises.

        Scan (a sensor_msgs/LaserScan's fields; ray i points at angle_min + i·angle_increment, counter-clockwise
        from ahead): pass `range_min` (and, optionally, `angle_max`, which is then checked) as the message has
        them. `age`: seconds since the oldest input the command was computed from was measured (the scan's
        stamp, odometry's...); negative means stamped in the future (clock offset), accepted up to
        −stale_after.

        Each reading, per REP 117 and the LaserScan message's own comments:
          - finite and in [range_min, range_max]: an obstacle at that range;
          - +inf, or finite above range_max: no return within range → free;
          - −inf: an object nearer than the sensor can measure → taken as touching the robot along that ray
            (a forward one stops forward motion); so is a reading of exactly 0 when range_min is 0;
          - NaN, negative, or below range_min: invalid → ignored (drivers use 0 or tiny values for "no
            reading"; a LiDAR that sees its own mount below range_min does not stop the robot for good).

        "stop_invalid_scan" (v = 0, ω = 0 at once) when: `ranges` is not a non-empty 1-D sequence of real
        numbers (None, a 0-d or 2-D array, a bool array, strings); angle_min or angle_increment is not finite,
        or |angle_min| > 4π; angle_increment ≤ 0 (< 0 is allowed with `allow_negative_increment`) or coarser
        than `max_increment`; range_min is NaN or range_max is NaN, ≤ 0 or ≤ range_min (a negative range_min
        counts as 0); the rays span more than one turn ((N − 1)·|increment| > 2π + |increment|), or do not end
        within one increment of a given `angle_max` (the length does not fit the header); the rays do not cover
        ±required_fov/2; or no reading within ±required_fov/2 is usable (all invalid).

        Otherwise: the readings that are obstacles, in the robot frame (x ahead, y left), inside the corridor
        x > 0, |y| ≤ corridor_half_width give the clearance ahead, min x − body_radius (inf if none; a box, so a
        point beside the front half of the body within the corridor reads < 0), less the distance the robot has
        driven since the scan (previous v × age). v is clipped to [0, v_max], may rise by
        at most accel_v·dt over the previous returned v, and is then capped by the clearance: 0 at
        ≤ stop_distance, v_max·(c − stop)/(slow − stop) up to slow_distance. ω is clipped to ±omega_max and
        moves at most accel_omega·dt from the previous returned ω; it is not zeroed by an obstacle (turning in
        place is how the policy gets away from a wall, and a round body sweeps nothing new while it turns)."""
        try:
            decision = self._filter(v, omega, ranges, angle_min, angle_increment, range_max, range_min, age, angle_max)
        except Exception:  # a bug in here must reach the motors as a stop, never as an exception
            decision = ShieldDecision(0.0, 0.0, "stop_error")
        cfg = self.config
        out_v, out_w = decision.v, decision.omega
        if not (0.0 <= out_v <= cfg.v_max and -cfg.omega_max <= out_w <= cfg.omega_max):  # NaN fails too
            decision = ShieldDecision(0.0, 0.0, "stop_error")  # cannot happen; the promise holds whatever the code
        decision = ShieldDecision(float(decision.v) + 0.0, float(decision.omega) + 0.0, decision.reason)  # no −0.0
        self.prev_command = (decision.v, decision.omega)
        return decision

    def _filter(self, v: Any, omega: Any, ranges: Any, angle_min: Any, angle_increment: Any, range_max: Any,
                range_min: Any, age: Any, angle_max: Any) -> ShieldDecision:
        cfg = self.config
        self.last_clearance = math.nan
        age_s = _real(age)
        if age_s is None or not -cfg.stale_after <= age_s <= cfg.stale_after:  # NaN fails the comparison
            return ShieldDecision(0.0, 0.0, "stop_stale")
        with np.errstate(all="ignore"):  # inf − inf, inf · 0 in the projections: handled by the masks
            clearance = self._clearance_ahead(ranges, angle_min, angle_increment, range_max, range_min, angle_max)
        if clearance is None:
            return ShieldDecision(0.0, 0.0, "stop_invalid_scan")
        self.last_clearance = clearance
        v_ask, w_ask = _real(v), _real(omega)
        if v_ask is None or w_ask is None or not (math.isfinite(v_ask) and math.isfinite(w_ask)):
            return ShieldDecision(0.0, 0.0, "stop_invalid_command")  # a policy that outputs NaN is broken: stop

        v_prev, w_prev = self.prev_command
        v_clip = min(max(v_ask, 0.0), cfg.v_max)  # no reverse: the policy was never trained to back up
        w_clip = min(max(w_ask, -cfg.omega_max), cfg.omega_max)
        # Rate limits. v may only *rise* by accel_v·dt: slowing down is never less safe for a robot that only
        # drives forward, and the robot's own controller brakes as hard as it can, so a lower command is passed
        # at once (limiting it would only lengthen the stopping distance). ω is limited both ways (a reversal
        # is an acceleration too).
        v_rate = min(v_clip, v_prev + cfg.accel_v * cfg.dt)
        dw = cfg.accel_omega * cfg.dt
        w_rate = min(max(w_clip, w_prev - dw), w_prev + dw)
        # The clearance cap comes after the rate limit, so it can brake at once.
        moved = v_prev * max(age_s, 0.0)  # the robot has been driving towards what the scan saw since it was taken
        c = clearance - moved
        if c <= cfg.stop_distance:
            v_cap = 0.0
        elif c >= cfg.slow_distance:
            v_cap = cfg.v_max
        else:
            v_cap = cfg.v_max * (c - cfg.stop_distance) / (cfg.slow_distance - cfg.stop_distance)
        v_out = min(v_rate, v_cap)
        if c <= cfg.stop_distance:
            reason = "stop_obstacle"
        elif v_out < v_rate:
            reason = "slow"
        elif v_rate != v_clip or w_rate != w_clip:
            reason = "rate_limited"
        elif v_clip != v_ask or w_clip != w_ask:
            reason = "clipped"
        else:
            reason = "ok"
        return ShieldDecision(v_out, w_rate, reason)

    def _clearance_ahead(self, ranges: Any, angle_min: Any, angle_increment: Any, range_max: Any, range_min: Any,
                         angle_max: Any) -> float | None:
        """The clearance ahead (m, inf if nothing is in the corridor), or None if the scan cannot be used."""
        cfg = self.config
        a0, inc, r_max, r_min = _real(angle_min), _real(angle_increment), _real(range_max), _real(range_min)
        if a0 is None or inc is None or r_max is None or r_min is None:
            return None
        if not (math.isfinite(a0) and math.isfinite(inc)) or abs(a0) > 2 * TWO_PI:
            return None
        if inc == 0 or (inc < 0 and not cfg.allow_negative_increment) or abs(inc) > cfg.max_increment + 1e-9:
            return None
        if math.isnan(r_min) or math.isnan(r_max):
            return None
        r_min = max(r_min, 0.0)  # a negative range is never a reading
        if not (r_max > 0 and r_max > r_min):
            return None
        r = _ranges(ranges)
        if r is None:
            return None
        n, step = r.size, abs(inc)
        if (n - 1) * step > TWO_PI + step + 1e-6:  # more rays than one turn holds: the header does not fit
            return None
        if angle_max is not None:
            a_max = _real(angle_max)
            if a_max is None or not math.isfinite(a_max) or abs(a0 + (n - 1) * inc - a_max) > 1.01 * step + 1e-6:
                return None
        # Coverage of [−h, h]: the rays cover an arc of n·step starting half an increment before the first
        # (lowest-angle) ray; it must contain [−h, h] modulo 2π.
        h = cfg.required_fov / 2
        lo = min(a0, a0 + (n - 1) * inc) - step / 2
        if n * step < TWO_PI - 1e-9:
            start = (-h - lo + 1e-6) % TWO_PI - 1e-6  # where −h falls in the arc; a rounding below 0 stays ≈ 0
            if start + 2 * h > n * step + 1e-6:
                return None
        angles = a0 + inc * np.arange(n)  # [N]
        forward = np.abs((angles + math.pi) % TWO_PI - math.pi) <= h + step / 2 + 1e-6  # [N]
        too_close = r == -np.inf
        free = (r == np.inf) | (r > r_max)
        hit = np.isfinite(r) & (r >= r_min) & (r <= r_max)  # NaN, negatives and r < range_min: invalid
        if not np.any((hit | too_close | free) & forward):
            return None  # blind ahead
        # −inf, and a reading of 0 (when range_min is 0), are touching: 1 µm out along their ray, so that a
        # forward one lies in the corridor (x > 0) and stops forward motion.
        dist = np.maximum(np.where(too_close, 0.0, r), 1e-6)
        obstacle = hit | too_close
        x, y = dist * np.cos(angles), dist * np.sin(angles)
        ahead = obstacle & (x > 0) & (np.abs(y) <= cfg.corridor_half_width)
        if not np.any(ahead):
            return math.inf
        return float(np.min(x[ahead])) - cfg.body_radius
