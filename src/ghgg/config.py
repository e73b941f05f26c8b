"""Frozen config dataclasses to and from plain data, and `key=value` overrides from the command line."""

from __future__ import annotations

import dataclasses
import enum
import types
import typing
from typing import Any


def config_to_dict(config: Any) -> dict[str, Any]:
    """Nested plain data (JSON-able) of a config dataclass; tuples become lists."""
    def plain(value: Any) -> Any:
        if dataclasses.is_dataclass(value):
            return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, tuple):
            return [plain(v) for v in value]
        if isinstance(value, enum.Enum):
            return value.value
        return value

    return plain(config)


def _convert(value: Any, annotation: Any, where: str) -> Any:
    """`value` (from JSON or the command line) as the field's declared type, or a ValueError naming the field."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None or (isinstance(value, str) and value.lower() == "none"):
            if type(None) in options:
                return None
        for option in options:
            if option is type(None):
                continue
            try:
                return _convert(value, option, where)
            except ValueError:
                continue
        raise ValueError(f"{where}: expected {annotation}, found {value!r}")
    if origin is tuple:
        if isinstance(value, str):
            value = [v for v in value.replace("x", ",").split(",") if v]
        item_type = typing.get_args(annotation)[0]
        return tuple(_convert(v, item_type, where) for v in value)
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        if isinstance(value, annotation):
            return value
        try:
            return annotation(value)
        except ValueError:
            raise ValueError(f"{where}: expected one of {[m.value for m in annotation]}, found {value!r}") from None
    if dataclasses.is_dataclass(annotation):
        if not isinstance(value, dict):
            raise ValueError(f"{where}: expected a table of fields, found {value!r}")
        return config_from_dict(annotation, value, where)
    if annotation is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "1", "yes", "false", "0", "no"):
            return value.lower() in ("true", "1", "yes")
        raise ValueError(f"{where}: expected true or false, found {value!r}")
    if annotation is int:
        if isinstance(value, bool):
            raise ValueError(f"{where}: expected an integer, found {value!r}")
        original = value
        if isinstance(value, str):
            try:
                value = float(value) if any(c in value for c in ".eE") else int(value)
            except ValueError:
                raise ValueError(f"{where}: expected an integer, found {original!r}") from None
        if not isinstance(value, (int, float)) or (isinstance(value, float) and not value.is_integer()):
            raise ValueError(f"{where}: expected an integer, found {original!r}")
        return int(value)
    if annotation is float:
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{where}: expected a number, found {value!r}") from None
    if annotation is str:
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string, found {value!r}")
        return value
    return value


def config_from_dict(cls: type, raw: dict[str, Any], where: str = "config") -> Any:
    """Build config dataclass `cls` from plain data; unknown keys are errors, missing ones take defaults."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - names)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed keys are {sorted(names)}")
    values = {name: _convert(value, hints[name], f"{where}.{name}") for name, value in raw.items()}
    return cls(**values)


def apply_overrides(config: Any, overrides: list[str]) -> Any:
    """A copy of `config` with `section.field=value` overrides applied, e.g. ``agent.actor_lr=3e-4``."""
    raw = config_to_dict(config)
    for override in overrides:
        key, sep, value = override.partition("=")
        if not sep:
            raise ValueError(f"override {override!r}: expected KEY=VALUE, e.g. agent.gamma=0.98")
        *sections, name = key.strip().split(".")
        target = raw
        for section in sections:
            if not isinstance(target.get(section), dict):
                raise ValueError(f"override {override!r}: {section!r} is not a config section; "
                                 f"sections are {sorted(k for k, v in raw.items() if isinstance(v, dict))}")
            target = target[section]
        if name not in target:
            raise ValueError(f"override {override!r}: unknown key {name!r}; allowed keys are {sorted(target)}")
        target[name] = value.strip()
    return config_from_dict(type(config), raw)
