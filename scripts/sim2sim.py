#!/usr/bin/env python
"""Drive an exported leader policy through `lfjax_runtime` in the MuJoCo proving ground (`lfjax.sim`) and
report what happens, physically and under lfjax's training rules. Writes a JSON record.

    python scripts/sim2sim.py --policy results/exported/pqn_seed0 --dynamics pioneer --geometry generalization \\
        --episodes 50 --out results/sim2sim/pqn_seed0_pioneer.json [--seed 0] [--lidar-noise 0.01] [--shield] \\
        [--video episode.gif]
    python scripts/sim2sim.py --reproduce --policy results/exported/pqn_seed0 --episodes 20 \\
        --out results/sim2sim/reproduction_pqn_seed0.json

Transfer runs: every robot (the leader and the followers) is of the `--dynamics` class
(`lfjax.env.dynamics.PRESETS`); the leader's LiDAR is a 360-ray full circle with Gaussian noise σ =
`--lidar-noise`, seeing walls and the other robots; each follower receives its predecessor's pose 4 control
steps late (`--followers`, default 1). Geometries come from the project's evaluation samplers under
`lfjax.sim.draws.SIM2SIM_KEY` (used for nothing else) and `--seed`.

`--reproduce`: the reproduction check, on `--episodes` Hard and as many fresh geometries: the `ideal` class,
no noise, exactly the JAX world's 21 beams (walls only), against the JAX world's greedy episodes of the run
the folder was exported from, in the nominal JAX world (exact (v, ω)) and in the JAX world with the same `ideal`
dynamics at the same 2 ms step (50 substeps); and a near-kinematic diagnostic class (10⁴ m/s², 10⁴ rad/s²)
against the nominal JAX world, which separates what the `ideal` class's finite accelerations change from what
the rest of the plumbing changes.

`--jax` also runs every episode in the JAX world (`lfjax.env`) on the same geometry, under the same robot class
(`lfjax.env.dynamics.preset`, its default substeps) and LiDAR noise (the fault model's), from the run the folder
was exported from: each row gets `jax_outcome`, the totals the JAX world's success and how often it agrees with
the MuJoCo episode's outcome under the training rules.

`--video FILE.gif` draws the first episode top-down: MuJoCo's renderer (MUJOCO_GL=egl, set here unless given),
or matplotlib where no OpenGL context can be made (the record says which).
"""

from __future__ import annotations

import json
import os
import sys
import time

from lfjax.tools.sim2sim import _args, reproduction, transfer


def main(argv: list[str] | None = None) -> int:
    args = _args(argv)
    if args.video is not None:
        os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported
    from lfjax.provenance import command_line, stamp

    t = time.perf_counter()
    record = reproduction(args) if args.reproduce else transfer(args)
    record = {**stamp(command_line("python scripts/sim2sim.py", argv)), **record,
              "wall_time_s": round(time.perf_counter() - t, 1)}  # the whole run, start-up and JAX compiles included
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
