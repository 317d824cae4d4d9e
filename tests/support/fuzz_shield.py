"""What `scripts/fuzz_shield.py` runs, and `tests/test_shield.py` as hypothesis properties: the input
generators, the checks and the record (the script parses the flags and prints). The script's own text:

Fuzz the runtime's safety shield (`lfjax_runtime.shield`): feed it arbitrary scans, headers, ages and commands,
in sequences on one shield, and count every broken promise. Writes a JSON record.

    python scripts/fuzz_shield.py --examples 100000 --out results/fuzz_shield.json [--engine numpy|hypothesis]

Each input is checked for: an exception out of `filter` (or its internal-error stop, "stop_error"); a command
outside [0, v_max] × [−omega_max, omega_max] or not a float; a non-finite command; a scan that is unusable by
the criteria below but not stopped at (0, 0); stale inputs not stopped; a non-finite asked command not stopped;
a valid reading inside the corridor at ≤ stop_distance with v > 0; v rising faster than accel_v·dt or ω changing
faster than accel_omega·dt between consecutive calls (except to a full stop). The "unusable" and "obstacle"
criteria are computed here from the raw input, independently of the shield's code: a scan is unusable if its
ranges are not a non-empty 1-D sequence of numbers, angle_min or angle_increment is not finite, the increment is
≤ 0, range_max is NaN or ≤ 0, or every reading is NaN, negative or below range_min.

`--engine numpy` (default) draws inputs from a seeded numpy generator (about 10⁴ per second); `--engine
hypothesis` draws them with hypothesis (the strategy `tests/test_shield.py` uses; slower).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import Counter
from typing import Any

import numpy as np
from lfjax_runtime.shield import STOPS, SafetyShield, ShieldConfig

CHECKS = ("exceptions", "out_of_limit", "non_finite", "unusable_scan_not_stopped", "stale_not_stopped",
          "invalid_command_not_stopped", "obstacle_not_stopped", "rate_limit_violations")
EDGE_VALUES = (math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, -1e-300, 1e-300, 1e308, -1e308, 5e-324)


def _float_or_none(x: Any) -> float | None:
    if isinstance(x, np.ndarray) and x.ndim == 0 and x.dtype.kind in "iuf":
        x = x.item()
    return float(x) if isinstance(x, (int, float, np.floating, np.integer)) and not isinstance(x, bool) else None


def _ranges_array(ranges: Any) -> np.ndarray | None:
    """The ranges as float64 if they plainly are a sequence of numbers (a list of floats, a numeric ndarray)."""
    if isinstance(ranges, np.ndarray) and ranges.dtype.kind in "iuf":
        return ranges.astype(np.float64)
    if isinstance(ranges, list) and all(isinstance(x, float) for x in ranges):
        return np.array(ranges, dtype=np.float64)
    return None


def _header(inp: dict) -> tuple[float | None, ...]:
    """(angle_min, angle_increment, range_max, range_min) as floats, None where one is not a plain number."""
    return tuple(_float_or_none(inp.get(k, 0.0)) for k in ("angle_min", "angle_increment", "range_max", "range_min"))


def unusable(inp: dict, cfg: ShieldConfig) -> bool:
    """Whether the scan in `inp` is unusable by this script's own criteria (the module docstring)."""
    ranges = inp["ranges"]
    if ranges is None or isinstance(ranges, (str, float, int, np.generic)):
        return True
    if isinstance(ranges, np.ndarray) and (ranges.ndim != 1 or ranges.size == 0):
        return True
    if isinstance(ranges, list) and (len(ranges) == 0 or any(isinstance(x, list) for x in ranges)):
        return True
    a0, inc, r_max, r_min = _header(inp)
    if a0 is not None and not math.isfinite(a0):
        return True
    if inc is not None and not (math.isfinite(inc) and (inc > 0 or cfg.allow_negative_increment and inc < 0)):
        return True
    if r_max is not None and not r_max > 0:
        return True
    r = _ranges_array(ranges)
    if r is None or r_min is None or math.isnan(r_min) or r_max is None:
        return False
    with np.errstate(invalid="ignore"):
        usable = np.isinf(r) | (np.isfinite(r) & (r >= max(r_min, 0.0)))
    return not bool(np.any(usable))


