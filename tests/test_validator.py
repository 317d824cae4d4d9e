"""Validation inside training (lfjax/validator.py, the host loop in lfjax/experiment.py): the validation
stream is disjoint from the evaluation and clean streams, the best validated parameters are kept and saved,
`stop_when_solved` freezes a member while the others train on, and a resume stays bit-identical."""

import json
from dataclasses import replace
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import lfjax
from lfjax import experiment, validator
from lfjax.config import load_config
from lfjax.env import geometry as geo
from lfjax.evaluation.evaluator import CLEAN_TEST_KEY, EVAL_KEY, VALIDATION_KEY
from lfjax.monitor import read_log
from lfjax.run_files import LAST_POLICY_FILE, SNAPSHOT_DIR

ROOT = Path(__file__).resolve().parents[1]
CHUNKS = 6  # the tiny run's budget, in chunks


def _tiny(**run):
    smoke = load_config(ROOT / "configs" / "pqn_smoke.yaml")
    return replace(smoke, num_envs=64, agent=replace(smoke.agent, hidden=32, head_hidden=16),
                   run=replace(smoke.run, chunk_steps=64, checkpoint_every=1, **run),
                   pqn=replace(smoke.pqn, total_env_steps=CHUNKS * 64 * 64, rollout_steps=16, minibatches=4))


def _episode_draws(key: jax.Array, n: int) -> np.ndarray:
    """The fresh-geometry episodes a rollout on `key` draws (as `lfjax.evaluate` splits it) → [n, fields]."""
    geo_key, _ = jax.random.split(key)
    params = jax.vmap(geo.as_distribution("generalization").sample)(jax.random.split(geo_key, n))
    leaves = [np.asarray(x, np.float64).reshape(n, -1) for x in jax.tree_util.tree_leaves(params)]
    return np.concatenate(leaves, axis=1)


def test_validation_keys_are_disjoint_from_the_evaluation_and_clean_keys():
    assert VALIDATION_KEY not in (EVAL_KEY, CLEAN_TEST_KEY)
    others = [jax.random.PRNGKey(EVAL_KEY), jax.random.PRNGKey(CLEAN_TEST_KEY)]
    keys = validator.validation_keys(4)  # the validation and the confirmation sets, each geometry
    assert len({tuple(np.asarray(k).tolist()) for k in keys + others}) == len(keys) + len(others)
    n = 256
    reported = np.concatenate([_episode_draws(k, n) for k in others])
    for k in keys:  # not one validation episode is an episode the evaluation or the clean test plays
        val = _episode_draws(k, n)
        same = (val[:, None, :] == reported[None, :, :]).all(-1)  # [n, 2n]
        assert not same.any()


def test_record_keeps_the_best_and_the_first_solved():
    s = validator.init_state(jnp.zeros(3))
    history = [(1, [0.5, 0.6]), (2, [1.0, 0.992]), (3, [0.2, 0.1]), (4, [1.0, 0.992]), (5, [0.99, 1.0]),
               (6, [0.4, 0.3])]
    for chunk, success in history:  # the parameters carry their chunk, so the kept ones name their validation
        s = validator.record(s, jnp.full(3, float(chunk)), jnp.asarray(success, jnp.float32), jnp.int32(chunk),
                             jnp.int32(100 * chunk))
    # chunk 2 and 4 tie (the earlier stays); 5 has a lower minimum (0.99 < 0.992)
    assert int(s.best_chunk) == 2 and int(s.best_progress) == 200 and np.all(np.asarray(s.best_params) == 2.0)
    assert bool(s.solved) and int(s.solved_chunk) == 2 and int(s.count) == 6
    assert np.allclose(s.last_success, [0.4, 0.3])
    # a higher mean at the same minimum wins
    s2 = validator.init_state(jnp.zeros(3))
    for chunk, success in ((1, [0.9, 0.92]), (2, [0.95, 0.9])):
        s2 = validator.record(s2, jnp.full(3, float(chunk)), jnp.asarray(success), jnp.int32(chunk), jnp.int32(chunk))
    assert int(s2.best_chunk) == 2 and not bool(s2.solved)
    # run.stop_success above the standard: 0.992 is not solved at 0.995
    s3 = validator.init_state(jnp.zeros(3))
    for chunk, success, passed in ((1, [1.0, 1.0], False), (2, [1.0, 0.996], True), (3, [1.0, 1.0], False)):
        s3 = validator.record(s3, jnp.full(3, float(chunk)), jnp.asarray(success), jnp.int32(chunk), jnp.int32(chunk),
                              jnp.bool_(passed))
    # a validation that passed (confirmed) outranks higher rates that did not
    assert bool(s3.solved) and int(s3.solved_chunk) == 2 and int(s3.best_chunk) == 2 and bool(s3.best_passed)


