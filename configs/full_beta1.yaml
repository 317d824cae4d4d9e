# Full with PER's importance-sampling correction at full strength from the start (β = 1 throughout instead of
# 0.4 → 1.0). The experiment that tests our explanation of the Full row's Q inflation (README, "PER with the
# paper's β schedule …"); everything else is the paper protocol.
inherit: paper.yaml
name: full_beta1
replay:
  beta_start: 1.0
