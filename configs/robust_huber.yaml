# Attempt 3 at our generalization variant: configs/robust.yaml with Huber δ = 100 instead of 1.
# Why: this world's rewards are unclipped (−100 collision, +100 success, +10/+20 checkpoints). With δ = 1
# every TD error beyond ±1 pulls with the same unit force, so the regression tracks the *median* target —
# and a collision that follows a state only now and then never moves the median. Q then values the near-door
# states as if they never crashed (world.md §13: every failure of the reference is a LiDAR-margin collision at the
# door), and optimism feeds on itself through the bootstrap (robust seed 2: Q 130 while returns were −84).
# δ = 100 keeps the squared loss for every TD error this world can produce (≈ the mean), and Adam's
# per-parameter scaling with the global-norm clip keeps the step size in check. Nothing else changes.
inherit: robust.yaml
run:
  name: robust_huber
  label: robust_huber (ours)
  group: ours
agent:
  huber_delta: 100.0
