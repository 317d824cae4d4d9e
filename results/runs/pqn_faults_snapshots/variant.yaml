# How scripts/make_figures.py describes this row (its config was retired for a command-line flag):
# the run was trained from configs/pqn_faults.yaml with a policy snapshot every 2 chunks,
#   lfjax train --config pqn_faults --snapshot-every 2 --set run.name=pqn_faults_snapshots --seed ...
# and config.yaml beside this file is its record (tests/test_results_data.py checks the two agree).
# The config's own words:
# A second draw of configs/pqn_faults.yaml with a policy snapshot every 2 chunks (20 rollouts), so its row
# is scored over the last 5k episodes' snapshots as well as the final policies. The host loop writes the
# snapshots; training is the same program. results/runs/pqn_faults/ was trained at an older commit
# (46820e0, before the follower's dead-band), so this is a second 5-seed measurement, not the same bits.
config: pqn_faults
snapshot_every: 2
label: pqn_faults_snapshots (ours)
group: ours
