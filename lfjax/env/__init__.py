"""The leader–follower world as a pure-JAX environment."""

from lfjax.env import actions, curriculum, geometry, lidar
from lfjax.env.config import EnvConfig
from lfjax.env.curriculum import CurriculumConfig
from lfjax.env.env import EnvState, LeaderFollowerEnv
from lfjax.env.geometry import EnvParams, GeometryDistribution, eval_params, fixed_geometry
from lfjax.env.outcome import OUTCOMES
from lfjax.env.reward import RewardConfig
from lfjax.env.wrappers import AutoReset, FrameStack, VmapEnv

__all__ = [
    "OUTCOMES", "AutoReset", "CurriculumConfig", "EnvConfig", "EnvParams", "EnvState", "FrameStack",
    "GeometryDistribution", "LeaderFollowerEnv", "RewardConfig", "VmapEnv", "actions", "curriculum",
    "eval_params", "fixed_geometry", "geometry", "lidar",
]
