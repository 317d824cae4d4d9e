#!/usr/bin/env python
"""Fuzz the runtime's safety shield (`lfjax_runtime.shield`): feed it arbitrary scans, headers, ages and commands,
in sequences on one shield, and count every broken promise. Writes a JSON record.

    python scripts/fuzz_shield.py --examples 100000 --out results/fuzz_shield.json [--engine numpy|hypothesis]

`--engine numpy` (default) draws inputs from a seeded numpy generator (about 10⁴ per second); `--engine
hypothesis` draws them with hypothesis (the strategy `tests/test_shield.py` uses; slower). The fuzz is test
support: `tests/support/fuzz_shield.py` says what each input is checked for, and holds the generators.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from support.fuzz_shield import CHECKS, fuzz_record  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    from lfjax.provenance import command_line

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=int, default=100_000, help="inputs to generate (numpy) or sequences (hypothesis)")
    ap.add_argument("--engine", choices=("numpy", "hypothesis"), default="numpy")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="JSON file to write")
    args = ap.parse_args(argv)
    record = fuzz_record(args.examples, args.engine, args.seed, command_line("python scripts/fuzz_shield.py", argv))
    print(json.dumps({k: v for k, v in record.items() if k not in ("config", "first_failures")}, indent=1))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=2) + "\n")
    return 0 if all(record[k] == 0 for k in CHECKS) else 1


if __name__ == "__main__":
    sys.exit(main())
