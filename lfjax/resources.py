"""Where the package finds what ships beside it: shipped configs (`lfjax.config.resolve_config`) and the
committed results of a clone (`results_path`), so notebooks and scripts never depend on the working directory.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def repository_root() -> Path | None:
    """The clone this package was installed from (an editable install, Colab's clone), or None (a wheel)."""
    root = _PACKAGE_DIR.parent
    return root if (root / "results").is_dir() and (root / "pyproject.toml").is_file() else None


def results_path(*parts: str) -> Path:
    """A path under the committed `results/`: `$LFJAX_RESULTS` if set, else the clone's `results/`."""
    if os.environ.get("LFJAX_RESULTS"):
        base = Path(os.environ["LFJAX_RESULTS"])
    elif (root := repository_root()) is not None:
        base = root / "results"
    else:
        raise ValueError("the committed results ship with a clone, not with the package: clone the repository "
                         "and `pip install -e .` from it, or set LFJAX_RESULTS to its results/ folder")
    return base.joinpath(*parts)


def runtime_importable() -> None:
    """Make `lfjax_runtime` importable: installed, or the clone's `runtime/` folder."""
    try:
        import lfjax_runtime  # noqa: F401
    except ImportError:
        root = repository_root()
        if root is None or not (root / "runtime" / "lfjax_runtime").is_dir():
            raise ImportError("this needs lfjax_runtime: pip install ./runtime") from None
        sys.path.insert(0, str(root / "runtime"))


__all__ = ["repository_root", "results_path", "runtime_importable"]
