#!/usr/bin/env python
"""Animate one episode of the privileged waypoint controller (or a trained leader: --policy) as a GIF, or record
it as an MCAP ROS 2 bag (--mcap): `lfjax rollout`.

    python scripts/rollout.py                                   # Hard geometry → docs/figures/waypoint_hard.gif
    python scripts/rollout.py --geometry generalization --seed 4 --out runs/gen.gif
    python scripts/rollout.py --followers 8 --topology leader --success-mode platoon --follower-law pd_predict \
        --packet-loss 0.3 --burst-length 5 --out docs/figures/platoon8_bursts.gif   # 8 robots, bursty loss
    python scripts/rollout.py --policy results/runs/platoon8/seed0 --followers 8 --packet-loss 0.3 \
        --burst-length 5 --out docs/figures/platoon8_trained.gif   # the trained leader, its own platoon settings
    python scripts/rollout.py --policy results/runs/pqn/seed0 --geometry hard --mcap runs/pqn_hard.mcap  # a bag

A --policy's own env config is the base: --followers, --topology, --success-mode and --follower-law change it
only when given (the waypoint controller's base is the default world).

The geometry is drawn the way the evaluator draws it (`lfjax.evaluation.episode_distribution`): a named fixed
geometry with the world.md §12 start jitter (`GeometryDistribution(eval_params(name), 0.0).sample(key)`), or for
`generalization` a full-strength randomised Hard geometry. The episode runs to success, collision or the
time limit; every `--every`-th step becomes a frame (leader, follower, virtual target, LiDAR rays, trails).
The logic lives in `lfjax.rollout`, `lfjax.viz.animation` and `lfjax.recording`.
"""

from __future__ import annotations

import sys

from lfjax.rollout import main

if __name__ == "__main__":
    sys.exit(main(prog="scripts/rollout.py"))
