"""The learners side by side: the registry, and a third learner written here (uniform random actions, no
updates) that the host loop trains, checkpoints, saves and the evaluator scores without any change to lfjax:
a new algorithm is one module, one registry entry and one config."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import pytest
from flax import struct

import lfjax
from lfjax.config import load_config
from lfjax.env.wrappers import EpisodeStatsState
from lfjax.experiment import run_experiment
from lfjax.learners import REGISTRY, DQNLearner, PQNLearner, make_learner, register
from lfjax.learners.base import LearnerBase, reward_sums
from lfjax.monitor import read_log


@struct.dataclass
class RandomTrain:
    params: dict
    updates: jax.Array  # [] int32, always 0


@struct.dataclass
class RandomCarry:
    train: RandomTrain
    env_state: EpisodeStatsState
    key: jax.Array
    env_steps: jax.Array  # [] int32
    finished: jax.Array  # [] bool

    episodes = property(lambda self: self.env_state.episodes)


class RandomLearner(LearnerBase):
    """Uniform random actions for `episodes` episodes; the saved policy is the untrained network."""

    budget_metric = "episodes"

    @property
    def budget(self) -> int:
        return self.config.episodes

    def init(self, key: jax.Array) -> RandomCarry:
        params, env_state, key = self.init_common(key)
        zero = jnp.zeros((), jnp.int32)
        return RandomCarry(RandomTrain(params, zero), env_state, key, zero, jnp.zeros((), bool))

    def step(self, c: RandomCarry, _) -> tuple[RandomCarry, dict]:
        key, k_act, k_env = jax.random.split(c.key, 3)
        action = jax.random.randint(k_act, (self.config.num_envs,), 0, self.config.env.num_actions)
        nxt = jax.lax.cond(c.finished, lambda s: s,
                           lambda s: self.env.step(k_env, s, action, self.distribution(c.episodes)), c.env_state)
        live = ~c.finished
        sums = {k: jnp.where(live, v, 0) for k, v in {**nxt.step_sums, **reward_sums(nxt.info)}.items()}
        new = RandomCarry(c.train, nxt, jnp.where(live, key, c.key), c.env_steps + live * self.config.num_envs,
                          c.finished | (nxt.episodes >= self.config.episodes))
        return new, {**sums, "live_steps": live.astype(jnp.int32)}

    def chunk(self, c: RandomCarry) -> tuple[RandomCarry, dict]:
        c, m = jax.lax.scan(self.step, c, None, length=self.config.run.chunk_steps)
        zero = jnp.zeros((), jnp.float32)
        out = self.episode_summary(m)
        out.update(self.progress_summary(c, c.episodes), loss=zero, q_abs_max=zero, epsilon=jnp.float32(1.0))
        return c, out


@pytest.fixture
def random_learner():
    register("random", RandomLearner)
    yield RandomLearner
    REGISTRY.pop("random")


def test_registry_names_both_learners():
    assert REGISTRY["dqn"] is DQNLearner and REGISTRY["pqn"] is PQNLearner
    assert isinstance(make_learner(load_config("pqn")), PQNLearner)
    assert isinstance(make_learner(load_config("paper")), DQNLearner)


def test_an_unregistered_algorithm_is_refused_with_the_registry():
    with pytest.raises(ValueError, match=r"algorithm must be one of \['dqn', 'pqn'\], got 'random'"):
        load_config("smoke", {"algorithm": "random"})


def test_register_refuses_a_taken_name_and_a_bad_one():
    with pytest.raises(ValueError, match="already registered"):
        register("pqn", RandomLearner)
    with pytest.raises(ValueError, match="identifier"):
        register("my learner", RandomLearner)


def test_a_third_learner_trains_saves_and_evaluates_through_the_one_host_loop(tmp_path, random_learner):
    config = load_config("smoke", {"algorithm": "random", "episodes": 12, "chunk_steps": 20})
    res = run_experiment(config, [0, 1], tmp_path / "random", progress=False)
    assert res.status == "finished"
    log = read_log(tmp_path / "random" / "seed1")
    assert log[-1]["episodes"] >= 12 and log[-1]["finished"] and log[-1]["epsilon"] == 1.0
    policy = lfjax.load_policy(tmp_path / "random" / "seed0")
    metrics = lfjax.evaluate(policy, "easy", num_episodes=4)
    assert 0.0 <= metrics["success_rate"] <= 1.0


def test_a_run_recorded_before_label_and_group_existed_is_the_same_run(tmp_path):
    import json

    from lfjax.config import to_dict
    from lfjax.experiment import RUN_FILE, prepare_out_dir

    config = load_config("no_per")
    old = {k: v for k, v in to_dict(config).items() if k not in ("label", "group")}
    (tmp_path / RUN_FILE).write_text(json.dumps({"config": old, "seeds": [0]}))
    with pytest.raises(ValueError, match="already holds this run"):
        prepare_out_dir(tmp_path, config, [0], resume=False)


def test_a_learner_s_config_record_holds_only_what_it_reads(tmp_path):
    import json

    from lfjax.config import from_dict, to_dict
    from lfjax.experiment import RUN_FILE, prepare_out_dir
    from lfjax.run_files import config_record

    pqn = config_record(load_config("pqn"))
    assert "replay" not in pqn and "exploration" not in pqn and "episodes" not in pqn and "lr" not in pqn["agent"]
    assert pqn["pqn"]["lr"] == 3e-4 and pqn["agent"]["hidden"] == 256
    assert "pqn" not in config_record(load_config("paper")) and "replay" in config_record(load_config("paper"))
    assert config_record(from_dict(pqn)) == pqn  # read back, the same record
    # a run recorded with every field (before records left ignored fields out) is still the same run
    full = to_dict(load_config("pqn", {"replay": {"capacity": 5000}}))
    (tmp_path / RUN_FILE).write_text(json.dumps({"config": full, "seeds": [0]}))
    with pytest.raises(ValueError, match="already holds this run"):
        prepare_out_dir(tmp_path, load_config("pqn"), [0], resume=False)
