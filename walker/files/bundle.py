"""A world file with every file it names, as bytes: what a task carries to its worker.

A worker (another process, or a Dask worker on another machine) must run the world the study
validated and hashed, whatever its own disk holds. :func:`bundle_world` loads the world once and
keeps the bytes the loader read (the world file, included environment files, waypoint, trajectory
and replay CSVs), each under the absolute path the world named it by, with its SHA-256;
:func:`load_bundle` checks every hash and runs the same loader on those bytes
(:func:`walker.files.reading.serving`): it opens no file, writes nothing, and an absolute path in
the world reads the submitting machine's file, not the worker's (docs/model.md#clusters).
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

from walker.errors import WorldError
from walker.files.reading import recording, serving

__all__ = ["WorldBundle", "bundle_world", "load_bundle"]


@dataclass(frozen=True, slots=True)
class WorldBundle:
    """A world file and the files it names: ``files`` is ``((absolute_path, content, sha256),
    ...)`` with the world file first, in reading order; ``includes`` are the paths among them that
    are environment files the world includes."""

    files: tuple[tuple[str, bytes, str], ...]
    includes: tuple[str, ...] = ()

    @property
    def main(self) -> str:
        """Absolute path of the world file itself (as the submitting process named it)."""
        return self.files[0][0]

    @property
    def digest(self) -> str:
        """SHA-256 over every (path, hash) pair: the bundle's identity."""
        h = hashlib.sha256()
        for path, _, sha in self.files:
            h.update(path.encode("utf-8", "surrogateescape") + b"\0" + sha.encode("ascii") + b"\0")
        return h.hexdigest()

    def check(self) -> None:
        """Raise :class:`WorldError` if any file's content does not match its recorded hash."""
        for path, data, sha in self.files:
            if hashlib.sha256(data).hexdigest() != sha:
                raise WorldError(f"bundled file {path!r} does not match its SHA-256 {sha[:12]}…; "
                                 "the task was corrupted in transit")


def bundle_world(path: str | os.PathLike) -> WorldBundle:
    """Load (and so validate) the world file at ``path``, keeping the bytes of every file read.

    Raises :class:`WorldError` as :func:`~walker.files.worldfile.load_world` does.
    """
    from walker.files.worldfile import world_reader

    main = os.path.abspath(path)
    with recording() as seen:
        reader = world_reader(main)
    order = [main, *(str(p) for p in reader.files_read)]
    files = tuple((p, seen[p], hashlib.sha256(seen[p]).hexdigest()) for p in dict.fromkeys(order))
    return WorldBundle(files, tuple(dict.fromkeys(str(p) for p in reader.includes)))


def load_bundle(bundle: WorldBundle):
    """The :class:`~walker.world.World` of ``bundle``, loaded from its bytes alone."""
    from walker.files.worldfile import load_world

    bundle.check()
    with serving({p: data for p, data, _ in bundle.files}):
        return load_world(Path(bundle.main))
