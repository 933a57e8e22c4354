"""Every file a world's loader reads goes through :func:`read_named`: from disk, or from the files
a task carries.

A world is validated where it is submitted and run where a worker is (another process, another
machine). Both must read the same bytes: the submitting process records what it read
(:func:`recording`), and a worker serves those bytes back to the same loader (:func:`serving`), so
that it never opens a path of its own disk, writes nothing, and loads exactly what was hashed into
the study's manifest (docs/model.md#clusters).

Reading from disk opens the file once (non-blocking, so a FIFO named as a file does not hang) and
reads at most ``limit + 1`` bytes of it: the size checked is the size read.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Literal, NamedTuple

__all__ = ["NamedFile", "read_named", "recording", "serving"]

_SERVED: ContextVar[Mapping[str, bytes] | None] = ContextVar("walker_served", default=None)
_RECORDED: ContextVar[dict[str, bytes] | None] = ContextVar("walker_recorded", default=None)


class NamedFile(NamedTuple):
    """What :func:`read_named` found at a path."""

    kind: Literal["file", "dir", "other"]
    size: int
    """Bytes in the file (at least ``limit + 1`` when it holds more than ``limit``)."""
    data: bytes
    """The content; empty unless ``kind == "file"`` and ``size <= limit``."""


def read_named(path: Path, limit: int) -> NamedFile:
    """The file a world names at absolute ``path``, read whole if it has at most ``limit`` bytes.

    Raises ``OSError`` (or ``ValueError`` for a name with a NUL) as opening the file does; under
    :func:`serving`, a path the task does not carry is ``FileNotFoundError``.
    """
    key = str(path)
    served = _SERVED.get()
    if served is not None:
        if key not in served:
            raise FileNotFoundError(errno.ENOENT, "not among the files the task carries", key)
        data = served[key]
        return NamedFile("file", len(data), data if len(data) <= limit else b"")
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            return NamedFile("dir" if stat.S_ISDIR(st.st_mode) else "other", 0, b"")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > limit:  # the size on disk in messages; what was read decides
        return NamedFile("file", max(size, st.st_size), b"")
    data = b"".join(chunks)
    recorded = _RECORDED.get()
    if recorded is not None:
        recorded[key] = data
    return NamedFile("file", size, data)


@contextmanager
def recording() -> Iterator[dict[str, bytes]]:
    """Collect, by absolute path, the bytes of every file :func:`read_named` reads in the block."""
    seen: dict[str, bytes] = {}
    token = _RECORDED.set(seen)
    try:
        yield seen
    finally:
        _RECORDED.reset(token)


@contextmanager
def serving(files: Mapping[str, bytes]) -> Iterator[None]:
    """In the block, :func:`read_named` answers from ``files`` (absolute path -> bytes) and
    never opens a file."""
    token = _SERVED.set(files)
    try:
        yield
    finally:
        _SERVED.reset(token)
