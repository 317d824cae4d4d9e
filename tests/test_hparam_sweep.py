"""Hyperparameter sweeps in one compiled program (`lfjax train --sweep pqn.lr=…`): every value combination ×
seed is a member that logs and saves like a seed; a one-member sweep trains the bits of `--set` with the same
values; a sweep resumes bit for bit; a bad sweep is refused before anything compiles."""

import gzip
import json
from pathlib import Path

import pytest

from lfjax.cli import parse_sweep, train
from lfjax.config import load_config
from lfjax.experiment import run_experiment
from lfjax.overrides import parse_overrides
from lfjax.run_files import members

TINY = ["pqn.total_env_steps=49152", "run.chunk_steps=32"]  # three chunks of one rollout


def _train(*args: str) -> int:
    """`lfjax train --config pqn_smoke` with TINY and `args`, through the CLI's own function in this process."""
    sets = [a for kv in TINY for a in ("--set", kv)]
    return train(["--config", "pqn_smoke", *sets, "--eval-episodes", "0", "--no-progress", *args])


def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def _log(folder: Path) -> list[dict]:
    with gzip.open(folder / "log.jsonl.gz", "rt") as f:
        return [json.loads(line) for line in f]


def test_members_and_their_folders():
    rows = members([0, 3], {"pqn.lr": [1e-4, 3e-4], "pqn.lam": [0.9]})
    assert [r.folder for r in rows] == ["pqn.lr=0.0001,pqn.lam=0.9/seed0", "pqn.lr=0.0001,pqn.lam=0.9/seed3",
                                        "pqn.lr=0.0003,pqn.lam=0.9/seed0", "pqn.lr=0.0003,pqn.lam=0.9/seed3"]
    assert rows[2].seed == 0 and rows[2].hparams == {"pqn.lr": 3e-4, "pqn.lam": 0.9}
    assert [r.folder for r in members([1, 2])] == ["seed1", "seed2"] and members([1]).pop().hparams is None
    assert parse_sweep(["pqn.lr=1e-4,3e-4"]) == {"pqn.lr": [1e-4, 3e-4]} and parse_sweep([]) is None


def test_a_one_member_sweep_trains_the_bits_of_set(tmp_path):
    assert _train("--seed", "0", "--sweep", "pqn.lr=0.001", "--sweep", "pqn.lam=0.5", "--sweep", "pqn.eps_end=0.2",
                  "--out", str(tmp_path / "sweep")) == 0
    assert _train("--seed", "0", "--set", "pqn.lr=0.001", "--set", "pqn.lam=0.5", "--set", "pqn.eps_end=0.2",
                  "--out", str(tmp_path / "set")) == 0
    member = tmp_path / "sweep" / "pqn.lr=0.001,pqn.lam=0.5,pqn.eps_end=0.2" / "seed0"
    assert _summary(member)["params_sha256"] == _summary(tmp_path / "set" / "seed0")["params_sha256"]
    assert _summary(member)["hparams"] == {"pqn.lr": 0.001, "pqn.lam": 0.5, "pqn.eps_end": 0.2}
    assert json.loads((tmp_path / "sweep" / "run.json").read_text())["sweep"] == {"pqn.lr": [0.001], "pqn.lam": [0.5],
                                                                                  "pqn.eps_end": [0.2]}


def test_a_vmapped_sweep_gives_each_member_its_values_and_resumes_bit_for_bit(tmp_path):
    config = load_config("pqn_smoke", parse_overrides(TINY))
    sweep = {"pqn.lr": [1e-4, 1e-3], "pqn.eps_decay_fraction": [0.1, 0.5]}
    whole = run_experiment(config, [0], tmp_path / "whole", progress=False, sweep=sweep)
    assert whole.status == "finished"
    rows = members([0], sweep)
    logs = {r.folder: _log(tmp_path / "whole" / r.folder) for r in rows}
    first = {r.folder: logs[r.folder][0] for r in rows}
    for r in rows:  # the learning rate decays linearly from the member's own value; ε from its own schedule
        assert first[r.folder]["lr"] == pytest.approx(r.hparams["pqn.lr"] * 5 / 6, abs=1e-6)  # logs round to 1e-6
    decays = {r.hparams["pqn.eps_decay_fraction"]: first[r.folder]["epsilon"] for r in rows}
    assert decays[0.1] == pytest.approx(0.05) and decays[0.5] > 0.5
    hashes = {_summary(tmp_path / "whole" / r.folder)["params_sha256"] for r in rows}
    assert len(hashes) == 4  # four different programs' outcomes
    run_experiment(config, [0], tmp_path / "resumed", progress=False, sweep=sweep, max_chunks=1)
    run_experiment(config, [0], tmp_path / "resumed", progress=False, sweep=sweep, resume=True)
    for r in rows:
        assert (_summary(tmp_path / "resumed" / r.folder)["params_sha256"]
                == _summary(tmp_path / "whole" / r.folder)["params_sha256"]), r.folder
    with pytest.raises(ValueError, match="--resume: the run swept"):
        run_experiment(config, [0], tmp_path / "resumed", progress=False, sweep={"pqn.lr": [1e-4]}, resume=True)


@pytest.mark.parametrize("config, sweep, message", [
    ("pqn_smoke", {"pqn.gamma": [0.9]}, "the 'pqn' learner sweeps pqn.lr"),
    ("smoke", {"pqn.lr": [1e-4]}, "the 'dqn' learner sweeps no field"),
    ("pqn_smoke", {"pqn.lr": [1e-4, 1e-4]}, "give distinct values"),
    ("pqn_smoke", {"pqn.lam": [0.5, 1.5]}, "pqn.lam"),
])
def test_a_bad_sweep_is_refused_before_anything_is_written(tmp_path, config, sweep, message):
    with pytest.raises(ValueError, match=message):
        run_experiment(load_config(config), [0], tmp_path / "run", progress=False, sweep=sweep)
    assert not (tmp_path / "run").exists()
    with pytest.raises(ValueError, match="--sweep takes key.path=v1,v2"):
        parse_sweep(["pqn.lr=fast"])