def test_config_refuses_bad_validation_fields():
    with pytest.raises(ValueError, match=r"run.stop_when_solved must be false while run.validate_every = 0"):
        _tiny(stop_when_solved=True)
    with pytest.raises(ValueError, match=r"run.validate_episodes must be an int in \[1, inf\)"):
        _tiny(validate_every=1, validate_episodes=0)
    with pytest.raises(ValueError, match=r"run.validate_every must be an int in \[0, inf\)"):
        _tiny(validate_every=-1)
    with pytest.raises(ValueError, match=r"run.stop_success must be in \[0.99, 1\]"):
        _tiny(validate_every=1, stop_success=0.95)
    with pytest.raises(ValueError, match=r"run.confirm_episodes must be an int in \[0, inf\)"):
        _tiny(validate_every=1, confirm_episodes=-1)


def test_validation_success_is_the_evaluators_on_the_validation_key():
    """One evaluator: the in-training validation scores what `lfjax.evaluate` scores on the same key."""
    policy = lfjax.load_policy(ROOT / "results" / "runs" / "pqn_budget" / "seed0")
    cfg = load_config(ROOT / "configs" / "pqn.yaml")
    cfg = replace(cfg, env=policy.env_config, run=replace(cfg.run, validate_every=1, validate_episodes=24))
    v = validator.Validator(cfg, policy.network)
    got = np.asarray(jax.jit(v.success)(policy.params, jnp.int32(1), jnp.int32(0)))
    want = [lfjax.evaluate(policy, g, 24, key=k)["success_rate"] for g, k in
            zip(validator.SOLVED_GEOMETRIES, validator.validation_keys())]
    assert np.allclose(got, want), (got, want)


# member 0 is solved at chunk 2; member 1 peaks at chunk 3 (0.8 / 0.9) and falls after it, never solved
SCRIPT = np.full((2, CHUNKS + 1, 2), 0.1, np.float32)
SCRIPT[0, 1], SCRIPT[0, 2:] = (0.5, 0.6), (1.0, 1.0)
SCRIPT[1, 1], SCRIPT[1, 2], SCRIPT[1, 3] = (0.5, 0.5), (0.6, 0.7), (0.8, 0.9)


@pytest.fixture
def scripted(monkeypatch):
    """Validation success read from SCRIPT[member, chunk] instead of played (the bookkeeping is the real one)."""
    table = jnp.asarray(SCRIPT)
    monkeypatch.setattr(validator.Validator, "success", lambda self, params, chunk, member: table[member, chunk])
    validator.programs.cache_clear()  # a program compiled with the real success is not reused
    yield
    validator.programs.cache_clear()


def _policy_params(path: Path):
    return jax.tree_util.tree_leaves(lfjax.load_policy(path).params)


def _same(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b))


def test_best_is_saved_and_a_solved_member_is_frozen_while_the_other_trains_on(tmp_path, scripted):
    cfg = _tiny(validate_every=1, stop_when_solved=True, snapshot_every=1)
    res = experiment.run_experiment(cfg, [0, 1], tmp_path / "run", progress=False)
    assert res.status == "finished" and res.chunks == CHUNKS
    run = tmp_path / "run"
    s0, s1 = (json.loads((run / f"seed{k}" / "summary.json").read_text()) for k in (0, 1))
    per_chunk = 64 * 64
    # member 0: validated solved at chunk 2, then frozen: no env step, no update after it
    assert s0["env_steps"] == 2 * per_chunk and s0["validation"]["solved"]["chunk"] == 2
    log0 = read_log(run / "seed0")
    assert [r["live_steps"] for r in log0[2:]] == [0] * (CHUNKS - 2) and log0[1]["val_solved"] is True
    assert s0["params_sha256"] == s0["params_sha256_last"]  # frozen at its best
    # member 1: trained to the budget; the saved policy is chunk 3's parameters, not the last ones
    assert s1["env_steps"] == CHUNKS * per_chunk and s1["validation"]["solved"] is None
    assert s1["validation"]["best"]["chunk"] == 3 and s1["validation"]["best"]["env_steps"] == 3 * per_chunk
    assert s1["validation"]["best"]["success"] == {"hard": pytest.approx(0.8), "generalization": pytest.approx(0.9)}
    best = _policy_params(run / "seed1" / "policy.msgpack")
    snap = sorted((run / "seed1" / SNAPSHOT_DIR).glob("*.msgpack"))  # one per chunk, in order
    assert _same(best, _policy_params(snap[2]))  # the snapshot after chunk 3
    assert not _same(best, _policy_params(run / "seed1" / LAST_POLICY_FILE))
    assert s1["params_sha256"] != s1["params_sha256_last"]
    log1 = read_log(run / "seed1")
    assert [r["val_hard"] for r in log1] == pytest.approx(SCRIPT[1, 1:, 0].tolist())


def test_resume_with_validation_is_bit_identical(tmp_path, scripted):
    cfg = _tiny(validate_every=1, stop_when_solved=True)
    full = experiment.run_experiment(cfg, [0, 1], tmp_path / "a", progress=False)
    part = experiment.run_experiment(cfg, [0, 1], tmp_path / "b", progress=False, max_chunks=2)
    assert part.status == "interrupted"
    rest = experiment.run_experiment(cfg, [0, 1], tmp_path / "b", resume=True, progress=False)
    assert rest.status == "finished" and rest.chunks == full.chunks
    for k in (0, 1):
        a, b = (json.loads((tmp_path / d / f"seed{k}" / "summary.json").read_text()) for d in "ab")
        assert a["params_sha256"] == b["params_sha256"] and a["params_sha256_last"] == b["params_sha256_last"]
        drop = lambda d: d and {x: y for x, y in d.items() if x != "wall_s"}  # noqa: E731  (a process's clock)
        for field in ("best", "solved"):
            assert drop(a["validation"][field]) == drop(b["validation"][field])
        assert a["validation"]["validations"] == b["validation"]["validations"] == CHUNKS
        strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa: E731
        assert strip(read_log(tmp_path / "a" / f"seed{k}")) == strip(read_log(tmp_path / "b" / f"seed{k}"))


