# No PER: uniform replay.
inherit: paper.yaml
run:
  name: no_per
  label: no_per
  group: paper protocol
  snapshot_every: 10
# A policy snapshot every 10 chunks (≈ 600 episodes), for scoring the last 5k episodes'
# snapshots; snapshots change no training bit. Seeds 0–2 were trained before this line, seeds 3–7 with it
# (seeds 5–7 were added so that five seeds have snapshots; results/runs/no_per/README.md).
replay:
  prioritized: false
