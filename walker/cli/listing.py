"""``walker list``: every controller, reset policy and path model with its parameters."""

from __future__ import annotations

import re

from walker.errors import ConfigError
from walker.params import Param

__all__ = ["listing"]


_ROLE = re.compile(r":[a-z:]+:`(~?)([^`]+)`")  # :func:`x`, :class:`~a.b.X` (shown as X)
_LITERAL = re.compile(r"`{1,2}([^`]+)`{1,2}")  # ``x``, `x`


def _first_line(obj) -> str:
    """The docstring's summary as plain text (reST roles and literals unmarked)."""
    doc = (obj.__doc__ or "").strip()
    line = doc.split("\n", 1)[0].rstrip(".") if doc else ""
    line = _ROLE.sub(lambda m: m[2].rsplit(".", 1)[-1] if m[1] else m[2], line)
    return _LITERAL.sub(r"\1", line)


def _param_lines(params: dict[str, Param]) -> list[str]:
    lines = []
    for p in params.values():
        unit = f" {p.unit}" if p.unit else ""
        lines.append(f"    {p.name} = {p.default!r}{unit}  ({p.expected()})")
        if p.doc:
            lines.append(f"        {p.doc}")
        if p.cite:
            lines.append(f"        source: {p.cite}")
    return lines or ["    (no parameters)"]


def _plugins(registry, title: str, brief: bool, extra) -> list[str]:
    out = [f"{title}:"]
    for entry in registry.entries():
        try:
            cls = registry.resolve(entry.name)
        except ConfigError as e:
            out.append(f"  {entry.name}  [{entry.origin}: {entry.target}] cannot be loaded: {e}")
            continue
        head = f"  {entry.name}  {_first_line(cls)}"
        out.append(head if brief else head + f"  [{entry.origin}: {entry.target}]")
        if not brief:
            out += extra(cls)
            out += _param_lines(dict(cls.PARAMS))
    return out


def listing(kind: str | None = None, *, brief: bool = False) -> str:
    """The text of ``walker list [controllers|resets|paths]``."""
    from walker.controllers import CONTROLLERS
    from walker.defaults import PATH_MODEL_PARAMS
    from walker.paths import PATH_MODELS
    from walker.resets import RESET_POLICIES

    parts = []
    if kind in (None, "controllers"):
        parts.append(_plugins(CONTROLLERS, "controllers (--controller NAME)", brief,
                              lambda c: [f"    default reset: {c.default_reset}"]))
    if kind in (None, "resets"):
        parts.append(_plugins(RESET_POLICIES, "reset policies (--reset NAME)", brief,
                              lambda c: []))
    if kind in (None, "paths"):
        lines = ["path models (path.model in a world file):"]
        for name, generate in PATH_MODELS.items():
            lines.append(f"  {name}  {_first_line(generate)}")
            if not brief:
                lines += _param_lines(PATH_MODEL_PARAMS[name])
        parts.append(lines)
    return "\n\n".join("\n".join(p) for p in parts)
