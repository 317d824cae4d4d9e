"""lfjax_runtime.shield: the safety shield between the policy and the motors.

Hand cases on synthetic scans (a 360°, 0.5° LiDAR at the robot's centre): clearance ahead, the slow ramp, the
corridor's width, REP 117 readings, every "stop_invalid_scan" case, stale inputs, the rate limits and reset();
then hypothesis properties over arbitrary input (the checks of tests/support/fuzz_shield.py, which
scripts/fuzz_shield.py runs): never an exception, always a finite command within the limits, a stop whenever
the scan is unusable or the input stale, v = 0 with a valid reading in the corridor within stop_distance,
acceleration within the limits.
"""

import array
import ast
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfjax.env.actions import OMEGA_MAX as LEADER_OMEGA_MAX
from lfjax.env.actions import V_MAX as LEADER_V_MAX
from lfjax.env.config import EnvConfig

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "runtime"))

from lfjax_runtime import SafetyShield, ShieldConfig, ShieldDecision  # noqa: E402
from lfjax_runtime.shield import REASONS  # noqa: E402


def _module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


from support import fuzz_shield as fuzz  # noqa: E402  (tests/support/: the fuzz scripts/fuzz_shield.py runs)

CFG = ShieldConfig()
R, STOP, SLOW, HALF = CFG.body_radius, CFG.stop_distance, CFG.slow_distance, CFG.corridor_half_width
INC = math.radians(0.5)
ANGLES = -math.pi + INC * np.arange(720)  # a 360° scan, ray 360 straight ahead
RANGE_MAX = 10.0
NO_RATE_LIMIT = ShieldConfig(accel_v=1e6, accel_omega=1e6)  # to look at the clearance alone


def _scan(wall_x: float | None = None, wall_y: tuple[float, ...] = (), posts: tuple[tuple[float, float], ...] = ()):
    """Ranges seen from the centre: a wall x = wall_x across the way ahead, walls y = w alongside, and
    points (thin posts) hit by the ray nearest their bearing."""
    c, s = np.cos(ANGLES), np.sin(ANGLES)
    r = np.full(ANGLES.shape, np.inf)
    with np.errstate(divide="ignore"):
        if wall_x is not None:
            r = np.where(c > 1e-9, np.minimum(r, wall_x / c), r)
        for w in wall_y:
            r = np.where(w * s > 1e-9, np.minimum(r, w / s), r)
    for px, py in posts:
        i = int(np.argmin(np.abs(np.angle(np.exp(1j * (ANGLES - math.atan2(py, px)))))))
        r[i] = min(r[i], math.hypot(px, py))
    return r


def _filter(shield, v, omega, ranges, **kw) -> ShieldDecision:
    return shield.filter(v, omega, ranges, -math.pi, INC, RANGE_MAX, **kw)


def _settled(ranges, v=0.5, omega=0.3, config=CFG, **kw) -> ShieldDecision:
    """The decision once the rate limits have caught up (the same input 20 times)."""
    shield = SafetyShield(config)
    for _ in range(20):
        d = _filter(shield, v, omega, ranges, **kw)
    return d


def test_defaults_are_the_trained_robot():
    env = EnvConfig()
    assert (CFG.body_radius, CFG.v_max, CFG.omega_max, CFG.dt) == (env.body_radius, LEADER_V_MAX, LEADER_OMEGA_MAX, env.dt)
    assert CFG.corridor_half_width >= CFG.body_radius
    assert CFG.slow_distance - CFG.stop_distance >= CFG.v_max**2 / CFG.accel_v  # the ramp's braking ≤ accel_v
    assert CFG.slow_distance - CFG.stop_distance > CFG.v_max * CFG.dt  # a step at v_max never crosses the stop line


def test_wall_far_ahead_passes():
    assert _settled(_scan(wall_x=2.0)) == (0.5, 0.3, "ok")
    shield = SafetyShield(NO_RATE_LIMIT)
    assert _filter(shield, 0.5, -0.7, _scan(wall_x=2.0)) == (0.5, -0.7, "ok")
    assert shield.last_clearance == pytest.approx(2.0 - R)


def test_wall_at_stop_distance_stops_but_lets_it_turn():
    for x in (R + STOP, R + STOP / 2, 0.1):
        d = _settled(_scan(wall_x=x))
        assert (d.v, d.reason) == (0.0, "stop_obstacle") and d.omega == pytest.approx(0.3)  # turning away is allowed
    assert _settled(_scan(wall_x=R + STOP), v=0.0).reason == "stop_obstacle"  # reported even when v = 0 was asked


