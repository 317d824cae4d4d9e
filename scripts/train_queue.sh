#!/usr/bin/env bash
# Train paper-protocol variants one after another (never two at once on a small machine), resuming a run that
# was stopped, and land each finished one in results/runs/<variant>/ with its 500-episode evaluation.
#
#   nohup scripts/train_queue.sh vanilla_dqn no_layernorm no_curriculum > queue.nohup 2>&1 &
#
# Per variant: skip it if every seed of SEEDS is landed in $RESULTS_DIR/<variant>/ (its summary.json is there
# and eval_all.json scores it); otherwise train `configs/<variant>.yaml` for SEEDS into $RUNS_DIR/<variant>/seeds<lo>-<hi>
# (with --resume if a run record is there); when every seed has its summary.json (the run finished), copy the
# policies, logs, summaries, config and run record into $RESULTS_DIR/<variant>/ and evaluate every seed landed
# there (EVAL_EPISODES per geometry). A later leg of more seeds (SEEDS=3..4 after 0..2) lands beside the earlier
# ones, its config and run record as config_seeds3-4.yaml and run_seeds3-4.json. Committing stays manual.
# Defaults: RUNS_DIR=${LFJAX_RUNS:-runs} (the project's folder for runs outside git: $LFJAX_RUNS if set, else runs/
# in the repository root, which git ignores; a relative path is taken from the repository root; created if
# missing; checkpoints of 50–150 MB each), RESULTS_DIR=results/runs, SEEDS=0..2, EVAL_EPISODES=500.
#
# To stop the queue: `touch $RUNS_DIR/STOP` (no new variant starts), then `pkill -TERM -f scripts/run.py`
# (the run saves a checkpoint and exits; the next call of this script on this machine resumes it).
set -uo pipefail
cd "$(dirname "$0")/.."
# The README's install makes .venv; use it unless a virtual environment is active already.
if [[ -z "${VIRTUAL_ENV:-}" && -f .venv/bin/activate ]]; then . .venv/bin/activate; fi
RUNS_DIR="${RUNS_DIR:-${LFJAX_RUNS:-runs}}"
RESULTS_DIR="${RESULTS_DIR:-results/runs}"
SEEDS="${SEEDS:-0..2}"
EVAL_EPISODES="${EVAL_EPISODES:-500}"
LOG="$RUNS_DIR/queue.log"
mkdir -p "$RUNS_DIR"
say() { echo "$(date -u '+%F %T') $*" | tee -a "$LOG"; }

seed_dirs() {  # the seed<k> folders a finished run must hold, from SEEDS like 0..2
  local lo="${SEEDS%..*}" hi="${SEEDS#*..}"
  for ((k = lo; k <= hi; k++)); do echo "seed$k"; done
}

LEG="seeds${SEEDS%..*}-${SEEDS#*..}"  # this leg's run folder under $RUNS_DIR/<variant>/

finished() {  # $1 = run dir: true when every seed wrote its summary.json
  local s
  for s in $(seed_dirs); do [[ -f "$1/$s/summary.json" ]] || return 1; done
}

landed() {  # $1 = variant: true when every seed of SEEDS is landed and in its evaluation
  local d="$RESULTS_DIR/$1"
  finished "$d" && [[ -f "$d/eval_all.json" ]] && python -c '
import json, sys
results = json.load(open(sys.argv[1]))["results"]
sys.exit(0 if all(s in results for s in sys.argv[2:]) else 1)' "$d/eval_all.json" $(seed_dirs)
}

land() {  # $1 = variant
  local src="$RUNS_DIR/$1/$LEG" dst="$RESULTS_DIR/$1" s tag=""
  mkdir -p "$dst"
  # an earlier leg's record stays run.json; this leg's goes beside it
  [[ -f "$dst/run.json" ]] && ! cmp -s "$src/run.json" "$dst/run.json" && tag="_$LEG"
  cp "$src/config.yaml" "$dst/config$tag.yaml"
  cp "$src/run.json" "$dst/run$tag.json"
  for s in $(seed_dirs); do
    mkdir -p "$dst/$s"
    cp "$src/$s/policy.msgpack" "$src/$s"/log.jsonl* "$src/$s/summary.json" "$dst/$s/"
  done
  python scripts/evaluate.py --run "$dst" --geometry all --episodes "$EVAL_EPISODES"
}

for v in "$@"; do
  if landed "$v"; then say "$v ($LEG): landed already, skipped"; continue; fi
  if [[ -f "$RUNS_DIR/STOP" ]]; then say "STOP present: not starting $v"; exit 0; fi
  out="$RUNS_DIR/$v/$LEG"
  if ! finished "$out"; then
    resume=()
    [[ -f "$out/run.json" ]] && resume=(--resume)
    say "$v: training (${resume[*]:-fresh}) at $(git rev-parse --short HEAD)"
    python scripts/run.py --config "configs/$v.yaml" --seed "$SEEDS" --out "$out" --no-progress --eval-episodes 0 "${resume[@]}" \
      >> "$RUNS_DIR/$v.out" 2>&1 || { say "$v: run.py failed (rc $?), see $RUNS_DIR/$v.out"; exit 1; }
    finished "$out" || { say "$v: interrupted (checkpoint saved)"; exit 0; }
  fi
  say "$v: finished, landing"
  land "$v" >> "$RUNS_DIR/$v.out" 2>&1 || { say "$v: landing failed, see $RUNS_DIR/$v.out"; exit 1; }
  say "$v: landed in $RESULTS_DIR/$v"
done
say "queue done"
