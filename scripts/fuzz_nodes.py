#!/usr/bin/env python
"""Fuzz the ROS 2 nodes (`runtime/ros2/lfjax_ros2`: the leader, the follower) without ROS: drive them on the
stand-in rclpy (`lfjax_ros2.standin`) through generated sequences of messages, timer ticks, enable toggles,
reset calls and TF changes, and count every broken promise. Writes a JSON record.

    python scripts/fuzz_nodes.py --examples 100000 --out results/fuzz_nodes.json [--seed 0]

The fuzz is test support (`tests/test_ros2.py` runs it as a hypothesis property): `tests/support/fuzz_nodes.py`
says what is generated and what is checked, `fuzz_nodes_inputs.py` draws the inputs, `fuzz_nodes_episode.py`
drives a node and checks it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from support.fuzz_nodes import fuzz_record  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    from lfjax.provenance import command_line

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=int, default=100_000, help="inputs to generate (messages, ticks, ...)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="JSON file to write")
    args = ap.parse_args(argv)
    record, tally = fuzz_record(args.examples, args.seed, command_line("python scripts/fuzz_nodes.py", argv))
    print(json.dumps({k: v for k, v in record.items() if k != "first_failures"}, indent=1))
    if tally.first:
        print(json.dumps(tally.first, indent=1, default=str)[:6000])
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=2, default=str) + "\n")
    return 0 if tally.failures() == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