@pytest.mark.parametrize("fraction", [0.1, 0.25, 0.5, 0.9])
def test_between_stop_and_slow_scales_linearly(fraction):
    d = _settled(_scan(wall_x=R + STOP + fraction * (SLOW - STOP)))
    assert d.v == pytest.approx(fraction * CFG.v_max) and d.reason == "slow" and d.omega == pytest.approx(0.3)
    assert _settled(_scan(wall_x=R + STOP + fraction * (SLOW - STOP)), v=0.01).v == pytest.approx(min(0.01, fraction * 0.5))


def test_only_the_corridor_ahead_counts():
    beside = _scan(wall_y=(HALF + 0.02, -(HALF + 0.02)))  # a 0.64 m wide passage: walls just outside the corridor
    assert _settled(beside) == (0.5, 0.3, "ok")
    assert _settled(_scan(posts=((-0.3, 0.0), (-0.02, 0.28)))) == (0.5, 0.3, "ok")  # behind, and beside behind the centre
    assert _settled(_scan(posts=((0.05, 0.28),))).reason == "stop_obstacle"  # beside the front half, within the margin
    assert _settled(_scan(posts=((0.3, HALF - 0.01),))).reason == "stop_obstacle"  # just inside the corridor edge
    assert _settled(_scan(posts=((0.3, HALF + 0.01),))) == (0.5, 0.3, "ok")  # just outside it
    assert _settled(_scan(posts=((0.6, -0.1),))).reason == "slow"  # the right side counts too


def test_rep117_readings():
    free = np.full(720, np.inf)
    assert _settled(free) == (0.5, 0.3, "ok")  # +inf: no return within range → free
    assert _settled(np.full(720, RANGE_MAX + 1.0)) == (0.5, 0.3, "ok")  # beyond range_max: no return
    nan_ahead = _scan(wall_x=0.3)
    nan_ahead[260:461] = np.nan  # ±50°, where the wall's corridor part is: NaN is invalid, ignored (blind there)
    assert _settled(nan_ahead) == (0.5, 0.3, "ok")
    too_close = free.copy()
    too_close[360] = -np.inf  # −inf: too close to measure → touching, straight ahead
    assert _settled(too_close).reason == "stop_obstacle"
    too_close_behind = free.copy()
    too_close_behind[0] = -np.inf
    assert _settled(too_close_behind) == (0.5, 0.3, "ok")
    below_min = _scan(wall_x=0.3)
    assert _settled(below_min, range_min=0.45) == (0.5, 0.3, "ok")  # the corridor part reads < 0.43 m: discarded
    negative = free.copy()
    negative[360] = -0.2  # a negative reading is invalid, not an obstacle
    assert _settled(negative) == (0.5, 0.3, "ok")
    zero = free.copy()
    zero[360] = 0.0
    assert _settled(zero).reason == "stop_obstacle"  # 0 with range_min = 0 is a reading: touching
    assert _settled(zero, range_min=0.05) == (0.5, 0.3, "ok")  # with the driver's range_min it is discarded


UNUSABLE = {
    "all NaN": dict(ranges=np.full(720, np.nan)),
    "empty list": dict(ranges=[]),
    "empty array": dict(ranges=np.zeros(0)),
    "None": dict(ranges=None),
    "0-d array": dict(ranges=np.array(1.0)),
    "scalar": dict(ranges=1.0),
    "2-D array": dict(ranges=np.ones((360, 2))),
    "strings": dict(ranges=["1.0"] * 720),
    "a string": dict(ranges="1.0 2.0"),
    "bools": dict(ranges=np.ones(720, bool)),
    "all below range_min": dict(ranges=np.full(720, 0.05), range_min=0.1),
    "all negative": dict(ranges=np.full(720, -1.0)),
    "NaN angle_min": dict(angle_min=math.nan),
    "inf angle_min": dict(angle_min=math.inf),
    "angle_min beyond two turns": dict(angle_min=-5 * math.pi),
    "NaN increment": dict(angle_increment=math.nan),
    "zero increment": dict(angle_increment=0.0),
    "negative increment": dict(angle_increment=-INC, angle_min=math.pi),
    "increment coarser than 6°": dict(ranges=np.full(45, np.inf), angle_increment=math.radians(8.0)),
    "more rays than a turn": dict(ranges=np.full(1000, np.inf)),
    "length does not fit angle_max": dict(angle_max=math.pi / 2),
    "NaN angle_max": dict(angle_max=math.nan),
    "does not cover ±60°": dict(ranges=np.full(181, np.inf), angle_min=-math.pi / 4),
    "nothing usable ahead": dict(ranges=np.where(np.abs(ANGLES) < 1.2, np.nan, 5.0)),
    "NaN range_max": dict(range_max=math.nan),
    "zero range_max": dict(range_max=0.0),
    "range_max ≤ range_min": dict(range_max=1.0, range_min=1.0),
    "NaN range_min": dict(range_min=math.nan),
    "angle_min not a number": dict(angle_min="0"),
    "range_max None": dict(range_max=None),
}


