"""The seeds of a run as a user writes them (`--seed 0..4`), parsed without importing JAX."""

from __future__ import annotations


def parse_seeds(text: str) -> list[int]:
    """`0..4` (inclusive), `0,2,5` or `3` → sorted unique non-negative ints; anything else is an error."""
    text = str(text).strip()
    err = ValueError(f"--seed must look like '0..4' (inclusive range), '0,2,5' or '3' with ints ≥ 0, got {text!r}")
    try:
        if ".." in text:
            lo_s, hi_s = text.split("..")
            lo, hi = int(lo_s), int(hi_s)
            if lo < 0 or hi < lo:
                raise err
            return list(range(lo, hi + 1))
        seeds = [int(s) for s in text.split(",")]
    except (TypeError, ValueError):
        raise err from None
    if any(s < 0 for s in seeds):
        raise err
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seed lists a seed twice: {text!r}")
    return seeds
