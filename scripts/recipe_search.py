#!/usr/bin/env python
"""The recipe search's table and Pareto figure, read from its runs (`lfjax.recipe_search`): each candidate a run
of development seeds with validation inside training and stop-when-solved. With `--measure`, each recipe's
single-seed training throughput is timed here (one after another, nothing else running) and turns env steps
to solved into training seconds. Prints a table and writes JSON (+ the figure).

    python scripts/recipe_search.py runs/search/* --measure --out results/recipe_search.json \\
        --figure docs/figures/recipe_search.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="candidate run folders (each with run.json and seed<k>/summary.json)")
    ap.add_argument("--measure", action="store_true", help="time each recipe's single-seed training throughput")
    ap.add_argument("--out", required=True, help="JSON output")
    ap.add_argument("--figure", default=None, help="the Pareto figure (PNG)")
    ap.add_argument("--solve", default=None, help="a scripts/bench_solve.py file drawn beside the candidates")
    ap.add_argument("--redraw", action="store_true", help="only draw --figure from the --out file already written")
    args = ap.parse_args(argv)

    from lfjax import recipe_search as rs
    from lfjax.provenance import command_line, stamp

    if args.redraw:
        data = json.loads(Path(args.out).read_text())
        rs.figure(data["candidates"] + ([data["measured"]] if "measured" in data else []), Path(args.figure))
        return 0

    runs = [Path(r) for r in args.runs if (Path(r) / "run.json").is_file()]
    done = [r for r in runs if all((r / f"seed{s}" / "summary.json").is_file()
                                   for s in json.loads((r / "run.json").read_text())["seeds"])]
    if not done:
        print("error: no finished candidate run among the folders given", file=sys.stderr)
        return 2
    rows = [rs.candidate_row(r) for r in done]
    if args.measure:  # one measurement per distinct recipe (candidates that differ only in budget or run share it)
        speed: dict[str, float] = {}
        for i, r in enumerate(rows):
            recipe = rs.recipe_key(r)
            speed.setdefault(recipe, rs.throughput(rs.config_of(r)))
            rows[i] = rs.with_seconds(r, speed[recipe])
    print(f"{'candidate':<22} {'solved':>7} {'Msteps med':>10} {'Msteps max':>10} {'steps/s':>8} {'s med':>6} {'s max':>6}")
    for r in rows:
        f = lambda x, d=1e6: "–" if x is None else f"{x / d:.2f}"  # noqa: E731
        print(f"{r['name']:<22} {r['solved']:>3}/{len(r['seeds']):<3} {f(r['env_steps_to_solved_median']):>10} "
              f"{f(r['env_steps_to_solved_max']):>10} {r.get('env_steps_per_s', '–'):>8} "
              f"{f(r.get('train_s_to_solved_median'), 1):>6} {f(r.get('train_s_to_solved_max'), 1):>6}")
    payload = {**stamp(command_line("python scripts/recipe_search.py", argv)),
               "means": "development numbers: seeds solved = validated >= 99% on Hard and fresh geometries "
                        "(the validation key) inside training; env steps to solved from the run's own validation; "
                        "train_s = env steps / the recipe's single-seed throughput measured here (training only: "
                        "start-up, compile and validation aside)",
               "candidates": [{k: v for k, v in r.items() if k != "config"} for r in rows]}
    if args.solve:
        payload["measured"] = rs.solve_row(Path(args.solve))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(payload, indent=1) + "\n")
    if args.figure and args.measure:
        rs.figure(rows + ([payload["measured"]] if args.solve else []), Path(args.figure))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
