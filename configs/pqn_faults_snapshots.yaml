# A second draw of configs/pqn_faults.yaml with a policy snapshot every 2 chunks (20 rollouts), so its row
# is scored over the last 5k episodes' snapshots as well as the final policies. The host loop writes the
# snapshots; training is the same program. results/runs/pqn_faults/ was trained at an older commit
# (46820e0, before the follower's dead-band), so this is a second 5-seed measurement, not the same bits.
inherit: pqn_faults.yaml
run:
  name: pqn_faults_snapshots
  label: pqn_faults_snapshots (ours)
  group: ours
  snapshot_every: 2