@pytest.mark.parametrize("case", UNUSABLE, ids=list(UNUSABLE))
def test_unusable_scans_stop_at_once(case):
    shield = SafetyShield(NO_RATE_LIMIT)
    assert _filter(shield, 0.5, 0.8, _scan(wall_x=3.0)) == (0.5, 0.8, "ok")  # moving at full speed
    args = dict(ranges=_scan(wall_x=3.0), angle_min=-math.pi, angle_increment=INC, range_max=RANGE_MAX)
    args.update(UNUSABLE[case])
    d = shield.filter(0.5, 0.8, **args)
    assert d == (0.0, 0.0, "stop_invalid_scan")  # braking and turning stop at once
    assert shield.prev_command == (0.0, 0.0) and math.isnan(shield.last_clearance)


def test_usable_scan_variants():
    free = np.full(720, np.inf)
    assert _settled(free.tolist()) == (0.5, 0.3, "ok")  # a list
    assert _settled(array.array("f", free)) == (0.5, 0.3, "ok")  # what a ROS 2 LaserScan's ranges are
    assert _settled(free.astype(np.float32), angle_max=-math.pi + 719 * INC) == (0.5, 0.3, "ok")
    assert _settled([5.0, None] * 360) == (0.5, 0.3, "ok")  # None entries: NaN, invalid
    fov = math.radians(120.0)  # exactly the trained field of view, 21 rays 6° apart
    shield = SafetyShield(NO_RATE_LIMIT)
    assert shield.filter(0.5, 0.3, [np.inf] * 21, -fov / 2, fov / 20, 3.0) == (0.5, 0.3, "ok")
    flipped = ShieldConfig(accel_v=1e6, accel_omega=1e6, allow_negative_increment=True)
    wall = _scan(wall_x=R + STOP)
    assert SafetyShield(flipped).filter(0.5, 0.3, wall[::-1], ANGLES[-1], -INC, RANGE_MAX).reason == "stop_obstacle"


def test_stale_inputs_stop():
    for age in (CFG.stale_after + 1e-6, 10.0, math.inf, math.nan, -1.0, -math.inf, None, "0.1"):
        shield = SafetyShield(NO_RATE_LIMIT)
        _filter(shield, 0.5, 0.5, np.full(720, np.inf))
        assert _filter(shield, 0.5, 0.5, np.full(720, np.inf), age=age) == (0.0, 0.0, "stop_stale"), age
    for age in (0.0, CFG.stale_after, -0.05, np.float32(0.2)):
        assert _settled(np.full(720, np.inf), age=age).reason == "ok", age


def test_age_counts_the_distance_driven_since_the_scan():
    shield = SafetyShield(NO_RATE_LIMIT)
    wall = _scan(wall_x=R + SLOW + 1e-9)
    assert _filter(shield, 0.5, 0.0, wall) == (0.5, 0.0, "ok")
    d = _filter(shield, 0.5, 0.0, wall, age=0.2)  # 0.1 m driven since: 0.4 m left
    assert d.v == pytest.approx(0.5 * (SLOW - 0.1 - STOP) / (SLOW - STOP)) and d.reason == "slow"


