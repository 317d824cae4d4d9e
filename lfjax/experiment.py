"""The host-side training loop, one for every learner (`lfjax.learners`): compiled chunks of `learner.chunk`,
vmapped over seeds and sharded over the visible devices, with logs, a progress bar, orbax checkpoints of the
whole carry, resume and signals.

Only at chunk boundaries does anything come back to the host: per-chunk metrics (one JSONL line per seed),
the progress bar, and every `checkpoint_every` chunks a checkpoint. SIGTERM/SIGINT finish the running
chunk, save, and exit cleanly; a SIGKILL loses at most the chunks since the last checkpoint. Resuming
replays nothing: the restored carry goes into the same compiled program, so a resumed run ends
bit-identical to an uninterrupted one on the same machine.

Canonical execution shape: the run's seed list. Several seeds run as one vmapped program; a single seed runs
the unbatched program (no vmap: a [1, ...] batch makes XLA's CPU matmuls ≈1.5× slower and turns the warm-up
and finished gates from skipped branches into selects). A seed trained alone and the same seed inside
`--seed 0..4` agree closely but not bitwise (vmap changes XLA's fusion); reproduce a figure with the seed list
it was made with.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import yaml
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from lfjax import distributed
from lfjax.config import TrainConfig, config_diff, from_dict
from lfjax.learners import Learner, config_record, make_learner
from lfjax.monitor import LOG_FILE, TensorBoardWriter, pack_log, unpack_log
from lfjax.policy import POLICY_FILE, save_policy
from lfjax.provenance import git_commit, host_cpu, stamp
from lfjax.seeds import parse_seeds

RUN_FILE = "run.json"
CONFIG_FILE = "config.yaml"
CHECKPOINT_DIR = "checkpoints"
SNAPSHOT_DIR = "snapshots"  # per seed: policy snapshots for validation-based selection


REPORTING_FIELDS = ("run.label", "run.group")  # TrainConfig fields a resume may see changed


class TrainingDiverged(RuntimeError):
    """A non-finite loss or Q-value appeared; the last good checkpoint is kept."""


def seed_mesh(num_seeds: int) -> NamedSharding:
    """Shard the seed axis over the largest number of visible devices that divides the seed count."""
    devices = jax.devices()
    n = max(d for d in range(1, len(devices) + 1) if num_seeds % d == 0)
    mesh = Mesh(np.array(devices[:n]), ("seed",))
    return NamedSharding(mesh, PartitionSpec("seed"))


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


@dataclasses.dataclass
class RunResult:
    status: str  # "finished" | "interrupted"
    chunks: int
    out_dir: Path
    carry: Any


class _StopFlag:
    def __init__(self) -> None:
        self.requested = False
        self._old: dict = {}

    def __enter__(self) -> _StopFlag:
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread
                pass
        return self

    def _handle(self, signum, frame) -> None:  # noqa: ARG002
        self.requested = True

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _checkpoint_manager(out_dir: Path):
    import orbax.checkpoint as ocp

    if distributed.is_primary():
        out_dir.mkdir(parents=True, exist_ok=True)
    options = ocp.CheckpointManagerOptions(max_to_keep=2, enable_async_checkpointing=False, create=True)
    return ocp.CheckpointManager((out_dir / CHECKPOINT_DIR).absolute(), options=options)


def prepare_out_dir(out_dir: Path, config: TrainConfig, seeds: list[int], resume: bool) -> None:
    """Refuse to mix runs: a fresh run needs an empty/new directory; a resume needs the same config and seeds
    and a checkpoint. Raises ValueError before anything is compiled or written."""
    run_file = out_dir / RUN_FILE
    if resume:
        if not run_file.is_file():
            raise ValueError(f"--resume: {str(out_dir)!r} holds no run (no {RUN_FILE})")
        stored = json.loads(run_file.read_text())
        # Parsed first, so a field added to the config since the run started compares at its default.
        diff = _training_diff(config_record(from_dict(stored["config"])), config_record(config))
        if diff:
            raise ValueError("--resume: the config differs from the checkpoint's in: " + "; ".join(diff))
        if stored["seeds"] != seeds:
            raise ValueError(f"--resume: the run has seeds {stored['seeds']}, not {seeds}")
        ckpt = out_dir / CHECKPOINT_DIR
        if not ckpt.is_dir() or not any(p.name.isdigit() for p in ckpt.iterdir()):
            raise ValueError(f"--resume: no checkpoint under {str(ckpt)!r}")
        return
    if run_file.exists():
        stored = json.loads(run_file.read_text())
        same = stored.get("seeds") == seeds and not _training_diff(
            config_record(from_dict(stored.get("config", {}))), config_record(config))
        what = "this run (use --resume to continue it)" if same else "a different run"
        raise ValueError(f"--out {str(out_dir)!r} already holds {what}")
    if out_dir.exists() and any(out_dir.iterdir()):
        raise ValueError(f"--out {str(out_dir)!r} exists and is not empty")


def _training_diff(a: dict, b: dict) -> list[str]:
    """`config_diff` without the fields that say how a run is reported, not what it trains."""
    return [d for d in config_diff(a, b) if d.split(":")[0] not in REPORTING_FIELDS]


def _log_line(metrics: dict, i: int, chunk: int, elapsed: float) -> str:
    row = {"chunk": chunk, "wall_s": round(elapsed, 2)}
    for k, v in metrics.items():
        x = np.asarray(v)[i]
        row[k] = [_json_number(y) for y in x.tolist()] if x.ndim else _json_number(x.item())  # [N] → a list
    return json.dumps(row)


def _json_number(x: bool | int | float) -> bool | int | float | str:
    return x if isinstance(x, (bool, int)) else (round(x, 6) if math.isfinite(x) else str(x))


def _truncate_logs(out_dir: Path, seeds: list[int], last_chunk: int) -> None:
    for s in seeds:
        unpack_log(out_dir / f"seed{s}")  # a finished run's log was packed; a resume appends to it again
        log = out_dir / f"seed{s}" / LOG_FILE
        if log.is_file():
            keep = [ln for ln in log.read_text().splitlines() if ln and json.loads(ln)["chunk"] <= last_chunk]
            log.write_text("".join(ln + "\n" for ln in keep))


@functools.lru_cache(maxsize=8)
def _programs(factory: Callable, config: TrainConfig, num_seeds: int) -> tuple[Any, NamedSharding, Any, Any]:
    """(learner, seed sharding, jitted init, jitted chunk) for `num_seeds` seeds, built once per process and
    (learner factory, config, seed count): a second run of the same config in one process (a resume, a test)
    neither traces nor compiles again."""
    learner = factory(config)
    sharding = seed_mesh(num_seeds)
    init = jax.jit(over_seeds(learner.init, num_seeds), out_shardings=sharding)
    chunk_fn = jax.jit(over_seeds(learner.chunk, num_seeds), in_shardings=(sharding,), out_shardings=sharding,
                       donate_argnums=0)
    return learner, sharding, init, chunk_fn


def over_seeds(fn, num_seeds: int):
    """`fn` (one seed's pytree → pytree) lifted to a leading [S] seed axis: `vmap` for several seeds, the
    unbatched `fn` between a free squeeze and expand for one (checkpoints and logs keep the [1, ...] axis)."""
    if num_seeds > 1:
        return jax.vmap(fn)

    def one(x):
        out = fn(jax.tree_util.tree_map(lambda a: a[0], x))
        return jax.tree_util.tree_map(lambda a: a[None], out)

    return one


def run_experiment(
    config: TrainConfig,
    seeds: list[int],
    out_dir: str | Path,
    resume: bool = False,
    progress: bool = True,
    max_chunks: int | None = None,
    command: str | None = None,
    tensorboard: bool = False,
) -> RunResult:
    """Train `seeds` (one program; vmapped when several) under `config` into `out_dir`. `max_chunks` stops early
    (tests); `tensorboard` mirrors the logs' scalars for TensorBoard (`lfjax.monitor`)."""
    out_dir = Path(out_dir)
    prepare_out_dir(out_dir, config, seeds, resume)
    distributed.barrier("lfjax: the run's folder checked")  # by every process before one writes to it
    primary = distributed.is_primary()  # of several processes, process 0 alone writes the run's files
    board = TensorBoardWriter(out_dir, seeds) if tensorboard and primary else None  # fails before any compile
    learner, sharding, init, chunk_fn = _programs(make_learner, config, len(seeds))
    keys = _seed_keys(seeds, sharding)

    mngr = _checkpoint_manager(out_dir)
    carry, chunk = _start(out_dir, config, seeds, learner, init, keys, sharding, mngr, resume, command)

    bar = _progress_bar(learner, config, seeds) if progress and primary else None
    t0, last_saved, status = time.time(), chunk, "finished"
    steps_before = int(np.min(np.asarray(distributed.gather(carry.env_steps))))
    with _StopFlag() as stop:
        while not bool(np.all(np.asarray(distributed.gather(carry.finished)))):
            if max_chunks is not None and chunk >= max_chunks:
                status = "interrupted"
                break
            t_chunk = time.time()
            new_carry, metrics = chunk_fn(carry)
            metrics = jax.device_get(distributed.gather(metrics))
            _check_finite(metrics, seeds, chunk + 1, last_saved, out_dir)
            carry, chunk = new_carry, chunk + 1
            if primary:
                _write_logs(out_dir, seeds, metrics, chunk, time.time() - t0, board)
            if config.run.snapshot_every and chunk % config.run.snapshot_every == 0:
                _snapshot(out_dir, seeds, learner, carry, config, metrics)
            done_all, stop_now = bool(np.all(metrics["finished"])), distributed.any_process(stop.requested)
            if chunk % config.run.checkpoint_every == 0 or done_all or stop_now:
                mngr.save(chunk, args=_save_args(carry))
                mngr.wait_until_finished()
                last_saved = chunk
            if bar is not None:
                _update_bar(bar, learner, config, metrics, time.time() - t_chunk)
            if stop_now:  # every process stops at the same chunk
                status = "interrupted"
                break
    for opened in (bar, board):
        if opened is not None:
            opened.close()
    if status == "finished":
        _export(out_dir, seeds, learner, distributed.gather(carry), config, time.time() - t0, steps_before)
    mngr.close()
    distributed.barrier("lfjax: the run's files written")  # before any process reads them (or exits)
    return RunResult(status=status, chunks=chunk, out_dir=out_dir, carry=carry)


def _start(out_dir: Path, config: TrainConfig, seeds: list[int], learner: Learner, init: Any, keys: jax.Array,
           sharding: NamedSharding, mngr: Any, resume: bool, command: str | None) -> tuple[Any, int]:
    """(carry, chunk): restored from the latest checkpoint on a resume (its logs cut back to it, the resume
    recorded), else fresh from the seeds' keys with the config and run metadata written."""
    chunk = 0
    if resume:
        abstract = jax.eval_shape(jax.vmap(learner.init), keys)
        abstract = jax.tree_util.tree_map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=sharding), abstract)
        chunk = mngr.latest_step()
        try:
            import orbax.checkpoint as ocp

            carry = mngr.restore(chunk, args=ocp.args.StandardRestore(abstract))
        except Exception as err:  # noqa: BLE001
            raise ValueError(f"checkpoint {str(out_dir / CHECKPOINT_DIR / str(chunk))!r} is corrupt or unreadable: "
                             f"{type(err).__name__}: {str(err)[:300]}") from None
        if not distributed.is_primary():
            return carry, chunk
        _truncate_logs(out_dir, seeds, chunk)
        # A resume is bit-identical only under the same compiled code on the same kind of CPU: record both.
        meta = json.loads((out_dir / RUN_FILE).read_text())
        meta.setdefault("resumes", []).append({"chunk": chunk, "git_commit": git_commit(), "jax": jax.__version__,
                                               "cpu": host_cpu(), "command": command, "time": time.ctime()})
        (out_dir / RUN_FILE).write_text(json.dumps(meta, indent=1))
    else:
        carry = init(keys)
        if not distributed.is_primary():
            return carry, chunk
        meta = {"config": config_record(config), "seeds": seeds, "git_commit": git_commit(), "command": command,
                "jax": jax.__version__, "devices": [str(d) for d in jax.devices()], "cpu": host_cpu(),
                "started": time.ctime()} | ({"processes": jax.process_count()} if distributed.several() else {})
        (out_dir / CONFIG_FILE).write_text(yaml.safe_dump(config_record(config), sort_keys=False))
        (out_dir / RUN_FILE).write_text(json.dumps(meta, indent=1))
    for s in seeds:
        (out_dir / f"seed{s}").mkdir(exist_ok=True)
    return carry, chunk


