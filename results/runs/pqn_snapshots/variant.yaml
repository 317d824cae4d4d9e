# How scripts/make_figures.py describes this row (its config was retired for a command-line flag):
# the run was trained from configs/pqn.yaml with a policy snapshot every 2 chunks,
#   lfjax train --config pqn --snapshot-every 2 --set run.name=pqn_snapshots --seed ...
# when that file held what configs/pqn_budget.yaml holds now (before validation inside training), so it names
# that config: the same program, the same bits.
# and config.yaml beside this file is its record (tests/test_results_data.py checks the two agree).
# The config's own words:
# configs/pqn.yaml with a policy snapshot every 2 chunks (20 rollouts, 164k env steps), for the time-to-solve
# curve (scripts/time_to_solve.py). Training is the same program: the same bits as configs/pqn.yaml.
config: pqn_budget
snapshot_every: 2
label: pqn_snapshots (PQN)
group: PQN
