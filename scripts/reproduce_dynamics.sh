#!/usr/bin/env bash
# Every number of docs/deploying.md's robot-dynamics sections, regenerated from today's code in one command
# (≈ 45 min on 2 cores; step 1 is a timing, nothing else should run meanwhile):
#   1. the dynamics-robust leader, seeds 0..2 each alone  → results/pqn_dynamics_solve.json, results/runs/pqn_dynamics/
#   2. exported for the runtime                           → results/exported/ (not committed)
#   3. the JAX world under each robot class, clean key    → results/dynamics/
#   4. the MuJoCo proving ground: reproduction, transfer of the headline and dynamics-robust policies across
#      robot classes, with and without the shield, with and without LiDAR faults → results/sim2sim/;
#      the ROS 2 nodes fuzzed with the new exports among their policies → results/fuzz_nodes.json
# Usage: scripts/reproduce_dynamics.sh [STEP ...]   (default: all four, in order)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=("$@")
[ ${#steps[@]} -gt 0 ] || steps=(1 2 3 4)
CLEAN_KEY=313372026  # lfjax.evaluation.CLEAN_TEST_KEY
SIM="python scripts/sim2sim.py --geometry generalization"
for step in "${steps[@]}"; do
  echo "== step $step ($(date -u +%H:%M:%S))"
  case "$step" in
    1) python scripts/bench_solve.py --config configs/pqn_dynamics.yaml --seed 0..2 --out results/pqn_dynamics_solve.json --runs results/runs/pqn_dynamics ;;
    2) python scripts/export_policy.py --headline ;;
    3) for d in none pioneer sluggish; do  # none: exact (v, ω), the nominal world
         flag=""; [ $d = none ] || flag="--dynamics $d"
         for g in hard generalization; do
           python scripts/evaluate.py --policy results/runs/pqn_dynamics --geometry $g --episodes 500 --key $CLEAN_KEY $flag --out results/dynamics/pqn_dynamics_${d}_$g.json
           python scripts/evaluate.py --policy results/runs/pqn --seed 0..2 --geometry $g --episodes 500 --key $CLEAN_KEY $flag --out results/dynamics/pqn_${d}_$g.json
           python scripts/evaluate.py --policy results/runs/robust_lr_val --geometry $g --episodes 500 --key $CLEAN_KEY $flag --out results/dynamics/robust_lr_val_${d}_$g.json
         done
       done ;;
    4) for p in pqn_seed0 robust_lr_val_seed0; do
         python scripts/sim2sim.py --reproduce --policy results/exported/$p --episodes 20 --out results/sim2sim/reproduction_$p.json
         for d in ideal pioneer sluggish; do
           $SIM --policy results/exported/$p --dynamics $d --episodes 50 --jax --out results/sim2sim/${p}_$d.json
           $SIM --policy results/exported/$p --dynamics $d --episodes 50 --shield --out results/sim2sim/${p}_${d}_shield.json
         done
       done
       for k in 0 1 2; do
         p=pqn_dynamics_seed$k
         for d in ideal pioneer sluggish; do
           $SIM --policy results/exported/$p --dynamics $d --episodes 200 --out results/sim2sim/${p}_$d.json
         done
         $SIM --policy results/exported/$p --dynamics sluggish --episodes 200 --shield --out results/sim2sim/${p}_sluggish_shield.json
         $SIM --policy results/exported/$p --dynamics sluggish --episodes 200 --follower-law path --out results/sim2sim/${p}_sluggish_path.json
         for s in "" "--shield"; do  # the fault model's LiDAR half: noise σ 0.05 m, 20% of rays dropped (0 or +inf)
           $SIM --policy results/exported/$p --dynamics sluggish --episodes 200 --lidar-noise 0.05 --beam-dropout 0.2 $s \
             --out results/sim2sim/${p}_sluggish_faults${s:+_shield}.json
         done
       done
       python scripts/sim2sim.py --policy results/exported/pqn_seed0 --dynamics pioneer --episodes 1 \
         --video docs/figures/sim2sim_pioneer.gif --out results/sim2sim/video_pqn_seed0_pioneer.json
       python scripts/sim2sim.py --policy results/exported/pqn_dynamics_seed0 --dynamics sluggish --episodes 1 \
         --video docs/figures/sim2sim_sluggish.gif --out results/sim2sim/video_pqn_dynamics_seed0_sluggish.json
       python scripts/fuzz_nodes.py --examples 100000 --out results/fuzz_nodes.json ;;  # its leaders include pqn_dynamics_seed0
    *) echo "unknown step $step (1..4)" >&2; exit 2 ;;
  esac
done
