#!/usr/bin/env python
"""The transfer matrix (policy × robot class × simulator) as Markdown, read from the committed result files:
the JAX world under each robot class (`results/dynamics/*.json`, `lfjax evaluate --dynamics`, the clean key) and
the MuJoCo proving ground (`results/sim2sim/<policy>_<class>[_shield|_faults[_shield]].json`).

    python scripts/transfer_table.py                 # prints both tables (docs/deploying.md quotes them)
    python scripts/transfer_table.py --out FILE.md   # and writes them

Every cell is a success rate in %; "training rules" counts a LiDAR-margin or clearance breach as a failure (the
JAX world's own rule), "physical" only MuJoCo contacts. Ranges are over seeds (min–max).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLASSES = ("none", "ideal", "pioneer", "sluggish")  # none: exact (v, ω), the JAX world's nominal robots
MUJOCO_POLICIES = {"pqn": ["pqn_seed0"], "robust_lr_val": ["robust_lr_val_seed0"],
                   "pqn_dynamics": [f"pqn_dynamics_seed{k}" for k in range(3)]}


def _span(values: list[float]) -> str:
    """Rates [0, 1] → "a" or "a–b" in % (one decimal where needed)."""
    lo, hi = min(values), max(values)
    fmt = lambda x: f"{100 * x:.1f}".rstrip("0").rstrip(".")  # noqa: E731
    return fmt(lo) if lo == hi else f"{fmt(lo)}–{fmt(hi)}"


def jax_cells(results: Path, variant: str, dynamics: str) -> dict[str, str]:
    """Hard and fresh success over the seeds of one `results/dynamics/<variant>_<class>_<geometry>.json` pair."""
    out = {}
    for g in ("hard", "generalization"):
        f = results / "dynamics" / f"{variant}_{dynamics}_{g}.json"
        if f.is_file():
            rates = [m[g]["success_rate"] for m in json.loads(f.read_text())["results"].values()]
            out[g] = f"{_span(rates)} ({len(rates)})"
    return out


def mujoco_cell(results: Path, names: list[str], suffix: str) -> tuple[str, str, str] | None:
    """(physical, training rules, contacts) over the policies' `results/sim2sim/<name>_<suffix>.json`."""
    files = [results / "sim2sim" / f"{n}_{suffix}.json" for n in names]
    if not all(f.is_file() for f in files):
        return None
    s = [json.loads(f.read_text())["summary"] for f in files]
    contacts = sum(sum(x["contacts"].values()) for x in s)
    episodes = sum(x["episodes"] for x in s)
    return (_span([x["success"]["rate"] for x in s]), _span([x["training_success"]["rate"] for x in s]),
            f"{contacts} / {episodes}")


def tables(results: Path) -> str:
    rows = ["| policy | robot class | JAX world: Hard (seeds) | JAX world: fresh (seeds) | MuJoCo: physical | "
            "MuJoCo: training rules | MuJoCo: episodes with a contact |", "|---|---|---|---|---|---|---|"]
    for variant, names in MUJOCO_POLICIES.items():
        for d in CLASSES:
            j = jax_cells(results, variant, d)
            m = mujoco_cell(results, names, d)
            if not j and m is None:
                continue
            phys, rules, contacts = m if m is not None else ("–", "–", "–")
            rows.append(f"| `{variant}` ({len(names)} in MuJoCo) | {d} | {j.get('hard', '–')} | "
                        f"{j.get('generalization', '–')} | {phys} | {rules} | {contacts} |")
    shield = ["| policy | follower law | LiDAR | shield | physical | training rules | episodes with a contact |",
              "|---|---|---|---|---|---|---|"]
    for variant, names in MUJOCO_POLICIES.items():
        for law, lidar, base in (("PD", "σ 0.01 m", "sluggish"), ("PD", "σ 0.05 m, 20% of rays dropped", "sluggish_faults"),
                                 ("path", "σ 0.01 m", "sluggish_path")):
            for on in (False, True):
                m = mujoco_cell(results, names, base + ("_shield" if on else ""))
                if m is not None:
                    shield.append(f"| `{variant}` | {law} | {lidar} | {'on' if on else 'off'} | {m[0]} | {m[1]} | {m[2]} |")
    return "\n".join(rows) + "\n\nUnder `sluggish` dynamics in MuJoCo:\n\n" + "\n".join(shield) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=ROOT / "results")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    text = tables(args.results)
    print(text)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
