#!/usr/bin/env python
"""Draw the paper's Fig. 2: the 8×8 m world in the three curriculum phases, side by side.

    python scripts/render_phases.py                       # → docs/figures/phases.png
    python scripts/render_phases.py --seed 3 --out runs/phases.png

Phase 1 (episode 0: gap 3.0, door 2.0, d_coll 0.35, start jitter only), phase 2 half-way (episode 20,000:
λ = 0.5, gap 2.5, door 1.5, randomisation at strength 0.5) and phase 3 (episode 35,000: gap 2.0, door 1.0,
full randomisation), each drawn by `stage(CurriculumConfig(), episode)` + `sample_episode_params(key, stage)`
with a fixed key, so the figure is reproducible. Each panel shows the walls, the gap and door widths, the
goal, leader (L) and follower (F) at the start pose, the follower's virtual target, the 21 LiDAR rays, the
d_coll margin and the waypoint controller's path (dashed: leader, dotted: follower).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures" / "phases.png"), help="output image")
    ap.add_argument("--seed", type=int, default=2, help="PRNG seed of the three geometry samples (default 2)")
    ap.add_argument("--dpi", type=int, default=120)
    args = ap.parse_args(argv)

    import jax
    import matplotlib.pyplot as plt

    from lfjax.viz import plot_phases

    t0 = time.perf_counter()
    fig, panels = plot_phases(jax.random.PRNGKey(args.seed))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # Fixed metadata so the PNG bytes depend only on the drawing.
    fig.savefig(out, dpi=args.dpi, metadata={"Software": None})
    plt.close(fig)
    for p in panels:
        print(f"phase {p['phase']} (episode {p['episode']:>6,}, strength {p['strength']:.2f}): "
              f"gap {p['gap_width']:.2f} at x={p['gap_x']:.2f}, wall y={p['wall_y']:.2f}, "
              f"door {p['door_width']:.2f} at y={p['door_y']:.2f}, d_coll {p['d_coll']:.2f}, "
              f"start ({p['start_x']:.2f}, {p['start_y']:.2f}, {p['start_theta']:.2f}) -> "
              f"waypoint {p['outcome']} in {p['time']:.1f} s (min LiDAR {p['lidar_min']:.2f} m)")
    size_kb = out.stat().st_size / 1024
    print(f"wrote {out} ({size_kb:.0f} KB) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
