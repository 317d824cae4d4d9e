#!/usr/bin/env python
"""The transfer matrix (policy × robot class × simulator) as Markdown, read from the committed result files:
the JAX world under each robot class (`results/dynamics/*.json`, `lfjax evaluate --dynamics`, the clean key) and
the MuJoCo proving ground (`results/sim2sim/<policy>_<class>[_shield|_faults[_shield]].json`). The tables are
`lfjax.tools.doc_dynamics`'s, the same that docs/deploying.md renders.

    python scripts/transfer_table.py                 # prints both tables
    python scripts/transfer_table.py --out FILE.md   # and writes them

Every cell is a success rate in %; "training rules" counts a LiDAR-margin or clearance breach as a failure (the
JAX world's own rule), "physical" only MuJoCo contacts. Ranges are over seeds (min–max).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from lfjax.tools.doc_dynamics import shield_table, transfer_matrix


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="also write the tables to this Markdown file")
    args = ap.parse_args(argv)
    text = f"{transfer_matrix()}\n\nUnder `sluggish` dynamics in MuJoCo:\n\n{shield_table()}\n"
    print(text)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
