# OUR variant, not the paper's: aimed at generalization under full randomization (issue 4 §4). The "full"
# rows stay the paper's protocol; this one changes three things the evidence points at:
# - uniform replay: PER with the paper's β 0.4 → 1 inflates Q and collapses the policy here
#   (results/diagnostics/README.md); SPEC §9's reference learner reached 81.5% with uniform replay;
# - a short curriculum (phase 1 for 1k episodes, phase 2 ramps to full randomization by 3k): most of the
#   training happens on randomized Hard-width geometry, where SPEC §9 says the work is (the 1.0 door);
# - 20k episodes with ε decayed over the first 5k.
inherit: paper.yaml
name: robust
episodes: 20000
curriculum:
  phase1_end: 1000
  phase2_end: 3000
replay:
  prioritized: false
exploration:
  eps_decay_episodes: 5000
