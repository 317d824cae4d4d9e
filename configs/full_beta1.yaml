# Full with PER's importance-sampling correction at full strength from the start (β = 1 throughout instead of
# 0.4 → 1.0). The experiment that tests our explanation of the Full row's Q inflation (README, "PER with the
# paper's β schedule …"); everything else is the paper protocol.
inherit: paper.yaml
run:
  name: full_beta1
  label: full_beta1 (diagnostic)
  group: paper protocol
  snapshot_every: 10
# A policy snapshot every 10 chunks (≈ 600 episodes), for scoring the last 5k episodes'
# snapshots; snapshots change no training bit. Seeds 0–2 were trained before this line, seeds 3–7 with it
# (seeds 5–7 were added so that five seeds have snapshots; results/runs/full_beta1/README.md).
replay:
  beta_start: 1.0
