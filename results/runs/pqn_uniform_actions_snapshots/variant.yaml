# How scripts/make_figures.py describes this row (its config was retired for a command-line flag):
# the run was trained from configs/pqn_uniform_actions.yaml with a policy snapshot every 2 chunks,
#   lfjax train --config pqn_uniform_actions --snapshot-every 2 --set run.name=pqn_uniform_actions_snapshots --seed ...
# and config.yaml beside this file is its record (tests/test_results_data.py checks the two agree).
# The config's own words:
# A second draw of configs/pqn_uniform_actions.yaml with a policy snapshot every 2 chunks (20 rollouts), so its row
# is scored over the last 5k episodes' snapshots as well as the final policies. The host loop writes the
# snapshots; training is the same program. results/runs/pqn_uniform_actions/ was trained on another machine, so
# this is a second 5-seed measurement on the AMD machine, not the same bits.
config: pqn_uniform_actions
snapshot_every: 2
label: pqn_uniform_actions_snapshots (PQN)
group: PQN