def _seed_keys(seeds: list[int], sharding: NamedSharding) -> jax.Array:
    """[S, 2] PRNG keys of the seeds, placed by `sharding` (over several processes: each its own shards)."""
    keys = np.stack([np.asarray(jax.random.PRNGKey(s)) for s in seeds])
    if distributed.several():
        return jax.make_array_from_callback(keys.shape, sharding, lambda index: keys[index])
    return jax.device_put(jnp.stack([jax.random.PRNGKey(s) for s in seeds]), sharding)


def _progress_bar(learner: Learner, config: TrainConfig, seeds: list[int]) -> Any:
    """A tqdm bar over the learner's budget, saying that the first chunk compiles."""
    from tqdm import tqdm

    unit = {"episodes": "ep", "env_steps": "step"}.get(learner.budget_metric, learner.budget_metric)
    bar = tqdm(total=learner.budget, unit=unit, desc=f"{config.run.name} seeds {seeds[0]}..{seeds[-1]}",
               dynamic_ncols=True)
    bar.set_postfix_str("compiling the training program (once per process) …")
    bar.refresh()
    return bar


def _check_finite(metrics: dict, seeds: list[int], chunk: int, last_saved: int, out_dir: Path) -> None:
    """Stop the run on a non-finite loss or Q value in `chunk`, naming the seeds and the checkpoint kept."""
    bad = ~np.isfinite(metrics["loss"]) | ~np.isfinite(metrics["q_abs_max"])
    if bad.any():
        which = [seeds[i] for i in np.flatnonzero(bad)]
        raise TrainingDiverged(f"non-finite loss/Q in chunk {chunk} (seeds {which}); "
                               f"the last good checkpoint (chunk {last_saved}) is kept in {out_dir}")


