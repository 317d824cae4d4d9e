# A second draw of Full: Full exactly (the paper protocol), retrained with a policy snapshot every 10 chunks (≈ 600
# episodes), so its row can be scored over its last 5k episodes' snapshots as well as its final policies.
# Snapshots are written from the host loop only: the training program is Full's. results/runs/full/ was
# trained on another machine, so this is a second 5-seed measurement of Full, not the same bits.
inherit: full.yaml
run:
  name: full_snapshots
  label: full_snapshots
  group: paper protocol
  snapshot_every: 10
