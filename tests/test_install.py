"""walker as installed: Python started anywhere imports the installed walker."""

from __future__ import annotations

import subprocess
import sys


def test_a_clone_named_walker_in_the_folder_does_not_shadow_the_installed_walker(tmp_path):
    """A folder ``walker/`` without ``__init__.py`` (a clone of the repository) in the current
    folder had been imported as an empty namespace package under an editable install
    (scripts/backend/walker_build.py says why and how it is not)."""
    clone = tmp_path / "walker"
    (clone / "walker").mkdir(parents=True)
    (clone / "pyproject.toml").write_text("[project]\nname = 'walker'\n")
    code = "import walker; print(walker.__file__ is not None, callable(walker.simulate))"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "True"]
