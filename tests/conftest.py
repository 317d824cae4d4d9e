import gc
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# Tests run on CPU; a persistent compilation cache keeps repeated compiles cheap across test files.
os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".jax_cache"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.5")

# Property tests draw the same examples on every run (CI and here), so a red run is reproducible; the shrunk
# failing example is printed either way.
settings.register_profile("lfjax", derandomize=True)
settings.load_profile("lfjax")

# Under xdist (pyproject's addopts) the longest files start first, longest first, so the two workers end together
# (a file runs on one worker): the order of the files' totals in the slowest tests that time_commands.py records.
HEAVY_FIRST = ("test_train.py", "test_scripts.py", "test_pqn.py", "test_evaluate.py", "test_hparam_sweep.py",
               "test_distributed.py", "test_sweep.py", "test_platoon.py", "test_notebooks.py", "test_validator.py",
               "test_faults.py", "test_sensing.py", "test_env.py", "test_learners.py")


def pytest_sessionfinish(session):
    """A worker's last full garbage collection runs here, while xdist's controller still waits for it, and what it
    leaves is frozen, so pytest's own collection at unconfigure is quick. Otherwise, on a loaded machine, that
    collection over a JAX-sized heap can outlast execnet's 5 s shutdown grace, and execnet then sends the worker a
    SIGINT: a KeyboardInterrupt in whatever runs at that moment, often hypothesis's gc callback, printed as a
    PytestUnraisableExceptionWarning after a green run."""
    gc.collect()
    gc.freeze()


def pytest_collection_modifyitems(items):
    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(HEAVY_FIRST)))  # stable: file order kept within


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    """The committed pqn seed 0, exported by the repository's exporter (a module that needs the ONNX graph too
    defines its own)."""
    root = Path(__file__).resolve().parents[1]
    out = tmp_path_factory.mktemp("exported") / "pqn_seed0"
    r = subprocess.run([sys.executable, str(root / "scripts" / "export_policy.py"), "--run",
                        str(root / "results" / "runs" / "pqn" / "seed0"), "--out", str(out)],
                       capture_output=True, text=True, timeout=120, cwd=root)
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
    return out
