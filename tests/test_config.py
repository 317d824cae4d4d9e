"""Config loading and validation: every error names its field, before anything is compiled."""

import glob

import pytest
import yaml

from lfjax.config import TrainConfig, config_diff, from_dict, load_config, to_dict
from lfjax.experiment import parse_seeds

DYNAMICS_FIELDS = ("enabled", "accel_min", "accel_max", "alpha_min", "alpha_max", "lag_max", "tau_min", "tau_max")
VARIANTS = ["full", "no_dueling", "no_per", "no_stacking", "no_golden_ratio", "no_layernorm", "no_curriculum",
            "full_goal_target", "vanilla_dqn"]


def test_every_config_file_loads():
    files = sorted(glob.glob("configs/*.yaml"))
    names = {load_config(f).run.name for f in files}
    assert set(VARIANTS) <= names


def test_variants_differ_from_paper_only_where_named():
    paper = to_dict(load_config("configs/paper.yaml"))
    expect = {
        "full": set(),
        "no_dueling": {"agent.dueling"},
        "no_per": {"replay.prioritized", "run.snapshot_every"},
        "no_stacking": {"frame_stack"},
        "no_golden_ratio": {"env.action_table"},
        "no_layernorm": {"agent.layer_norm"},
        "no_curriculum": {"curriculum.enabled"},
        "full_goal_target": {"env.target_mode"},
        "vanilla_dqn": {"frame_stack", "agent.dueling", "agent.double_q", "agent.target_update", "replay.prioritized"},
        "full_beta1": {"replay.beta_start", "run.snapshot_every"},
        "full_lr_quarter": {"agent.lr", "run.snapshot_every"},
        "no_dueling_beta1": {"agent.dueling", "replay.beta_start", "run.snapshot_every"},
        "vanilla_dqn_no_layernorm": {"frame_stack", "agent.dueling", "agent.double_q", "agent.target_update",
                                     "replay.prioritized", "agent.layer_norm"},
    }
    for name, fields in expect.items():
        diff = config_diff(paper, to_dict(load_config(f"configs/{name}.yaml")))
        changed = {d.split(":")[0] for d in diff} - {"run.name", "run.label", "run.group"}
        assert changed == fields, (name, changed)


def test_the_default_trains_what_the_recipe_before_validation_trains():
    """configs/pqn.yaml is configs/pqn_budget.yaml validated and stopped: every other field is the same."""
    diff = config_diff(to_dict(load_config("configs/pqn_budget.yaml")), to_dict(load_config("configs/pqn.yaml")))
    validation = {"run.validate_every", "run.validate_episodes", "run.validate_min_success", "run.stop_when_solved",
                  "run.stop_success", "run.confirm_episodes"}
    assert {d.split(":")[0] for d in diff} - {"run.name", "run.label"} == validation


def test_pqn_ablations_differ_from_their_recipe_only_where_named():
    pqn = to_dict(load_config("configs/pqn_budget.yaml"))  # the recipe they were measured with
    expect = {"pqn_no_stacking": {"frame_stack"},
              "pqn_uniform_actions": {"env.action_table"}, "pqn_plain_head": {"agent.dueling"},
              "pqn_no_layernorm": {"agent.layer_norm"},
              "pqn_curriculum": {"curriculum.enabled", "curriculum.phase1_end", "curriculum.phase2_end"},
              "pqn_dynamics": {"env.velocity_obs", "pqn.total_env_steps"}
              | {f"env.dynamics.{k}" for k in DYNAMICS_FIELDS}}
    for name, fields in expect.items():
        diff = config_diff(pqn, to_dict(load_config(f"configs/{name}.yaml")))
        assert {d.split(":")[0] for d in diff} - {"run.name", "run.label", "run.group"} == fields, name


def test_round_trip():
    cfg = load_config("configs/paper.yaml")
    assert from_dict(to_dict(cfg)) == cfg


