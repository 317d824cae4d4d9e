#!/usr/bin/env python
"""Plot a run from its logs: each seed's training success, episode return and mean |Q| against env steps.

    python scripts/plot_run.py runs/pqn                    # → runs/pqn/learning_curve.png
    python scripts/plot_run.py runs/full --out full.png --seed 0..2

Reads `seed<k>/log.jsonl` (or `.jsonl.gz`) only, so it works while the run is still training.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

PANELS = (("success_window", "training success (last episodes)", 100.0),
          ("return_window", "episode return (last episodes)", 1.0),
          ("q_abs_max", "max |Q| (chunk)", 1.0))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="a run folder (its seed<k>/log.jsonl) or one seed folder")
    ap.add_argument("--seed", default=None, help="only these seeds ('0..4', '0,2', '3')")
    ap.add_argument("--out", default=None, help="PNG output (default: RUN/learning_curve.png)")
    args = ap.parse_args(argv)

    from lfjax.experiment import parse_seeds
    from lfjax.monitor import read_log

    run = Path(args.run)
    try:
        dirs = [run] if (run / "log.jsonl").is_file() or (run / "log.jsonl.gz").is_file() else sorted(
            (p for p in run.glob("seed*") if p.is_dir()), key=lambda p: int(p.name[4:]) if p.name[4:].isdigit() else 0)
        if args.seed is not None:
            wanted = {f"seed{s}" for s in parse_seeds(args.seed)}
            dirs = [d for d in dirs if d.name in wanted]
        logs = {d.name: read_log(d) for d in dirs}
        if not logs:
            raise ValueError(f"{str(run)!r} holds no seed<k>/log.jsonl")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [p for p in PANELS if any(p[0] in row for rows in logs.values() for row in rows)]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), squeeze=False)
    colours = plt.get_cmap("tab10" if len(logs) <= 10 else "tab20")
    for j, (key, label, scale) in enumerate(panels):
        ax = axes[0, j]
        for i, (name, rows) in enumerate(logs.items()):
            pts = [(r["env_steps"], r[key]) for r in rows if isinstance(r.get(key), (int, float))]
            if pts:
                x, y = zip(*pts, strict=True)
                ax.plot([v / 1e6 for v in x], [v * scale for v in y], color=colours(i % colours.N), lw=1.2, label=name)
        ax.set_xlabel("env steps (millions)")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 8), frameon=False)
    fig.suptitle(str(run), fontsize=10)
    fig.set_layout_engine("constrained")
    out = Path(args.out) if args.out else (run / "learning_curve.png")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
