# The platoon-aware leader: configs/pqn.yaml with three followers, the observation extended by
# the last follower (follower_obs: first_and_last, 40 per frame), success only when every robot has passed the
# door (success_mode: platoon), and each follower link's channel drawn afresh per episode: delays uniform in
# [delay_min, delay_max] with delay_min in 2..4 and delay_max in 4..4, packet loss uniform in [0, 0.3].
inherit: pqn_budget.yaml
run:
  name: pqn_platoon
  label: pqn_platoon (ours)
  group: ours
env:
  num_followers: 3
  follower_topology: predecessor  # as trained: the defaults for N > 1 are now leader and dcacc
  follower_law: pd
  follower_obs: first_and_last
  success_mode: platoon
channel:
  randomise: true
  delay_min: [2, 4]
  delay_max: [4, 4]
  packet_loss: [0.0, 0.3]
