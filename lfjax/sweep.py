"""Sweeps on Ray: configs × seed groups, one task per (config, seed group), each task one `lfjax train`.

    lfjax sweep --config pqn --config pqn_no_stacking --seed 0..7 --seeds-per-task 2 --out runs/sweep
    lfjax sweep ... --address ray://head:10001         # a running cluster instead of a local instance

A task trains its seeds (vmapped) through the one host loop, as `lfjax train --config C --seed S --out
<out>/<run.name>/<leg>` in a fresh process, so a task for seed k alone gives the bits of `scripts/run.py
--seed k`. Its checkpoints make a preempted or failed task (Ray retries it) resume where it stopped; a task
whose seeds all wrote `summary.json` is skipped when the sweep runs again; `<out>/STOP` starts no new task.
`--land DIR` copies each finished task into `DIR/<run.name>/` (a later leg of seeds beside the earlier ones)
and scores every landed seed there. Without `--address` a local Ray instance is started with `--workers`
CPUs, one task per CPU. Ray is an extra: `pip install -e ".[cluster]"`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

RESULT_FILE = "sweep.json"


@dataclasses.dataclass(frozen=True)
class SweepTask:
    """One (config, seed group): the arguments of its `lfjax train` and where its run folder goes."""

    config: str  # a shipped config name or a YAML path, as `--config` takes it
    name: str  # the config's run.name after the overrides: the run's folder under the sweep's --out
    seeds: tuple[int, ...]
    out: Path  # <sweep out>/<name>/<leg>
    train_args: tuple[str, ...] = ()  # the --set / --snapshot-every flags every task of the sweep passes on

    @property
    def leg(self) -> str:
        return self.out.name

    def finished(self) -> bool:
        """Every seed wrote its summary.json: the run ended (an interrupted run has none)."""
        return all((self.out / f"seed{s}" / "summary.json").is_file() for s in self.seeds)


def leg_name(seeds: tuple[int, ...]) -> str:
    """`seeds0-2` for consecutive seeds, `seeds3` for one, `seeds0_2_5` otherwise."""
    if len(seeds) == 1:
        return f"seeds{seeds[0]}"
    if list(seeds) == list(range(seeds[0], seeds[-1] + 1)):
        return f"seeds{seeds[0]}-{seeds[-1]}"
    return "seeds" + "_".join(map(str, seeds))


def plan(configs: list[str], seeds: list[int], seeds_per_task: int, out: Path,
         train_args: tuple[str, ...] = ()) -> list[SweepTask]:
    """Every (config, seed group) task, configs in the order given, seeds in groups of `seeds_per_task`;
    each config is loaded and validated first (with the overrides of `train_args`), so a bad one stops the
    sweep before anything is started or written."""
    from lfjax.cli import resolve_train_config, train_parser

    if not (isinstance(seeds_per_task, int) and seeds_per_task >= 1):
        raise ValueError(f"--seeds-per-task must be an int in [1, inf), got {seeds_per_task!r}")
    if not configs:
        raise ValueError("--config: name at least one config")
    if len(set(configs)) < len(configs):
        raise ValueError(f"--config {next(c for c in configs if configs.count(c) > 1)} is named twice")
    tasks, names = [], {}
    for config in configs:
        name = resolve_train_config(train_parser().parse_args(["--config", config, *train_args])).run.name
        if names.setdefault(name, config) != config:
            raise ValueError(f"--config {config} and --config {names[name]} both name their runs {name!r}")
        for i in range(0, len(seeds), seeds_per_task):
            group = tuple(sorted(seeds[i:i + seeds_per_task]))
            tasks.append(SweepTask(config, name, group, out / name / leg_name(group), tuple(train_args)))
    return tasks


def train_command(task: SweepTask, eval_episodes: int) -> list[str]:
    """The task's `lfjax train` command line; `--resume` where its run record is already there."""
    cmd = [sys.executable, "-m", "lfjax.cli", "train", "--config", task.config,
           "--seed", ",".join(map(str, task.seeds)), "--out", str(task.out), "--no-progress",
           "--eval-episodes", str(eval_episodes), *task.train_args]
    return cmd + (["--resume"] if (task.out / "run.json").is_file() else [])


