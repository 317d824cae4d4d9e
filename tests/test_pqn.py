"""PQN (lfjax/learners/pqn.py): Q(λ) targets against hand computations, the compiled loop, resume, and a smoke
run that learns the phase-1 geometry."""

import json
from dataclasses import replace
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import lfjax
from lfjax.config import load_config
from lfjax.env import geometry as geo
from lfjax.experiment import params_hash, run_experiment
from lfjax.learners import make_train
from lfjax.learners.pqn import PQNLearner, q_lambda_targets
from lfjax.monitor import read_log_text

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "pqn_smoke.yaml"
G, L = 0.9, 0.5  # γ and λ of the hand computations


@pytest.fixture(scope="module")
def smoke():
    return load_config(SMOKE)


def _targets(r, term, ended, v):
    col = lambda x, dt: jnp.asarray(x, dt)[:, None]  # noqa: E731 - one env: [T] → [T, 1]
    return np.asarray(q_lambda_targets(col(r, jnp.float32), col(term, bool), col(ended, bool),
                                       col(v, jnp.float32), G, L))[:, 0]


def test_q_lambda_chain_without_episode_end():
    r, v = [1.0, 2.0, 3.0], [10.0, 20.0, 30.0]  # v[t] = max_a Q(s'_t)
    g2 = 3 + G * 30  # the rollout's last step bootstraps
    g1 = 2 + G * ((1 - L) * 20 + L * g2)
    g0 = 1 + G * ((1 - L) * 10 + L * g1)
    np.testing.assert_allclose(_targets(r, [0, 0, 0], [0, 0, 0], v), [g0, g1, g2], rtol=1e-6)


def test_q_lambda_terminal_stops_bootstrap_and_cuts_the_chain():
    r, v = [1.0, 2.0, 3.0], [10.0, 20.0, 30.0]
    g2 = 3 + G * 30
    g1 = 2.0  # terminal: no bootstrap, and nothing of the next episode (g2) leaks in
    g0 = 1 + G * ((1 - L) * 10 + L * g1)
    np.testing.assert_allclose(_targets(r, [0, 1, 0], [0, 1, 0], v), [g0, g1, g2], rtol=1e-6)


def test_q_lambda_timeout_bootstraps_from_its_final_observation_and_cuts_the_chain():
    r, v = [1.0, 2.0, 3.0], [10.0, 20.0, 30.0]  # v[1] is Q of the time-out's true final observation
    g2 = 3 + G * 30
    g1 = 2 + G * 20  # bootstraps, but not through the next episode's g2
    g0 = 1 + G * ((1 - L) * 10 + L * g1)
    np.testing.assert_allclose(_targets(r, [0, 0, 0], [0, 1, 0], v), [g0, g1, g2], rtol=1e-6)


def test_q_lambda_last_step_terminal_and_lambda_limits():
    np.testing.assert_allclose(_targets([1.0, 2.0], [0, 1], [0, 1], [10.0, 20.0]), [1 + G * ((1 - L) * 10 + L * 2), 2])
    # λ = 0: one-step Q-learning targets; λ = 1: discounted returns up to the bootstrap at the end
    r, v = jnp.asarray([[1.0], [2.0], [3.0]]), jnp.asarray([[10.0], [20.0], [30.0]])
    z = jnp.zeros((3, 1), bool)
    np.testing.assert_allclose(q_lambda_targets(r, z, z, v, G, 0.0)[:, 0], [1 + G * 10, 2 + G * 20, 3 + G * 30], rtol=1e-6)
    np.testing.assert_allclose(q_lambda_targets(r, z, z, v, G, 1.0)[:, 0, ],
                               [1 + G * 2 + G**2 * 3 + G**3 * 30, 2 + G * 3 + G**2 * 30, 3 + G * 30], rtol=1e-6)


def test_targets_use_the_true_next_observation_at_an_episode_end(smoke):
    """Through the real rollout: at a reset, next_obs is the finished episode's final stack, not the new obs."""
    learner = PQNLearner(replace(smoke, env=replace(smoke.env, max_steps=5)))  # time-outs every 5 steps
    c = jax.jit(learner.init)(jax.random.PRNGKey(0))
    _, traj, _ = jax.jit(learner.rollout)(c.train.params, c.env_state, jax.random.PRNGKey(1), jnp.float32(1.0))
    ended = np.asarray(traj.ended)
    assert ended[4].all() and not np.asarray(traj.terminated)[4].any()  # step 5 of every env is a time-out
    nxt, obs = np.asarray(traj.next_obs), np.asarray(traj.obs)
    np.testing.assert_array_equal(nxt[:4], obs[1:5])  # inside an episode: the next step's observation
    assert not np.allclose(nxt[4], obs[5])  # at the time-out: its own final observation, not the reset's


