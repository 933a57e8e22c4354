"""Writing a file so that it is either complete or not there: a temporary sibling, then a rename."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from walker.errors import ConfigError

__all__ = ["atomic_write"]

T = TypeVar("T")


def atomic_write(path: str | os.PathLike, write: Callable[[Path], T], *, fsync: bool = False) -> T:
    """Run ``write(tmp)`` into a temporary sibling of ``path``, then move it into place.

    A reader never sees a half-written file, and an interrupted or failing ``write`` leaves
    ``path`` as it was and no temporary file behind. With ``fsync`` the data reach the disk
    before the rename (results files survive a power cut). Returns what ``write`` returns; OS
    errors become :class:`~walker.errors.ConfigError` naming the file.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"cannot create the folder of {str(path)!r}: {e.strerror}") from e
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        result = write(tmp)
        if fsync:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as e:
        raise ConfigError(f"cannot write {str(path)!r}: {e.strerror or e}") from e
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:  # a read-only file system: nothing was written there to clean up
            pass
    return result
