"""The scanned learner: one pure program, deterministic, vmappable over seeds; checkpoints, resume, signals."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import lfjax
from lfjax.config import load_config
from lfjax.experiment import TrainingDiverged, over_seeds, params_hash, run_experiment
from lfjax.learner import make_train
from lfjax.provenance import host_cpu
from lfjax.train import Learner

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "smoke.yaml"


@pytest.fixture(scope="module")
def smoke():
    return load_config(SMOKE)


def _run(args, **kw):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "run.py"), "--no-progress", "--eval-episodes", "0", *args],
                          capture_output=True, text=True, env=env, timeout=300, **kw)


def _final_hashes(out: Path, seeds) -> list[str]:
    return [json.loads((out / f"seed{s}" / "summary.json").read_text())["params_sha256"] for s in seeds]


def test_make_train_is_pure_and_vmaps_over_seeds(smoke):
    small = load_config(SMOKE, {"episodes": 12})
    train = jax.jit(jax.vmap(make_train(small)))
    keys = jnp.stack([jax.random.PRNGKey(0), jax.random.PRNGKey(1)])
    a = train(keys)
    b = train(keys)
    assert bool(jnp.all(a.finished)) and bool(jnp.all(a.episodes >= 12))
    assert params_hash(a) == params_hash(b)  # same config + seed ⇒ the same bits
    assert params_hash(a, 0) != params_hash(a, 1)  # each seed has its own key


def test_finished_seed_stops_changing(smoke):
    learner = Learner(load_config(SMOKE, {"episodes": 1}))
    chunk = jax.jit(learner.chunk)
    c = jax.jit(learner.init)(jax.random.PRNGKey(0))
    while not bool(c.finished):
        c, _ = chunk(c)
    c2, m = chunk(c)
    assert params_hash(jax.tree_util.tree_map(lambda x: x[None], c)) == params_hash(
        jax.tree_util.tree_map(lambda x: x[None], c2))
    assert int(m["live_steps"]) == 0 and int(c2.env_steps) == int(c.env_steps)


def test_a_run_ending_at_a_phase_boundary_logs_the_phase_it_trained_in():
    """configs/quick.yaml's shape (phase 1 ends where the budget does): the last chunk reports phase 1, not 3."""
    learner = Learner(load_config(SMOKE, {"episodes": 12, "curriculum": {"phase1_end": 12, "phase2_end": 12}}))
    chunk = jax.jit(learner.chunk)
    c = jax.jit(learner.init)(jax.random.PRNGKey(0))
    phases = []
    while not bool(c.finished):
        c, m = chunk(c)
        phases.append(int(m["phase"]))
    assert int(c.episodes) >= 12 and set(phases) == {1}


def test_run_exports_policies_and_logs(tmp_path, smoke):
    out = tmp_path / "run"
    res = run_experiment(smoke, [0, 1], out, progress=False)
    assert res.status == "finished"
    for s in (0, 1):
        lines = (out / f"seed{s}" / "log.jsonl").read_text().splitlines()
        assert len(lines) == res.chunks and json.loads(lines[-1])["finished"] is True
        policy = lfjax.load_policy(out / f"seed{s}")
        assert policy.frame_stack == 3 and policy.actions.shape == (40, 2)
        act = jax.jit(policy.act)(jnp.zeros((5, 108)))
        assert act.shape == (5,) and act.dtype == jnp.int32
        assert (out / f"seed{s}" / "policy.msgpack").stat().st_size < 5e6
    assert any("checkpoint" in p.name for p in out.iterdir())
    # the policy plays in the evaluator
    m = lfjax.evaluate(lfjax.load_policy(out / "seed0"), "easy", num_episodes=4)
    assert m["num_episodes"] == 4


