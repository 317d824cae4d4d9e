# A second draw of configs/pqn_no_stacking.yaml with a policy snapshot every 2 chunks (20 rollouts), so its row
# is scored over the last 5k episodes' snapshots as well as the final policies. The host loop writes the
# snapshots; training is the same program. results/runs/pqn_no_stacking/ was trained on another machine, so
# this is a second 5-seed measurement on the AMD machine, not the same bits.
inherit: pqn_no_stacking.yaml
run:
  name: pqn_no_stacking_snapshots
  label: pqn_no_stacking_snapshots (PQN)
  group: PQN
  snapshot_every: 2
