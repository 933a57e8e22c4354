"""walker's build backend: setuptools' own, with one change to editable installs.

setuptools installs an editable project with a package-dir mapping (``controllers/`` is
``walker.controllers``) through an import hook that it puts *last* on ``sys.meta_path``, after
the finder of ``sys.path``. Python started in a folder that holds a clone of walker named
``walker/`` (which has no ``__init__.py`` at its top) then imports that folder as an empty
namespace package, and ``walker.simulate`` fails with "module 'walker' has no attribute" (an open
setuptools issue: github.com/pypa/setuptools/issues/3557). The editable wheel built here carries
one more ``.pth`` line that moves walker's hook to the front, so ``import walker`` is the
installed walker wherever Python starts, as it is for a regular install. Everything else is
setuptools' (``pyproject.toml`` names this module as the backend).
"""

from __future__ import annotations

import base64
import hashlib
import zipfile
from pathlib import Path

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F403 - the rest of the backend is setuptools'

FIRST_PTH = "walker-editable-first.pth"
"""Sorted after setuptools' ``__editable__.walker-*.pth``, so its hook is installed already."""


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    name = _setuptools.build_editable(wheel_directory, config_settings, metadata_directory)
    wheel = Path(wheel_directory) / name
    with zipfile.ZipFile(wheel) as z:  # the hook's module, e.g. __editable___walker_0_3_0_finder
        [hook] = [n[:-3] for n in z.namelist()
                  if n.startswith("__editable___walker_") and n.endswith("_finder.py")]
    line = (f"import sys; sys.meta_path[:] = sorted(sys.meta_path, key=lambda f: "
            f"getattr(f, '__module__', None) != {hook!r})\n")
    _add_file(wheel, FIRST_PTH, line.encode())
    return name


def _add_file(wheel: Path, arcname: str, data: bytes) -> None:
    """Add ``arcname`` to the wheel and to its RECORD (rewritten aside, then renamed)."""
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    tmp = wheel.with_suffix(".tmp")
    with zipfile.ZipFile(wheel) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as out:
        for item in src.infolist():
            content = src.read(item)
            if item.filename.endswith(".dist-info/RECORD"):
                content += f"{arcname},sha256={digest},{len(data)}\n".encode()
            out.writestr(item, content)
        out.writestr(arcname, data)
    tmp.replace(wheel)