def test_config_rejects_bad_pqn_fields():
    for over, needle in [({"pqn": {"minibatches": 7}}, "pqn.minibatches"), ({"pqn": {"lam": 1.5}}, "pqn.lam"),
                         ({"chunk_steps": 100}, "chunk_steps"), ({"pqn": {"rollout_steps": 0}}, "pqn.rollout_steps"),
                         ({"algorithm": "ppo"}, "algorithm"),
                         ({"pqn": {"optimizer": "sgd"}}, "pqn.optimizer"), ({"pqn": {"lr_final": 1.0}}, "pqn.lr_final"),
                         ({"pqn": {"total_env_steps": 0}}, "pqn.total_env_steps")]:
        with pytest.raises(ValueError, match=needle.replace(".", r"\.")):
            load_config(SMOKE, over)


def test_make_train_is_pure_and_vmaps_over_seeds(smoke):
    small = replace(smoke, num_envs=64, run=replace(smoke.run, chunk_steps=32),
                    agent=replace(smoke.agent, hidden=32, head_hidden=16),
                    pqn=replace(smoke.pqn, total_env_steps=3 * 64 * 16, rollout_steps=16, minibatches=4))
    train = jax.jit(jax.vmap(make_train(small)))
    keys = jnp.stack([jax.random.PRNGKey(0), jax.random.PRNGKey(1)])
    a, b = train(keys), train(keys)
    assert bool(jnp.all(a.finished)) and [int(x) for x in a.env_steps] == [3 * 64 * 16] * 2
    assert [int(x) for x in a.train.updates] == [3 * 2 * 4] * 2  # iterations × epochs × minibatches
    assert params_hash(a) == params_hash(b) and params_hash(a, 0) != params_hash(a, 1)


def test_resume_in_process_is_bit_identical_and_a_finished_seed_stands_still(tmp_path, smoke):
    # 11 rollouts of 32 steps in chunks of 2: the 6th chunk's second rollout comes after the budget.
    budget = 11 * 32 * 256
    cfg = replace(smoke, run=replace(smoke.run, chunk_steps=64), pqn=replace(smoke.pqn, total_env_steps=budget))
    full = run_experiment(cfg, [0], tmp_path / "a", progress=False)
    part = run_experiment(cfg, [0], tmp_path / "b", progress=False, max_chunks=2)
    assert part.status == "interrupted"
    rest = run_experiment(cfg, [0], tmp_path / "b", resume=True, progress=False)
    assert rest.status == "finished" and rest.chunks == full.chunks == 6
    assert params_hash(rest.carry) == params_hash(full.carry)
    logs = [read_log_text(tmp_path / d / "seed0").splitlines() for d in "ab"]
    strip = lambda ln: {k: v for k, v in json.loads(ln).items() if k != "wall_s"}  # noqa: E731
    assert [strip(x) for x in logs[0]] == [strip(x) for x in logs[1]]
    last = json.loads(logs[0][-1])  # one live rollout, then the finished seed stood still
    p = cfg.pqn
    assert last["live_steps"] == 32 and last["env_steps"] == budget and last["finished"] is True
    assert last["updates"] == 11 * p.epochs * p.minibatches
    assert len(last["spacing_rmse"]) == 1 and 0 < last["spacing_rmse"][0] < 1  # world.md §17, per follower


def test_smoke_run_learns_the_phase1_geometry(tmp_path, smoke):
    """The whole PQN path (host loop, export, evaluator) learns the phase-1 geometry from scratch."""
    res = run_experiment(smoke, [0], tmp_path / "run", progress=False)
    assert res.status == "finished"
    policy = lfjax.load_policy(tmp_path / "run" / "seed0")
    phase1 = geo.fixed_geometry(gap_width=3.0, door_width=2.0, d_coll=0.35)
    m = lfjax.evaluate(policy, phase1, num_episodes=100, key=jax.random.PRNGKey(5))
    # An untrained or broken learner passes 0 of 100; seed 0 alone passed 79 on the AMD EPYC (seeds 0..2
    # vmapped: 98, 100, 100), and the bits, so the exact count, move with the CPU: the bar is "it learned".
    assert m["success_rate"] >= 0.5, m
