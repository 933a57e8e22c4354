"""Plugin registries: controllers and reset policies by name (docs/plugins.md).

A :class:`Registry` knows the bundled classes, the classes other installed packages declare in an
entry-point group (``walker.controllers``, ``walker.resets``), classes registered at run time with
:meth:`Registry.register`, and any class given as an import path ``package.module:Class``. Entry
points are found the first time a name is looked up and imported only when used, so a broken
plugin affects only the runs that ask for it. A plain ``dict`` is never handed out: the bundled
names cannot be replaced by accident.

Worker processes: a forked worker sees everything registered before the study started; a
spawned process or a Dask worker finds entry points and ``module:Class`` paths itself (so use one
of those on a cluster).
"""

from __future__ import annotations

import importlib
import logging
import os
import re
import sys
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Generic, TypeVar

from walker.errors import ConfigError, suggest

__all__ = ["Registry", "Entry", "import_object", "is_import_path", "no_imports", "on_import",
           "ImportPathNotChecked", "IMPORT_PATHS_ENV", "object_kind"]

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class Entry:
    """Where a registered name comes from: ``"bundled"``, ``"entry point (DIST)"``,
    ``"registered"`` or ``"import path"``."""

    name: str
    origin: str
    target: str
    """``module:qualname`` of the class."""


IMPORT_PATHS_ENV = "WALKER_IMPORT_PATHS"
"""Environment variable: ``refuse`` refuses every ``module:Class`` name (from files, options and
the API) instead of importing it (docs/plugins.md#trust)."""

_IMPORT_PATH = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*\Z")
_UNCHECKED: ContextVar[list[str] | None] = ContextVar("walker_unchecked", default=None)
_NOTICE: list[Callable[[str], None]] = []


class ImportPathNotChecked(ConfigError):
    """A ``module:Class`` name met inside :func:`no_imports`: valid as a name, not imported."""


def is_import_path(name: object) -> bool:
    """Is ``name`` an import path ``package.module:Class`` (dotted identifiers either side)?"""
    return isinstance(name, str) and _IMPORT_PATH.match(name) is not None


@contextmanager
def no_imports() -> Iterator[list[str]]:
    """In the block nothing is imported for a ``module:Class`` name: looking one up raises
    :class:`ImportPathNotChecked`, and the names met are collected in the list yielded
    (``walker validate`` checks files without running their code)."""
    met = _UNCHECKED.get()
    if met is None:
        met = []
    token = _UNCHECKED.set(met)  # an inner block adds to the outer one's list
    try:
        yield met
    finally:
        _UNCHECKED.reset(token)


def on_import(notice: Callable[[str], None]) -> None:
    """Call ``notice(message)`` before a ``module:Class`` name imports a module not imported yet
    (the command line prints it; without one the message is logged at INFO)."""
    _NOTICE[:] = [notice]


def import_object(path: str, what: str) -> Any:
    """The object named by ``"package.module:Attr.Sub"`` (a ConfigError naming the path if not).

    Importing runs the module's code: it is refused when :data:`IMPORT_PATHS_ENV` is ``refuse``,
    never done inside :func:`no_imports`, and announced first (:func:`on_import`).
    """
    if not is_import_path(path):
        raise ConfigError(f"{what} {path!r}: expected an import path 'package.module:Class'")
    module, _, attr = path.partition(":")
    if os.environ.get(IMPORT_PATHS_ENV, "").strip().lower() == "refuse":
        raise ConfigError(f"{what} {path!r}: import paths are refused ({IMPORT_PATHS_ENV}=refuse); "
                          "use a bundled or installed (entry point) name")
    met = _UNCHECKED.get()
    if met is not None:
        met.append(path)
        raise ImportPathNotChecked(f"{what} {path!r} names code; it was not imported")
    if module not in sys.modules:
        message = (f"importing module {module!r} for {what} {path!r}: its code runs now, as code "
                   f"you trust ({IMPORT_PATHS_ENV}=refuse refuses import paths)")
        if _NOTICE:
            _NOTICE[0](message)
        else:
            logging.getLogger("walker").info(message)
    try:
        obj = importlib.import_module(module)
    except Exception as e:  # noqa: BLE001 - any failure of the plugin's import is the user's to fix
        raise ConfigError(f"{what} {path!r}: cannot import module {module!r} "
                          f"({type(e).__name__}: {e})") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ConfigError(f"{what} {path!r}: module {module!r} has no {attr!r}") from None
    return obj


