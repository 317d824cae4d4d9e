"""`lfjax sweep` on a local Ray instance with two workers: a task's bits are `lfjax train`'s, an interrupted
task resumes, finished tasks are skipped, STOP starts nothing, and finished tasks land with their scores."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from lfjax.sweep import SweepTask, leg_name, plan, train_command

ROOT = Path(__file__).resolve().parents[1]
# Three chunks of one rollout of the PQN smoke config: seconds of training after the compile.
TINY = ("--set", "pqn.total_env_steps=49152", "--set", "run.chunk_steps=32")


def _lfjax(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "lfjax.cli", *args], capture_output=True, text=True, timeout=900,
                          cwd=cwd, stdin=subprocess.DEVNULL)


def _params(seed_dir: Path) -> str:
    return json.loads((seed_dir / "summary.json").read_text())["params_sha256"]


def test_leg_names_and_the_plan(tmp_path):
    assert [leg_name(s) for s in ((3,), (0, 1, 2), (0, 2, 5))] == ["seeds3", "seeds0-2", "seeds0_2_5"]
    tasks = plan(["pqn_smoke", "smoke"], [0, 1, 2], 2, tmp_path, ("--set", "run.checkpoint_every=2"))
    assert [(t.name, t.seeds, t.leg) for t in tasks] == [("pqn_smoke", (0, 1), "seeds0-1"), ("pqn_smoke", (2,), "seeds2"),
                                                          ("smoke", (0, 1), "seeds0-1"), ("smoke", (2,), "seeds2")]
    assert tasks[0].out == tmp_path / "pqn_smoke" / "seeds0-1"
    cmd = train_command(tasks[0], 0)
    assert cmd[cmd.index("--seed") + 1] == "0,1" and "--resume" not in cmd and "run.checkpoint_every=2" in cmd
    (tasks[0].out).mkdir(parents=True)
    (tasks[0].out / "run.json").write_text("{}")
    assert train_command(tasks[0], 0)[-1] == "--resume"  # a run record there: the task resumes it


@pytest.mark.parametrize("configs, seeds_per_task, sets, message", [
    (["pqn_smoke"], 0, (), "--seeds-per-task must be an int in [1, inf)"),
    ([], 1, (), "--config: name at least one config"),
    (["pqn_smoke", "pqn_smoke"], 1, (), "--config pqn_smoke is named twice"),
    (["pqn_smoke", "configs/pqn_smoke.yaml"], 1, (), "both name their runs 'pqn_smoke'"),
    (["pqn_smoke"], 1, ("--set", "pqn.lr=-1"), "pqn.lr"),
    (["no_such_config"], 1, (), "no_such_config"),
])
def test_a_bad_sweep_is_refused_before_anything_starts(tmp_path, configs, seeds_per_task, sets, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        plan(configs, [0, 1], seeds_per_task, tmp_path / "sweep", sets)
    assert not (tmp_path / "sweep").exists()


def test_sweep_on_local_ray_with_two_workers(tmp_path):
    from lfjax.config import load_config
    from lfjax.experiment import run_experiment
    from lfjax.overrides import parse_overrides

    # seed 1 trained plainly (what `lfjax train --seed 1` runs: tests/test_train.py holds the CLI to it), in process
    config = load_config("pqn_smoke", parse_overrides([TINY[1], TINY[3]]))
    assert run_experiment(config, [1], tmp_path / "direct", progress=False).status == "finished"
    # seed 0's task was preempted after its first chunk: its run record and checkpoint are there, no summary
    interrupted = tmp_path / "sweep" / "pqn_smoke" / "seeds0"
    assert run_experiment(config, [0], interrupted, progress=False, max_chunks=1).status == "interrupted"
    args = ["sweep", "--config", "pqn_smoke", *TINY, "--seed", "0..1", "--workers", "2", "--out", str(tmp_path / "sweep"),
            "--eval-episodes", "2", "--no-progress"]
    bad = _lfjax(*args[:-1], "--workers", "0", cwd=tmp_path)
    assert bad.returncode == 2 and "--workers must be an int in [1, inf)" in bad.stderr
    r = _lfjax(*args, "--land", str(tmp_path / "land"), cwd=tmp_path)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    record = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert record["command"].startswith("lfjax sweep --config pqn_smoke") and record["git_commit"] and record["cpu"]
    rows = {r["out"].rsplit("/", 1)[1]: r for r in record["tasks"]}
    assert rows["seeds0"]["status"] == rows["seeds1"]["status"] == "finished"
    assert rows["seeds0"]["resumed"] and not rows["seeds1"]["resumed"]
    # a task of one seed trains the bits of `lfjax train --seed k` with the same config
    assert _params(tmp_path / "sweep" / "pqn_smoke" / "seeds1" / "seed1") == _params(tmp_path / "direct" / "seed1")
    landed = tmp_path / "land" / "pqn_smoke"
    assert set(json.loads((landed / "eval_all.json").read_text())["results"]) == {"seed0", "seed1"}
    assert {p.name for p in (landed / "seed1").iterdir()} == {"policy.msgpack", "log.jsonl.gz", "summary.json"}
    again = _lfjax(*args, cwd=tmp_path)  # finished tasks are skipped, nothing is trained again
    assert again.returncode == 0 and again.stdout.count(": skipped") == 2, again.stdout
    (tmp_path / "sweep" / "STOP").touch()
    stopped = _lfjax(*args[:args.index("--seed")], "--seed", "2", *args[args.index("--seed") + 2:], cwd=tmp_path)
    assert stopped.returncode == 0 and "seeds2: not started (STOP)" in stopped.stdout
    assert not (tmp_path / "sweep" / "pqn_smoke" / "seeds2").exists()


def test_a_task_row_names_its_run(tmp_path):
    task = SweepTask("pqn_smoke", "pqn_smoke", (4,), tmp_path / "pqn_smoke" / "seeds4")
    assert task.leg == "seeds4" and not task.finished()


def test_finished_or_stopped_tasks_start_no_ray(tmp_path):
    from lfjax.sweep import run_sweep

    def no_ray():
        raise AssertionError("Ray was started for a sweep with nothing to train")

    done = SweepTask("pqn_smoke", "pqn_smoke", (0,), tmp_path / "pqn_smoke" / "seeds0")
    (done.out / "seed0").mkdir(parents=True)
    (done.out / "seed0" / "summary.json").write_text("{}")
    todo = SweepTask("pqn_smoke", "pqn_smoke", (1,), tmp_path / "pqn_smoke" / "seeds1")
    (tmp_path / "STOP").touch()
    rows = run_sweep([done, todo], tmp_path / "STOP", no_ray, progress=False)
    assert [r["status"] for r in rows] == ["skipped", "not started (STOP)"]
    (tmp_path / "STOP").unlink()
    with pytest.raises(AssertionError, match="Ray was started"):  # and a task that trains does start it
        run_sweep([done, todo], tmp_path / "STOP", no_ray, progress=False)
