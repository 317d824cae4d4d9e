#!/usr/bin/env python
"""Draw a recorded episode (an MCAP ROS 2 bag from `lfjax rollout --mcap`) from the bag alone, read back with
mcap's ROS 2 reader: walls and goal from /world/markers, paths from /<robot>/odom, the leader's scans, its
commands.

    python scripts/plot_recording.py --bag results/recordings/pqn_seed0_hard.mcap \
        --out docs/figures/recording_pqn_hard.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from lfjax.recording import read_episode  # noqa: E402
from lfjax.viz.recording import draw_recording  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bag", required=True)
    ap.add_argument("--out", required=True, help="a PNG")
    args = ap.parse_args(argv)
    if not Path(args.bag).is_file():
        ap.error(f"--bag must be an existing .mcap file, got {args.bag}")
    rec = read_episode(args.bag)
    fig, (ax_world, ax_cmd) = plt.subplots(1, 2, figsize=(8.4, 3.9), gridspec_kw={"width_ratios": [1.1, 1]})
    draw_recording(ax_world, ax_cmd, rec)
    ax_world.set_title(f"{Path(args.bag).name}: /world/markers, /*/odom, /leader/scan ({rec['outcome']})", fontsize=8)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out} from {args.bag}: {len(rec['times'])} scans, robots {sorted(rec['poses'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
