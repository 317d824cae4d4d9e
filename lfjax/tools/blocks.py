"""Numbers in the README and the docs rendered from result files, so that they cannot go stale.

Two kinds of rendered text, each between HTML comments that Markdown does not show:

    <!-- rendered:headline from results/table2.json, results/pqn_solve.json -->   a block: whole lines (a table)
    ...
    <!-- /rendered:headline -->
    on <!--v:pqn_solve.solved-->18 of 20<!--/v--> seeds                          a value inside a sentence

A value's name starts with the key of the result file it is read from (`FILES`); a block names its files in
its opening comment. `render_text` rewrites every block and value of a text from the files, `stale` lists
those that differ (what `tests/test_docs.py` checks), and `scripts/render_blocks.py --write` writes them.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = ("README.md", "docs/*.md")  # the files whose blocks and values are rendered (globs under ROOT)
BLOCK = re.compile(r"<!-- rendered:(?P<name>[a-z0-9_]+)(?: from [^>]*)? -->\n(?P<body>.*?)\n?<!-- /rendered:(?P=name) -->",
                   re.S)
VALUE = re.compile(r"<!--v:(?P<name>[a-z0-9_.]+)-->(?P<body>.*?)<!--/v-->", re.S)


@dataclass(frozen=True)
class Block:
    """A rendered block: the result files it reads (paths under ROOT) and its text from them."""

    files: tuple[str, ...]
    render: Callable[[], str]


def load(path: str) -> dict:
    """A result file (a path under ROOT), parsed once per process."""
    return _load(str(ROOT / path))


@cache
def _load(path: str) -> dict:
    return json.loads(Path(path).read_text())


def documents(root: Path = ROOT) -> list[Path]:
    """The README and the docs pages."""
    return sorted({p for pattern in DOCUMENTS for p in root.glob(pattern)})


def render_text(text: str, blocks: dict[str, Block], values: dict[str, Callable[[], str]]) -> str:
    """The text with every block and value rendered afresh; an unknown name is an error."""
    def block(m: re.Match) -> str:
        name = m["name"]
        if name not in blocks:
            raise KeyError(f"no rendered block named {name!r}; known: {sorted(blocks)}")
        b = blocks[name]
        return f"<!-- rendered:{name} from {', '.join(b.files)} -->\n{b.render()}\n<!-- /rendered:{name} -->"

    def value(m: re.Match) -> str:
        if m["name"] not in values:
            raise KeyError(f"no rendered value named {m['name']!r}")
        return f"<!--v:{m['name']}-->{values[m['name']]()}<!--/v-->"

    return VALUE.sub(value, BLOCK.sub(block, text))


def differences(text: str, rendered: str) -> list[str]:
    """The names of the blocks and values whose text differs between two versions of one document."""
    out = []
    for pattern in (BLOCK, VALUE):
        old = [(m["name"], m["body"]) for m in pattern.finditer(text)]
        new = [(m["name"], m["body"]) for m in pattern.finditer(rendered)]
        out += [f"{a[0]}: {a[1]!r} → {b[1]!r}" for a, b in zip(old, new) if a != b]
    return out


def stale(blocks: dict[str, Block], values: dict[str, Callable[[], str]], root: Path = ROOT) -> list[str]:
    """Every block and value in the README and the docs that its files no longer say, as `file: name: old → new`."""
    out = []
    for path in documents(root):
        text = path.read_text()
        out += [f"{path.relative_to(root)}: {d}" for d in differences(text, render_text(text, blocks, values))]
    return out


def write(blocks: dict[str, Block], values: dict[str, Callable[[], str]], root: Path = ROOT) -> list[Path]:
    """Render every document in place; the ones that changed."""
    changed = []
    for path in documents(root):
        text = path.read_text()
        new = render_text(text, blocks, values)
        if new != text:
            path.write_text(new)
            changed.append(path)
    return changed


def count(root: Path = ROOT) -> dict[str, int]:
    """How many blocks and values the documents hold."""
    texts = [p.read_text() for p in documents(root)]
    return {"blocks": sum(len(BLOCK.findall(t)) for t in texts), "values": sum(len(VALUE.findall(t)) for t in texts)}
