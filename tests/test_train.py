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
from lfjax.experiment import TrainingDiverged, params_hash, run_experiment
from lfjax.learners.dqn import DQNLearner
from lfjax.monitor import read_log_text
from lfjax.provenance import host_cpu

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "smoke.yaml"


@pytest.fixture(scope="module")
def smoke():
    return load_config(SMOKE)


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory, smoke):
    """The smoke config trained to the end in-process for seeds [0, 1] (several tests read it; one compile)."""
    out = tmp_path_factory.mktemp("smoke_run") / "run"
    return out, run_experiment(smoke, [0, 1], out, progress=False)


def _run(args, **kw):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "run.py"), "--no-progress", "--eval-episodes", "0", *args],
                          capture_output=True, text=True, env=env, timeout=300, **kw)


def _final_hashes(out: Path, seeds) -> list[str]:
    return [json.loads((out / f"seed{s}" / "summary.json").read_text())["params_sha256"] for s in seeds]


def test_a_run_ending_at_a_phase_boundary_logs_its_phase_and_a_finished_seed_stops_changing():
    """configs/quick.yaml's shape (phase 1 ends where the budget does): the last chunk reports phase 1, not 3;
    and a chunk after the budget is reached changes nothing. With replay.n_step = 3 (the robust variant's
    lever), so the same program also shows the n-step learner training: updates made, finite losses."""
    cfg = load_config(SMOKE, {"episodes": 12, "curriculum": {"phase1_end": 12, "phase2_end": 12},
                              "replay": {"n_step": 3}})
    learner = DQNLearner(cfg)
    chunk = jax.jit(learner.chunk)
    c = jax.jit(learner.init)(jax.random.PRNGKey(0))
    phases = []
    while not bool(c.finished):
        c, m = chunk(c)
        phases.append(int(m["phase"]))
        assert np.isfinite(float(m["loss"])) and np.isfinite(float(m["q_abs_max"]))
    assert int(c.episodes) >= 12 and set(phases) == {1}
    assert int(c.train.updates) > 0 and bool(jnp.any(c.replay.last))  # learned; episode ends were stored
    c2, m = chunk(c)
    one = lambda x: jax.tree_util.tree_map(lambda a: a[None], x)  # noqa: E731
    assert params_hash(one(c)) == params_hash(one(c2))
    assert int(m["live_steps"]) == 0 and int(c2.env_steps) == int(c.env_steps)


def test_run_exports_policies_and_logs(smoke_run):
    out, res = smoke_run
    assert res.status == "finished"
    for s in (0, 1):
        assert not (out / f"seed{s}" / "log.jsonl").exists()  # a finished run's log is packed
        lines = read_log_text(out / f"seed{s}").splitlines()
        assert len(lines) == res.chunks and json.loads(lines[-1])["finished"] is True
        row = json.loads(lines[-1])  # the formation metrics of world.md §17, one per follower
        assert len(row["spacing_rmse"]) == 1 and 0 <= row["spacing_rmse"][0] < 1
        policy = lfjax.load_policy(out / f"seed{s}")
        assert policy.frame_stack == 3 and policy.actions.shape == (40, 2)
        act = jax.jit(policy.act)(jnp.zeros((5, 108)))
        assert act.shape == (5,) and act.dtype == jnp.int32
        assert (out / f"seed{s}" / "policy.msgpack").stat().st_size < 5e6
    assert any("checkpoint" in p.name for p in out.iterdir())
    assert len(set(_final_hashes(out, [0, 1]))) == 2  # each seed has its own key
    # the policy plays in the evaluator
    m = lfjax.evaluate(lfjax.load_policy(out / "seed0"), "easy", num_episodes=4)
    assert m["num_episodes"] == 4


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


