"""The program's bits as hashes: for a refactor that must change nothing, run this before and after and compare.

    python scripts/fingerprint.py --out runs/fingerprint_before.json
    ... refactor ...
    python scripts/fingerprint.py --compare runs/fingerprint_before.json

What it hashes (SHA-256 over every leaf), each on tiny settings so the whole takes a few minutes on 2 cores:
- `train/<case>`: the whole carry (parameters, optimiser, replay, env state, key, counters) and the chunk
  metrics after two chunks of each learner on configs that switch on each part of the world: the DQN with
  PER, n-step and hard targets; PQN with the curriculum, the fault model, robot dynamics, a 3-robot platoon
  over a randomised lossy channel;
- `env/<case>`: every `EnvState` leaf over 200 steps of a fixed action sequence for the env configs above
  and the predecessor / leader topologies, the goal-only target and body collisions;
- `evaluate/<case>`: `lfjax.evaluate`'s metrics for a policy from the PQN carry, nominal, with faults and
  with dynamics, on Hard and on fresh geometries.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from lfjax.provenance import stamp
from lfjax.tools.fingerprint import NEW_FIELDS, env_cases, evaluate_cases, train_cases


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, help="write the hashes here (JSON)")
    ap.add_argument("--compare", type=Path, help="compare with an earlier file; exit 1 on any difference")
    ap.add_argument("--new-field", action="append", default=[], metavar="NAME",
                    help="leave out the leaves of a field added since (every other bit must still match)")
    args = ap.parse_args(argv)
    NEW_FIELDS.update(args.new_field)
    hashes, carries = train_cases()
    hashes.update(env_cases())
    hashes.update(evaluate_cases(carries))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        record = {**stamp("python scripts/fingerprint.py " + " ".join(argv or sys.argv[1:])), "hashes": hashes}
        args.out.write_text(json.dumps(record, indent=1) + "\n")
    if args.compare:
        before = json.loads(args.compare.read_text())["hashes"]
        diff = sorted(k for k in before.keys() | hashes.keys() if before.get(k) != hashes.get(k))
        for k in diff:
            print(f"DIFFERENT {k}: {before.get(k, '-')[:16]} -> {hashes.get(k, '-')[:16]}")
        print(f"{len(hashes) - len(diff)} of {len(before.keys() | hashes.keys())} hashes identical")
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
