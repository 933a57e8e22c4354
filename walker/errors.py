"""walker's error family.

Every error a user can cause is a :class:`WalkerError`; the command line prints its message as one
line and exits with status 2 (never a traceback). Errors about a world file name the file, the line,
the key path and the reason (docs/world-format.md#errors).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path

__all__ = [
    "WalkerError",
    "WorldError",
    "ConfigError",
    "SamplingError",
    "DependencyNotInstalled",
    "suggest",
]


class WalkerError(Exception):
    """Base class of every error walker raises on purpose."""


class WorldError(WalkerError, ValueError):
    """A world file (or world mapping) is malformed or describes an impossible world.

    ``str(error)`` is ``"FILE:LINE KEY.PATH: reason"``; the parts are also attributes.
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str | Path | None = None,
        line: int | None = None,
        key: str | None = None,
    ) -> None:
        self.reason = reason
        self.path = None if path is None else str(path)
        self.line = line
        self.key = key
        super().__init__(self._format())

    def __reduce__(self):  # keep the fields through pickling (worker processes, Dask)
        return (_world_error, (self.reason, self.path, self.line, self.key))

    def _format(self) -> str:
        where = self.path or "<world>"
        if self.line is not None:
            where += f":{self.line}"
        if self.key:
            where += f" {self.key}"
        return f"{where}: {self.reason}"


def _world_error(reason: str, path: str | None, line: int | None, key: str | None) -> WorldError:
    return WorldError(reason, path=path, line=line, key=key)


class ConfigError(WalkerError, ValueError):
    """A bad command-line argument, parameter, study file or output folder."""


class SamplingError(WalkerError, RuntimeError):
    """Rejection sampling (start poses, waypoints, goals) gave up after its bounded number of tries."""


class DependencyNotInstalled(WalkerError, ImportError):
    """An optional dependency is missing; the message names the pip extra that installs it."""


def suggest(name: str, options: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest option, or a list of valid options."""
    options = sorted(options)
    close = difflib.get_close_matches(name, options, n=1, cutoff=0.6)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f" (expected one of: {', '.join(options)})" if options else ""
