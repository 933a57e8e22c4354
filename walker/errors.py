"""walker's error family.

Every error a user can cause is a :class:`WalkerError`; the command line prints each line of its
message after ``walker: error:`` and exits with status 2 (never a traceback). Errors about a world
file name the file, the line, the key path and the reason, one line per mistake
(docs/world-format.md#errors).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from pathlib import Path

__all__ = [
    "WalkerError",
    "WorldError",
    "ConfigError",
    "SamplingError",
    "DependencyNotInstalled",
    "suggest",
    "MAX_PROBLEMS_SHOWN",
]

MAX_PROBLEMS_SHOWN = 20
"""Most mistakes one :class:`WorldError`'s message lists (then ``... and N more``)."""


class WalkerError(Exception):
    """Base class of every error walker raises on purpose."""


class WorldError(WalkerError, ValueError):
    """A world file (or world mapping) is malformed or describes an impossible world.

    ``str(error)`` is ``"FILE:LINE KEY.PATH: reason"``; the parts are also attributes. A file with
    several independent mistakes raises one error (:meth:`combine`) whose message has a line per
    mistake (at most :data:`MAX_PROBLEMS_SHOWN`, then ``... and N more``); ``problems`` holds
    them all, each a one-line WorldError, and the attributes are those of the first.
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
        self.problems: tuple[WorldError, ...] = (self,)
        super().__init__(self._format())

    @classmethod
    def combine(cls, problems: Sequence[WorldError]) -> WorldError:
        """One error for ``problems`` (in order): the error itself if there is one."""
        if len(problems) == 1:
            return problems[0]
        first = problems[0]
        error = cls(first.reason, path=first.path, line=first.line, key=first.key)
        error.problems = tuple(problems)
        lines = [p._format() for p in problems[:MAX_PROBLEMS_SHOWN]]
        if len(problems) > MAX_PROBLEMS_SHOWN:
            lines.append(f"... and {len(problems) - MAX_PROBLEMS_SHOWN} more")
        error.args = ("\n".join(lines),)
        return error

    def __reduce__(self):  # keep the fields through pickling (worker processes, Dask)
        more = self.problems if len(self.problems) > 1 else ()
        return (_world_error, (self.reason, self.path, self.line, self.key, more))

    def _format(self) -> str:
        where = self.path or "<world>"
        if self.line is not None:
            where += f":{self.line}"
        if self.key:
            where += f" {self.key}"
        return f"{where}: {self.reason}"


def _world_error(reason: str, path: str | None, line: int | None, key: str | None,
                 problems: Sequence[WorldError] = ()) -> WorldError:
    if problems:
        return WorldError.combine(problems)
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
