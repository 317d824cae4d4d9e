"""Training configuration as frozen dataclasses, loaded from YAML (with `inherit:`), validated up front.

Every error names its field (dotted path) and the allowed range, and is raised before anything is compiled
or written. A YAML file may start with `inherit: other.yaml` (relative to itself) and override any subset.
A config is named by a path or by the name of a shipped config (`pqn`, `paper`, …: `resolve_config`), and
`key.path=value` overrides (`parse_overrides`) are typed by the field they name.
"""

from __future__ import annotations

import dataclasses
import os
import typing
from pathlib import Path
from typing import Any

import yaml

from lfjax.env.config import EnvConfig
from lfjax.env.curriculum import CurriculumConfig
from lfjax.env.geometry import ChannelDistribution
from lfjax.env.reward import RewardConfig
from lfjax.learners import validate_learner
from lfjax.validation import validate


@dataclasses.dataclass(frozen=True)
class AgentConfig:
    dueling: bool = True
    double_q: bool = True
    layer_norm: bool = True
    hidden: int = 256
    num_layers: int = 3
    head_hidden: int = 128
    lr: float = 5e-4
    max_grad_norm: float = 10.0
    gamma: float = 0.99
    huber_delta: float = 1.0
    target_update: str = "soft"  # "soft": Polyak τ every update; "hard": copy every hard_update_every updates
    tau: float = 0.005
    hard_update_every: int = 1000


@dataclasses.dataclass(frozen=True)
class ReplayConfig:
    prioritized: bool = True
    capacity: int = 100_000
    batch_size: int = 128
    alpha: float = 0.6
    beta_start: float = 0.4
    beta_end: float = 1.0
    priority_eps: float = 1e-6
    warmup: int = 1000  # transitions before the first gradient update
    n_step: int = 1  # n-step returns (1 = the paper's one-step TD target); not in the paper, see replay.NStepReplay


@dataclasses.dataclass(frozen=True)
class ExplorationConfig:
    eps_start: float = 1.0
    eps_end: float = 0.02
    eps_decay_episodes: int = 10_000


@dataclasses.dataclass(frozen=True)
class PQNConfig:
    """The parallel Q(λ) learner (`algorithm: pqn`, `lfjax.learners.pqn`): ε-greedy rollouts of `rollout_steps`
    vector steps over `num_envs` envs, Q(λ) returns, then `epochs` passes of `minibatches` minibatches. No
    replay buffer, no target network. The network and γ come from `agent`."""

    total_env_steps: int = 3_000_000  # the training budget per seed, in env steps (rounded up to whole rollouts)
    rollout_steps: int = 32  # T: vector steps per rollout
    lam: float = 0.9  # λ of the Q(λ) return (0: one-step Q-learning targets, 1: Monte-Carlo up to the rollout end)
    epochs: int = 2  # passes over each rollout
    minibatches: int = 8  # per epoch; a minibatch holds num_envs · rollout_steps / minibatches transitions
    optimizer: str = "radam"  # "radam" | "adam"
    lr: float = 3e-4  # initial learning rate
    lr_final: float = 0.0  # decayed linearly to this over all gradient steps (= lr: constant)
    max_grad_norm: float = 10.0  # global-norm gradient clipping
    eps_start: float = 1.0  # ε-greedy exploration: eps_start → eps_end linearly over
    eps_end: float = 0.05
    eps_decay_fraction: float = 0.3  # this fraction of total_env_steps, then eps_end


