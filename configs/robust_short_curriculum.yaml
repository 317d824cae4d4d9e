# FIRST ATTEMPT at our generalization variant — it failed: the switch from the phase-1 geometry
# to randomized geometry diverged (Q 40 → 270, success 54% → 0%; logs in results/attempts/robust_short_curriculum/,
# stopped at chunk 48). Superseded by configs/robust.yaml. What it changed against the paper protocol:
# - uniform replay: PER with the paper's β 0.4 → 1 inflates Q and collapses the policy here
#   (results/diagnostics/README.md); world.md §13's reference learner reached 81.5% with uniform replay;
# - a short curriculum (phase 1 for 1k episodes, phase 2 ramps to full randomization by 3k): most of the
#   training happens on randomized Hard-width geometry, where world.md §13 says the work is (the 1.0 door);
# - 20k episodes with ε decayed over the first 5k.
inherit: paper.yaml
run:
  name: robust_short_curriculum
episodes: 20000
curriculum:
  phase1_end: 1000
  phase2_end: 3000
replay:
  prioritized: false
exploration:
  eps_decay_episodes: 5000