def test_rate_limits_and_braking():
    shield = SafetyShield()
    free = np.full(720, np.inf)
    d = _filter(shield, 0.5, 1.0, free)
    assert d.v == pytest.approx(0.75 * 0.1) and d.omega == pytest.approx(2.5 * 0.1) and d.reason == "rate_limited"
    assert _filter(shield, 0.5, 1.0, free).v == pytest.approx(0.15)
    for _ in range(10):
        d = _filter(shield, 0.5, 1.0, free)
    assert d == (0.5, 1.0, "ok")
    d = _filter(shield, 0.0, -1.0, free)  # braking is at once, ω reverses at accel_omega
    assert d.v == 0.0 and d.omega == pytest.approx(0.75) and d.reason == "rate_limited"
    for _ in range(10):
        _filter(shield, 0.5, 0.0, free)
    assert _filter(shield, 0.5, 0.0, _scan(wall_x=R + STOP)).v == 0.0  # an obstacle stop brakes from v_max at once


def test_reset_forgets_the_previous_command():
    shield = SafetyShield()
    free = np.full(720, np.inf)
    for _ in range(10):
        _filter(shield, 0.5, 1.0, free)
    assert shield.prev_command == (0.5, 1.0)
    shield.reset()
    assert shield.prev_command == (0.0, 0.0)
    d = _filter(shield, 0.5, 1.0, free)
    assert d.v == pytest.approx(0.075) and d.omega == pytest.approx(0.25)


def test_commands_are_clipped_and_bad_ones_stop():
    shield = SafetyShield(NO_RATE_LIMIT)
    free = np.full(720, np.inf)
    assert _filter(shield, -0.3, 3.0, free) == (0.0, 1.0, "clipped")  # no reverse, |ω| ≤ omega_max
    assert _filter(shield, 2.0, -3.0, free) == (0.5, -1.0, "clipped")
    for v, w in ((math.nan, 0.0), (0.2, math.nan), (math.inf, 0.0), (0.2, -math.inf), (None, 0.0), ("0.2", 0.0),
                 (np.array([0.2]), 0.0), (True, 0.0)):
        assert _filter(shield, v, w, free) == (0.0, 0.0, "stop_invalid_command"), (v, w)
    assert _filter(shield, np.float32(0.25), np.array(0.5), free) == (0.25, 0.5, "ok")


def test_config_is_validated():
    for bad in (dict(stop_distance=0.6), dict(corridor_half_width=0.2), dict(dt=0.0), dict(v_max=math.nan),
                dict(required_fov=7.0), dict(accel_v=-1.0)):
        with pytest.raises(ValueError):
            ShieldConfig(**bad)


def test_runtime_shield_imports_only_numpy():
    tree = ast.parse((ROOT / "runtime" / "lfjax_runtime" / "shield.py").read_text())
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert imported <= {"__future__", "dataclasses", "math", "numbers", "typing", "numpy"}, imported
    assert set(REASONS) >= {"ok", "slow", "stop_obstacle", "stop_invalid_scan", "stop_stale", "rate_limited"}


@settings(max_examples=300, deadline=None)
@given(st.lists(fuzz.inputs_strategy(), min_size=1, max_size=4), st.booleans())
def test_property_any_input_gives_a_safe_command(seq, default_config):
    """Arbitrary floats (NaN, ±inf, negatives, any magnitude), lengths (0 included), headers and commands, in a
    sequence on one shield: no exception, a finite command within the limits, a stop whenever the scan is
    unusable or the input stale, v = 0 with a valid reading within stop_distance ahead, acceleration limited."""
    other = ShieldConfig(allow_negative_increment=True, stop_distance=0.3, accel_v=100.0, accel_omega=100.0)
    shield = SafetyShield(CFG if default_config else other)
    for inp in seq:
        fail, d = fuzz.check(shield, inp)
        assert not any(fail.values()), (fail, d, fuzz._brief(inp))
        assert d.reason in REASONS


def test_fuzz_script_numpy_engine(tmp_path):
    """The numpy generator of the fuzz for a few thousand inputs, and the record scripts/fuzz_shield.py writes."""
    out = tmp_path / "fuzz.json"
    door = _module(ROOT / "scripts" / "fuzz_shield.py", "fuzz_shield_script")
    assert door.main(["--examples", "3000", "--seed", "1", "--out", str(out)]) == 0
    rec = json.loads(out.read_text())
    assert list(rec)[:8] == ["command", "git_commit", "cpu", "inputs", "exceptions", "out_of_limit", "non_finite",
                             "unusable_scan_not_stopped"]
    assert rec["inputs"] == 3000 and all(rec[k] == 0 for k in fuzz.CHECKS)
    assert rec["unusable_inputs"] > 300 and rec["reasons"].get("slow", 0) > 0 and rec["reasons"].get("ok", 0) > 0
