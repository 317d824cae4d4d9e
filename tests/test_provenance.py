"""The git provenance recorded in every result JSON."""

import re
import subprocess
from pathlib import Path

from lfjax.provenance import git_commit, package_dirty

ROOT = Path(__file__).resolve().parents[1]


def test_git_commit_is_head_of_this_checkout():
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    assert re.fullmatch(r"[0-9a-f]{40}", git_commit())
    assert git_commit() == head


def test_outside_a_checkout(tmp_path):
    assert git_commit(tmp_path) == "unknown"
    assert package_dirty(tmp_path) is None


def test_package_dirty_is_a_bool_inside_the_checkout():
    assert isinstance(package_dirty(), bool)