@dataclasses.dataclass(frozen=True)
class ChannelConfig:
    """Per-episode randomisation of the follower links' channel in training (world.md §17); off by default."""

    randomise: bool = False  # draw every training episode's channel from the ranges below
    delay_min: tuple[int, int] = (4, 4)  # inclusive range of an episode's delay_min, steps (≤ env.tau_delay)
    delay_max: tuple[int, int] = (4, 4)  # an episode's delay_max = max(delay_min, a draw from this range)
    packet_loss: tuple[float, float] = (0.0, 0.0)  # inclusive range of an episode's packet-loss probability
    # inclusive range of an episode's mean loss-burst length, messages ((0, 0): independent losses; else within
    # [1, 100], and env.bursts must be on)
    burst_length: tuple[float, float] = (0.0, 0.0)
    # inclusive range of an episode's platoon size, followers ((0, 0): all of env.num_followers; else ints within
    # [1, env.num_followers], and env.variable_platoon must be on)
    platoon_size: tuple[int, int] = (0, 0)

    def distribution(self, tau_delay: int) -> ChannelDistribution | None:
        """The sampler, or None when off (the sampler then computes exactly what it did before)."""
        if not self.randomise:
            return None
        return ChannelDistribution.make(tuple(self.delay_min), tuple(self.delay_max), tuple(self.packet_loss),
                                        tau_delay=tau_delay, burst_length=tuple(self.burst_length),
                                        platoon_size=tuple(self.platoon_size))


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """How a run is executed and recorded, not what it trains (the `run:` section): its name and results row,
    the compiled loop's chunks, checkpoints, policy snapshots and the running success window."""

    name: str = "pqn"  # the run's name: its default output folder ($LFJAX_RUNS/<name>) and its variant
    label: str = ""  # the variant's row label in results tables and figures; empty: its `name`
    group: str = ""  # the results group it is reported in ("paper protocol", "PQN", "ours"); empty: none
    chunk_steps: int = 320  # vector steps per compiled chunk (host round-trip granularity; PQN: whole rollouts)
    checkpoint_every: int = 10  # chunks between checkpoints
    snapshot_every: int = 0  # chunks between policy snapshots (seed<k>/snapshots/) for validation; 0 = none
    # chunks between greedy validations of every member on Hard and fresh geometries (lfjax.validator), its
    # best parameters kept as the policy; 0 = none (the policy: the final parameters, as the paper keeps)
    validate_every: int = 1
    validate_episodes: int = 512  # validation episodes per geometry, on the validation key
    # validate only once some member's running training success (success_window episodes) reaches this (0: always)
    validate_min_success: float = 0.5
    stop_when_solved: bool = True  # freeze a member once a validation reaches stop_success on both geometries
    # episodes per geometry of a second validation set, played only when a validation reaches stop_success: a member
    # counts as solved when both sets do (0: no confirmation)
    confirm_episodes: int = 512
    # the validation success on both geometries that counts as solved (≥ the solved standard, 0.99; above it is a
    # margin for the noise of the evaluation that reports on other episodes: 0.996 allows 2 failures in 512)
    stop_success: float = 0.996
    success_window: int = 100  # episodes in the running success rate


RUN_FIELDS = tuple(f.name for f in dataclasses.fields(RunConfig))  # top-level keys of configs before `run:`


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """One training run's config, by concern, under one validator:

        run      how it is executed and recorded (`RunConfig`)
        world    `env` (the world, its robots and sensors), `curriculum` (which geometries when), `channel`
                 (the training channel's randomisation)
        learner  `algorithm` (a name in `lfjax.learners.REGISTRY`) and its own section: `pqn`, or the DQN's
                 `episodes`, `replay`, `exploration` and `agent`'s learning fields; `agent`'s network fields,
                 `frame_stack` and `num_envs` serve every learner
    A run's record (`lfjax.run_files.config_record`) holds only what its learner reads.

    The defaults are the default run, PQN as `configs/pqn.yaml` writes it out (a test holds the two equal); the
    DQN's own sections (`episodes`, `replay`, `exploration`, `agent`'s learning fields) default to the paper's
    values, and `configs/paper.yaml` names the rest of the paper's protocol."""

    algorithm: str = "pqn"  # a name in lfjax.learners.REGISTRY: "pqn" (the default), "dqn" (the paper's learner)
    pqn: PQNConfig = dataclasses.field(default_factory=PQNConfig)  # used when algorithm is "pqn"
    env: EnvConfig = dataclasses.field(default_factory=EnvConfig)
    # off: every episode a fresh full-strength geometry (the paper's three phases: configs/paper.yaml)
    curriculum: CurriculumConfig = dataclasses.field(default_factory=lambda: CurriculumConfig(enabled=False))
    agent: AgentConfig = dataclasses.field(default_factory=AgentConfig)
    replay: ReplayConfig = dataclasses.field(default_factory=ReplayConfig)
    exploration: ExplorationConfig = dataclasses.field(default_factory=ExplorationConfig)
    channel: ChannelConfig = dataclasses.field(default_factory=ChannelConfig)  # training channel randomisation
    run: RunConfig = dataclasses.field(default_factory=RunConfig)
    frame_stack: int = 3  # observation frames the policy sees, newest first
    num_envs: int = 256  # parallel envs per seed (the paper: 12)
    episodes: int = 40_000  # DQN's budget per seed, counted over its parallel envs (PQN: pqn.total_env_steps)

    def __post_init__(self) -> None:
        validate(self)
        validate_learner(self)


