"""Declarative parameter tables (the scikit-learn idea).

A :class:`Param` states a parameter's type, range or choices, default, unit and citation. Tables of
them drive validation at the boundary (world files, the command line, controller constructors) with
one message shape: what was expected and what arrived.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from walker.errors import ConfigError, suggest

__all__ = ["Param", "Scalar", "resolve_params", "parse_scalar"]

Scalar = bool | int | float | str


@dataclass(frozen=True, slots=True, kw_only=True)
class Param:
    """One parameter: type, admissible values, default, unit and where the default comes from."""

    name: str
    default: Scalar
    kind: type
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    unit: str = ""
    cite: str = ""
    doc: str = ""

    def expected(self) -> str:
        """Human description of the admissible values."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind is bool:
            return "true or false"
        if self.kind is str:  # free text: the path models' 'file'
            return "a file name"
        noun = "an integer" if self.kind is int else "a number"
        if self.low is None and self.high is None:
            return noun
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        left = "(" if self.low_open or self.low is None else "["
        right = ")" if self.high_open or self.high is None else "]"
        return f"{noun} in {left}{lo}, {hi}{right}"

    def check(self, value: Any) -> Scalar:
        """Return ``value`` converted to the parameter's type, or raise ``ValueError(reason)``."""
        got = f"got {value!r}"
        if self.kind is bool:
            if isinstance(value, bool):
                return value
            raise ValueError(f"expected {self.expected()}, {got}")
        if self.kind is str:
            if not isinstance(value, str):
                raise ValueError(f"expected {self.expected()}, {got}")
            if self.choices is not None and value not in self.choices:
                close = suggest(value, self.choices)
                hint = close if close.startswith(" (did you mean") else ""
                raise ValueError(f"expected {self.expected()}, {got}{hint}")
            return value
        # numbers: a bool is not a number (YAML 'yes'/'true' must not become 1)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"expected {self.expected()}, {got}")
        if self.kind is int:
            if isinstance(value, float):
                if not value.is_integer():
                    raise ValueError(f"expected {self.expected()}, {got}")
                value = int(value)
        else:
            value = float(value)
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"expected a finite number, {got}")
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            raise ValueError(f"expected {self.expected()}, {got}")
        if self.high is not None and (value > self.high or (self.high_open and value == self.high)):
            raise ValueError(f"expected {self.expected()}, {got}")
        return value


def parse_scalar(text: str) -> Scalar:
    """Parse a command-line value: ``true``/``false``, an int, a float, else the string itself."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def resolve_params(
    table: Mapping[str, Param],
    overrides: Mapping[str, Any],
    *,
    owner: str,
) -> dict[str, Scalar]:
    """Defaults of ``table`` updated by ``overrides``; unknown names and bad values raise.

    Raises :class:`~walker.errors.ConfigError` naming the owner, the parameter, what was expected
    and what arrived (with a close-match suggestion for unknown names).
    """
    values: dict[str, Scalar] = {name: p.default for name, p in table.items()}
    for name, value in overrides.items():
        if name not in table:
            raise ConfigError(f"{owner}: unknown parameter {name!r}{suggest(name, table)}")
        try:
            values[name] = table[name].check(value)
        except ValueError as e:
            raise ConfigError(f"{owner}: parameter {name!r}: {e}") from None
    return values
