# Vanilla DQN baseline (world.md §11): single frame, uniform replay, no dueling, no double-Q, hard target copy
# every 1,000 updates, same actions, same curriculum.
inherit: paper.yaml
run:
  name: vanilla_dqn
  label: vanilla_dqn
  group: paper protocol
frame_stack: 1
agent:
  dueling: false
  double_q: false
  target_update: hard
  hard_update_every: 1000
replay:
  prioritized: false