# ----------------------------------------------------------------------------------------------------------
# dict <-> dataclass


def _from_dict(cls: type, data: Any, path: str) -> Any:
    if not isinstance(data, dict):
        raise ValueError(f"{path or 'config'} must be a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        where = f"{path}." if path else ""
        raise ValueError(f"unknown config key(s) {', '.join(where + k for k in unknown)}; allowed: {sorted(names)}")
    kwargs = {}
    for k, v in data.items():
        t = hints[k]
        sub = f"{path}.{k}" if path else k
        if dataclasses.is_dataclass(t):
            kwargs[k] = _from_dict(t, v, sub)
        elif typing.get_origin(t) is tuple and isinstance(v, list):
            kwargs[k] = tuple(v)
        elif t is float and isinstance(v, int) and not isinstance(v, bool):
            kwargs[k] = float(v)
        elif t is float and isinstance(v, str):
            kwargs[k] = _float_text(sub, v)
        else:
            kwargs[k] = v
    try:
        return cls(**kwargs)
    except ValueError as err:
        if path and not str(err).startswith(("EnvConfig", "RewardConfig", "curriculum")):
            raise ValueError(f"{path}: {err}") from None
        raise


def _float_text(field: str, text: str) -> float:
    # YAML 1.1 (PyYAML) reads `3e-4` (no dot) as a string; the number is what was meant.
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{field} must be a number, got the string {text!r}") from None


def to_dict(cfg: Any) -> dict:
    """Plain nested dict of a config (tuples as lists), the form written to YAML. An env's "auto" follower law
    and topology are written as what they are for its N, so a record says which law ran."""
    out = {}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        out[f.name] = to_dict(v) if dataclasses.is_dataclass(v) else (list(v) if isinstance(v, tuple) else v)
    if isinstance(cfg, EnvConfig):
        out["follower_law"], out["follower_topology"] = cfg.law, cfg.topology
    return out


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(base[k], v) if isinstance(v, dict) and isinstance(base.get(k), dict) else v
    return out


def _load_yaml(path: Path, seen: tuple = ()) -> dict:
    if not path.is_file():
        raise ValueError(f"config file {str(path)!r} does not exist")
    if path.resolve() in seen:
        raise ValueError(f"config inherit cycle through {str(path)!r}")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise ValueError(f"config file {str(path)!r}: {_yaml_problem(err)}") from None
    if not isinstance(data, dict):
        raise ValueError(f"config file {str(path)!r} must hold a mapping")
    parent = data.pop("inherit", None)
    data = upgrade_layout(data)
    if parent is None:
        return data
    return _merge(_load_yaml(path.parent / parent, seen + (path.resolve(),)), data)


def upgrade_layout(data: dict) -> dict:
    """A config mapping in today's layout: the run fields that sat at the top level before the `run:` section
    existed (`chunk_steps: 320`, as in every run recorded before it) move into it; a `run:` value set as well
    wins. Everything else is returned as it is."""
    old = [k for k in RUN_FIELDS if k in data]
    if not old:
        return data
    out = {k: v for k, v in data.items() if k not in old}
    run = out.get("run")
    out["run"] = {**{k: data[k] for k in old}, **(run if isinstance(run, dict) else {})}
    return out


def _yaml_problem(err: yaml.YAMLError) -> str:
    """A YAML error as one line: line and column (1-based), then the problem."""
    mark = getattr(err, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return where + (getattr(err, "problem", None) or str(err).splitlines()[0])


def from_dict(data: dict) -> TrainConfig:
    """A validated `TrainConfig` from a mapping (today's layout, or one recorded before `run:` existed)."""
    return _from_dict(TrainConfig, upgrade_layout(data), "")


# What a record that lacks a field ran with: the field's default before it existed or before PQN became the
# default. Records before `algorithm` are all the DQN's; before validation inside training, nothing validated.
RECORD_BASE = {"algorithm": "dqn", "run": {"validate_every": 0, "validate_episodes": 256, "validate_min_success": 0.0,
                                           "stop_when_solved": False, "stop_success": 0.99, "confirm_episodes": 0}}


def from_record(data: dict) -> TrainConfig:
    """The config a run recorded (`run.json`'s `config`, `config.yaml`): a field it lacks takes `RECORD_BASE`'s
    value, what it ran with, not today's default."""
    return from_dict(_merge(RECORD_BASE, upgrade_layout(data)))


def load_record(path: str | Path) -> TrainConfig:
    """A run's recorded `config.yaml` (`from_record`)."""
    return from_record(yaml.safe_load(Path(path).read_text()) or {})


def load_config(path: str | Path, overrides: dict | None = None) -> TrainConfig:
    """Load a YAML config (a path or a shipped name, following `inherit:`), apply nested `overrides`, validate."""
    data = _load_yaml(resolve_config(path))
    if overrides:
        data = _merge(data, upgrade_layout(overrides))
    return from_dict(data)


# ----------------------------------------------------------------------------------------------------------
# Names of shipped configs (typed `key.path=value` overrides: `lfjax.overrides`)


def config_dirs() -> list[Path]:
    """Where a config name is looked up, in order: `$LFJAX_CONFIGS`, the installed package's `configs/` (a
    wheel ships them there), the checkout's `configs/` (a clone or an editable install)."""
    package = Path(__file__).resolve().parent
    extra = [Path(os.environ["LFJAX_CONFIGS"])] if os.environ.get("LFJAX_CONFIGS") else []
    return [*extra, package / "configs", package.parent / "configs"]


def available_configs() -> list[str]:
    """The names of every shipped config (the first directory of `config_dirs` that holds one wins)."""
    return sorted({p.stem for d in config_dirs() if d.is_dir() for p in d.glob("*.yaml")})


def resolve_config(name: str | Path) -> Path:
    """A config file from a path (`configs/pqn.yaml`, `my.yaml`) or a shipped name (`pqn`); a path that does
    not exist here but names a shipped config (`configs/pqn.yaml` outside the checkout) resolves to it."""
    path = Path(name)
    if path.is_file():
        return path
    for d in config_dirs():
        if (d / f"{path.stem}.yaml").is_file() and path.suffix in ("", ".yaml"):
            return d / f"{path.stem}.yaml"
    raise ValueError(f"config file {str(name)!r} does not exist, nor is {path.stem!r} a shipped config; shipped: "
                     f"{', '.join(available_configs())}")


def config_diff(a: dict, b: dict, prefix: str = "") -> list[str]:
    """Dotted names of the fields where two config dicts differ."""
    out = []
    for k in sorted(set(a) | set(b)):
        va, vb = a.get(k), b.get(k)
        name = f"{prefix}{k}"
        if isinstance(va, dict) and isinstance(vb, dict):
            out += config_diff(va, vb, name + ".")
        elif va != vb:
            out.append(f"{name}: {va!r} != {vb!r}")
    return out


__all__ = ["AgentConfig", "ChannelConfig", "CurriculumConfig", "EnvConfig", "ExplorationConfig", "PQNConfig", "ReplayConfig",
           "RewardConfig", "RunConfig", "TrainConfig", "available_configs", "config_diff", "from_dict", "from_record",
           "load_config", "load_record", "resolve_config", "to_dict", "upgrade_layout"]
