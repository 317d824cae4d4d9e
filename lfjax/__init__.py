"""lfjax: leader–follower narrow-passage navigation (Dueling DDQN + PER + frame stacking + curriculum) in JAX."""

from lfjax.evaluate import evaluate
from lfjax.policy import Policy, load_policy

__all__ = ["Policy", "evaluate", "load_policy"]
__version__ = "0.1.0"