def run_task(task: SweepTask, eval_episodes: int) -> dict:
    """Train one task in a fresh process (what a Ray worker runs): skipped if finished, resumed if its run
    record is there; its output goes to <out>/<name>/<leg>.log. → a row of the sweep's record."""
    row = _row(task)
    if task.finished():
        return row | {"status": "skipped", "seconds": 0.0}
    task.out.parent.mkdir(parents=True, exist_ok=True)
    cmd = train_command(task, eval_episodes)
    start = time.perf_counter()
    with open(task.out.parent / f"{task.leg}.log", "a") as log:
        rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL).returncode
    status = "failed" if rc != 0 else ("finished" if task.finished() else "interrupted")
    return row | {"status": status, "rc": rc, "resumed": "--resume" in cmd,
                  "seconds": round(time.perf_counter() - start, 1)}


def landed(task: SweepTask, dest: Path) -> bool:
    """Every seed of the task is in dest/<name>/ with its summary and in its eval_all.json."""
    run = dest / task.name
    if not all((run / f"seed{s}" / "summary.json").is_file() for s in task.seeds):
        return False
    scored = run / "eval_all.json"
    return scored.is_file() and all(f"seed{s}" in json.loads(scored.read_text())["results"] for s in task.seeds)


def land(task: SweepTask, dest: Path, eval_episodes: int) -> None:
    """Copy a finished task's policies, logs, summaries, config and run record into dest/<name>/ (a later leg's
    record beside the first as config_<leg>.yaml, run_<leg>.json), then score every seed landed there on every
    geometry with the evaluation key (dest/<name>/eval_all.json)."""
    run = dest / task.name
    run.mkdir(parents=True, exist_ok=True)
    first = run / "run.json"
    tag = "" if not first.is_file() or first.read_bytes() == (task.out / "run.json").read_bytes() else f"_{task.leg}"
    shutil.copy(task.out / "config.yaml", run / f"config{tag}.yaml")
    shutil.copy(task.out / "run.json", run / f"run{tag}.json")
    for s in task.seeds:
        (run / f"seed{s}").mkdir(exist_ok=True)
        for f in ["policy.msgpack", "summary.json", *[p.name for p in (task.out / f"seed{s}").glob("log.jsonl*")]]:
            shutil.copy(task.out / f"seed{s}" / f, run / f"seed{s}" / f)
    cmd = [sys.executable, "-m", "lfjax.cli", "evaluate", "--run", str(run), "--geometry", "all",
           "--episodes", str(eval_episodes)]
    done = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    if done.returncode != 0:
        raise RuntimeError(f"scoring {run} failed: {done.stderr[-2000:]}")


def ray_module():
    """Ray, imported (a clear error when the `cluster` extra is not installed)."""
    try:
        import ray
    except ImportError:
        raise ValueError('lfjax sweep needs Ray: pip install -e ".[cluster]"') from None
    return ray


def start_ray(address: str | None, workers: int):
    """The Ray module, connected: to the cluster at `address`, or to a new local instance of `workers` CPUs."""
    ray = ray_module()
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    return ray


