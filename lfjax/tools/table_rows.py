"""The rows of Table 2 and its figures (scripts/make_figures.py, `lfjax.tools.figures`): which variants of
`RESULTS`/runs are reported and in what order, each row's label and group (from its config or the run folder's
variant.yaml), and where the results are (`RESULTS`, set by `lfjax.tools.figures.make_figures` from --results)."""

from __future__ import annotations

import functools
from pathlib import Path

import yaml

from lfjax.resources import repository_root

# The clone this package runs from (its results/ and configs/), else the working directory (a wheel in a clone).
ROOT = repository_root() or Path.cwd()
RESULTS = ROOT / "results"  # `lfjax.tools.figures.make_figures` sets it from --results
# A row's label and group are data: `run.label` and `run.group` in configs/<variant>.yaml, or the run folder's
# variant.yaml where the row has no config of its own (`variant_meta`). The
# groups this script lays out: the paper-protocol rows (their own figure panels and phase table), the PQN block.
PAPER_GROUP, PQN_GROUP = "paper protocol", "PQN"
# The order of the rows in every table and figure (a variant not listed follows, by name): the paper's protocol,
# each row beside its diagnostics and redraw, then the PQN rows, each beside its retrain with snapshots.
ROW_ORDER = ["full", "full_snapshots", "full_beta1", "full_lr_quarter", "no_dueling", "no_dueling_beta1", "no_per",
             "no_stacking", "no_golden_ratio", "vanilla_dqn", "vanilla_dqn_no_layernorm", "no_layernorm",
             "no_curriculum", "full_goal_target", "pqn", "pqn_budget", "pqn_snapshots"] + [
    r for v in ("pqn_no_stacking", "pqn_uniform_actions", "pqn_plain_head", "pqn_no_layernorm", "pqn_curriculum")
    for r in (v, f"{v}_snapshots")]
# A run no shipped config describes (a validation-selected copy, scripts/select_policy.py) is one of ours.
UNCONFIGURED = ("{name} (ours)", "ours")


def reported_variants(runs: Path, only: list[str] | None = None) -> list[str]:
    """The variants (folders of `runs`) the tables report, in row order (`ROW_ORDER`, then the rest by name);
    `only` keeps those named. Platoon leaders solve another task (N followers, its own success mode):
    results/platoon/ scores them."""
    if not runs.is_dir():
        return []
    folders = {p.name for p in runs.glob("*") if p.is_dir()}
    variants = [v for v in ROW_ORDER if v in folders] + sorted(folders - set(ROW_ORDER))
    return [v for v in variants if (only is None or v in only) and _num_followers(runs / v) == 1]


@functools.cache
def variant_meta(name: str) -> tuple[str, str]:
    """(label, group) of a variant: `label` (empty: `name`) and `group` of its shipped config, the YAML of that
    name (`lfjax.config.config_dirs`: `$LFJAX_CONFIGS` first); else those of the run folder's `variant.yaml`
    (a row trained from another config with a command-line flag, e.g. `--snapshot-every`). A run's saved
    config.yaml is not read: runs saved before the fields existed lack them. Neither: `UNCONFIGURED`.
    Cached per name (`variant_meta.cache_clear()` forgets, as each `make_figures` call does)."""
    from lfjax.config import available_configs, load_config

    if name in available_configs():
        config = load_config(name)
        return config.run.label or config.run.name, config.run.group
    described = RESULTS / "runs" / name / "variant.yaml"
    if described.is_file():
        meta = yaml.safe_load(described.read_text())
        return meta.get("label") or name, meta.get("group", "")
    return UNCONFIGURED[0].format(name=name), UNCONFIGURED[1]


def _label(v: str) -> str:
    return variant_meta(v)[0]


def _group(v: str) -> str:
    return variant_meta(v)[1]


def _num_followers(run: Path) -> int:
    """env.num_followers of the run's resolved config (1 without a config)."""
    cfg = run / "config.yaml"
    return int((yaml.safe_load(cfg.read_text()) or {}).get("env", {}).get("num_followers", 1)) if cfg.is_file() else 1