def obstacle_within_stop(inp: dict, cfg: ShieldConfig) -> bool:
    """Whether a valid reading (finite, in [range_min, range_max]) lies in the corridor ahead at a clearance
    ≤ stop_distance (forward motion must then be 0, whatever else the input holds)."""
    r = _ranges_array(inp["ranges"])
    a0, inc, r_max, r_min = _header(inp)
    if r is None or r.ndim != 1 or None in (a0, inc, r_max, r_min):
        return False
    with np.errstate(all="ignore"):
        ang = a0 + inc * np.arange(r.size)
        valid = np.isfinite(r) & (r >= max(r_min, 0.0)) & (r <= r_max) & np.isfinite(ang)
        x, y = r * np.cos(ang), r * np.sin(ang)
        hit = valid & (x > 0) & (np.abs(y) <= cfg.corridor_half_width) & (x - cfg.body_radius <= cfg.stop_distance)
    return bool(np.any(hit))


def check(shield: SafetyShield, inp: dict) -> tuple[dict[str, bool], Any]:
    """Run one input through `shield` (whose previous command is the last one it returned) → (which checks
    failed, the decision or None)."""
    cfg = shield.config
    v_prev, w_prev = shield.prev_command
    fail = dict.fromkeys(CHECKS, False)
    kwargs = {k: inp[k] for k in ("range_min", "age", "angle_max") if k in inp}
    try:
        d = shield.filter(inp["v"], inp["omega"], inp["ranges"], inp["angle_min"], inp["angle_increment"],
                          inp["range_max"], **kwargs)
    except Exception:  # noqa: BLE001 - counting them is the point
        fail["exceptions"] = True
        return fail, None
    v, w = d.v, d.omega
    fail["exceptions"] = d.reason == "stop_error"
    floats = type(v) is float and type(w) is float
    fail["non_finite"] = not (floats and math.isfinite(v) and math.isfinite(w))
    fail["out_of_limit"] = not (floats and 0.0 <= v <= cfg.v_max and -cfg.omega_max <= w <= cfg.omega_max)
    stopped = v == 0.0 and w == 0.0
    fail["unusable_scan_not_stopped"] = unusable(inp, cfg) and not stopped
    age = _float_or_none(inp.get("age", 0.0))
    fail["stale_not_stopped"] = (age is None or not abs(age) <= cfg.stale_after) and not stopped
    va, wa = _float_or_none(inp["v"]), _float_or_none(inp["omega"])
    bad_command = va is None or wa is None or not (math.isfinite(va) and math.isfinite(wa))
    fail["invalid_command_not_stopped"] = bad_command and not stopped
    fail["obstacle_not_stopped"] = obstacle_within_stop(inp, cfg) and not v == 0.0
    full_stop = stopped and d.reason in STOPS
    eps = 1e-9
    fail["rate_limit_violations"] = not full_stop and not (
        v <= v_prev + cfg.accel_v * cfg.dt + eps and abs(w - w_prev) <= cfg.accel_omega * cfg.dt + eps)
    return fail, d


# --- numpy generator ------------------------------------------------------------------------------------------

def _pick(rng: np.random.Generator, options: list | tuple) -> Any:
    return options[int(rng.integers(len(options)))]


