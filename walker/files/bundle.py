"""A world file with every file it names, as bytes: what a task carries to a remote worker.

A Dask worker on another machine (or started in another folder) cannot open the path of the
world file it is asked to run. A :class:`WorldBundle` holds the world file's content and that of
every file the loader read for it (waypoint and trajectory CSVs, included environment files), each
with its SHA-256, keyed by its path relative to the files' common folder. The worker checks every
hash, writes the files once into a private cache folder (same relative layout, so relative
references resolve as they did on the submitting machine) and loads the world from there: the
trials equal those of a serial run on the submitting machine (docs/model.md#clusters).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from walker.errors import WorldError
from walker.files.atomic import atomic_write

__all__ = ["WorldBundle", "bundle_world", "materialise"]

CACHE_FOLDER = "walker-bundles"
"""Folder (in the system's temporary folder) where workers unpack bundles, one sub-folder per
bundle digest."""


@dataclass(frozen=True, slots=True)
class WorldBundle:
    """A world file and the files it names: ``files`` is ``((relative_path, content, sha256),
    ...)`` with the world file first; paths are POSIX, relative to the files' common folder."""

    files: tuple[tuple[str, bytes, str], ...]

    @property
    def main(self) -> str:
        """Relative path of the world file itself."""
        return self.files[0][0]

    @property
    def digest(self) -> str:
        """SHA-256 over every (path, hash) pair: the bundle's identity."""
        h = hashlib.sha256()
        for rel, _, sha in self.files:
            h.update(rel.encode("utf-8") + b"\0" + sha.encode("ascii") + b"\0")
        return h.hexdigest()

    def check(self) -> None:
        """Raise :class:`WorldError` if any file's content does not match its recorded hash."""
        for rel, data, sha in self.files:
            if hashlib.sha256(data).hexdigest() != sha:
                raise WorldError(f"bundled file {rel!r} does not match its SHA-256 {sha[:12]}…; "
                                 "the task was corrupted in transit")


def bundle_world(path: str | os.PathLike) -> WorldBundle:
    """Read the world file at ``path`` and every file it names into a :class:`WorldBundle`.

    The world is loaded (and so validated) once here to learn which files it reads.
    """
    from walker.files.worldfile import world_files

    files = [Path(os.path.abspath(p)) for p in world_files(path)]
    root = Path(os.path.commonpath([p.parent for p in files]))
    out = []
    for p in files:
        data = p.read_bytes()
        rel = PurePosixPath(*p.relative_to(root).parts).as_posix()
        out.append((rel, data, hashlib.sha256(data).hexdigest()))
    return WorldBundle(tuple(out))


def materialise(bundle: WorldBundle, cache: str | os.PathLike | None = None) -> Path:
    """Check ``bundle`` and write its files under ``cache/<digest>/`` (once; files already there
    with the right content are kept); return the world file's path there.

    ``cache`` defaults to ``walker-bundles`` in the system's temporary folder. Writes are atomic, so
    worker processes sharing a machine may unpack the same bundle at once.
    """
    bundle.check()
    base = Path(cache) if cache is not None else Path(tempfile.gettempdir()) / CACHE_FOLDER
    folder = base / bundle.digest
    for rel, data, sha in bundle.files:
        target = folder.joinpath(*PurePosixPath(rel).parts)
        if target.is_file() and hashlib.sha256(target.read_bytes()).hexdigest() == sha:
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(target, lambda tmp, data=data: Path(tmp).write_bytes(data))
    return folder.joinpath(*PurePosixPath(bundle.main).parts)
