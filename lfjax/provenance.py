"""Where a result came from: the git state of the checkout, recorded in every JSON the scripts write, and the
host CPU, recorded in every run record (XLA compiles for the host's vector units, so float results, and with
them whole training runs, are bit-identical only on the same kind of CPU)."""

from __future__ import annotations

import platform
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


def host_cpu() -> str:
    """The CPU model and its AVX extensions, e.g. "AMD EPYC; avx avx2 avx512f" (Linux; else the machine type)."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.machine() or "unknown"
    fields = dict(line.split(":", 1) for line in info.splitlines()[:40] if ":" in line)
    fields = {k.strip(): v.strip() for k, v in fields.items()}
    avx = sorted(f for f in fields.get("flags", "").split() if f.startswith("avx"))
    return "; ".join(x for x in (fields.get("model name", platform.machine()), " ".join(avx)) if x) or "unknown"


def command_line(script: str, argv: list[str] | None = None) -> str:
    """The command as a user would type it again: `script` and its arguments, shell-quoted."""
    import shlex
    import sys

    args = sys.argv[1:] if argv is None else argv
    return " ".join([script, *(shlex.quote(a) for a in args)])


def stamp(command: str) -> dict:
    """The three keys every result JSON starts with: the command that made it, the git commit, the host CPU."""
    return {"command": command, "git_commit": git_commit(), "cpu": host_cpu()}
