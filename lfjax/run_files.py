"""What a run writes, member by member: its log lines, policy snapshots, final policies and summaries.

A run's members are the rows of its batch: one per seed (folder `seed<k>/`), or in a hyperparameter sweep one
per (value combination, seed), folder `<field>=<value>[,…]/seed<k>/` (`members`). Every writer takes the
members, so a sweep member logs and saves exactly like a seed.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from pathlib import Path
from typing import Any, NamedTuple

import jax
import numpy as np
import yaml

from lfjax import distributed
from lfjax.config import TrainConfig, to_dict
from lfjax.learners import REGISTRY
from lfjax.monitor import LOG_FILE, pack_log, read_log, unpack_log
from lfjax.policy import POLICY_FILE, save_policy
from lfjax.provenance import git_commit, host_cpu, stamp
from lfjax.validator import summary as validation_summary

RUN_FILE = "run.json"
CONFIG_FILE = "config.yaml"
SNAPSHOT_DIR = "snapshots"  # per seed: policy snapshots for validation-based selection
LAST_POLICY_FILE = "policy_last.msgpack"  # with validation: the final parameters (policy.msgpack: the best)


class Member(NamedTuple):
    """One row of the run's batch: its folder under the run, its seed, its swept values (None: none)."""

    folder: str
    seed: int
    hparams: dict[str, float] | None = None


def config_record(config: TrainConfig) -> dict:
    """The config as its learner reads it: `to_dict` less the fields the learner `ignored` (a PQN config holds
    no replay section). What a run writes to `config.yaml` and `run.json` and `--print-config` shows;
    `lfjax.config.from_record` reads it back (an absent field takes its default, which the learner does not read)."""
    return _without(to_dict(config), getattr(REGISTRY[config.algorithm], "ignored", {}))


