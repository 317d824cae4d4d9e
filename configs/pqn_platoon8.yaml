# One leader for every platoon size: configs/pqn.yaml with eight follower slots of which each episode draws
# 1..8 (env.variable_platoon, channel.platoon_size), every follower on the leader's received path (topology
# leader) under the leader–predecessor cooperative law (follower_law: cacc), the last present follower in the
# observation (first_and_last, 40 per frame), success only once every robot is past the door, and each
# episode's channel drawn afresh: delays 2..4 steps, loss 0–30% in Gilbert–Elliott bursts of mean 1–8 messages.
# Twice the default budget (6M env steps): the task is larger.
inherit: pqn_budget.yaml
run:
  name: platoon8
  label: platoon8 (ours)
  group: ours
pqn:
  total_env_steps: 6000000
env:
  num_followers: 8
  follower_topology: leader
  follower_law: cacc
  success_mode: platoon
  follower_obs: first_and_last
  bursts: true
  variable_platoon: true
channel:
  randomise: true
  delay_min: [2, 4]
  delay_max: [4, 4]
  packet_loss: [0.0, 0.3]
  burst_length: [1.0, 8.0]
  platoon_size: [1, 8]
