# Attempt 4 at the fault-robust leader: attempt 3 (configs/pqn_faults_ramp.yaml) with twice
# the budget and a ramp twice as long. Why: in attempt 3 one seed of three collapsed while the fault ceilings
# were still rising and then had too little of the decaying learning rate left to recover (71% training
# success at the end); here the faults grow over the first 12,000 episodes (again ≈ 40% of the budget) and
# the learning rate decays over 6M env steps instead of 3M.
inherit: pqn_faults_ramp.yaml
run:
  name: pqn_faults_ramp_long
  label: pqn_faults_ramp_long (ours)
  group: ours
curriculum:
  fault_ramp_episodes: 12000
pqn:
  total_env_steps: 6000000
