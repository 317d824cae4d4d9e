# Full with target_mode: goal — the literal reading of the paper (world.md §7): no milestone guidance.
inherit: paper.yaml
run:
  name: full_goal_target
  label: full_goal_target
  group: paper protocol
env:
  target_mode: goal
