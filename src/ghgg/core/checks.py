"""One style for every check of a setting: ``KEY: expected WHAT, found VALUE. Fix: e.g. KEY=EXAMPLE``.

KEY is the setting as a user types it on the command line (``agent.actor_lr``, ``iterations``), VALUE what was
given (``'abc'`` when it was text that is no number), EXAMPLE the default written as it would be typed. The config
dataclasses (AgentConfig, ReplayConfig, CurriculumConfig, TrainConfig) check their fields through `FieldChecks`;
strings given in Python for enum fields are turned into the enum here too, so each config parses them once.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import numbers
from typing import Any

__all__ = ["FieldChecks", "SettingError", "typed"]


class SettingError(ValueError):
    """A setting outside what it may be; the message names it as the user types it and says how to fix it."""

    def __init__(self, key: str, expected: str, found: Any, fix: str) -> None:
        self.key = key
        super().__init__(f"{key}: expected {expected}, found {shown(found)}. Fix: {fix}")


def typed(value: Any) -> str:
    """A value as it is typed after KEY=: 0.001, 31x31x11, true, none, uniform."""
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, tuple):
        return "x".join(typed(v) for v in value)
    return str(value)


def shown(value: Any) -> str:
    """A found value in a message: text quoted (so that 'abc' reads as given), numbers and the rest as they are."""
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, enum.Enum):
        return repr(value.value)
    if isinstance(value, tuple):
        return typed(value)
    return repr(value) if isinstance(value, float) else str(value)


def is_integer(value: Any) -> bool:
    """An int (numpy's too), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def is_number(value: Any) -> bool:
    """A real number (int or float, numpy's too), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def interval(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    """'a finite number > 0', 'a number in [0, 1]', 'a number in (0, 1)', ... as an `expected` phrase."""
    if low is not None and high is not None:
        return f"a number in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        return f"a finite number {'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"a finite number {'<' if high_open else '<='} {high:g}"
    return "a finite number"


class FieldChecks:
    """The checks of one config dataclass's fields; each raises a SettingError naming SECTION.FIELD."""

    def __init__(self, config: Any, section: str = "") -> None:
        self.config = config
        self.prefix = f"{section}." if section else ""
        self._defaults = {f.name: f.default for f in dataclasses.fields(config)}

    def key(self, name: str) -> str:
        return self.prefix + name

    def example(self, name: str) -> str:
        """`Fix: e.g. KEY=DEFAULT` with the field's default (its factory's value where it has one)."""
        return f"e.g. {self.key(name)}={typed(self._defaults.get(name))}"

    def error(self, name: str, expected: str, fix: str | None = None, found: Any = dataclasses.MISSING
              ) -> SettingError:
        value = getattr(self.config, name) if found is dataclasses.MISSING else found
        return SettingError(self.key(name), expected, value, fix or self.example(name))

    def integer(self, name: str, minimum: int = 1, maximum: int | None = None, fix: str | None = None) -> int:
        value = getattr(self.config, name)
        if not is_integer(value) or value < minimum or (maximum is not None and value > maximum):
            expected = (f"an integer >= {minimum}" if maximum is None else
                        f"an integer in {minimum}..{maximum}")
            raise self.error(name, expected, fix)
        return int(value)

    def number(self, name: str, *, low: float | None = None, high: float | None = None, low_open: bool = False,
               high_open: bool = False, fix: str | None = None) -> float:
        """A finite real number within the bounds given (NaN and ±inf are never accepted)."""
        value = getattr(self.config, name)
        inside = is_number(value) and math.isfinite(value)
        if inside and low is not None:
            inside = value > low if low_open else value >= low
        if inside and high is not None:
            inside = value < high if high_open else value <= high
        if not inside:
            raise self.error(name, interval(low, high, low_open, high_open), fix)
        return float(value)

    def flag(self, name: str) -> bool:
        value = getattr(self.config, name)
        if not isinstance(value, bool):
            raise self.error(name, "true or false")
        return value

    def choice(self, name: str, choices: type[enum.Enum] | tuple[str, ...]) -> Any:
        """One of an enum's values (a string given is replaced by the member: parsed here, once) or of `choices`."""
        value = getattr(self.config, name)
        if isinstance(choices, tuple):
            if value not in choices:
                raise self.error(name, f"one of {list(choices)}")
            return value
        if not isinstance(value, choices):
            try:
                member = choices(value)
            except (ValueError, TypeError):
                raise self.error(name, f"one of {[m.value for m in choices]}") from None
            object.__setattr__(self.config, name, member)
        return getattr(self.config, name)

    def text(self, name: str) -> str:
        value = getattr(self.config, name)
        if not isinstance(value, str):
            raise self.error(name, "a text")
        return value

    def section(self, name: str, cls: type) -> Any:
        value = getattr(self.config, name)
        if not isinstance(value, cls):
            raise self.error(name, f"a {cls.__name__} (on the command line: {name}.FIELD=VALUE)",
                             fix=f"set its fields, e.g. {self.key(name)}.{dataclasses.fields(cls)[0].name}=...")
        return value