def object_kind(obj: object) -> str:
    """What ``obj`` is, in a message: a class by its name, anything else by its type (its repr
    may be long, or the content of a file)."""
    if isinstance(obj, type):
        return f"class {obj.__module__}.{obj.__qualname__}"
    return f"a {type(obj).__name__}"


def _target(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


class Registry(Mapping[str, T], Generic[T]):
    """Classes of one kind by name (a read-only mapping; see the module docstring).

    Parameters
    ----------
    kind : str
        What the classes are, for messages ("controller", "reset policy").
    group : str
        The entry-point group plugins declare their classes in.
    builtins : mapping
        The bundled classes by name.
    check : callable
        ``check(obj, what)`` raises ConfigError unless ``obj`` is a class of this kind.
    """

    def __init__(self, kind: str, group: str, builtins: Mapping[str, T],
                 check: Callable[[Any, str], None]) -> None:
        self.kind = kind
        self.group = group
        self._check = check
        self._classes: dict[str, T] = dict(builtins)
        self._entries: dict[str, Entry] = {n: Entry(n, "bundled", _target(c))
                                           for n, c in builtins.items()}
        self._pending: dict[str, Any] = {}  # entry points not imported yet
        self._scanned = False

    # --- discovery ------------------------------------------------------------------------------
    def _scan(self) -> None:
        if self._scanned:
            return
        self._scanned = True
        for ep in entry_points(group=self.group):
            if ep.name in self._entries:
                continue  # a bundled or registered name wins over a plugin's
            dist = getattr(ep, "dist", None)
            origin = f"entry point ({dist.name})" if dist is not None else "entry point"
            self._entries[ep.name] = Entry(ep.name, origin, ep.value)
            self._pending[ep.name] = ep

    def register(self, cls: T | None = None, *, name: str | None = None,
                 replace: bool = False):
        """Register ``cls`` under ``name`` (default: its ``name`` attribute); usable as a
        decorator. Replacing an existing name needs ``replace=True``."""

        def add(c: T) -> T:
            n = name or getattr(c, "name", "")
            if not isinstance(n, str) or not n or ":" in n:
                raise ConfigError(f"{self.kind} {c!r}: expected a name (a non-empty string "
                                  f"without ':'), got {n!r}")
            self._check(c, f"{self.kind} {n!r}")
            self._scan()
            if n in self._entries and not replace:
                raise ConfigError(f"{self.kind} {n!r} is already registered "
                                  f"({self._entries[n].origin}: {self._entries[n].target}); "
                                  "pass replace=True to replace it")
            self._classes[n] = c
            self._pending.pop(n, None)
            self._entries[n] = Entry(n, "registered", _target(c))
            return c

        return add if cls is None else add(cls)

    def resolve(self, name: str) -> T:
        """The class registered as ``name``, or imported from ``package.module:Class``."""
        if name in self._classes:
            return self._classes[name]
        if ":" in name:
            cls = import_object(name, self.kind)
            self._check(cls, f"{self.kind} {name!r}")
            return cls
        self._scan()
        if name in self._pending:
            ep = self._pending.pop(name)
            try:
                cls = ep.load()
            except Exception as e:  # noqa: BLE001 - report a broken plugin, do not crash
                self._entries.pop(name, None)
                raise ConfigError(f"{self.kind} {name!r} (entry point {ep.value!r} in group "
                                  f"{self.group!r}) cannot be loaded: {type(e).__name__}: "
                                  f"{e}") from None
            self._check(cls, f"{self.kind} {name!r}")
            self._classes[name] = cls
            return cls
        raise ConfigError(f"unknown {self.kind} {name!r}{suggest(name, self._entries)}; or give "
                          "an import path 'package.module:Class'")

    def entries(self) -> list[Entry]:
        """Every known name with its origin (entry points included, not imported)."""
        self._scan()
        return list(self._entries.values())

    # --- Mapping --------------------------------------------------------------------------------
    def __getitem__(self, name: str) -> T:
        try:
            return self.resolve(name)
        except ConfigError as e:
            raise KeyError(name) from e

    def __contains__(self, name: object) -> bool:
        if not isinstance(name, str):
            return False
        if name in self._classes:
            return True
        self._scan()
        # a well-formed import path is a name; asking does not import it (that runs its code):
        # what it names is checked where it is built, with the reason if it is not a class
        return name in self._entries or is_import_path(name)

    def __iter__(self) -> Iterator[str]:
        self._scan()
        return iter(list(self._entries))

    def __len__(self) -> int:
        self._scan()
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {sorted(self)})"
