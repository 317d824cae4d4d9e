"""The repository speaks of itself alone: no file in it names a folder of the machine it was made on, or a
numbered work period or tracker item that a reader of the repository cannot see.

Runs kept outside git go under `$LFJAX_RUNS` (default `runs/`, ignored by git); examples write there or into
the repository, tests into pytest's `tmp_path`. What a reference to a work period or a tracker item stood for
is said in the project's own words (what the run or the check is for).
"""

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# Both patterns are built from pieces, so that this file's own text does not match them (it is scanned too).
# An absolute path into a machine's top folders; a character before the slash that could belong to a word or a
# relative path (`runs/tmp/`, `./tmp/`) makes it no match.
ABSOLUTE_PATH = re.compile(r"(^|[^A-Za-z0-9_.])/(" + "wo" + "rk|t" + "mp|ro" + "ot|ho" + "me)/", re.MULTILINE)
# A numbered work period or tracker item.
WORK_PERIOD = re.compile(r"\b[Ss]ess" + r"ions? [0-9]+|\b[Ii]ss" + r"ues? §?[0-9]+")

# (path, the whole line) pairs that may match. Keep it short; say why for each entry.
ALLOWED: set[tuple[str, str]] = set()

MAX_SHOWN = 20


def _git(*args: str) -> list[str]:
    out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, check=True).stdout
    return [p for p in out.decode("utf-8", "surrogateescape").split("\0") if p]


def _files() -> list[str]:
    """Tracked files plus untracked ones git does not ignore (new files about to be committed)."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    try:
        top = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.strip()
    except subprocess.CalledProcessError:
        pytest.skip("not a git checkout")
    if Path(top).resolve() != ROOT:
        pytest.skip("the repository root is not a git checkout of its own")
    return sorted(set(_git("ls-files", "-z") + _git("ls-files", "-z", "--others", "--exclude-standard")))


def _text(path: Path) -> str | None:
    """The file's text, or None for a binary file (a NUL byte, or not UTF-8) or one that is gone."""
    if not path.is_file():  # deleted in the working tree, or a submodule
        return None
    data = path.read_bytes()
    if b"\0" in data[:8192]:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def _hits(pattern: re.Pattern) -> list[str]:
    hits = []
    for name in _files():
        text = _text(ROOT / name)
        if text is None or not pattern.search(text):  # one search per file; lines only where it matched
            continue
        for i, line in enumerate(text.splitlines(), 1):
            if pattern.search(line) and (name, line.strip()) not in ALLOWED:
                hits.append(f"{name}:{i}: {line.strip()[:160]}")
    return hits


def _report(hits: list[str], what: str) -> str:
    shown = "\n".join(hits[:MAX_SHOWN])
    more = f"\n... and {len(hits) - MAX_SHOWN} more" if len(hits) > MAX_SHOWN else ""
    return f"{len(hits)} line(s) {what}:\n{shown}{more}"


def test_no_absolute_paths_of_a_machine():
    """Run folders are `$LFJAX_RUNS/<name>` (or a path inside the repository), test files live in tmp_path."""
    hits = _hits(ABSOLUTE_PATH)
    if hits:
        pytest.fail(_report(hits, "name an absolute path of a machine (use $LFJAX_RUNS/..., runs/... or tmp_path)"),
                    pytrace=False)


def test_no_numbered_work_periods_or_tracker_items():
    """Say what a run or a check is for, not which numbered work period or tracker item asked for it."""
    hits = _hits(WORK_PERIOD)
    if hits:
        pytest.fail(_report(hits, "name a numbered work period or tracker item (say what it is for instead)"),
                    pytrace=False)


def test_the_patterns_catch_what_they_guard():
    """Each pattern matches the forms it is meant to catch and leaves look-alikes alone."""
    bad_paths = ["--out /" + "tmp/g.json", "`/" + "work/runs/full`", "/" + "root/x", "(/" + "home/u/x)"]
    good_paths = ["--out runs/g.json", "runs/tmp/x", "./tmp/x", "$LFJAX_RUNS/full", "https://example.org/home/x"]
    assert all(ABSOLUTE_PATH.search(s) for s in bad_paths)
    assert not any(ABSOLUTE_PATH.search(s) for s in good_paths)
    bad_periods = ["(sess" + "ion 21)", "Sess" + "ions 15–21", "iss" + "ue 20 item 3", "Iss" + "ue 4 §4",
                   "iss" + "ues 2 and 3"]
    good_periods = ["a test session", "at the session end", "a known issue", "the session's checkpoint"]
    assert all(WORK_PERIOD.search(s) for s in bad_periods)
    assert not any(WORK_PERIOD.search(s) for s in good_periods)