def test_sigterm_then_sigkill_then_resume_match_uninterrupted_run(tmp_path, smoke_run):
    """One CLI run stopped twice: SIGTERM mid-chunk, resumed, SIGKILL between chunks, resumed to the end."""
    out = tmp_path / "run"
    log = out / "seed0" / "log.jsonl"
    args = ["--config", str(SMOKE), "--seed", "0..1", "--out", str(out)]
    want = _final_hashes(smoke_run[0], [0, 1])  # uninterrupted, in-process: the CLI must give the same bits
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    cli = [sys.executable, str(ROOT / "scripts" / "run.py"), "--no-progress", "--eval-episodes", "0", *args]

    proc = subprocess.Popen(cli, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    # mid-chunk: as soon as the first chunk is logged, the next one is running
    assert _wait_for(lambda: log.is_file() and log.read_text().count("\n") >= 1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err.decode()[-2000:]  # a clean stop with a checkpoint
    stopped = _checkpoints(out)[-1]

    proc = subprocess.Popen([*cli, "--resume"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    # between chunks: right after the resumed run commits its second checkpoint
    assert _wait_for(lambda: _checkpoints(out)[-1] >= stopped + 2)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=120)
    with log.open("a") as f:  # as if killed after a chunk's log line and before its checkpoint: dropped on resume
        f.write(json.dumps({"chunk": _checkpoints(out)[-1] + 1}) + "\n")
    assert not (out / "seed0" / "summary.json").exists()

    res = _run([*args, "--resume"])
    assert res.returncode == 0, res.stderr[-2000:]
    assert _final_hashes(out, [0, 1]) == want  # same config + seed ⇒ the same bits, across both stops
    chunks = [json.loads(ln)["chunk"] for ln in read_log_text(out / "seed0").splitlines()]
    assert chunks == list(range(1, smoke_run[1].chunks + 1))  # no chunk logged twice or lost
    run = json.loads((out / "run.json").read_text())
    assert [r["chunk"] for r in run["resumes"]][0] == stopped and len(run["resumes"]) == 2
    assert all(r["git_commit"] for r in run["resumes"])  # which code continued the run
    assert run["cpu"] == run["resumes"][0]["cpu"] == host_cpu() != "unknown"  # and on which kind of CPU


def test_non_finite_loss_stops_and_keeps_last_checkpoint(tmp_path, smoke, monkeypatch):
    import lfjax.experiment as ex

    programs = ex._programs

    def exploding(*args):
        """The compiled smoke programs (shared with the other one-seed runs here), their loss NaN from 6 episodes."""
        learner, sharding, init, chunk_fn = programs(*args)

        def chunk(c):
            c, m = chunk_fn(c)
            return c, {**m, "loss": jnp.where(m["episodes"] >= 6, jnp.nan, m["loss"])}

        return learner, sharding, init, chunk

    monkeypatch.setattr(ex, "_programs", exploding)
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


def test_cli_rejects_bad_input_with_clear_errors(tmp_path, capsys):
    from lfjax.cli import train

    res = _run(["--seed", "4..0", "--out", str(tmp_path / "x")])  # the script's door, as a user runs it
    assert res.returncode == 2 and "--seed" in res.stderr, res.stderr[-500:]
    for args, needle in [  # the same function behind it, in this process
        (["--seed", "0,0"], "twice"),
        (["--episodes", "0"], "--episodes"),
        (["--config", str(ROOT / "configs" / "nope.yaml")], "does not exist"),
    ]:
        assert train([*args, "--out", str(tmp_path / "x"), "--no-progress"], prog="scripts/run.py") == 2, args
        assert needle in capsys.readouterr().err, args
        assert not (tmp_path / "x").exists()


def test_seed_axis_is_sharded_over_two_devices(tmp_path):
    # the program of tests/test_distributed.py's one-process run (two seeds, two host devices): compiled once
    code = f"""
import jax, json
from lfjax.config import load_config
from lfjax.experiment import run_experiment, params_hash
cfg = load_config("pqn_smoke", {{"pqn": {{"total_env_steps": 65536}}, "run": {{"chunk_steps": 32}}}})
res = run_experiment(cfg, [0, 1], {str(tmp_path / 'mesh')!r}, progress=False, max_chunks=2)
leaf = jax.tree_util.tree_leaves(res.carry.train.params)[0]
print(json.dumps({{"devices": len(jax.devices()), "shards": len(leaf.sharding.device_set)}}))
"""
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    info = json.loads(res.stdout.strip().splitlines()[-1])
    assert info == {"devices": 2, "shards": 2}


def test_one_seed_alone_is_close_to_the_same_seed_in_a_batch(tmp_path, smoke):
    """A lone seed runs the unbatched program (`over_seeds`), a seed list the vmapped one: close, not bitwise.
    (Two chunks through `run_experiment`: the programs of the one- and two-seed runs above, compiled once.)"""
    one = run_experiment(smoke, [1], tmp_path / "one", progress=False, max_chunks=2).carry
    two = run_experiment(smoke, [0, 1], tmp_path / "two", progress=False, max_chunks=2).carry
    assert int(one.train.updates[0]) > 0  # past warm-up: the comparison covers learning, not just acting
    a = jax.tree_util.tree_leaves(one.train.params)
    b = jax.tree_util.tree_leaves(jax.tree_util.tree_map(lambda x: x[1:], two.train.params))
    for x, y in zip(a, b):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-3, atol=1e-4)


# ------------------------------------------------------------------ what DQNLearner.step stores as the discount
BOUNDARY = 12  # one vector step of the smoke config's 12 envs ending together


@pytest.fixture(scope="module")
def stored_transitions():
    """Smoke learner with max_steps 3 and d_coll 0.35 → 2.9 once `BOUNDARY` episodes are done: the first
    episodes all time out (step 3); those started after the switch are at once inside the 2.9 m LiDAR margin
    (walls are ≤ 2 m from the start), a leader collision on their first step. Per vector step: the ring slots
    it wrote, their stored discount, and the env's flags/outcome/geometry for those transitions."""
    cfg = load_config(SMOKE, {"episodes": 1000, "env": {"max_steps": 3},
                              "curriculum": {"phase1_end": BOUNDARY, "phase2_end": BOUNDARY, "d_coll": [0.35, 2.9]}})
    learner = DQNLearner(cfg)
    step = jax.jit(learner.step)
    c = jax.jit(learner.init)(jax.random.PRNGKey(0))
    rows, start_count = [], np.zeros(cfg.num_envs, int)  # the episode count each env's episode was drawn at
    for _ in range(8):
        slots = (int(c.replay.insert_pos) + np.arange(cfg.num_envs)) % cfg.replay.capacity
        d_coll = np.asarray(c.env_state.inner.inner.params.d_coll)  # the running episodes' geometry
        length = np.asarray(c.env_state.ep_length) + 1
        episodes_before = int(c.episodes)
        c, _ = step(c)
        s = c.env_state
        rows.append(dict(discount=np.asarray(c.replay.discount)[slots], terminated=np.asarray(s.terminated),
                         truncated=np.asarray(s.truncated), outcome=np.asarray(s.info["outcome"]),
                         lidar_min=np.asarray(s.info["lidar_min"]), d_coll=d_coll, length=length,
                         start_count=start_count.copy()))
        start_count = np.where(rows[-1]["terminated"] | rows[-1]["truncated"], episodes_before, start_count)
    return {k: np.stack([r[k] for r in rows]) for k in rows[0]}


def test_time_outs_are_stored_with_discount_one(stored_transitions):
    t = stored_transitions
    timed_out = t["truncated"]
    assert timed_out.sum() >= 12 and (t["length"][timed_out] == 3).all()  # every first episode timed out at step 3
    np.testing.assert_array_equal(t["discount"][timed_out], 1.0)  # a time-out still bootstraps
    np.testing.assert_array_equal(t["discount"][~(t["terminated"] | timed_out)], 1.0)


def test_terminal_transitions_are_stored_with_discount_zero(stored_transitions):
    from lfjax.env.outcome import OUTCOMES

    t = stored_transitions
    hit = t["terminated"]
    assert hit.sum() >= 12
    assert (t["outcome"][hit] == OUTCOMES.index("collision_leader")).all()
    assert (t["d_coll"][hit] == np.float32(2.9)).all() and (t["lidar_min"][hit] < 2.9).all()  # the LiDAR margin
    assert (t["length"][hit] == 1).all()  # on the episode's first step
    np.testing.assert_array_equal(t["discount"][hit], 0.0)  # a terminal stops bootstrapping
    assert not (t["terminated"] & t["truncated"]).any()


def test_training_env_switches_d_coll_at_the_phase_boundary(stored_transitions):
    """The geometry the env really ran: an episode drawn (at init or at an auto-reset) while fewer than
    `BOUNDARY` episodes were done has d_coll 0.35, one drawn after has 2.9."""
    t = stored_transitions
    after = t["start_count"] >= BOUNDARY
    assert after.any() and (~after).any()
    np.testing.assert_array_equal(t["d_coll"], np.where(after, np.float32(2.9), np.float32(0.35)))


# ------------------------------------------------------------------ schedules and curriculum, configs/paper.yaml
@pytest.fixture(scope="module")
def paper_learner():
    return DQNLearner(load_config(ROOT / "configs" / "paper.yaml"))


def test_epsilon_and_beta_follow_the_episode_count(paper_learner):
    """ε 1.0 → 0.02 over the first 10k episodes, β 0.4 → 1.0 over the 40k-episode budget (world.md §11)."""
    eps = [float(paper_learner.epsilon(jnp.int32(e))) for e in (0, 5_000, 10_000, 20_000, 10**6)]
    np.testing.assert_allclose(eps, [1.0, 0.51, 0.02, 0.02, 0.02], rtol=1e-6)
    beta = [float(paper_learner.beta(jnp.int32(e))) for e in (0, 10_000, 20_000, 40_000, 80_000)]
    np.testing.assert_allclose(beta, [0.4, 0.55, 0.7, 1.0, 1.0], rtol=1e-6)


@pytest.mark.parametrize("episodes, d_coll, gap, door, strength", [
    (0, 0.35, 3.0, 2.0, 0.0),
    (9_999, 0.35, 3.0, 2.0, 0.0),
    (10_000, 0.50, 3.0, 2.0, 0.0),
    (20_000, 0.50, 2.5, 1.5, 0.5),
    (29_999, 0.50, 2.0 + 1 / 20_000, 1.0 + 1 / 20_000, 1 - 1 / 20_000),
    (30_000, 0.50, 2.0, 1.0, 1.0),
    (50_000, 0.50, 2.0, 1.0, 1.0),
])
def test_training_distribution_follows_the_paper_curriculum(paper_learner, episodes, d_coll, gap, door, strength):
    dist = paper_learner.distribution(jnp.int32(episodes))
    got = [float(x) for x in (dist.base.d_coll, dist.base.gap_width, dist.base.door_width, dist.strength)]
    np.testing.assert_allclose(got, [d_coll, gap, door, strength], atol=1e-5)
    # and the geometries drawn from it carry those widths and d_coll
    p = dist.sample(jax.random.PRNGKey(episodes))
    np.testing.assert_allclose([float(p.d_coll), float(p.gap_width), float(p.door_width)], [d_coll, gap, door], atol=1e-5)


@pytest.mark.parametrize("curriculum", [True, False])
def test_the_progress_bar_draws_once_per_chunk_and_names_a_phase_only_with_a_curriculum(curriculum):
    import io
    from types import SimpleNamespace

    from tqdm import tqdm

    from lfjax.experiment import _update_bar

    config = load_config("configs/pqn.yaml", {"curriculum": {"enabled": curriculum}})
    learner = SimpleNamespace(budget_metric="env_steps", budget=1000)
    metrics = {"env_steps": np.array([100, 120]), "live_steps": np.array([32, 32]), "phase": np.array([3, 3]),
               "epsilon": np.array([0.5, 0.5]), "success_window": np.array([0.1, 0.2])}
    log = io.StringIO()
    bar = tqdm(total=1000, file=log, desc="tiny", mininterval=0)
    before = log.getvalue().count("tiny")
    _update_bar(bar, learner, config, metrics, chunk_s=1.0)
    assert log.getvalue().count("tiny") - before == 1  # one line per update in a log
    assert ("phase=3" in log.getvalue()) == curriculum