def test_resume_in_process_is_bit_identical(tmp_path, smoke):
    full = run_experiment(smoke, [0], tmp_path / "a", progress=False)
    part = run_experiment(smoke, [0], tmp_path / "b", progress=False, max_chunks=3)
    assert part.status == "interrupted"
    rest = run_experiment(smoke, [0], tmp_path / "b", resume=True, progress=False)
    assert rest.status == "finished" and rest.chunks == full.chunks
    assert params_hash(rest.carry) == params_hash(full.carry)
    assert _final_hashes(tmp_path / "a", [0]) == _final_hashes(tmp_path / "b", [0])
    log_b = [json.loads(ln)["chunk"] for ln in (tmp_path / "b" / "seed0" / "log.jsonl").read_text().splitlines()]
    assert log_b == list(range(1, full.chunks + 1))
    run = json.loads((tmp_path / "b" / "run.json").read_text())
    resumes = run["resumes"]
    assert [r["chunk"] for r in resumes] == [3] and resumes[0]["git_commit"]  # which code continued the run
    assert run["cpu"] == resumes[0]["cpu"] == host_cpu() != "unknown"  # and on which kind of CPU


def _wait_for(pred, timeout=240):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.05)
    return False


def _checkpoints(out: Path) -> list[int]:
    d = out / "checkpoints"
    return sorted(int(p.name) for p in d.iterdir() if p.name.isdigit()) if d.is_dir() else []


