# world.md §13's reference learner, replicated: the paper's network and update, uniform replay, no curriculum
# (every episode under phase-3 conditions: gap 2.0, door 1.0, d_coll 0.50, full randomisation), ~9k episodes.
# The reference reached 70–86% training success from episode ~2,700 and 81.5% greedy on 200 randomized
# geometries. A diagnostic for our learner, not a paper row. ε decays over 2k episodes (the reference's
# schedule is not given; its training success at ~2.7k implies a short one).
inherit: paper.yaml
run:
  name: phase3_uniform
episodes: 9000
curriculum:
  enabled: false
replay:
  prioritized: false
exploration:
  eps_decay_episodes: 2000
