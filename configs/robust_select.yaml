# Attempt 4 at our generalization variant: configs/robust_huber.yaml, trained identically, plus a
# policy snapshot every 5 chunks (≈ 350 episodes). Why: in attempts 2 and 3 single seeds reached high training
# success and then collapsed late (Q above any reachable return); the final policy is then the worst one to
# keep. `scripts/select_policy.py` picks each seed's snapshot by validation (Hard + Generalization, 200
# episodes each, the validation key, never the test key) into its own variant folder.
inherit: robust_huber.yaml
run:
  name: robust_select
  label: robust_select (ours)
  group: ours
  snapshot_every: 5
