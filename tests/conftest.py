import os

from hypothesis import settings

# Tests run on CPU; a persistent compilation cache keeps repeated compiles cheap across test files.
os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".jax_cache"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.5")

# Property tests draw the same examples on every run (CI and here), so a red run is reproducible; the shrunk
# failing example is printed either way.
settings.register_profile("lfjax", derandomize=True)
settings.load_profile("lfjax")

# Under xdist (pyproject's addopts) the longest files start first, so the two workers end together.
HEAVY_FIRST = ("test_train.py", "test_scripts.py", "test_pqn.py", "test_evaluate.py", "test_faults.py",
               "test_platoon.py", "test_notebooks.py", "test_env.py")


def pytest_collection_modifyitems(items):
    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(HEAVY_FIRST)))  # stable: file order kept within
