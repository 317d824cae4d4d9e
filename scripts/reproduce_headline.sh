#!/usr/bin/env bash
# Every number of the README's headline, regenerated from today's code in one command (≈ 60 min on 2 cores;
# nothing else should run meanwhile, the first three steps are timings):
#   1. the default from scratch, seeds 0..19 each alone  → results/pqn_solve.json, results/runs/pqn/seed0..19/
#   2. seeds 100..107 the same way (seeds no search saw) → results/pqn_solve_seeds100-107.json
#   3. the recipe before the search (pqn_budget), seeds 0..4 with policy snapshots → $LFJAX_RUNS/tts/ (not committed)
#   4. time to solve from those snapshots                → results/time_to_solve.json, results/figures/time_to_solve.png
#   5. every committed policy re-evaluated (Table 2)     → results/eval_cache/, results/table2.{json,md}, results/figures/
#   6. the exported headline policies                    → results/exported/ (not committed)
#   7. the README's headline block                       → README.md
#   8. the headline rows on a key used for nothing else  → results/clean_test/, results/headline_seeds.{json,md}
# Usage: scripts/reproduce_headline.sh [STEP ...]   (default: all eight, in order)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS="${LFJAX_RUNS:-runs}"
steps=("$@")
[ ${#steps[@]} -gt 0 ] || steps=(1 2 3 4 5 6 7 8)
CLEAN_KEY=313372026  # lfjax.evaluation.CLEAN_TEST_KEY
for step in "${steps[@]}"; do
  echo "== step $step ($(date -u +%H:%M:%S))"
  case "$step" in
    1) python scripts/bench_solve.py --config configs/pqn.yaml --seed 0..19 --out results/pqn_solve.json --runs results/runs/pqn ;;
    2) python scripts/bench_solve.py --config configs/pqn.yaml --seed 100..107 --out results/pqn_solve_seeds100-107.json --runs "$RUNS/pqn_solve_100-107" ;;
    3) rm -rf "$RUNS/tts"
       python scripts/bench_solve.py --config configs/pqn_budget.yaml --set run.snapshot_every=2 --seed 0..4 --out "$RUNS/tts/solve.json" --runs "$RUNS/tts/pqn" ;;
    4) python scripts/time_to_solve.py --run "pqn=$RUNS/tts/pqn" --out results/time_to_solve.json --figure results/figures/time_to_solve.png ;;
    5) rm -rf results/eval_cache
       python scripts/make_figures.py --episodes 500 > /dev/null ;;
    6) python scripts/export_policy.py --headline ;;
    7) python scripts/render_blocks.py --write ;;
    8) for v in pqn robust_lr_val; do
         python scripts/evaluate.py --policy "results/runs/$v" --geometry hard --episodes 500 --key $CLEAN_KEY --out "results/clean_test/${v}_hard.json"
         python scripts/evaluate.py --policy "results/runs/$v" --geometry generalization --episodes 1000 --key $CLEAN_KEY --out "results/clean_test/${v}_generalization_1000.json"
       done
       python scripts/headline_seeds.py --run results/runs/pqn --seed 0..19 --versus results/runs/robust_lr_val --key clean \
         --out results/headline_seeds.json --table results/headline_seeds.md ;;
    *) echo "unknown step $step (1..8)" >&2; exit 2 ;;
  esac
done
