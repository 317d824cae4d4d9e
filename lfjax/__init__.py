"""lfjax: leader–follower narrow-passage navigation in JAX. The default learner is PQN, validated inside training
(`configs/pqn.yaml`); the paper's Dueling DDQN + PER + frame stacking + curriculum is `configs/paper.yaml`."""

from lfjax.evaluation import evaluate
from lfjax.policy import Policy, load_policy

GYM_ENV_ID = "lfjax/LeaderFollower-v0"


def _register_gymnasium() -> None:
    """Make `gymnasium.make("lfjax/LeaderFollower-v0")` work after `import lfjax` (the adapter module itself is
    imported only when the env is made)."""
    try:
        import gymnasium
    except ImportError:  # gymnasium is a dependency, but the core never needs it
        return
    if GYM_ENV_ID not in gymnasium.registry:
        gymnasium.register(id=GYM_ENV_ID, entry_point="lfjax.env.adapters.gymnasium_env:LeaderFollowerGymEnv",
                           nondeterministic=False)


_register_gymnasium()

__all__ = ["Policy", "evaluate", "load_policy"]
__version__ = "0.1.0"
