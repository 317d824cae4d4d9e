"""Typed `key.path=value` overrides of a `TrainConfig` (`lfjax train --set`), and the check that refuses an
override of a field the config's learner does not read (its `ignored`), naming the field to set instead."""

from __future__ import annotations

import dataclasses
import typing
from typing import Any

import yaml

from lfjax.config import RUN_FIELDS, TrainConfig, _float_text, _yaml_problem
from lfjax.learners import REGISTRY


def _field_type(names: list[str]) -> Any:
    """The type of the TrainConfig field at a dotted path (a clear error for a wrong name)."""
    cls: Any = TrainConfig
    for i, n in enumerate(names):
        fields = {f.name for f in dataclasses.fields(cls)}
        if i == 0 and n in RUN_FIELDS:
            raise ValueError(f"config key {n!r} is run.{n} (the run's fields have their own section)")
        if n not in fields:
            where = ".".join(names[:i])
            raise ValueError(f"unknown config key {'.'.join(names[: i + 1])!r}; allowed"
                             f"{' under ' + where if where else ''}: {sorted(fields)}")
        cls = typing.get_type_hints(cls)[n]
        if i < len(names) - 1 and not dataclasses.is_dataclass(cls):
            raise ValueError(f"config key {'.'.join(names[: i + 1])!r} is a value, not a section")
    return cls


def _typed_value(field: str, text: str, t: Any) -> Any:
    """`text` read as YAML, then as the field's type: `3e-4` a float for a float field, `pqn` a str."""
    if dataclasses.is_dataclass(t):
        raise ValueError(f"{field} is a section; set one of its fields ({field}.<name>=value)")
    if t is str:
        return text
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f"{field}={text!r}: {_yaml_problem(err)}") from None
    if t is float and isinstance(value, str):
        return _float_text(field, value)
    return value


def parse_overrides(items: list[str]) -> dict:
    """`["pqn.lr=3e-4", "seeds..."]`-style `key.path=value` strings → nested overrides, each value typed by the
    TrainConfig field it names (unknown names fail here, ranges when the config is built)."""
    out: dict = {}
    for item in items:
        path, sep, text = item.partition("=")
        if not sep or not path.strip():
            raise ValueError(f"--set takes key.path=value (e.g. pqn.lr=3e-4), got {item!r}")
        names = path.strip().split(".")
        value = _typed_value(path.strip(), text.strip(), _field_type(names))
        d = out
        for n in names[:-1]:
            d = d.setdefault(n, {})
        d[names[-1]] = value
    return out


def _leaves(d: dict, prefix: str = "") -> list[str]:
    return [x for k, v in d.items() for x in (_leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else [prefix + k])]


def check_overrides_used(config: TrainConfig, overrides: dict, flags: dict[str, str] | None = None) -> None:
    """Refuse an override of a field the config's learner ignores, naming the field to set instead.
    `flags` maps a dotted field to the command-line flag that set it (for the message)."""
    ignored = getattr(REGISTRY[config.algorithm], "ignored", {})
    for leaf in _leaves(overrides):
        hit = next((k for k in ignored if leaf == k or leaf.startswith(k + ".")), None)
        if hit is None:
            continue
        what = (flags or {}).get(leaf, leaf)
        instead = ignored[hit]
        hint = f"; set {instead} instead" if instead else ""
        raise ValueError(f"{what} is not used by the {config.algorithm!r} learner ({config.run.name}){hint}")


__all__ = ["check_overrides_used", "parse_overrides"]