def _update_bar(bar: Any, learner: Learner, config: TrainConfig, metrics: dict, chunk_s: float) -> None:
    bar.n = min(int(np.mean(metrics[learner.budget_metric])), learner.budget)
    sps = np.sum(metrics["live_steps"]) * config.num_envs / max(chunk_s, 1e-9)
    bar.set_postfix(phase=int(np.max(metrics["phase"])), eps=f"{np.mean(metrics['epsilon']):.3f}",
                    success=f"{np.mean(metrics['success_window']):.2f}", steps_s=f"{sps:,.0f}")
    bar.refresh()


def _write_logs(out_dir: Path, seeds: list[int], metrics: dict, chunk: int, elapsed: float, board: Any) -> None:
    """One log line per seed for this chunk (and its TensorBoard scalars)."""
    for i, s in enumerate(seeds):
        line = _log_line(metrics, i, chunk, elapsed)
        with open(out_dir / f"seed{s}" / LOG_FILE, "a") as f:
            f.write(line + "\n")
        if board is not None:
            board.write(s, json.loads(line))


def _save_args(carry: Any):
    import orbax.checkpoint as ocp

    return ocp.args.StandardSave(carry)


def _snapshot(out_dir: Path, seeds: list[int], learner: Learner, carry: Any, config: TrainConfig,
              metrics: dict) -> None:
    """Each still-training seed's current policy → seed<k>/snapshots/ep<episodes>.msgpack (for validation-based
    selection, `scripts/select_policy.py`). A finished seed's params no longer change, so it writes nothing."""
    all_params = distributed.gather(carry.train.params)  # every process takes part; process 0 writes
    for i, s in enumerate(seeds if distributed.is_primary() else ()):
        if int(metrics["live_steps"][i]) == 0:
            continue
        eps = int(metrics["episodes"][i])
        params = jax.tree_util.tree_map(lambda x, i=i: x[i], all_params)
        save_policy(out_dir / f"seed{s}" / SNAPSHOT_DIR / f"ep{eps:06d}.msgpack", params, learner.network,
                    config.frame_stack, config.env, extra={"variant": config.run.name, "seed": s, "episodes": eps})