def test_a_real_validation_runs_in_the_loop(tmp_path):
    """The played validation (no script) in a tiny run: every chunk logged, the policy the best's."""
    cfg = _tiny(validate_every=2, validate_episodes=8)
    res = experiment.run_experiment(cfg, [0], tmp_path / "run", progress=False)
    assert res.status == "finished"
    log = read_log(tmp_path / "run" / "seed0")
    assert [r["chunk"] for r in log if "val_hard" in r] == [2, 4, 6]  # every 2 chunks, and at the end
    s = json.loads((tmp_path / "run" / "seed0" / "summary.json").read_text())
    assert s["validation"]["validations"] == 3 and s["validation"]["episodes"] == 8
    assert all(0.0 <= x <= 1.0 for x in s["validation"]["best"]["success"].values())


def test_validation_is_due_every_k_chunks_once_training_succeeds_and_always_at_the_end():
    cfg = _tiny(validate_every=2, validate_min_success=0.5)
    low, high = np.array([0.1, 0.4]), np.array([0.1, 0.6])
    assert [validator.due(cfg, c, False, high) for c in (1, 2, 3, 4)] == [False, True, False, True]
    assert not validator.due(cfg, 2, False, low) and validator.due(cfg, 3, True, low)
    assert not validator.due(_tiny(), 2, True, high)  # validate_every = 0: never


def test_a_pass_is_confirmed_on_other_episodes_before_a_member_stops(tmp_path, monkeypatch):
    """With run.confirm_episodes, member 0's first pass (chunk 2) fails its confirmation: it trains on and stops
    at chunk 4, where both sets pass; member 1 never passes. The played confirmation is replaced by a script."""
    screen = np.full((2, CHUNKS + 1, 2), 0.5, np.float32)
    screen[0, 2], screen[0, 4] = (1.0, 1.0), (1.0, 0.998)
    confirm = np.zeros((2, CHUNKS + 1, 2), np.float32)
    confirm[0, 2], confirm[0, 4] = (1.0, 0.98), (1.0, 1.0)
    calls = []
    monkeypatch.setattr(validator.Validator, "success", lambda self, p, chunk, member: jnp.asarray(screen)[member, chunk])

    def confirmation(self, p, chunk, member):
        calls.append(1)  # traced once per compiled branch
        return jnp.asarray(confirm)[member, chunk]

    monkeypatch.setattr(validator.Validator, "confirmation", confirmation)
    validator.programs.cache_clear()
    try:
        cfg = _tiny(validate_every=1, stop_when_solved=True, confirm_episodes=8, stop_success=0.996)
        experiment.run_experiment(cfg, [0, 1], tmp_path / "run", progress=False)
    finally:
        validator.programs.cache_clear()
    s0, s1 = (json.loads((tmp_path / "run" / f"seed{k}" / "summary.json").read_text()) for k in (0, 1))
    assert s0["validation"]["solved"]["chunk"] == 4 and s0["env_steps"] == 4 * 64 * 64
    assert s0["validation"]["best"]["chunk"] == 4 and s0["validation"]["best"]["passed"] is True
    assert s1["validation"]["solved"] is None and s1["env_steps"] == CHUNKS * 64 * 64 and calls


def test_the_dqn_learner_validates_and_stops_the_same_way(tmp_path, monkeypatch):
    """Every learner: the DQN (budget in episodes) keeps its best and stops on the same scripted history."""
    table = np.full((2, 64, 2), 0.2, np.float32)
    table[0, 2:] = 1.0  # member 0 passes from chunk 2 on
    monkeypatch.setattr(validator.Validator, "success", lambda self, p, chunk, member: jnp.asarray(table)[member, chunk])
    validator.programs.cache_clear()
    try:
        smoke = load_config(ROOT / "configs" / "smoke.yaml")
        cfg = replace(smoke, run=replace(smoke.run, validate_every=1, stop_when_solved=True))
        res = experiment.run_experiment(cfg, [0, 1], tmp_path / "run", progress=False)
    finally:
        validator.programs.cache_clear()
    s0, s1 = (json.loads((tmp_path / "run" / f"seed{k}" / "summary.json").read_text()) for k in (0, 1))
    assert res.status == "finished" and s0["validation"]["solved"]["chunk"] == 2 and "episodes" in s0["validation"]["best"]
    assert s0["episodes"] < s1["episodes"] and s1["episodes"] >= cfg.episodes  # frozen early; the other to its budget
    assert s0["params_sha256"] == s0["params_sha256_last"]
