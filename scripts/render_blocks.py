#!/usr/bin/env python
"""Render every number the README and the docs read from result files (`lfjax.tools.blocks`): each
`<!-- rendered:name -->` block (the headline, the pages' tables) and each `<!--v:name-->…<!--/v-->` value. Run it
after regenerating a result file.

    python scripts/render_blocks.py            # list what the files say differently (exit 1 if anything)
    python scripts/render_blocks.py --write    # rewrite README.md and docs/*.md, and draw the headline figure
"""

from __future__ import annotations

import argparse
import sys

from lfjax.tools import blocks, headline
from lfjax.tools.doc_numbers import BLOCKS, VALUES


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help="rewrite the documents and the headline figure")
    args = ap.parse_args(argv)
    if args.write:
        changed = blocks.write(BLOCKS, VALUES)
        print("wrote", ", ".join(str(p.relative_to(blocks.ROOT)) for p in changed) or "nothing (all current)",
              "and", headline.figure().relative_to(blocks.ROOT))
        return 0
    stale = blocks.stale(BLOCKS, VALUES)
    print("\n".join(stale) or f"all current: {blocks.count()}")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