def meta_command(out_dir: Path) -> str:
    """The training command of the run in `out_dir` (its run record's, the last resume's if any)."""
    meta = json.loads((out_dir / RUN_FILE).read_text())
    resumes = meta.get("resumes") or [meta]
    return resumes[-1].get("command") or meta.get("command") or "lfjax.experiment.run_experiment (no command given)"


def _export(out_dir: Path, seeds: list[int], learner: Learner, carry: Any, config: TrainConfig,
            wall_s: float, steps_before: int) -> None:
    """Write each seed's final policy file and a summary (process 0 of several: `carry` is gathered)."""
    env_steps = int(np.min(np.asarray(carry.env_steps))) - steps_before
    for i, s in enumerate(seeds if distributed.is_primary() else ()):
        params = jax.tree_util.tree_map(lambda x, i=i: x[i], carry.train.params)
        save_policy(out_dir / f"seed{s}" / POLICY_FILE, params, learner.network, config.frame_stack, config.env,
                    extra={"variant": config.run.name, "seed": s})
        summary = {
            **stamp(meta_command(out_dir)), "seed": s, "episodes": int(carry.episodes[i]), "env_steps": int(carry.env_steps[i]),
            "updates": int(carry.train.updates[i]), "params_sha256": params_hash(carry, i),
            "success_window": float(np.sum(carry.env_state.recent_success[i]) / config.run.success_window),
            "wall_s_this_process": round(wall_s, 1), "env_steps_this_process": env_steps,
        }
        (out_dir / f"seed{s}" / "summary.json").write_text(json.dumps(summary, indent=1))
        pack_log(out_dir / f"seed{s}")


__all__ = ["RunResult", "TrainingDiverged", "over_seeds", "params_hash", "parse_seeds", "run_experiment"]
