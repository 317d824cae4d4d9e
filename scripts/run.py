#!/usr/bin/env python
"""Train one config for one or more seeds (all seeds vmapped in one compiled program): `lfjax train`.

    python scripts/run.py                                   # the default: PQN until solved (results/pqn_solve.json)
    python scripts/run.py --seed 0..4                       # five seeds in one vmapped program
    python scripts/run.py --config pqn --set pqn.total_env_steps=200000 --print-config
    python scripts/run.py --config quick                    # the DQN's small run
    python scripts/run.py --config paper --seed 0..4 --out runs/full [--resume]

`--config` takes a shipped name (configs/<name>.yaml) or a YAML path; `--set key.path=value` overrides any
field (repeatable); `python scripts/run.py --help` lists every flag. The logic lives in `lfjax.cli`.
"""

from __future__ import annotations

import sys

from lfjax.cli import train

if __name__ == "__main__":
    sys.exit(train(prog="scripts/run.py"))
