"""The learner protocol every training algorithm implements, and `make_learner(config)`.

A learner is built from one `TrainConfig` and is pure: the host loop (`lfjax.experiment`) only ever calls
`init` once, then `chunk` again and again, with logs, checkpoints and resume in between, the same for every
algorithm. Adding an algorithm means one module implementing this protocol, an entry in `make_learner`,
and a config.

Its carry is a pytree with, at least:
    train.params, train.updates   online network parameters; gradient steps so far
    env_state                     an `EpisodeStatsState` (episode count, success ring)
    env_steps, finished           [] int32 transitions collected; [] bool budget reached (then it stands still)
and `chunk`'s metrics include `EPISODE_METRICS`, `live_steps`, `loss`, `q_abs_max`, `epsilon`, `phase`,
`success_window`, `finished`, the learner's `budget_metric` and `formation_log`'s `spacing_rmse` [N]
(`string_gain_max` with N > 1).
"""

from __future__ import annotations

from typing import Any, Protocol

import jax

from lfjax.agent.networks import QNetwork
from lfjax.config import TrainConfig


class Learner(Protocol):
    config: TrainConfig
    network: QNetwork  # what the saved policy evaluates
    budget_metric: str  # the chunk metric ("episodes", "env_steps") that counts progress towards `budget`

    @property
    def budget(self) -> int: ...

    def init(self, key: jax.Array) -> Any: ...

    def chunk(self, carry: Any) -> tuple[Any, dict]: ...


def make_learner(config: TrainConfig) -> Learner:
    """The learner `config.algorithm` names."""
    if config.algorithm == "pqn":
        from lfjax.agent.pqn import PQNLearner

        return PQNLearner(config)
    from lfjax.train import Learner as DQNLearner

    return DQNLearner(config)


def make_train(config: TrainConfig):
    """`train(key) -> carry`: a pure function that trains one seed to its budget, for any learner.

    `jax.jit(jax.vmap(train))(keys)` trains several seeds in one program; the host loop in
    `lfjax.experiment` runs the same `chunk` with checkpoints in between.
    """
    learner = make_learner(config)

    def train(key: jax.Array) -> Any:
        carry = learner.init(key)
        return jax.lax.while_loop(lambda c: ~c.finished, lambda c: learner.chunk(c)[0], carry)

    return train


__all__ = ["Learner", "make_learner", "make_train"]
