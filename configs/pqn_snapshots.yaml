# configs/pqn.yaml with a policy snapshot every 2 chunks (20 rollouts, 164k env steps), for the time-to-solve
# curve (scripts/time_to_solve.py). Training is the same program: the same bits as configs/pqn.yaml.
inherit: pqn.yaml
run:
  name: pqn_snapshots
  label: pqn_snapshots (PQN)
  group: PQN
  snapshot_every: 2
