# OUR variant, not the paper's: aimed at generalization under full randomization. The "full"
# rows stay the paper's protocol. What the evidence points at, and what this changes:
# - uniform replay: PER with the paper's β 0.4 → 1 inflates Q and collapses the policy here
#   (results/diagnostics/README.md; the Full run);
# - no curriculum: every episode under phase-3 conditions (gap 2.0, door 1.0, d_coll 0.50, full
#   randomization). A short phase-1 → phase-3 curriculum diverged at the switch (Q 40 → 270 while success fell
#   from 54% to 0%: results/attempts/robust_short_curriculum/); training on phase 3 from the start did not
#   (configs/phase3_uniform.yaml: 82% training success by episode 2.9k, Q ≈ 90, as world.md §13's reference);
# - 20k episodes, ε decayed over the first 2k.
inherit: paper.yaml
run:
  name: robust
  label: robust (ours)
  group: ours
episodes: 20000
curriculum:
  enabled: false
replay:
  prioritized: false
exploration:
  eps_decay_episodes: 2000
