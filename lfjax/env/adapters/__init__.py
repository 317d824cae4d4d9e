"""Adapters to other RL APIs. Each is imported on first use, so `import lfjax.env` never pulls in brax:

- `BraxLeaderFollower` (`lfjax.env.adapters.brax_env`): a `brax.envs.base.Env`;
- `LeaderFollowerGymEnv` (`lfjax.env.adapters.gymnasium_env`): a `gymnasium.Env`, registered as
  `lfjax/LeaderFollower-v0` when its module is imported.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "BraxLeaderFollower": "lfjax.env.adapters.brax_env",
    "BraxPipelineState": "lfjax.env.adapters.brax_env",
    "LeaderFollowerGymEnv": "lfjax.env.adapters.gymnasium_env",
    "as_distribution": "lfjax.env.geometry",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
