# No Dueling with PER's β = 1 throughout (instead of 0.4 → 1.0): the diagnostic that compares the plain Q head
# with the dueling head (full_beta1) once the β schedule, which breaks both Full and No Dueling here, is out of
# the way (README, "No Dueling, Hard 27.0% vs 71.2%"). Everything else is the paper protocol.
inherit: paper.yaml
run:
  name: no_dueling_beta1
  label: no_dueling_beta1 (diagnostic)
  group: paper protocol
  snapshot_every: 10
# A policy snapshot every 10 chunks (≈ 600 episodes), so the row is scored over its last 5k episodes' snapshots
# as well as its final policies; snapshots change no training bit.
agent:
  dueling: false
replay:
  beta_start: 1.0
