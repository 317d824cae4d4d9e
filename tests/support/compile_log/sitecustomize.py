"""A compile log for `scripts/time_commands.py tests`: with this folder on PYTHONPATH and LFJAX_COMPILE_LOG naming a
file, every Python process that imports JAX (the test workers and every process a test starts) appends one JSON line
per compile stage of at least 0.05 s: [pid, the test (pytest's PYTEST_CURRENT_TEST, which child processes inherit),
the stage, seconds]. A process that never imports JAX is left alone (no JAX import is added)."""

import importlib.machinery
import json
import os
import sys

LOG = os.environ.get("LFJAX_COMPILE_LOG")
STAGES = {"/jax/core/compile/backend_compile_duration": "compile", "/jax/core/compile/jaxpr_trace_duration": "trace",
          "/jax/core/compile/jaxpr_to_mlir_module_duration": "lower",
          "/jax/compilation_cache/compile_time_saved_sec": "cache_saved"}


def _listener(event: str, seconds: float, **_) -> None:
    if event in STAGES and seconds >= 0.05:
        test = os.environ.get("PYTEST_CURRENT_TEST", "").rsplit(" (", 1)[0]
        with open(LOG, "a") as f:  # one short write per line: the processes' lines do not interleave
            f.write(json.dumps([os.getpid(), test, STAGES[event], round(seconds, 3)]) + "\n")


class _AfterJaxMonitoring:
    """Registers the listener once `jax._src.monitoring` has executed (found by the usual finders)."""

    def find_spec(self, name, path=None, target=None):
        if name != "jax._src.monitoring":
            return None
        sys.meta_path.remove(self)
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        run = spec.loader.exec_module

        def exec_module(module):
            run(module)
            module.register_event_duration_secs_listener(_listener)

        spec.loader.exec_module = exec_module
        return spec


if LOG:
    sys.meta_path.insert(0, _AfterJaxMonitoring())
