# A diagnostic row: separates PER's bias from step size. Full exactly (PER, β annealed 0.4 → 1, the curriculum),
# with Adam's learning rate at a quarter of the paper's (1.25e-4 instead of 5e-4), as Schaul et al. ran PER
# against their uniform baseline. A policy snapshot every 10 chunks (≈ 600 episodes) for scoring the last 5k
# episodes' snapshots, not only the final policy.
inherit: paper.yaml
run:
  name: full_lr_quarter
  label: full_lr_quarter (diagnostic)
  group: paper protocol
  snapshot_every: 10
agent:
  lr: 1.25e-4
