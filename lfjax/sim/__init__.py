"""The MuJoCo proving ground: an exported leader policy driven through `lfjax_runtime` at 10 Hz in a MuJoCo
physics world built from one mission geometry, as a robot would drive it (docs/deploying.md, "The MuJoCo
proving ground").

    from lfjax.sim import EpisodeConfig, LeaderPolicy, run_episode
    result = run_episode(LeaderPolicy.load(folder), params, EpisodeConfig(dynamics="pioneer"))

Needs `mujoco` (the `sim` extra) and `lfjax_runtime` (`pip install ./runtime`; in a clone, `runtime/` is put on
the path when the package is not installed).
"""

from __future__ import annotations

from lfjax.resources import runtime_importable

runtime_importable()

from lfjax_runtime import LeaderPolicy  # noqa: E402

from lfjax.sim.episode import EpisodeConfig, EpisodeResult, mission_of, run_episode  # noqa: E402
from lfjax.sim.model import RobotClass, build_mjcf  # noqa: E402
from lfjax.sim.mujoco_world import CONTACT_KINDS, MujocoWorld  # noqa: E402

__all__ = ["CONTACT_KINDS", "EpisodeConfig", "EpisodeResult", "LeaderPolicy", "MujocoWorld", "RobotClass", "build_mjcf",
           "mission_of", "run_episode"]
