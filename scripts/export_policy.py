#!/usr/bin/env python
"""Export a trained policy for `lfjax_runtime` (runtime/): plain numpy weights + a JSON description, and
optionally an ONNX graph of the same Q-network (`lfjax export`).

    python scripts/export_policy.py --run results/runs/pqn/seed0 --out results/exported/pqn_seed0 \
        --onnx results/exported/pqn_seed0/policy.onnx
    python scripts/export_policy.py --headline                    # every headline policy → results/exported/
    python scripts/export_policy.py --index results/exported      # rewrite results/exported/index.md

The flags and the logic (the weights' names, policy.json, the ONNX graph) live in `lfjax.tools.export_policy`.
"""

from __future__ import annotations

import sys

from lfjax.tools.export_policy import HEADLINE, main, sha256  # noqa: F401 (tests read HEADLINE, sha256 here)

if __name__ == "__main__":
    sys.exit(main(prog="scripts/export_policy.py"))
