"""lfjax-runtime: run an exported lfjax leader policy on a robot with numpy only (no JAX).

    from lfjax_runtime import LeaderPolicy, Mission
    policy = LeaderPolicy.load("pqn_seed0")                        # a folder written by scripts/export_policy.py
    mission = Mission.from_centres(gap_centre=(4.0, 4.0), door_centre=(8.0, 6.5))
    policy.reset()
    v, omega = policy.act(scan, (x, y, theta), (fx, fy), mission)  # every 0.1 s

    from lfjax_runtime import FollowerLaw                           # the follower's PD law (eq. 4)
    v_f, omega_f = FollowerLaw().step(follower_pose, received_leader_pose)
"""

from lfjax_runtime.follower import FollowerLaw, PathFollowerLaw
from lfjax_runtime.network import q_values
from lfjax_runtime.observation import Mission, ObservationConfig, relative_pose, resample_scan
from lfjax_runtime.policy import LaserScan, LeaderPolicy
from lfjax_runtime.shield import SafetyShield, ShieldConfig, ShieldDecision

__all__ = ["FollowerLaw", "LaserScan", "LeaderPolicy", "Mission", "ObservationConfig", "PathFollowerLaw", "SafetyShield",
           "ShieldConfig", "ShieldDecision", "q_values", "relative_pose", "resample_scan"]
__version__ = "0.1.0"
