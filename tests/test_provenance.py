"""The git provenance recorded in every result JSON."""

import re
import subprocess
from pathlib import Path

import pytest

from lfjax.provenance import git_commit, host_cpu, package_dirty

ROOT = Path(__file__).resolve().parents[1]


def test_git_commit_is_head_of_this_checkout():
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    assert re.fullmatch(r"[0-9a-f]{40}", git_commit())
    assert git_commit() == head


def test_outside_a_checkout(tmp_path):
    assert git_commit(tmp_path) == "unknown"
    assert package_dirty(tmp_path) is None


def _git(cwd, *args):
    return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=cwd, capture_output=True,
                          text=True, check=True).stdout.strip()


def test_commit_and_dirty_state_of_a_fresh_repository(tmp_path):
    """A throwaway repo: clean right after a commit; dirty after an edit or a new file; clean again after the
    next commit, whose hash `git_commit` then reports."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    _git(tmp_path, "init", "-q")
    (pkg / "a.py").write_text("x = 1\n")
    _git(tmp_path, "add", "-A")
    _git(tmp_path, "commit", "-qm", "one")
    assert git_commit(pkg) == _git(tmp_path, "rev-parse", "HEAD")
    assert package_dirty(pkg) is False
    (pkg / "a.py").write_text("x = 2\n")
    assert package_dirty(pkg) is True
    _git(tmp_path, "commit", "-qam", "two")
    assert package_dirty(pkg) is False and git_commit(pkg) == _git(tmp_path, "rev-parse", "HEAD")
    (pkg / "b.py").write_text("")
    assert package_dirty(pkg) is True
    (pkg / "b.py").unlink()
    (tmp_path / "elsewhere.txt").write_text("")  # outside the package directory: not the package's state
    assert package_dirty(pkg) is False


def test_package_dirty_matches_git_status_of_the_package():
    status = subprocess.run(["git", "status", "--porcelain", "lfjax"], cwd=ROOT, capture_output=True, text=True).stdout
    assert package_dirty() is bool(status.strip())


def test_host_cpu_names_the_model_and_avx_flags_from_proc_cpuinfo():
    info = Path("/proc/cpuinfo")
    if not info.is_file():
        pytest.skip("no /proc/cpuinfo")
    lines = info.read_text().splitlines()
    model = next(ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("model name"))
    flags = next(ln.split(":", 1)[1].split() for ln in lines if ln.startswith("flags"))
    name, _, extensions = host_cpu().partition("; ")
    assert name == model
    assert extensions.split() == sorted(f for f in flags if f.startswith("avx"))
