# A second draw of configs/pqn_no_layernorm.yaml with a policy snapshot every 2 chunks (20 rollouts), so its row
# is scored over the last 5k episodes' snapshots as well as the final policies. The host loop writes the
# snapshots; training is the same program. results/runs/pqn_no_layernorm/ was trained on another machine, so
# this is a second 5-seed measurement on the AMD machine, not the same bits.
inherit: pqn_no_layernorm.yaml
run:
  name: pqn_no_layernorm_snapshots
  label: pqn_no_layernorm_snapshots (PQN)
  group: PQN
  snapshot_every: 2
