"""One run across processes: `lfjax launch --processes 2` (two processes joined by jax.distributed, stopped by
SIGTERM at the same chunk and resumed) trains the bits of one process with two forced host devices, and its
logs and run record are written once."""

import gzip
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lfjax.distributed import launch

# Eight chunks of one rollout of the PQN smoke config, two seeds: one per device.
TRAIN = ["train", "--config", "pqn_smoke", "--set", "pqn.total_env_steps=65536", "--set", "run.chunk_steps=32",
         "--seed", "0..1", "--eval-episodes", "0", "--no-progress"]


def _env(**extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("LFJAX_") or k == "LFJAX_RUNS"}
    return env | {"JAX_PLATFORMS": "cpu"} | extra


def _lines(seed_dir: Path) -> list[dict]:
    with gzip.open(seed_dir / "log.jsonl.gz", "rt") as f:
        return [{k: v for k, v in json.loads(line).items() if k != "wall_s"} for line in f]


def test_two_processes_train_the_bits_of_two_devices(tmp_path):
    one = subprocess.run([sys.executable, "-m", "lfjax.cli", *TRAIN, "--out", str(tmp_path / "devices")],
                         env=_env(XLA_FLAGS="--xla_force_host_platform_device_count=2"), capture_output=True,
                         text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert one.returncode == 0, one.stderr[-3000:]
    out = tmp_path / "processes"
    cmd = [sys.executable, "-m", "lfjax.cli", "launch", "--processes", "2", "--", *TRAIN, "--out", str(out)]
    first = subprocess.Popen(cmd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             stdin=subprocess.DEVNULL)
    deadline = time.time() + 300
    while not (out / "checkpoints" / "1").is_dir() and first.poll() is None and time.time() < deadline:
        time.sleep(0.1)
    first.send_signal(signal.SIGTERM)  # the launcher passes it to both; they stop at the same chunk
    stdout, stderr = first.communicate(timeout=300)
    assert first.returncode == 0 and "interrupted after chunk" in stdout, (stdout + stderr)[-3000:]
    assert not (out / "seed0" / "summary.json").exists()
    resumed = subprocess.run(cmd + ["--resume"], env=_env(), capture_output=True, text=True, timeout=600,
                             stdin=subprocess.DEVNULL)
    assert resumed.returncode == 0, (resumed.stdout + resumed.stderr)[-3000:]
    record = json.loads((out / "run.json").read_text())
    assert record["processes"] == 2 and len(record["devices"]) == 2 and len(record["resumes"]) == 1
    for s in (0, 1):
        a, b = (json.loads((d / f"seed{s}" / "summary.json").read_text()) for d in (out, tmp_path / "devices"))
        assert a["params_sha256"] == b["params_sha256"], s
        assert _lines(out / f"seed{s}") == _lines(tmp_path / "devices" / f"seed{s}")  # each chunk's line once


def test_launch_refuses_what_it_cannot_run():
    with pytest.raises(ValueError, match=r"--processes must be an int in \[1, inf\)"):
        launch(0, ["train"])
    with pytest.raises(ValueError, match="runs `train` across processes"):
        launch(2, ["evaluate", "--policy", "waypoint"])
    bad = subprocess.run([sys.executable, "-m", "lfjax.cli", "train", "--print-config"], capture_output=True, text=True,
                         env=_env(LFJAX_COORDINATOR="127.0.0.1:1", LFJAX_NUM_PROCESSES="2", LFJAX_PROCESS_ID="2"))
    assert bad.returncode == 2 and "LFJAX_PROCESS_ID must be in [0, LFJAX_NUM_PROCESSES = 2), got 2" in bad.stderr