def _without(d: dict, dotted: Any, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        name = prefix + k
        if name in dotted:
            continue
        out[k] = _without(v, dotted, name + ".") if isinstance(v, dict) else v
    return out


def write_record(out_dir: Path, config: TrainConfig, seeds: list[int], sweep: dict | None, command: str) -> None:
    """A new run's record: `config.yaml` (its `config_record`) and `run.json` (the record, the seeds, the sweep
    and where it ran: commit, command, JAX, devices, CPU)."""
    meta = {"config": config_record(config), "seeds": seeds, **({"sweep": sweep} if sweep else {}),
            "git_commit": git_commit(), "command": command,
            "jax": jax.__version__, "devices": [str(d) for d in jax.devices()], "cpu": host_cpu(),
            "started": time.ctime()} | ({"processes": jax.process_count()} if distributed.several() else {})
    (out_dir / CONFIG_FILE).write_text(yaml.safe_dump(config_record(config), sort_keys=False))
    (out_dir / RUN_FILE).write_text(json.dumps(meta, indent=1))


def members(seeds: list[int], sweep: dict[str, list[float]] | None = None) -> list[Member]:
    """The batch rows: each seed; with a sweep, each value combination (fields in the order given, the first
    varying slowest) × each seed."""
    if not sweep:
        return [Member(f"seed{s}", s) for s in seeds]
    out = []
    for combo in itertools.product(*sweep.values()):
        hp = dict(zip(sweep, combo))
        name = ",".join(f"{k}={v:g}" for k, v in hp.items())
        out += [Member(f"{name}/seed{s}", s, hp) for s in seeds]
    return out


def _tree_hash(tree: Any) -> str:
    import hashlib

    h = hashlib.sha256()
    for leaf in jax.tree_util.tree_leaves(jax.device_get(tree)):
        h.update(np.ascontiguousarray(leaf).tobytes())
    return h.hexdigest()


def params_hash(carry: Any, seed_index: int | None = None) -> str:
    """SHA-256 of the online parameters (of one seed, or of all)."""
    params = carry.train.params
    if seed_index is not None:
        params = jax.tree_util.tree_map(lambda x: x[seed_index], params)
    return _tree_hash(params)


def log_line(metrics: dict, i: int, chunk: int, elapsed: float) -> str:
    row = {"chunk": chunk, "wall_s": round(elapsed, 2)}
    for k, v in metrics.items():
        x = np.asarray(v)[i]
        row[k] = [_json_number(y) for y in x.tolist()] if x.ndim else _json_number(x.item())  # [N] → a list
    return json.dumps(row)


def _json_number(x: bool | int | float) -> bool | int | float | str:
    return x if isinstance(x, (bool, int)) else (round(x, 6) if math.isfinite(x) else str(x))


def truncate_logs(out_dir: Path, rows: list[Member], last_chunk: int) -> None:
    """Each member's log cut back to `last_chunk` (a resume continues from the checkpoint)."""
    for m in rows:
        unpack_log(out_dir / m.folder)  # a finished run's log was packed; a resume appends to it again
        log = out_dir / m.folder / LOG_FILE
        if log.is_file():
            keep = [ln for ln in log.read_text().splitlines() if ln and json.loads(ln)["chunk"] <= last_chunk]
            log.write_text("".join(ln + "\n" for ln in keep))


def write_logs(out_dir: Path, rows: list[Member], metrics: dict, chunk: int, elapsed: float, board: Any) -> None:
    """One log line per member for this chunk (and its TensorBoard scalars)."""
    for i, m in enumerate(rows):
        line = log_line(metrics, i, chunk, elapsed)
        with open(out_dir / m.folder / LOG_FILE, "a") as f:
            f.write(line + "\n")
        if board is not None:
            board.write(m.folder, json.loads(line))


def snapshot(out_dir: Path, rows: list[Member], network: Any, carry: Any, config: TrainConfig,
             metrics: dict) -> None:
    """Each still-training member's current policy → <member>/snapshots/ep<episodes>.msgpack (for validation-based
    selection, `scripts/select_policy.py`). A finished member's params no longer change, so it writes nothing."""
    all_params = distributed.gather(carry.train.params)  # every process takes part; process 0 writes
    for i, m in enumerate(rows if distributed.is_primary() else ()):
        if int(metrics["live_steps"][i]) == 0:
            continue
        eps = int(metrics["episodes"][i])
        params = jax.tree_util.tree_map(lambda x, i=i: x[i], all_params)
        save_policy(out_dir / m.folder / SNAPSHOT_DIR / f"ep{eps:06d}.msgpack", params, network, config.frame_stack,
                    config.env, extra={"variant": config.run.name, "seed": m.seed, "episodes": eps, **_swept(m)})


def _swept(m: Member) -> dict:
    return {"hparams": m.hparams} if m.hparams else {}


def meta_command(out_dir: Path) -> str:
    """The training command of the run in `out_dir` (its run record's, the last resume's if any)."""
    meta = json.loads((out_dir / RUN_FILE).read_text())
    resumes = meta.get("resumes") or [meta]
    return resumes[-1].get("command") or meta.get("command") or "lfjax.experiment.run_experiment (no command given)"


def export(out_dir: Path, rows: list[Member], learner: Any, carry: Any, config: TrainConfig,
           wall_s: float, steps_before: int, vstate: Any = None) -> None:
    """Write each member's policy file and a summary (process 0 of several: `carry` is gathered). With
    validation (`vstate`, `lfjax.validator`) the policy is the member's best validated parameters and the final
    ones go to `policy_last.msgpack`; without, the final parameters."""
    network = learner.network
    env_steps = int(np.min(np.asarray(carry.env_steps))) - steps_before
    for i, m in enumerate(rows if distributed.is_primary() else ()):
        final = jax.tree_util.tree_map(lambda x, i=i: x[i], carry.train.params)
        params = final if vstate is None else jax.tree_util.tree_map(lambda x, i=i: x[i], vstate.best_params)
        extra = {"variant": config.run.name, "seed": m.seed, **_swept(m)}
        save_policy(out_dir / m.folder / POLICY_FILE, params, network, config.frame_stack, config.env, extra=extra)
        summary = {
            **stamp(meta_command(out_dir)), "seed": m.seed, **_swept(m), "episodes": int(carry.episodes[i]),
            "env_steps": int(carry.env_steps[i]), "updates": int(carry.train.updates[i]),
            "params_sha256": _tree_hash(params),
            "success_window": float(np.sum(carry.env_state.recent_success[i]) / config.run.success_window),
            "wall_s_this_process": round(wall_s, 1), "env_steps_this_process": env_steps,
        }
        if vstate is not None:
            save_policy(out_dir / m.folder / LAST_POLICY_FILE, final, network, config.frame_stack, config.env,
                        extra={**extra, "last": True})
            summary["params_sha256_last"] = _tree_hash(final)
            summary["validation"] = validation_summary(vstate, i, config, learner.budget_metric,
                                                       read_log(out_dir / m.folder))
        (out_dir / m.folder / "summary.json").write_text(json.dumps(summary, indent=1))
        pack_log(out_dir / m.folder)
