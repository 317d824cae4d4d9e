# The platoon leader for the followers that see (world.md §17): configs/pqn_platoon8.yaml with every follower
# under `dcacc` (the leader's and the predecessor's messages fused with its own measurement of its predecessor,
# ACC on that measurement once the leader's messages go stale, the unfolding hold), validated inside training
# over the training channel's draws (platoon sizes 1..8, delays 2..4, loss 0–30% in bursts of 1–8): every 4th
# chunk once the ε-greedy success reaches 0.5, 256 episodes per geometry; the best validated parameters are
# kept (a platoon leader is not stopped: no seed reaches 99.6% on fresh geometries with eight followers).
inherit: pqn_platoon8.yaml
run:
  name: platoon8_dcacc
  label: platoon8, dcacc followers (ours)
  validate_every: 4
  validate_episodes: 256
  validate_min_success: 0.5
env:
  follower_law: dcacc