def run_sweep(tasks: list[SweepTask], stop: Path, connect, cpus_per_task: int = 1, eval_episodes: int = 500,
              land_in: Path | None = None, progress: bool = True) -> list[dict]:
    """Run the tasks on Ray, as many at once as the cluster's CPUs hold (`cpus_per_task` each), submitting a
    task only while `stop` does not exist; a finished task is landed as it comes back (`land_in`). Ray is
    started (`connect()`, once) only for a task that trains: a finished task is skipped here, so a re-run of a
    finished or stopped sweep starts none."""
    from tqdm import tqdm

    pending = [t for t in tasks if land_in is None or not landed(t, land_in)]
    rows = [_row(t) | {"status": "landed already"} for t in tasks if t not in pending]
    running, bar = {}, tqdm(total=len(tasks), initial=len(rows), desc="sweep tasks", disable=not progress)
    ray = remote = None
    slots = 0

    def done(task: SweepTask, row: dict) -> None:
        if land_in is not None and row["status"] in ("finished", "skipped"):
            land(task, land_in, eval_episodes)
            row["landed"] = str(land_in / task.name)
        rows.append(row)
        bar.update(1)
        bar.set_postfix_str(f"{task.name}/{task.leg}: {row['status']}")

    for task in [t for t in pending if t.finished()]:  # what run_task would answer, without a worker, STOP or not
        pending.remove(task)
        done(task, run_task(task, 0))
    while pending or running:
        while pending and len(running) < max(slots, 1) and not stop.exists():
            task = pending.pop(0)
            if ray is None:
                ray = connect()
                remote = ray.remote(num_cpus=cpus_per_task, max_retries=3)(run_task)
                slots = max(1, int(ray.cluster_resources().get("CPU", 1) // cpus_per_task))
            # a task that lands is scored on landing, with every seed landed beside it: not twice
            running[remote.remote(task, 0 if land_in is not None else eval_episodes)] = task
        if not running:
            rows += [_row(t) | {"status": "not started (STOP)"} for t in pending]
            break
        (ready,), _ = ray.wait(list(running), num_returns=1)
        task = running.pop(ready)
        done(task, ray.get(ready))
    bar.close()
    order = {t.out: i for i, t in enumerate(tasks)}
    return sorted(rows, key=lambda r: order[Path(r["out"])])


def _row(task: SweepTask) -> dict:
    return {"config": task.config, "name": task.name, "seeds": list(task.seeds), "out": str(task.out)}


def write_record(out: Path, rows: list[dict], command: str, seconds: float) -> Path:
    """<out>/sweep.json: the command, commit and CPU, then one row per task."""
    from lfjax.provenance import stamp

    out.mkdir(parents=True, exist_ok=True)
    record = stamp(command) | {"wall_s": round(seconds, 1), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
                               "tasks": rows}
    (out / RESULT_FILE).write_text(json.dumps(record, indent=1) + "\n")
    return out / RESULT_FILE


def sweep_parser(prog: str = "lfjax sweep") -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=prog, description="Train configs × seed groups as tasks on Ray (lfjax.sweep); "
                                 "a re-run skips finished tasks and resumes interrupted ones.")
    ap.add_argument("--config", action="append", required=True, help="a config to train (repeatable)")
    ap.add_argument("--seed", default="0", help="the seeds of every config: '0..4' (inclusive), '0,2,5' or '3'")
    ap.add_argument("--seeds-per-task", type=int, default=1, metavar="K", help="seeds vmapped in one task")
    ap.add_argument("--out", default=None, help="the sweep's folder: <out>/<run name>/seeds<lo>-<hi>/ per task "
                                                "(default: $LFJAX_RUNS/sweep)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="an override for every config")
    ap.add_argument("--snapshot-every", type=int, default=None, metavar="K", help="as in lfjax train")
    ap.add_argument("--eval-episodes", type=int, default=500, help="as in lfjax train; also the landing's episodes")
    ap.add_argument("--land", default=None, metavar="DIR", help="copy each finished task into DIR/<run name>/ and score "
                                                                "its seeds there (e.g. results/runs)")
    ap.add_argument("--address", default=None, help="a running Ray cluster (default: start a local instance)")
    ap.add_argument("--workers", type=int, default=1, help="the local instance's CPUs, one task each (default 1: "
                                                           "one training at a time, as a small machine wants)")
    ap.add_argument("--cpus-per-task", type=int, default=1, help="CPUs a task asks of the cluster")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv: list[str] | None = None, prog: str = "lfjax sweep") -> int:
    """`lfjax sweep`: plan, start Ray, run the tasks, write the record → 0, 1 if a task failed, 2 on bad input."""
    args = sweep_parser(prog).parse_args(argv)
    from lfjax.cli import runs_dir
    from lfjax.provenance import command_line

    start = time.perf_counter()
    try:
        from lfjax.seeds import parse_seeds

        out = Path(args.out) if args.out else runs_dir() / "sweep"
        if args.eval_episodes < 0:
            raise ValueError(f"--eval-episodes must be an int in [0, inf), got {args.eval_episodes}")
        if args.cpus_per_task < 1:
            raise ValueError(f"--cpus-per-task must be an int in [1, inf), got {args.cpus_per_task}")
        passed = [a for kv in args.set for a in ("--set", kv)]
        passed += ["--snapshot-every", str(args.snapshot_every)] if args.snapshot_every is not None else []
        if not args.address and args.workers < 1:
            raise ValueError(f"--workers must be an int in [1, inf), got {args.workers!r}")
        tasks = plan(args.config, parse_seeds(args.seed), args.seeds_per_task, out, tuple(passed))
        ray_module()
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    started = []  # Ray, once a task needs it

    def connect():
        started.append(start_ray(args.address, args.workers))
        return started[0]

    try:
        rows = run_sweep(tasks, out / "STOP", connect, args.cpus_per_task, args.eval_episodes,
                         Path(args.land) if args.land else None, progress=not args.no_progress)
    finally:
        for ray in started:
            ray.shutdown()
    record = write_record(out, rows, command_line(prog, argv), time.perf_counter() - start)
    for r in rows:
        print(f"{r['name']}/{Path(r['out']).name}: {r['status']}" + (f" ({r['seconds']} s)" if r.get("seconds") else ""))
    print(f"record: {record}")
    return 1 if any(r["status"] == "failed" for r in rows) else 0
