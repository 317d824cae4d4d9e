"""Where a result came from: the git state of the checkout, recorded in every JSON the scripts write."""

from __future__ import annotations

import subprocess
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def _git(cwd: Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def git_commit(path: str | Path | None = None) -> str:
    """HEAD of the git checkout holding `path` (default: this package), or "unknown" outside one."""
    return _git(Path(path) if path is not None else _PACKAGE_DIR, "rev-parse", "HEAD") or "unknown"


def package_dirty(path: str | Path | None = None) -> bool | None:
    """Whether the package directory has uncommitted changes (None outside a git checkout)."""
    d = Path(path) if path is not None else _PACKAGE_DIR
    status = _git(d, "status", "--porcelain", ".")
    return None if status is None else bool(status)
