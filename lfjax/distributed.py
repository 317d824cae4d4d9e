"""One run across processes: `jax.distributed`, with the seed axis sharded over every process's devices.

    lfjax launch --processes 2 -- train --seed 0..3 --out runs/pqn4     # two local processes, one run

Each process runs the same host loop on its own devices' seeds; what leaves the devices (metrics, the stop
flag, the final parameters) is gathered to every process at chunk bounds, and only process 0 writes logs, run
records, policies and summaries (orbax writes the checkpoints, each process its shards). The processes meet
through `jax.distributed.initialize`, configured by environment variables: `LFJAX_COORDINATOR` (host:port of
process 0), `LFJAX_NUM_PROCESSES`, `LFJAX_PROCESS_ID`, which `launch` sets for P processes on this machine;
or `LFJAX_DISTRIBUTED=auto`, where JAX reads them from the cluster (Slurm's `srun`, Open MPI): docs/scaling.md.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from typing import Any

import numpy as np

COORDINATOR, NUM_PROCESSES, PROCESS_ID, AUTO = ("LFJAX_COORDINATOR", "LFJAX_NUM_PROCESSES", "LFJAX_PROCESS_ID",
                                                "LFJAX_DISTRIBUTED")


def initialize() -> bool:
    """Join the run's processes if the environment names them (see the module docstring) → whether this is
    one process of several. Call it before anything touches a JAX device."""
    import jax

    if os.environ.get(AUTO) == "auto":
        jax.distributed.initialize()
        return jax.process_count() > 1
    if not os.environ.get(COORDINATOR):
        return False
    try:
        n, i = int(os.environ[NUM_PROCESSES]), int(os.environ[PROCESS_ID])
    except (KeyError, ValueError):
        raise ValueError(f"{COORDINATOR} is set: {NUM_PROCESSES} and {PROCESS_ID} must be ints") from None
    if not (n >= 1 and 0 <= i < n):
        raise ValueError(f"{PROCESS_ID} must be in [0, {NUM_PROCESSES} = {n}), got {i}")
    jax.distributed.initialize(coordinator_address=os.environ[COORDINATOR], num_processes=n, process_id=i)
    return n > 1


def several() -> bool:
    import jax

    return jax.process_count() > 1


def is_primary() -> bool:
    """Process 0 (or the only one): the one that writes files."""
    import jax

    return jax.process_index() == 0


def gather(tree: Any) -> Any:
    """A pytree of seed-sharded arrays whole on every process (numpy); in one process, the tree itself."""
    if not several():
        return tree
    from jax.experimental import multihost_utils

    return multihost_utils.process_allgather(tree, tiled=True)


def any_process(flag: bool) -> bool:
    """True on every process if `flag` is true on any (one process: `flag`)."""
    if not several():
        return flag
    from jax.experimental import multihost_utils

    return bool(np.any(multihost_utils.process_allgather(np.array([flag]))))


def barrier(name: str) -> None:
    """Wait until every process gets here (one process: return)."""
    if several():
        from jax.experimental import multihost_utils

        multihost_utils.sync_global_devices(name)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def launch(processes: int, argv: list[str], poll_s: float = 0.2) -> int:
    """Run `lfjax <argv>` as `processes` local processes joined by jax.distributed → the first non-zero exit
    code, else 0. Process 0's output is this command's; the others' is printed if one fails. SIGTERM/SIGINT
    go to every process (each saves its checkpoint shards and stops at the same chunk); one failing stops
    the rest, which would otherwise wait for it forever."""
    if not (isinstance(processes, int) and processes >= 1):
        raise ValueError(f"--processes must be an int in [1, inf), got {processes!r}")
    if not argv or argv[0] != "train":
        raise ValueError("lfjax launch runs `train` across processes: lfjax launch --processes P -- train …")
    env = {**os.environ, COORDINATOR: f"127.0.0.1:{free_port()}", NUM_PROCESSES: str(processes)}
    logs = [None] + [tempfile.TemporaryFile(mode="w+") for _ in range(1, processes)]
    procs = [subprocess.Popen([sys.executable, "-m", "lfjax.cli", *argv], env=env | {PROCESS_ID: str(i)},
                              stdout=logs[i], stderr=subprocess.STDOUT if i else None, stdin=subprocess.DEVNULL)
             for i in range(processes)]
    def forward(sig: int, _frame: Any) -> None:
        for p in procs:
            if p.poll() is None:
                p.send_signal(sig)

    old = {sig: signal.signal(sig, forward) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        rc = _wait_all(procs, poll_s)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    if rc:
        for i, log in enumerate(logs[1:], start=1):
            log.seek(0)
            print(f"--- process {i} (exit {procs[i].returncode}) ---\n{log.read()[-4000:]}", file=sys.stderr)
    return rc


def _wait_all(procs: list[subprocess.Popen], poll_s: float) -> int:
    """Wait for every process; on the first failure terminate the others → the first non-zero code, else 0."""
    while any(p.poll() is None for p in procs):
        failed = [p.returncode for p in procs if p.returncode not in (None, 0)]
        if failed:
            for p in procs:
                if p.poll() is None:
                    p.terminate()
            for p in procs:
                p.wait()
            return failed[0]
        time.sleep(poll_s)
    return next((p.returncode for p in procs if p.returncode), 0)


def main(argv: list[str] | None = None, prog: str = "lfjax launch") -> int:
    """`lfjax launch --processes P -- train …` → the processes' exit code (2 on bad input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    inner = argv[argv.index("--") + 1:] if "--" in argv else []
    ap = argparse.ArgumentParser(prog=prog, description="Run `lfjax train …` as P processes on this machine, "
                                 "one run: the seed axis sharded over every process's devices (docs/scaling.md).",
                                 usage=f"{prog} --processes P -- train [train's flags]")
    ap.add_argument("--processes", type=int, required=True, help="how many processes (each its own CPU device)")
    args = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    try:
        return launch(args.processes, inner)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
