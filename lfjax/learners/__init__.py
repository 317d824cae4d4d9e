"""The learners side by side, and the registry that names them.

    lfjax/learners/base.py   what every learner shares (env stack, network, next episode's world, init,
                             ε-greedy, chunk metrics)
    lfjax/learners/dqn.py    `algorithm: dqn`, the paper's Dueling Double DQN + PER
    lfjax/learners/pqn.py    `algorithm: pqn`, parallel Q(λ)

A learner is built from one `TrainConfig` and is pure: the host loop (`lfjax.experiment`) only ever calls
`init` once, then `chunk` again and again, with logs, checkpoints and resume in between, the same for every
algorithm. Adding an algorithm is one module (a `LearnerBase` subclass implementing this protocol), one
entry in `REGISTRY` (or `register(name, cls)` from outside the package) and one config naming it in
`algorithm:`. A learner whose policy is a greedy `QNetwork` is saved, exported and evaluated like the others.

Its carry is a pytree with, at least:
    train.params, train.updates   online network parameters; gradient steps so far
    env_state                     an `EpisodeStatsState` (episode count, success ring)
    env_steps, finished           [] int32 transitions collected; [] bool budget reached (then it stands still)
and `chunk`'s metrics include `EPISODE_METRICS`, `live_steps`, `loss`, `q_abs_max`, `epsilon`, `phase`,
`success_window`, `finished`, the learner's `budget_metric` and `formation_log`'s `spacing_rmse` [N]
(`string_gain_max` with N > 1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import jax

from lfjax.learners.dqn import DQNLearner
from lfjax.learners.networks import QNetwork
from lfjax.learners.pqn import PQNLearner
from lfjax.validation import fail

if TYPE_CHECKING:
    from lfjax.config import TrainConfig


class Learner(Protocol):
    config: TrainConfig
    network: QNetwork  # what the saved policy evaluates
    budget_metric: str  # the chunk metric ("episodes", "env_steps") that counts progress towards `budget`

    @property
    def budget(self) -> int: ...

    def init(self, key: jax.Array) -> Any: ...

    def chunk(self, carry: Any) -> tuple[Any, dict]: ...


REGISTRY: dict[str, type] = {"dqn": DQNLearner, "pqn": PQNLearner}  # `algorithm:` → learner class


def register(name: str, cls: type) -> None:
    """Add a learner under `name` (then `algorithm: <name>` builds it); a name already taken is refused."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"a learner's name must be an identifier, got {name!r}")
    if name in REGISTRY and REGISTRY[name] is not cls:
        raise ValueError(f"learner {name!r} is already registered ({REGISTRY[name].__name__})")
    REGISTRY[name] = cls


def make_learner(config: TrainConfig) -> Learner:
    """The learner `config.algorithm` names."""
    return REGISTRY[config.algorithm](config)


def validate_learner(config: TrainConfig) -> None:
    """`algorithm` names a registered learner, and that learner's own fields are valid (its `validate`).
    `TrainConfig` calls this after `lfjax.validation.validate`, before anything is compiled or written."""
    if config.algorithm not in REGISTRY:
        fail("algorithm", f"one of {sorted(REGISTRY)}", config.algorithm)
    getattr(REGISTRY[config.algorithm], "validate", lambda _: None)(config)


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


__all__ = ["REGISTRY", "DQNLearner", "Learner", "PQNLearner", "make_learner", "make_train", "register",
           "validate_learner"]