def _scene(rng: np.random.Generator, angles: np.ndarray) -> np.ndarray:
    """Ranges of a random scene seen from the centre: a wall ahead, side walls, a few posts, and free space."""
    c, s = np.cos(angles), np.sin(angles)
    r = np.full(angles.shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = rng.uniform(0.05, 4.0) if rng.random() < 0.8 else math.inf
        r = np.where(c > 1e-9, np.minimum(r, d / c), r)  # wall x = d
        for side in (1.0, -1.0):
            if rng.random() < 0.6:
                w = rng.uniform(0.05, 1.5) if rng.random() < 0.2 else rng.uniform(0.3, 1.5)
                r = np.where(side * s > 1e-9, np.minimum(r, w / (side * s)), r)  # wall y = ±w
        for _ in range(int(rng.integers(0, 4))):  # posts: discs of radius 0.05 m
            px, py = rng.uniform(-1, 3), rng.uniform(-1.5, 1.5)
            b = px * c + py * s
            disc = b * b - (px * px + py * py - 0.0025)
            t = b - np.sqrt(np.maximum(disc, 0))
            r = np.where((disc >= 0) & (t > 0), np.minimum(r, t), r)
    return r + rng.normal(0, 0.01, r.shape) * rng.random()


def _structured(rng: np.random.Generator) -> dict:
    """A plausible LaserScan (sometimes slightly wrong) of a random scene, with special values mixed in."""
    fov = _pick(rng, (2 * math.pi, 2 * math.pi, 1.5 * math.pi, 4 * math.pi / 3, math.pi, 2 * math.pi / 3) * 3 + (math.pi / 2,))
    inc = math.radians(_pick(rng, (0.25, 0.5, 1.0, 3.0, 6.0) * 3 + (8.0,)))
    n = int(round(fov / inc)) + (0 if fov >= 2 * math.pi else 1)
    full = fov >= 2 * math.pi
    odd = (-math.pi, 0.0, rng.uniform(-math.pi, math.pi)) if full else (rng.uniform(-math.pi, math.pi),)  # only 360° fits
    a0 = _pick(rng, (-fov / 2,) * 6 + odd)
    if rng.random() < 0.05:
        inc = -inc
        a0 = -a0
    angles = a0 + inc * np.arange(n)
    r = _scene(rng, angles)
    r_max = _pick(rng, (3.5, 10.0, 12.0, 30.0, math.inf))
    r_min = _pick(rng, (0.0, 0.0, 0.05, 0.15, 0.3))
    r = np.where(r > r_max, _pick(rng, (math.inf, r_max + 1.0, math.nan)), r)
    p = _pick(rng, (0.0, 0.0, 0.0, 0.0, 0.01, 0.05, 0.1, 0.3, 0.5, 0.99, 1.0))
    special = rng.random(n) < p
    r = np.where(special, np.asarray(EDGE_VALUES + (0.01, 0.2, -0.5))[rng.integers(0, len(EDGE_VALUES) + 3, n)], r)
    kind = _pick(rng, ("f64", "f32", "list"))
    with np.errstate(over="ignore"):
        ranges = r.astype(np.float32) if kind == "f32" else (r.tolist() if kind == "list" else r)
    inp = {"ranges": ranges, "angle_min": a0, "angle_increment": inc, "range_max": r_max, "range_min": r_min}
    if rng.random() < 0.3:
        inp["angle_max"] = a0 + inc * (n - 1) + _pick(rng, (0.0, 0.0, 0.0, inc / 2, inc, 3 * inc, -2 * inc))
    return inp


def _chaos(rng: np.random.Generator) -> dict:
    """Anything: odd types, shapes and lengths, headers from a pool of special and random values."""
    n = int(_pick(rng, (0, 1, 2, 3, rng.integers(0, 30), rng.integers(0, 400), rng.integers(0, 3000))))
    pool = np.asarray(EDGE_VALUES + (1.0, 2.5, 0.3))
    vals = np.where(rng.random(n) < 0.5, pool[rng.integers(0, len(pool), n)], rng.uniform(-5, 15, n))
    kind = _pick(rng, ("f64", "f32", "list", "int", "uint8", "0d", "2d", "none", "str", "list_none", "bool", "empty",
                       "strlist", "nested"))
    first = vals[0] if n else 1.0
    make = {
        "f64": lambda: vals, "f32": lambda: vals.astype(np.float32), "list": lambda: vals.tolist(),
        "int": lambda: np.nan_to_num(vals).clip(-1e9, 1e9).astype(np.int64),
        "uint8": lambda: np.abs(np.nan_to_num(vals)).clip(0, 255).astype(np.uint8),
        "0d": lambda: np.float64(first) if rng.random() < 0.5 else np.array(first),
        "2d": lambda: vals[: (n // 2) * 2].reshape(-1, 2) if n >= 2 else np.zeros((1, 1)), "none": lambda: None,
        "str": lambda: "1.0 2.0", "list_none": lambda: [None if rng.random() < 0.3 else float(x) for x in vals],
        "bool": lambda: vals > 1, "empty": lambda: [], "strlist": lambda: [str(x) for x in vals],
        "nested": lambda: [[float(x)] for x in vals],
    }
    with np.errstate(all="ignore"):
        ranges = make[kind]()

    def header(pool_extra: tuple) -> Any:
        return _pick(rng, EDGE_VALUES + pool_extra + (rng.uniform(-10, 10), rng.normal(), None, "x", np.array([1.0, 2.0])))

    inp = {"ranges": ranges, "angle_min": header((-math.pi, -2.0, 0.0, 1e300)),
           "angle_increment": header((math.radians(0.5), math.radians(6.0), 2 * math.pi / max(n, 1), 1e-12, 7.0)),
           "range_max": header((3.0, 12.0, math.inf)), "range_min": header((0.0, 0.1, math.inf))}
    if rng.random() < 0.2:
        inp["angle_max"] = header((math.pi,))
    return inp


def random_input(rng: np.random.Generator, previous: dict | None = None) -> dict:
    """One input: a structured scan 70% of the time, chaos otherwise; an age (odd 15% of the time) and a command
    (odd 15% of the time; half the time the previous input's command, so that the rate limits get to ramp up)."""
    inp = _structured(rng) if rng.random() < 0.7 else _chaos(rng)
    if rng.random() < 0.85:
        inp["age"] = _pick(rng, (0.0, rng.uniform(0, 0.2), rng.uniform(0, 0.5)))
    else:
        inp["age"] = _pick(rng, (rng.uniform(-0.7, 0.7), math.nan, math.inf, -math.inf, 0.5, 0.5000001, -0.5000001, None,
                                 np.float32(0.1), "0.1"))
    if rng.random() < 0.85:
        inp["v"], inp["omega"] = rng.uniform(-0.2, 0.7), rng.uniform(-1.3, 1.3)
    else:
        inp["v"] = _pick(rng, EDGE_VALUES + (0.5, 0.118, None, "0.5", np.float32(0.3), np.array(0.2), True))
        inp["omega"] = _pick(rng, EDGE_VALUES + (1.0, -1.0, 0.236, None, np.int64(1), np.array([0.1])))
    if previous is not None and rng.random() < 0.5:
        inp["v"], inp["omega"] = previous["v"], previous["omega"]
    if rng.random() < 0.3:
        inp.pop("range_min")  # the default
    return inp


def run_numpy(examples: int, seed: int = 0, config: ShieldConfig | None = None) -> dict:
    rng = np.random.default_rng(seed)
    shield = SafetyShield(config or ShieldConfig())

    def inputs():
        inp = None
        for _ in range(examples):
            inp = random_input(rng, inp)
            yield inp

    return _run(shield, inputs(), lambda: rng.random() < 0.01)


def _brief(inp: dict) -> str:
    """An input as a short string (long range arrays summarised)."""
    long = lambda v: isinstance(v, (list, np.ndarray)) and np.ndim(v) > 0 and len(v) > 8
    short = lambda v: f"<{type(v).__name__} of {len(v)}>" if long(v) else v
    return repr({k: short(v) for k, v in inp.items()})[:400]


def _run(shield: SafetyShield, inputs: Any, reset_now: Any) -> dict:
    counts = Counter({k: 0 for k in ("inputs", "unusable_inputs", *CHECKS)})
    reasons: Counter = Counter()
    first: dict[str, str] = {}
    for inp in inputs:
        if reset_now():
            shield.reset()
        counts["inputs"] += 1
        counts["unusable_inputs"] += unusable(inp, shield.config)
        fail, d = check(shield, inp)
        reasons[d.reason if d is not None else "raised"] += 1
        for k, bad in fail.items():
            if bad:
                counts[k] += 1
                first.setdefault(k, _brief(inp))
    return {**counts, "reasons": dict(sorted(reasons.items())), "first_failures": first}


# --- hypothesis -----------------------------------------------------------------------------------------------

def inputs_strategy() -> Any:
    """A hypothesis strategy for one input dict: raw floats (NaN, ±inf, any magnitude) for everything, raw lists
    under a consistent ±60° header, and numpy-generated structured scans from a drawn seed."""
    from hypothesis import strategies as st

    floats = st.floats(allow_nan=True, allow_infinity=True)
    anything = st.one_of(floats, st.none(), st.integers(-3, 3), st.just("x"))
    two_d = st.lists(floats, min_size=2, max_size=16).map(lambda x: np.array(x[: len(x) // 2 * 2]).reshape(-1, 2))
    raw = st.fixed_dictionaries(
        {"ranges": st.one_of(st.lists(floats, max_size=64), st.none(), floats,
                             st.lists(floats, max_size=64).map(lambda x: np.array(x, np.float64)), two_d),
         "angle_min": anything, "angle_increment": anything, "range_max": anything},
        optional={"range_min": anything, "angle_max": anything})

    def headed(values: list) -> dict:  # ≥ 22 rays over 122°: at most 5.8° apart, within max_increment
        span = 2 * math.pi / 3 + 0.02
        return {"ranges": values, "angle_min": -span / 2, "angle_increment": span / (len(values) - 1), "range_max": 10.0}

    consistent = st.lists(floats, min_size=22, max_size=64).map(headed)
    # a good header over readings that are all, or all but a few, invalid (NaN, negative, below range_min)
    invalid = st.sampled_from([math.nan, -1.0, -1e-300, 0.0, 0.01])
    mostly_invalid = st.lists(st.one_of(*[invalid] * 9, floats), min_size=22, max_size=64).map(
        lambda x: {**headed(x), "range_min": 0.05})
    structured = st.integers(0, 2**32 - 1).map(lambda s: _structured(np.random.default_rng(s)))
    scan = st.one_of(raw, consistent, mostly_invalid, structured, structured)
    command = st.fixed_dictionaries({"v": st.one_of(floats, st.floats(-0.2, 0.7)),
                                     "omega": st.one_of(floats, st.floats(-1.3, 1.3)),
                                     "age": st.one_of(*[st.floats(-0.1, 0.4)] * 3, floats, st.none())})
    return st.tuples(scan, command).map(lambda sc: {**sc[0], **sc[1]})


def run_hypothesis(examples: int, seed: int = 0) -> dict:
    from hypothesis import HealthCheck, given, settings
    from hypothesis import seed as hyp_seed
    from hypothesis import strategies as st

    shield = SafetyShield()
    results: list[dict] = []

    @hyp_seed(seed)
    @settings(max_examples=examples, deadline=None, database=None, derandomize=False,
              suppress_health_check=list(HealthCheck))
    @given(st.lists(inputs_strategy(), min_size=1, max_size=4))
    def fuzz(seq: list[dict]) -> None:
        shield.reset()
        results.append(_run(shield, iter(seq), lambda: False))

    fuzz()
    total: Counter = Counter()
    reasons: Counter = Counter()
    first: dict[str, str] = {}
    for r in results:
        total.update({k: v for k, v in r.items() if isinstance(v, int)})
        reasons.update(r["reasons"])
        for k, v in r["first_failures"].items():
            first.setdefault(k, v)
    return {**{k: total[k] for k in ("inputs", "unusable_inputs", *CHECKS)}, "reasons": dict(sorted(reasons.items())),
            "first_failures": first}


def fuzz_record(examples: int, engine: str, seed: int, command: str) -> dict:
    """`examples` inputs (numpy) or sequences (hypothesis) of `engine` with seed `seed` → the JSON record,
    stamped with `command` (every check's count, the reasons the shield gave, the first failure of each check)."""
    from lfjax.provenance import stamp

    t = time.perf_counter()
    counts = run_numpy(examples, seed) if engine == "numpy" else run_hypothesis(examples, seed)
    seconds = time.perf_counter() - t
    return {**stamp(command), **{k: counts[k] for k in ("inputs", *CHECKS[:4])},
            **{k: counts[k] for k in ("unusable_inputs", *CHECKS[4:])}, "engine": engine, "seed": seed,
            "seconds": round(seconds, 1), "config": _config_dict(), "reasons": counts["reasons"],
            "first_failures": counts["first_failures"]}


def _config_dict() -> dict:
    return dataclasses.asdict(ShieldConfig())