@pytest.mark.parametrize(
    "data, field",
    [
        ({"agent": {"lr": -1e-3}}, "agent.lr"),
        ({"replay": {"batch_size": 200, "capacity": 100}}, "replay.batch_size"),
        ({"agent": {"tau": 0.0}}, "agent.tau"),
        ({"replay": {"n_step": 0}}, "replay.n_step"),
        ({"replay": {"n_step": 20, "capacity": 200, "warmup": 100}}, "replay.n_step"),
        ({"agent": {"tau": 1.5}}, "agent.tau"),
        ({"exploration": {"eps_start": 0.1, "eps_end": 0.5}}, "exploration.eps_end"),
        ({"episodes": 0}, "episodes"),
        ({"episodes": -5}, "episodes"),
        ({"frame_stack": 0}, "frame_stack"),
        ({"snapshot_every": -1}, "snapshot_every"),
        ({"agent": {"gamma": 1.5}}, "agent.gamma"),
        ({"agent": {"target_update": "sometimes"}}, "agent.target_update"),
        ({"env": {"tau_delay": -1}}, "tau_delay"),
        ({"env": {"num_beams": 0}}, "num_beams"),
        ({"env": {"action_table": "fibonacci"}}, "action_table"),
        ({"curriculum": {"phase1_end": 10, "phase2_end": 5}}, "phase2_end"),
        ({"bogus": 1}, "bogus"),
        ({"agent": {"duelling": True}}, "agent.duelling"),
    ],
)
def test_bad_values_name_the_field(data, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        from_dict({"algorithm": "dqn", "num_envs": 12, **data})  # the paper's DQN reads every section named here


def test_unknown_variant_file_is_a_clear_error():
    with pytest.raises(ValueError, match="does not exist"):
        load_config("configs/no_such_variant.yaml")


@pytest.mark.parametrize("text, seeds", [("0..4", [0, 1, 2, 3, 4]), ("0,2,5", [0, 2, 5]), ("3", [3]), ("2..2", [2])])
def test_seed_ranges(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["4..0", "0..", "-1", "0,0", "1,x", "", "..3", "0..-1"])
def test_malformed_seed_ranges(text):
    with pytest.raises(ValueError, match="seed"):
        parse_seeds(text)


def test_the_dqn_sections_default_to_the_paper_numbers():
    c = TrainConfig()
    assert (c.agent.lr, c.agent.tau, c.agent.gamma, c.replay.capacity, c.replay.batch_size) == (5e-4, 0.005, 0.99, 100_000, 128)
    assert (c.replay.alpha, c.replay.beta_start, c.replay.beta_end) == (0.6, 0.4, 1.0)
    assert (c.frame_stack, c.episodes) == (3, 40_000)
    paper = load_config("paper")
    assert (paper.algorithm, paper.num_envs, paper.curriculum.enabled, paper.run.validate_every) == ("dqn", 12, True, 0)


def test_the_default_is_said_once():
    """TrainConfig's defaults, configs/pqn.yaml and the CLI's default config are one run, and pqn.yaml stands on
    its own: no `inherit:`, no field its learner does not read."""
    import yaml

    from lfjax.cli import DEFAULT_CONFIG
    from lfjax.config import resolve_config
    from lfjax.learners import REGISTRY
    from lfjax.run_files import config_record

    default, shipped = TrainConfig(), load_config(DEFAULT_CONFIG)
    assert default.algorithm == shipped.algorithm == "pqn"
    reported = ("name", "label", "group")
    strip = lambda c: {**config_record(c), "run": {k: v for k, v in config_record(c)["run"].items() if k not in reported}}
    assert strip(default) == strip(shipped)
    raw = yaml.safe_load(resolve_config(DEFAULT_CONFIG).read_text())
    assert "inherit" not in raw
    ignored = REGISTRY["pqn"].ignored
    written = {f"{k}.{j}" for k, v in raw.items() if isinstance(v, dict) for j in v} | set(raw)
    assert not [w for w in written if any(w == i or w.startswith(i + ".") for i in ignored)]


def test_a_record_from_before_the_algorithm_field_is_the_dqn():
    import json
    from pathlib import Path

    from lfjax.config import _merge, from_record

    stored = json.loads(Path("results/runs/full/run.json").read_text())["config"]
    assert "algorithm" not in stored and from_record(stored).algorithm == "dqn"
    assert from_record({**stored, "algorithm": "dqn"}) == from_record(stored)
    reported = {"run": {"label": "", "group": ""}}  # how a run is reported, not what it trains
    assert from_record(stored) == from_dict(_merge(to_dict(load_config("full")), reported))
    # a PQN seed trained before validation inside training existed: no validation, whatever today's default
    budget = json.loads(Path("results/runs/pqn_budget/seed0/run.json").read_text())["config"]
    assert "validate_every" not in budget.get("run", {}) and from_record(budget).run.validate_every == 0


def test_paper_yaml_matches_world_md_field_by_field():
    """configs/paper.yaml against the field table in docs/world.md §11 (the project's own spec)."""
    import re
    from pathlib import Path

    text = Path("docs/world.md").read_text()
    start = text.index("### `configs/paper.yaml`, field by field")
    section = text[start:text.index("Replay storage:", start)]
    rows = re.findall(r"^\| `([a-z_.0-9]+)` \| ([^|]+) \| [^|]+ \|$", section, re.M)
    assert len(rows) >= 50
    flat = {}

    def walk(d, prefix=""):
        for k, v in d.items():
            walk(v, f"{prefix}{k}.") if isinstance(v, dict) else flat.__setitem__(prefix + k, v)

    walk(to_dict(load_config("configs/paper.yaml")))
    for field, value in rows:
        want = yaml.safe_load(value.strip())
        assert field in flat, field
        got = flat[field]
        assert got == want or (isinstance(want, float) and abs(got - want) < 1e-12), (field, got, want)


def test_channel_section_reaches_the_training_distribution():
    """`channel:` (world.md §17) is validated at load time and feeds both learners' episode sampler."""
    import jax

    from lfjax.learners import make_learner

    with pytest.raises(ValueError, match=r"channel: ChannelDistribution\.packet_loss"):
        load_config("configs/pqn_platoon.yaml", {"channel": {"packet_loss": [0.0, 1.5]}})
    with pytest.raises(ValueError, match=r"channel: ChannelDistribution\.delay_max"):
        load_config("configs/smoke.yaml", {"channel": {"delay_max": [4, 9]}})
    for path in ("configs/pqn_platoon.yaml", "configs/smoke.yaml"):
        cfg = load_config(path, {"channel": {"randomise": True, "packet_loss": [0.2, 0.2]}})
        dist = make_learner(cfg).distribution(jax.numpy.zeros((), jax.numpy.int32))
        assert float(dist.sample(jax.random.PRNGKey(0)).packet_loss) == pytest.approx(0.2)
    off = make_learner(load_config("configs/smoke.yaml")).distribution(jax.numpy.zeros((), jax.numpy.int32))
    assert off.channel is None


def test_a_config_recorded_before_the_run_section_is_read_into_it():
    old = {k: v for k, v in to_dict(load_config("pqn")).items() if k != "run"}
    old.update(name="pqn", chunk_steps=640, snapshot_every=2)  # the top-level layout of every earlier run record
    cfg = from_dict(old)
    assert (cfg.run.name, cfg.run.chunk_steps, cfg.run.snapshot_every) == ("pqn", 640, 2)
    assert load_config("pqn", {"chunk_steps": 640}).run.chunk_steps == 640