def test_sigkill_and_sigterm_then_resume_match_uninterrupted_run(tmp_path):
    args = ["--config", str(SMOKE), "--seed", "0..1"]
    ref = _run([*args, "--out", str(tmp_path / "ref")])
    assert ref.returncode == 0, ref.stderr[-2000:]
    want = _final_hashes(tmp_path / "ref", [0, 1])

    for sig in (signal.SIGKILL, signal.SIGTERM):
        out = tmp_path / f"sig{int(sig)}"
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        proc = subprocess.Popen([sys.executable, str(ROOT / "scripts" / "run.py"), "--no-progress", "--eval-episodes", "0", *args,
                                 "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        log = out / "seed0" / "log.jsonl"
        if sig == signal.SIGKILL:  # between chunks: right after the second checkpoint is committed
            assert _wait_for(lambda out=out: len(_checkpoints(out)) >= 1 and _checkpoints(out)[-1] >= 2)
        else:  # mid-chunk: as soon as the first chunk is logged, the next one is running
            assert _wait_for(lambda log=log: log.is_file() and log.read_text().count("\n") >= 1)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        if sig == signal.SIGTERM:
            assert proc.returncode == 0, err.decode()[-2000:]
        assert not (out / "seed0" / "summary.json").exists()
        res = _run([*args, "--out", str(out), "--resume"])
        assert res.returncode == 0, res.stderr[-2000:]
        assert _final_hashes(out, [0, 1]) == want, sig


def test_non_finite_loss_stops_and_keeps_last_checkpoint(tmp_path, smoke, monkeypatch):
    import lfjax.experiment as ex

    class Exploding(Learner):
        def chunk(self, c):
            c, m = super().chunk(c)
            m["loss"] = jnp.where(m["episodes"] >= 6, jnp.nan, m["loss"])
            return c, m

    monkeypatch.setattr(ex, "make_learner", Exploding)
    out = tmp_path / "boom"
    with pytest.raises(TrainingDiverged, match=r"chunk \d+") as err:
        run_experiment(smoke, [0], out, progress=False)
    saved = _checkpoints(out)
    assert saved, "the last good checkpoint must be kept"
    assert f"chunk {saved[-1]}" in str(err.value)


def test_bad_runs_are_refused_before_anything_is_written(tmp_path, smoke):
    out = tmp_path / "r"
    with pytest.raises(ValueError, match="no run"):
        run_experiment(smoke, [0], out, resume=True, progress=False)
    assert not out.exists()
    run_experiment(smoke, [0], out, progress=False, max_chunks=1)
    with pytest.raises(ValueError, match="already holds this run"):
        run_experiment(smoke, [0], out, progress=False)
    other = load_config(SMOKE, {"agent": {"lr": 1e-3}, "frame_stack": 2})
    with pytest.raises(ValueError, match="already holds a different run"):
        run_experiment(other, [0], out, progress=False)
    with pytest.raises(ValueError, match=r"agent\.lr.*frame_stack|frame_stack.*agent\.lr"):
        run_experiment(other, [0], out, resume=True, progress=False)
    with pytest.raises(ValueError, match="seeds"):
        run_experiment(smoke, [0, 1], out, resume=True, progress=False)
    # a corrupt checkpoint is named, not a traceback from deep inside orbax
    ckpt = out / "checkpoints" / str(_checkpoints(out)[-1])
    for f in ckpt.rglob("*"):
        if f.is_file() and f.stat().st_size > 0 and "ocdbt" in str(f) or f.name == "_METADATA":
            f.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="corrupt"):
        run_experiment(smoke, [0], out, resume=True, progress=False)


def test_cli_rejects_bad_input_with_clear_errors(tmp_path):
    for args, needle in [
        (["--seed", "4..0"], "--seed"),
        (["--seed", "0,0"], "twice"),
        (["--episodes", "0"], "--episodes"),
        (["--config", str(ROOT / "configs" / "nope.yaml")], "does not exist"),
    ]:
        res = _run([*args, "--out", str(tmp_path / "x")])
        assert res.returncode == 2 and needle in res.stderr, (args, res.stderr[-500:])
        assert not (tmp_path / "x").exists()


def test_seed_axis_is_sharded_over_two_devices(tmp_path):
    code = f"""
import jax, json
from lfjax.config import load_config
from lfjax.experiment import run_experiment, params_hash
cfg = load_config({str(SMOKE)!r})
res = run_experiment(cfg, [0, 1], {str(tmp_path / 'mesh')!r}, progress=False, max_chunks=2)
leaf = jax.tree_util.tree_leaves(res.carry.train.params)[0]
print(json.dumps({{"devices": len(jax.devices()), "shards": len(leaf.sharding.device_set)}}))
"""
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    info = json.loads(res.stdout.strip().splitlines()[-1])
    assert info == {"devices": 2, "shards": 2}


def test_n_step_learner_trains(smoke):
    """replay.n_step = 3 (the robust variant's lever): the same scanned loop, finite losses, updates made."""
    from dataclasses import replace

    cfg = replace(smoke, replay=replace(smoke.replay, n_step=3))
    learner = Learner(cfg)
    carry = jax.jit(learner.init)(jax.random.PRNGKey(0))
    chunk = jax.jit(learner.chunk)
    for _ in range(3):
        carry, m = chunk(carry)
    assert int(carry.train.updates) > 0 and np.isfinite(float(m["loss"])) and np.isfinite(float(m["q_abs_max"]))
    assert bool(jnp.any(carry.replay.last))  # episode ends were stored


def test_one_seed_alone_is_close_to_the_same_seed_in_a_batch(smoke):
    """A lone seed runs the unbatched program (`over_seeds`), a seed list the vmapped one: close, not bitwise."""
    learner = Learner(smoke)
    one = jax.jit(over_seeds(learner.init, 1))(jnp.stack([jax.random.PRNGKey(1)]))
    two = jax.jit(over_seeds(learner.init, 2))(jnp.stack([jax.random.PRNGKey(0), jax.random.PRNGKey(1)]))
    chunk_one, chunk_two = jax.jit(over_seeds(learner.chunk, 1)), jax.jit(over_seeds(learner.chunk, 2))
    for _ in range(2):
        one, _ = chunk_one(one)
        two, _ = chunk_two(two)
    assert int(one.train.updates[0]) > 0  # past warm-up: the comparison covers learning, not just acting
    a = jax.tree_util.tree_leaves(one.train.params)
    b = jax.tree_util.tree_leaves(jax.tree_util.tree_map(lambda x: x[1:], two.train.params))
    for x, y in zip(a, b):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-3, atol=1e-4)
