"""Scan → cmd_vel latency of the leader node over Cyclone DDS, between two OS processes on the loopback.

    python scripts/bench_dds.py [--scans 600] [--out results/bench_dds.json]

The leader node (`python -m lfjax_ros2.leader`, the committed PQN seed 0 exported, `tick_on: scan`) runs in its
own process; this process plays the robot's drivers (`lfjax_ros2.probe.Probe`): every 0.1 s it publishes
odometry, the follower's pose and a 541-ray scan, and waits for the command that scan triggers. Latency is the
command's arrival minus the scan's send, on the one wall clock both processes share; the node's header stamp
splits it into scan → command published (wire in, policy, shield) and published → received (wire out). The
same with `tick_on: timer` gives the scan's age when the command leaves (the 10 Hz timer is not aligned to the
scans). Writes percentiles with command, git commit and CPU to `--out`.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "runtime"), str(ROOT / "runtime" / "ros2")]

from lfjax_ros2.probe import Probe, launch  # noqa: E402

from lfjax.provenance import git_commit, host_cpu  # noqa: E402

LEADER, FOLLOWER = (2.0, 1.7, math.pi / 2), (2.0, 0.8, math.pi / 2)


def percentiles(ms: np.ndarray) -> dict[str, float]:
    return {"n": int(ms.size), **{f"p{q}": round(float(np.percentile(ms, q)), 3) for q in (50, 90, 99)},
            "max": round(float(ms.max()), 3)}


def measure(policy_dir: Path, tick_on: str, scans: int) -> dict[str, dict[str, float]]:
    domain = random.SystemRandom().randint(1, 100)
    node = launch("leader", domain, "/leader", policy_dir=policy_dir, start_enabled=True, use_tf=False, tick_on=tick_on)
    probe = Probe(domain, "/leader")
    try:
        probe.drive(LEADER, FOLLOWER, 2.0)  # discovery, and the policy's first steps
        rows = np.array(probe.latencies(scans, LEADER, FOLLOWER)) * 1e3  # [n, 3] ms
    finally:
        probe.close()
        node.terminate()
        node.wait(10)
    sent, stamped, received = rows.T
    return {"scan_to_received_ms": percentiles(received - sent), "scan_to_published_ms": percentiles(stamped - sent),
            "published_to_received_ms": percentiles(received - stamped), "answered": int(len(rows)), "sent": scans}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scans", type=int, default=600, help="scans per mode (10 Hz: 60 s each at the default)")
    ap.add_argument("--out", default=str(ROOT / "results" / "bench_dds.json"))
    args = ap.parse_args(argv)
    if args.scans < 10:
        ap.error(f"--scans must be an int in [10, inf), got {args.scans}")
    with tempfile.TemporaryDirectory() as tmp:
        policy = Path(tmp) / "pqn_seed0"
        subprocess.run([sys.executable, str(ROOT / "scripts" / "export_policy.py"), "--run",
                        str(ROOT / "results" / "runs" / "pqn" / "seed0"), "--out", str(policy)], check=True,
                       capture_output=True)
        t0 = time.time()
        modes = {mode: measure(policy, mode, args.scans) for mode in ("scan", "timer")}
    out = {"command": "python scripts/bench_dds.py" + (f" --scans {args.scans}" if args.scans != 600 else ""),
           "git_commit": git_commit(ROOT), "cpu": host_cpu(), "middleware": "cyclonedds (Python binding), loopback",
           "policy": "results/runs/pqn/seed0, exported (numpy backend)", "wall_s": round(time.time() - t0, 1),
           "tick_on": modes}
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    for mode, r in modes.items():
        print(f"tick_on={mode}: scan → cmd_vel received {r['scan_to_received_ms']} ms "
              f"({r['answered']} of {r['sent']} answered)")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
