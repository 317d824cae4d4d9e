"""The command line: typed `--set` overrides, `--print-config`, shipped config names, refusals before compiling."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from lfjax import cli
from lfjax.config import load_config, resolve_config
from lfjax.overrides import parse_overrides

ROOT = Path(__file__).resolve().parents[1]
POLICY = ROOT / "results" / "runs" / "pqn" / "seed0"


def test_set_is_typed_by_the_dataclass():
    o = parse_overrides(["pqn.lr=3e-4", "num_envs=64", "channel.delay_min=[2, 4]", "run.name=3", "agent.dueling=false"])
    assert o == {"pqn": {"lr": 3e-4}, "num_envs": 64, "channel": {"delay_min": [2, 4]}, "run": {"name": "3"},
                 "agent": {"dueling": False}}
    assert isinstance(o["pqn"]["lr"], float) and isinstance(o["run"]["name"], str)
    config = load_config("pqn", o)
    assert config.pqn.lr == 3e-4 and config.channel.delay_min == (2, 4) and config.run.name == "3"


@pytest.mark.parametrize("item, says", [("pqn.lrr=1", "unknown config key 'pqn.lrr'"), ("pqn=1", "is a section"),
                                        ("pqn.lr=fast", "pqn.lr must be a number"), ("lr", "key.path=value"),
                                        ("pqn.lr.x=1", "is a value, not a section"),
                                        ("chunk_steps=64", "'chunk_steps' is run.chunk_steps")])
def test_bad_set_names_the_field(item, says):
    with pytest.raises(ValueError, match=says.replace(".", r"\.")):
        parse_overrides([item])


def test_a_range_error_names_the_field():
    with pytest.raises(ValueError, match=r"pqn\.lr must be in \(0, 1\]"):
        load_config("pqn", parse_overrides(["pqn.lr=2"]))


def test_yaml_float_without_a_dot_and_bad_yaml(tmp_path):
    good = tmp_path / "lr.yaml"
    good.write_text(f"inherit: {ROOT / 'configs' / 'pqn.yaml'}\npqn:\n  lr: 3e-4\n")  # YAML 1.1: a string
    assert load_config(good).pqn.lr == 3e-4
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\npqn: [1, 2\nnum_envs: 3\n")
    with pytest.raises(ValueError, match=r"bad\.yaml': line 3, column \d+: ") as err:
        load_config(bad)
    assert "\n" not in str(err.value)


def test_shipped_names_resolve_from_anywhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_config("pqn") == ROOT / "configs" / "pqn.yaml"
    assert resolve_config("configs/quick.yaml") == ROOT / "configs" / "quick.yaml"  # not here: the shipped one
    with pytest.raises(ValueError, match="does not exist, nor is 'nonexistent' a shipped config; shipped: .*pqn"):
        resolve_config("nonexistent")


def test_print_config_prints_the_override_and_exits_before_compiling(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "run.py"), "--config", "pqn", "--set",
                        "pqn.total_env_steps=200000", "--print-config"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    printed = yaml.safe_load(r.stdout)
    assert printed["pqn"]["total_env_steps"] == 200000 and printed["algorithm"] == "pqn"
    assert not (tmp_path / "runs").exists()


def test_a_flag_the_learner_ignores_is_refused(tmp_path, capsys):
    assert cli.train(["--episodes", "500", "--out", str(tmp_path / "r")]) == 2
    assert "--episodes is not used by the 'pqn' learner (pqn); set pqn.total_env_steps instead" in capsys.readouterr().err
    assert cli.train(["--config", "quick", "--set", "pqn.lr=1e-3", "--out", str(tmp_path / "r")]) == 2
    assert "pqn.lr is not used by the 'dqn' learner" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_lfjax_command_lists_its_subcommands():
    r = subprocess.run([sys.executable, "-m", "lfjax.cli", "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and all(s in r.stdout for s in ("train", "evaluate", "export", "figures"))
    r = subprocess.run([sys.executable, "-m", "lfjax.cli", "fly"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "unknown subcommand 'fly'" in r.stderr


@pytest.mark.skipif(not (POLICY / "policy.msgpack").is_file(), reason="no committed PQN policy")
def test_evaluate_takes_a_seed_folder(tmp_path, capsys):
    out = tmp_path / "e.json"
    assert cli.evaluate(["--policy", str(POLICY), "--geometry", "hard", "--episodes", "4", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert set(data["results"]) == {"seed0"} and all(data[k] for k in ("command", "git_commit", "cpu"))
    assert cli.evaluate(["--policy", str(POLICY.parent), "--seed", "99", "--episodes", "4"]) == 2
    assert "holds no seed99" in capsys.readouterr().err


def test_the_cli_names_the_geometries_lfjax_defines():
    from lfjax.env import geometry as geo

    assert cli.GEOMETRIES == geo.GEOMETRIES and cli.EVAL_GEOMETRIES == geo.SOLVED_GEOMETRIES


def test_snapshot_every_is_a_flag():
    args = cli.train_parser().parse_args(["--config", "pqn", "--snapshot-every", "2"])
    assert cli.resolve_train_config(args).run.snapshot_every == 2
    with pytest.raises(ValueError, match=r"run.snapshot_every must be an int in \[0, inf\), got -1"):
        cli.resolve_train_config(cli.train_parser().parse_args(["--snapshot-every", "-1"]))


@pytest.mark.parametrize("setting", ["folder", "off"])
def test_the_compile_cache_is_on_by_default_and_can_be_turned_off(tmp_path, setting):
    cache = tmp_path / "cache"
    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    env["LFJAX_COMPILE_CACHE"] = str(cache) if setting == "folder" else "off"
    r = subprocess.run([sys.executable, "-m", "lfjax.cli", "evaluate", "--policy", "waypoint", "--episodes", "2",
                        "--out", str(tmp_path / "eval.json")], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (cache.is_dir() and any(cache.iterdir())) == (setting == "folder")  # the compiled rollout is kept
