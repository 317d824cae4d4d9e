#!/usr/bin/env python
"""Evaluate a trained run (every seed), one seed folder or a baseline controller; print a table and write
JSON: `lfjax evaluate`.

    python scripts/evaluate.py --policy runs/pqn --geometry all --episodes 500
    python scripts/evaluate.py --policy runs/pqn/seed0 --geometry hard
    python scripts/evaluate.py --policy waypoint --geometry all --episodes 500

The logic lives in `lfjax.cli`.
"""

from __future__ import annotations

import sys

from lfjax.cli import evaluate

if __name__ == "__main__":
    sys.exit(evaluate(prog="scripts/evaluate.py"))
