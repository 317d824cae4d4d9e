"""How the documents write the numbers they read from result files: rates, ranges, seconds, Markdown tables.
Shared by `lfjax.tools.doc_numbers` and the page modules it merges (`doc_platoons`, `doc_deploying`, …)."""

from __future__ import annotations

from collections.abc import Callable, Iterable

from lfjax.tools.blocks import load


def reader(files: dict[str, str]) -> Callable[[str], dict]:
    """A function reading the result file of a key of `files` (a path under the repository root)."""
    return lambda key: load(files[key])


def pct(x: float) -> str:
    """A rate as a percentage with one decimal; exactly 100% and 0% as `100` and `0`."""
    return {1: "100", 0: "0"}.get(x, f"{100 * x:.1f}")


def pct1(x: float) -> str:
    """A rate as a percentage with one decimal, always (`100.0`, `0.0`)."""
    return f"{100 * x:.1f}"


def pct0(x: float) -> str:
    """A rate as a whole percentage."""
    return f"{100 * x:.0f}"


def pctg(x: float) -> str:
    """A rate as a percentage with at most one decimal, a trailing zero dropped (`97`, `99.5`)."""
    return f"{100 * x:.1f}".rstrip("0").rstrip(".")


def span(xs: Iterable[float], unit: str = "%", fmt: Callable[[float], str] = pct) -> str:
    """`lo–hi` of a list (one number when they agree), then the unit."""
    xs = list(xs)
    lo, hi = fmt(min(xs)), fmt(max(xs))
    return f"{lo}{unit}" if lo == hi else f"{lo}–{hi}{unit}"


def seconds(x: float) -> str:
    """Whole seconds: `44 s`."""
    return f"{x:.0f} s"


def joined(xs: list[str]) -> str:
    """`a`, `a and b`, `a, b and c`."""
    return xs[0] if len(xs) == 1 else ", ".join(xs[:-1]) + " and " + xs[-1]


def table(head: list[str], rows: Iterable[Iterable[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["|" + "|".join(f" {c} " if c else " " for c in r) + "|" for r in rows])
