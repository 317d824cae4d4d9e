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
