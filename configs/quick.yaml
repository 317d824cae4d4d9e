# The DQN's small run (`python scripts/run.py --config configs/quick.yaml`; the README default before PQN):
# the full architecture on the phase-1 geometry
# (gap 3.0, door 2.0, d_coll 0.35, start jitter only), 3,000 episodes, ε decayed over the first 1,500, and
# PER with full importance-sampling correction (β = 1 throughout): with the paper's β = 0.4 → 1 this short
# run rises to 28% success by episode 280 and then collapses as Q inflates (see README, "PER and β").
# About 10 minutes on 2 CPU cores. It shows the learner learning; it is not the paper protocol.
inherit: paper.yaml
run:
  name: quick
episodes: 3000
curriculum:
  phase1_end: 3000
  phase2_end: 3000
exploration:
  eps_decay_episodes: 1500
replay:
  beta_start: 1.0
