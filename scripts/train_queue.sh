#!/usr/bin/env bash
# Train paper-protocol variants one after another (never two at once on a small machine), resuming across
# sessions, and land each finished one in results/runs/<variant>/ with its 500-episode evaluation.
#
#   nohup scripts/train_queue.sh vanilla_dqn no_layernorm no_curriculum > queue.nohup 2>&1 &
#
# Per variant: skip it if $RESULTS_DIR/<variant>/eval_all.json exists (landed); otherwise train
# `configs/<variant>.yaml` for SEEDS into $RUNS_DIR/<variant> (with --resume if a run record is there); when every
# seed has its summary.json (the run finished), copy the policies, logs, summaries, config and run record into
# $RESULTS_DIR/<variant>/ and evaluate them (EVAL_EPISODES per geometry). Committing stays manual.
# Defaults: RUNS_DIR=/work/runs (checkpoints, 50–150 MB each), RESULTS_DIR=results/runs, SEEDS=0..2,
# EVAL_EPISODES=500.
#
# To stop at a session end: `touch $RUNS_DIR/STOP` (no new variant starts), then `pkill -TERM -f scripts/run.py`
# (the run saves a checkpoint and exits; the next call of this script on this machine resumes it).
set -uo pipefail
cd "$(dirname "$0")/.."
# The README's install makes .venv; use it unless a virtual environment is active already.
if [[ -z "${VIRTUAL_ENV:-}" && -f .venv/bin/activate ]]; then . .venv/bin/activate; fi
RUNS_DIR="${RUNS_DIR:-/work/runs}"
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

finished() {  # $1 = run dir: true when every seed wrote its summary.json
  local s
  for s in $(seed_dirs); do [[ -f "$1/$s/summary.json" ]] || return 1; done
}

land() {  # $1 = variant
  local src="$RUNS_DIR/$1" dst="$RESULTS_DIR/$1" s
  mkdir -p "$dst"
  cp "$src/config.yaml" "$src/run.json" "$dst/"
  for s in $(seed_dirs); do
    mkdir -p "$dst/$s"
    cp "$src/$s/policy.msgpack" "$src/$s/log.jsonl" "$src/$s/summary.json" "$dst/$s/"
  done
  python scripts/evaluate.py --run "$dst" --geometry all --episodes "$EVAL_EPISODES"
}

for v in "$@"; do
  if [[ -f "$RESULTS_DIR/$v/eval_all.json" ]]; then say "$v: landed already, skipped"; continue; fi
  if [[ -f "$RUNS_DIR/STOP" ]]; then say "STOP present: not starting $v"; exit 0; fi
  out="$RUNS_DIR/$v"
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
