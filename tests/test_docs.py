"""The documentation: the site builds without a warning, and the README stays a front page whose links resolve."""

import os
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
MAX_README_LINES = 200
SETUP_COMMANDS = (
    'python3 -m venv .venv && . .venv/bin/activate && pip install -c constraints.txt -e ".[dev]" && python scripts/run.py',
    "python -m pytest -q",
)
# [text](target) and ![alt](target), with an optional "title"; reference-style definitions `[id]: target`.
INLINE_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE_LINK = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$", re.MULTILINE)
FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)


def _readme() -> str:
    return README.read_text(encoding="utf-8")


def test_site_builds_strict(tmp_path):
    """`mkdocs build --strict`: every nav page exists, every link and anchor between pages resolves, and the API
    reference's modules load (mkdocstrings)."""
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, env=env, timeout=300,
    )
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{proc.stdout}\n{proc.stderr}"
    assert (tmp_path / "site" / "index.html").is_file()
    assert "WARNING" not in proc.stderr, proc.stderr


def test_readme_is_a_front_page():
    text = _readme()
    lines = text.splitlines()
    assert len(lines) <= MAX_README_LINES, f"README.md has {len(lines)} lines (at most {MAX_README_LINES})"
    for command in SETUP_COMMANDS:
        assert any(line.strip() == command for line in lines), f"README.md lacks the set-up command {command!r}"
    markers = ("<!-- rendered:headline from", "<!-- /rendered:headline -->")
    begin, end = (text.find(m) for m in markers)
    assert text.count(markers[0]) == 1 and text.count(markers[1]) == 1, "one headline block"
    assert 0 <= begin < end, "the headline markers are missing or out of order"
    assert "|" in text[begin:end], "the headline block holds no table"


def _links(text: str) -> list[str]:
    prose = FENCE.sub("", text)  # a link-like string inside a code block is not a link
    return INLINE_LINK.findall(prose) + REFERENCE_LINK.findall(prose)


def test_readme_links_resolve():
    targets = _links(_readme())
    assert targets, "README.md has no links"
    broken = []
    for target in targets:
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE) or target.startswith("#"):
            continue  # a URL (http:, mailto:) or an anchor on the same page
        path = unquote(target.split("#", 1)[0].split("?", 1)[0])
        if path.startswith("/"):
            broken.append(f"{target} (absolute: links in README.md must be relative)")
        elif not (ROOT / path).exists():
            broken.append(target)
    assert not broken, "README.md links to missing files: " + ", ".join(broken)


def test_link_finder_sees_links():
    """The checker above is only as good as its pattern: it must find inline, image and reference links."""
    sample = '[a](docs/x.md) ![b](docs/f.png "t") [c](https://e.org)\n[d]: LICENSE\n```\n[e](gone.md)\n```\n'
    assert _links(sample) == ["docs/x.md", "docs/f.png", "https://e.org", "LICENSE"]


def test_every_rendered_number_is_what_its_file_says(tmp_path):
    """Every block and value in the README and the docs equals what `lfjax.tools.doc_numbers` renders from its
    result file (after regenerating one, run `python scripts/render_blocks.py --write`); and the check sees an
    edited number, a changed result file and an unknown name."""
    import json
    import shutil

    from lfjax.tools import blocks
    from lfjax.tools.doc_numbers import BLOCKS, VALUES

    assert blocks.stale(BLOCKS, VALUES) == []
    assert blocks.count()["values"] >= 40 and blocks.count()["blocks"] >= 1
    (tmp_path / "docs").mkdir()
    readme = _readme().replace("<!--v:pqn_solve.solved-->18 of 20<!--/v-->", "<!--v:pqn_solve.solved-->19 of 20<!--/v-->", 1)
    assert readme != _readme(), "the README no longer states the solved count"
    (tmp_path / "README.md").write_text(readme)
    assert [d.split(":")[1].strip() for d in blocks.stale(BLOCKS, VALUES, tmp_path)] == ["pqn_solve.solved"]
    for name in ("table2.json", "pqn_solve.json"):
        shutil.copy(ROOT / "results" / name, tmp_path / name)
    solve = json.loads((tmp_path / "pqn_solve.json").read_text())
    solve["summary"]["solved"] -= 1
    (tmp_path / "pqn_solve.json").write_text(json.dumps(solve))
    from lfjax.tools import headline

    assert headline.render(tmp_path) != headline.render()
    with pytest.raises(KeyError, match="no rendered value"):
        blocks.render_text("<!--v:nowhere.nothing-->1<!--/v-->", BLOCKS, VALUES)


def test_a_rendered_value_is_named_by_its_file():
    """Every value's name starts with the key of a result file that exists; every block names files that do."""
    from lfjax.tools.doc_numbers import BLOCKS, FILES, VALUES

    assert all((ROOT / path).exists() for path in FILES.values())
    assert [name for name in VALUES if name.split(".")[0] not in FILES] == []
    assert all((ROOT / path).is_file() for b in BLOCKS.values() for path in b.files)


def test_home_page_carries_the_readme_front():
    """docs/index.md shows what the README's front shows: the set-up commands verbatim, each one line (the site wraps
    the long one with CSS, so its copy button still gives a line that pastes into a shell), the headline block and
    the headline figure lfjax.tools.headline draws; every stylesheet mkdocs.yml names exists."""
    import yaml

    home = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    for command in SETUP_COMMANDS:
        assert command in (line.strip() for line in home.splitlines()), f"docs/index.md lacks {command!r}"
    assert '--8<-- "README.md:headline"' in home, "the home page does not include the README's headline block"
    figure = __import__('lfjax.tools.headline', fromlist=['FIGURE']).FIGURE.relative_to(ROOT / "docs").as_posix()
    assert f"]({figure})" in home, f"the home page does not show {figure}"
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    for css in config.get("extra_css", []):
        assert (ROOT / "docs" / css).is_file(), f"mkdocs.yml names {css}, which docs/ lacks"
