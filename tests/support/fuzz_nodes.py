"""What `scripts/fuzz_nodes.py` runs, and `tests/test_ros2.py` as a hypothesis property: the engines and the
record (`fuzz_nodes_inputs` draws the inputs, `fuzz_nodes_episode` drives a node and checks it; the script
parses the flags and prints). The script's own text:

Fuzz the ROS 2 nodes (`runtime/ros2/lfjax_ros2`: the leader, the follower) without ROS: drive them on the
stand-in rclpy (`lfjax_ros2.standin`) through generated sequences of messages, timer ticks, enable toggles,
reset calls and TF changes, and count every broken promise. Writes a JSON record.

    python scripts/fuzz_nodes.py --examples 100000 --out results/fuzz_nodes.json [--seed 0]

One example is one input: a message delivered to a subscription, a control tick, an enable message, a reset
call, a TF change or a jump of the node clock. The inputs come in episodes, each on a freshly built node
with drawn parameters: the leader with an exported policy (`results/exported/pqn_seed0`, or
`pqn_dynamics_seed0`, which observes the odometry twist; exported into a temporary folder when missing), or
the follower (with or without a scan, leader pose as PoseStamped or Odometry, a delay line); TF on or off;
the shield on (75%) or off, its limits sometimes changed; start enabled or not. Each episode has a fault rate
(0 to 1) and a focus (one input, TF, the ticks, or all alike): that share of the focus's messages is corrupted,
a tenth of it of the others': scans with NaN, ±inf, negative, zero or too-small readings,
empty, truncated or over-long ranges, zero, negative, coarse or NaN increments, NaN angles, zero, negative,
NaN or huge range_max, too narrow or rotated, the wrong frame_id; odometry teleports, NaN, infinite or huge
poses, zero, scaled or NaN quaternions, NaN or infinite twists, the wrong frame; peer poses in frames TF does
or does not know; header stamps stale, in the future, zero, repeated, going backwards, with nanosec ≥ 10⁹;
ticks late or doubled, the clock jumping back. Between faults the robot's own pose follows its published
commands (a unicycle) and the other robot drives along, so the nodes drive too.

Checks, on every callback, service call and tick:
  exceptions                an exception escaping a callback, the reset service or the timer;
  internal_errors           an exception out of the node's decision that the timer turned into a stop;
  out_of_limit              a published v outside [0, v_max] or |ω| > ω_max (the shield's limits, and the
                            follower law's; without a shield the leader's action range or the law's);
  non_finite                a published v or ω that is NaN or infinite;
  rate_limit_violations     (shield on) v rising by more than accel_v·dt or ω changing by more than
                            accel_omega·dt between consecutive published commands, unless the new one is (0, 0);
  disabled_not_stopped      a non-zero command after the last `enable` said false (or none came and
                            start_enabled is false);
  arrived_not_stopped       (leader) a non-zero command once, at a tick when it was enabled with every input
                            usable, each fresh own pose (TF, odometry) lay within the goal radius (until a
                            reset);
  stale_not_stopped         a non-zero command while an input it needs is missing, older than input_timeout
                            by its header stamp, stamped more than future_tolerance ahead of the clock now or
                            when it arrived;
  frame_not_stopped         ... while an input is in the wrong frame (scan_frame, odom_frame) or a peer pose is
                            in a frame it cannot place (not base/odom, and no transform in TF);
  bad_pose_not_stopped      ... while a pose it uses is not finite or its orientation is not a unit
                            quaternion (|q|² off 1 by more than 0.01, tf2's tolerance; of the follower's pose
                            the leader uses only the position), or (a policy that observes it) the odometry
                            twist is not finite;
  unusable_scan_not_stopped ... while the scan, where the policy or the shield reads it, is unusable: empty;
                            angle_min or angle_increment not finite; (leader) the trained beams at ±60° not
                            each within half an increment of a ray;
                            (shield on) also an increment ≤ 0 or coarser than max_increment; range_min NaN,
                            range_max NaN or ≤ max(range_min, 0); ranges that do not fit the header (the last ray
                            more than 1.01 increments from angle_max) or span more than a turn; a direction in
                            ±60° with no ray within half an increment; every reading within ±60° NaN, negative
                            or below range_min;
  obstacle_not_stopped      (shield on) v > 0 while a valid reading (finite, in [range_min, range_max], or −inf)
                            lies in the corridor ahead within stop_distance of the body;
  policy_non_finite         (leader) the policy chose an action from an observation or Q-values that are not
                            all finite (read from its `last_frame` and `last_q` after a tick where it acted).
"Usable" is decided here from the messages as generated, independently of the nodes' code; margins of
1e-6 s and the like keep boundary cases out of the counts. TF transforms are always finite unit quaternions
(tf2 refuses others on insertion); their stamps are fuzzed.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from lfjax_ros2 import standin

from support import ROOT
from support.fuzz_nodes_episode import Episode, Tally
from support.fuzz_nodes_inputs import CHECKS, P_BAD, POLICIES, STEP_KINDS, Event, Spec, random_episode, random_spec, step_events

__all__ = ["CHECKS", "POLICIES", "Episode", "Spec", "Tally", "episode_strategy", "fuzz_record", "policy_dirs",
           "random_episode", "run_episode", "run_numpy"]

# ----------------------------------------------------------------------------------------------------------
# Engines


def policy_dirs(tmp: Path | None = None) -> dict[str, Path]:
    """The exported policies the leader runs: results/exported/<name>, exported into `tmp` when missing."""
    out = {}
    for key, (name, run) in POLICIES.items():
        path = ROOT / "results" / "exported" / name
        if not (path / "policy.json").is_file():
            if tmp is None:
                raise FileNotFoundError(f"{path} is missing (export it: scripts/export_policy.py --run "
                                        f"results/runs/{run} --out {path})")
            path = tmp / name
            r = subprocess.run([sys.executable, str(ROOT / "scripts" / "export_policy.py"), "--run",
                                str(ROOT / "results" / "runs" / run), "--out", str(path)], capture_output=True,
                               text=True, cwd=ROOT)
            if r.returncode != 0:
                raise RuntimeError(f"exporting {run} failed: {r.stderr[-2000:]}")
        out[key] = path
    return out


def run_episode(spec: Spec, events: Iterable[Event], ros: Any, dirs: dict[str, Path], tally: Tally | None = None) -> Tally:
    """Build the node of `spec` on the stand-ins (`ros`: installed), apply `events` → the tally."""
    tally = Tally() if tally is None else tally
    episode = Episode(spec, ros, dirs, tally)
    for event in events:
        episode.apply(event)
    return tally


def run_numpy(examples: int, seed: int, dirs: dict[str, Path]) -> Tally:
    rng = np.random.default_rng(seed)
    tally = Tally()
    with standin.install() as ros:
        standin.Node.publisher_keep = 4
        try:
            while tally.counts["inputs"] < examples:
                length = int(min(examples - tally.counts["inputs"], rng.integers(20, 600)))
                spec, events = random_episode(rng, length)
                run_episode(spec, events, ros, dirs, tally)
        finally:
            standin.Node.publisher_keep = None
    return tally


def episode_strategy(min_steps: int = 8, max_steps: int = 40) -> Any:
    """A hypothesis strategy for (spec, events): a spec from a drawn seed, an `enable` first or not, then
    `min_steps` to `max_steps` generator steps, each (kind, seed, fault rate), expanded by `step_events` (the
    numpy engine's generator)."""
    from hypothesis import strategies as st

    def build(args: tuple) -> tuple[Spec, list[Event]]:
        spec_seed, enable_first, steps = args
        spec = random_spec(np.random.default_rng(spec_seed))
        events: list[Event] = [("enable", {"flag": True})] if enable_first else []
        for kind, seed, p in steps:
            events += step_events(kind, np.random.default_rng(seed), spec, p)
        return spec, events

    step = st.tuples(st.sampled_from(STEP_KINDS), st.integers(0, 2**32 - 1), st.sampled_from(P_BAD))
    return st.tuples(st.integers(0, 2**32 - 1), st.booleans(),
                     st.lists(step, min_size=min_steps, max_size=max_steps)).map(build)


def fuzz_record(examples: int, seed: int, command: str) -> tuple[dict, Tally]:
    """`examples` inputs from the numpy engine (seed `seed`) on the exported policies (exported into a temporary
    folder when missing) → (the JSON record, stamped with `command`; the tally)."""
    from lfjax.provenance import stamp

    with tempfile.TemporaryDirectory() as tmp:
        dirs = policy_dirs(Path(tmp))
        policies = {k: {"dir": f"results/exported/{POLICIES[k][0]}",
                        "weights_sha256": json.loads((d / "policy.json").read_text()).get("weights_sha256")}
                    for k, d in dirs.items()}
        t = time.perf_counter()
        tally = run_numpy(examples, seed, dirs)
        seconds = time.perf_counter() - t
    c = tally.counts
    record = {**stamp(command),
              **{k: c[k] for k in ("inputs", "episodes", "ticks", "commands_published", "nonzero_commands")},
              **{k: c[k] for k in CHECKS}, "seed": seed, "seconds": round(seconds, 1),
              "policies": policies,
              "inputs_by_kind": dict(sorted(tally.inputs_by_kind.items())), "nodes": dict(sorted(tally.nodes.items())),
              "stops": dict(sorted(tally.stops.items())), "driving": dict(sorted(tally.driving.items())),
              "promises_applied": {k: tally.armed[k] for k in CHECKS[5:]},
              "first_failures": tally.first}
    return record, tally
