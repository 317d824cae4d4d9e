"""The host-side training loop, one for every learner (`lfjax.learners`): compiled chunks of `learner.chunk`,
vmapped over seeds (or the members of a hyperparameter sweep, `lfjax.run_files.members`) and sharded over the
visible devices, of one process or several (`lfjax.distributed`), with logs, a progress bar, orbax checkpoints
of the whole carry, resume and signals.

Only at chunk boundaries does anything come back to the host: per-chunk metrics (one JSONL line per seed),
the progress bar, every `run.validate_every` chunks a compiled validation of every member that keeps its best
parameters and can stop it (`lfjax.validator`), and every `checkpoint_every` chunks a checkpoint.
SIGTERM/SIGINT finish the running chunk, save, and exit cleanly; a SIGKILL loses at most the chunks since the
last checkpoint. Resuming replays nothing: the restored carry (and validation state) goes into the same compiled
program, so a resumed run ends bit-identical to an uninterrupted one on the same machine.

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
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import numpy as np
from jax.sharding import NamedSharding

from lfjax import distributed, validator
from lfjax.batch import over_seeds, place, seed_mesh
from lfjax.config import TrainConfig, config_diff, from_record
from lfjax.learners import REGISTRY, Learner, make_learner
from lfjax.monitor import TensorBoardWriter
from lfjax.provenance import git_commit, host_cpu
from lfjax.run_files import (
    CONFIG_FILE,
    RUN_FILE,
    SNAPSHOT_DIR,
    Member,
    config_record,
    export,
    members,
    params_hash,
    snapshot,
    truncate_logs,
    write_logs,
    write_record,
)
from lfjax.seeds import parse_seeds

CHECKPOINT_DIR = "checkpoints"


REPORTING_FIELDS = ("run.label", "run.group")  # TrainConfig fields a resume may see changed


class TrainingDiverged(RuntimeError):
    """A non-finite loss or Q-value appeared; the last good checkpoint is kept."""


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


def prepare_out_dir(out_dir: Path, config: TrainConfig, seeds: list[int], resume: bool, sweep: dict | None = None) -> None:
    """Refuse to mix runs: a fresh run needs an empty/new directory; a resume needs the same config and seeds
    and a checkpoint. Raises ValueError before anything is compiled or written."""
    run_file = out_dir / RUN_FILE
    if resume:
        if not run_file.is_file():
            raise ValueError(f"--resume: {str(out_dir)!r} holds no run (no {RUN_FILE})")
        stored = json.loads(run_file.read_text())
        # Parsed first, so a field added to the config since the run started compares at its default.
        diff = _training_diff(config_record(from_record(stored["config"])), config_record(config))
        if diff:
            raise ValueError("--resume: the config differs from the checkpoint's in: " + "; ".join(diff))
        if stored["seeds"] != seeds:
            raise ValueError(f"--resume: the run has seeds {stored['seeds']}, not {seeds}")
        if stored.get("sweep") != sweep:
            raise ValueError(f"--resume: the run swept {stored.get('sweep')}, not {sweep}")
        ckpt = out_dir / CHECKPOINT_DIR
        if not ckpt.is_dir() or not any(p.name.isdigit() for p in ckpt.iterdir()):
            raise ValueError(f"--resume: no checkpoint under {str(ckpt)!r}")
        return
    if run_file.exists():
        stored = json.loads(run_file.read_text())
        same = stored.get("seeds") == seeds and not _training_diff(
            config_record(from_record(stored.get("config", {}))), config_record(config))
        what = "this run (use --resume to continue it)" if same else "a different run"
        raise ValueError(f"--out {str(out_dir)!r} already holds {what}")
    if out_dir.exists() and any(out_dir.iterdir()):
        raise ValueError(f"--out {str(out_dir)!r} exists and is not empty")


def _training_diff(a: dict, b: dict) -> list[str]:
    """`config_diff` without the fields that say how a run is reported, not what it trains."""
    return [d for d in config_diff(a, b) if d.split(":")[0] not in REPORTING_FIELDS]


@functools.lru_cache(maxsize=8)
def _programs(factory: Callable, config: TrainConfig, num_seeds: int,
              swept: tuple[str, ...] = ()) -> tuple[Any, NamedSharding, Any, Any]:
    """(learner, seed sharding, jitted init, jitted chunk) for `num_seeds` members, built once per process and
    (learner factory, config, member count, swept fields): a second run of the same config in one process (a
    resume, a test) neither traces nor compiles again."""
    learner = factory(config)
    sharding = seed_mesh(num_seeds)
    init = jax.jit(over_seeds(_member_init(learner, swept), num_seeds), out_shardings=sharding)
    chunk_fn = jax.jit(over_seeds(learner.chunk, num_seeds), in_shardings=(sharding,), out_shardings=sharding,
                       donate_argnums=0)
    return learner, sharding, init, chunk_fn


def run_experiment(
    config: TrainConfig,
    seeds: list[int],
    out_dir: str | Path,
    resume: bool = False,
    progress: bool = True,
    max_chunks: int | None = None,
    command: str | None = None,
    tensorboard: bool = False,
    sweep: dict[str, list[float]] | None = None,
) -> RunResult:
    """Train `seeds` (one program; vmapped when several) under `config` into `out_dir`; `sweep` (a field of the
    learner's `sweepable` → values) makes every value combination × seed a member (`lfjax.run_files.members`).
    `max_chunks` stops early (tests); `tensorboard` mirrors the logs for TensorBoard (`lfjax.monitor`)."""
    out_dir = Path(out_dir)
    sweep = _check_sweep(config, sweep)
    prepare_out_dir(out_dir, config, seeds, resume, sweep)
    distributed.barrier("lfjax: the run's folder checked")  # by every process before one writes to it
    primary = distributed.is_primary()  # of several processes, process 0 alone writes the run's files
    rows = members(seeds, sweep)
    board = TensorBoardWriter(out_dir, [m.folder for m in rows]) if tensorboard and primary else None
    learner, sharding, init, chunk_fn = _programs(make_learner, config, len(rows), tuple(sweep or ()))
    checks = validator.programs(config, learner.network, len(rows), sharding) if config.run.validate_every else None
    init_args, mngr = _init_args(rows, sharding), _checkpoint_manager(out_dir)
    carry, vstate, chunk = _start(out_dir, config, rows, learner, init, init_args, sharding, mngr, resume, command,
                                  sweep, checks)

    bar = _progress_bar(learner, config, seeds) if progress and primary else None
    t0, last_saved, status = time.time(), chunk, "finished"
    steps_before = int(np.min(np.asarray(distributed.gather(carry.env_steps))))
    with _StopFlag() as stop:
        while not bool(np.all(np.asarray(distributed.gather(carry.finished)))):
            if max_chunks is not None and chunk >= max_chunks:
                status = "interrupted"
                break
            t_chunk = time.time()
            carry, vstate, metrics = _train_chunk(chunk_fn, checks, learner, config, rows, carry, vstate, chunk,
                                                  (last_saved, out_dir, sharding))
            chunk += 1
            if primary:
                write_logs(out_dir, rows, metrics, chunk, time.time() - t0, board)
            if config.run.snapshot_every and chunk % config.run.snapshot_every == 0:
                snapshot(out_dir, rows, learner.network, carry, config, metrics)
            done_all = bool(np.all(metrics["finished"] | metrics.get("val_stop", False)))
            stop_now = distributed.any_process(stop.requested)
            if chunk % config.run.checkpoint_every == 0 or done_all or stop_now:
                last_saved = _checkpoint(mngr, chunk, carry, vstate)
            if bar is not None:
                _update_bar(bar, learner, config, metrics, time.time() - t_chunk)
            if stop_now:  # every process stops at the same chunk
                status = "interrupted"
                break
    _close(bar, board)
    if status == "finished":
        export(out_dir, rows, learner, distributed.gather(carry), config, time.time() - t0, steps_before,
               None if vstate is None else distributed.gather(vstate))
    mngr.close()
    distributed.barrier("lfjax: the run's files written")  # before any process reads them (or exits)
    return RunResult(status=status, chunks=chunk, out_dir=out_dir, carry=carry)


def _train_chunk(chunk_fn: Any, checks: validator.Programs | None, learner: Learner, config: TrainConfig,
                 rows: list[Member], carry: Any, vstate: Any, chunk: int, where: tuple) -> tuple[Any, Any, dict]:
    """Chunk `chunk + 1`: the compiled training, its metrics on the host (checked finite), then a validation
    when one is due → (carry, validation state, metrics). `where`: (last checkpoint, out_dir, sharding)."""
    last_saved, out_dir, sharding = where
    new_carry, metrics = chunk_fn(carry)
    metrics = jax.device_get(distributed.gather(metrics))
    _check_finite(metrics, rows, chunk + 1, last_saved, out_dir)
    if checks is not None and validator.due(config, chunk + 1, bool(np.all(metrics["finished"])),
                                            metrics["success_window"]):
        new_carry, vstate, val = validator.validate(checks, learner.budget_metric, new_carry, vstate, chunk + 1,
                                                    sharding)
        metrics = {**metrics, **val}
    return new_carry, vstate, metrics


def _close(*opened: Any) -> None:
    """Close the progress bar and the TensorBoard writer, those that were opened."""
    for thing in opened:
        if thing is not None:
            thing.close()


def _start(out_dir: Path, config: TrainConfig, rows: list[Member], learner: Learner, init: Any, init_args: Any,
           sharding: NamedSharding, mngr: Any, resume: bool, command: str | None,
           sweep: dict | None, checks: validator.Programs | None) -> tuple[Any, Any, int]:
    """(carry, validation state or None, chunk): restored from the latest checkpoint on a resume (its logs cut
    back to it, the resume recorded), else fresh from the members' keys (and swept values) with the config and
    run metadata written."""
    chunk = 0
    if resume:
        abstract = jax.eval_shape(jax.vmap(_member_init(learner, sweep)), init_args)
        if checks is not None:
            abstract = {"carry": abstract, "validation": jax.eval_shape(checks.init, abstract.train.params)}
        abstract = jax.tree_util.tree_map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=sharding), abstract)
        chunk = mngr.latest_step()
        try:
            import orbax.checkpoint as ocp

            restored = mngr.restore(chunk, args=ocp.args.StandardRestore(abstract))
        except Exception as err:  # noqa: BLE001
            raise ValueError(f"checkpoint {str(out_dir / CHECKPOINT_DIR / str(chunk))!r} is corrupt or unreadable: "
                             f"{type(err).__name__}: {str(err)[:300]}") from None
        carry, vstate = (restored, None) if checks is None else (restored["carry"], restored["validation"])
        if not distributed.is_primary():
            return carry, vstate, chunk
        truncate_logs(out_dir, rows, chunk)
        # A resume is bit-identical only under the same compiled code on the same kind of CPU: record both.
        meta = json.loads((out_dir / RUN_FILE).read_text())
        meta.setdefault("resumes", []).append({"chunk": chunk, "git_commit": git_commit(), "jax": jax.__version__,
                                               "cpu": host_cpu(), "command": command, "time": time.ctime()})
        (out_dir / RUN_FILE).write_text(json.dumps(meta, indent=1))
    else:
        carry = init(init_args)
        vstate = None if checks is None else checks.init(carry.train.params)
        if not distributed.is_primary():
            return carry, vstate, chunk
        seeds = sorted({m.seed for m in rows}, key=[m.seed for m in rows].index)
        write_record(out_dir, config, seeds, sweep, command)
    for m in rows:
        (out_dir / m.folder).mkdir(parents=True, exist_ok=True)
    return carry, vstate, chunk


def _init_args(rows: list[Member], sharding: NamedSharding) -> Any:
    """What the jitted init takes: the members' PRNG keys [M, 2]; with a sweep, (keys, {field: [M] values})."""
    keys = place(np.stack([np.asarray(jax.random.PRNGKey(m.seed)) for m in rows]), sharding)  # one way for all
    if rows[0].hparams is None:
        return keys
    return keys, {k: place(np.array([m.hparams[k] for m in rows], np.float32), sharding) for k in rows[0].hparams}


def _member_init(learner: Learner, sweep: dict | None) -> Callable:
    """One member's init: the learner's of its key, or of (key, swept values) in a sweep."""
    return learner.init if not sweep else (lambda args: learner.init(args[0], hparams=args[1]))


def _check_sweep(config: TrainConfig, sweep: dict | None) -> dict | None:
    """The sweep as {field: [float]}, each field one the learner traces (`sweepable`), each value valid."""
    if not sweep:
        return None
    allowed = getattr(REGISTRY[config.algorithm], "sweepable", ())
    for field, values in sweep.items():
        if field not in allowed:
            raise ValueError(f"--sweep {field}: the {config.algorithm!r} learner sweeps "
                             + (", ".join(allowed) if allowed else "no field"))
        if not values or len(set(values)) < len(values):
            raise ValueError(f"--sweep {field}: give distinct values, got {values!r}")
        section, name = field.split(".")
        for v in values:  # each value where the config would hold it, checked by the config's own ranges
            dataclasses.replace(config, **{section: dataclasses.replace(getattr(config, section), **{name: v})})
    return {k: [float(v) for v in vs] for k, vs in sweep.items()}


def _progress_bar(learner: Learner, config: TrainConfig, seeds: list[int]) -> Any:
    """A tqdm bar over the learner's budget, saying that the first chunk compiles."""
    from tqdm import tqdm

    unit = {"episodes": "ep", "env_steps": "step"}.get(learner.budget_metric, learner.budget_metric)
    bar = tqdm(total=learner.budget, unit=unit, desc=f"{config.run.name} seeds {seeds[0]}..{seeds[-1]}",
               dynamic_ncols=True)
    bar.set_postfix_str("compiling the training program (once per process) …")
    bar.refresh()
    return bar


def _check_finite(metrics: dict, rows: list[Member], chunk: int, last_saved: int, out_dir: Path) -> None:
    """Stop the run on a non-finite loss or Q value in `chunk`, naming the seeds and the checkpoint kept."""
    bad = ~np.isfinite(metrics["loss"]) | ~np.isfinite(metrics["q_abs_max"])
    if bad.any():
        which = [rows[i].seed if rows[i].hparams is None else rows[i].folder for i in np.flatnonzero(bad)]
        raise TrainingDiverged(f"non-finite loss/Q in chunk {chunk} (seeds {which}); "
                               f"the last good checkpoint (chunk {last_saved}) is kept in {out_dir}")


def _update_bar(bar: Any, learner: Learner, config: TrainConfig, metrics: dict, chunk_s: float) -> None:
    bar.n = min(int(np.mean(metrics[learner.budget_metric])), learner.budget)
    sps = np.sum(metrics["live_steps"]) * config.num_envs / max(chunk_s, 1e-9)
    # the validation's lowest-geometry success, the best so far (worst member), and the members solved
    if "val_best" in metrics:  # kept on the bar between validations
        bar.lfjax_val = {"val": f"{np.min(metrics['val_best']):.3f}",
                         "solved": f"{int(np.sum(metrics['val_solved']))}/{len(metrics['val_solved'])}"}
    val = getattr(bar, "lfjax_val", {})
    phase = {"phase": int(np.max(metrics["phase"]))} if config.curriculum.enabled else {}  # none without one
    bar.set_postfix(**phase, eps=f"{np.mean(metrics['epsilon']):.3f}", success=f"{np.mean(metrics['success_window']):.2f}",
                    steps_s=f"{sps:,.0f}", **val, refresh=False)
    bar.refresh()  # once: set_postfix would draw the bar a second time


def _checkpoint(mngr: Any, chunk: int, carry: Any, vstate: Any) -> int:
    """Save the carry (and the validation state) as checkpoint `chunk`, synchronously → `chunk`."""
    mngr.save(chunk, args=_save_args(carry, vstate))
    mngr.wait_until_finished()
    return chunk


def _save_args(carry: Any, vstate: Any = None):
    """The checkpoint: the carry alone (the layout of every run without validation), or with the validation
    state beside it."""
    import orbax.checkpoint as ocp

    return ocp.args.StandardSave(carry if vstate is None else {"carry": carry, "validation": vstate})


__all__ = ["CONFIG_FILE", "RUN_FILE", "SNAPSHOT_DIR", "RunResult", "TrainingDiverged", "over_seeds", "params_hash", "parse_seeds",
           "run_experiment"]
