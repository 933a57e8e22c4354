"""walker's pytest plugin (entry point ``pytest11: walker``): fixtures for collision tests.

* ``walker_world``: the world of ``--walker-world FILE`` (or the ini option ``walker_world``, a
  path relative to the ini file), loaded once per session; tests that use it are skipped when
  neither is given. One test file then checks any lab's room: ``pytest --walker-world lab.yaml``.
* ``walker_box``: :func:`walker.testing.box_world`, a factory of rectangular rooms.
* ``walker_walk``: :func:`walker.testing.walk`.

The fixtures import :mod:`walker.testing` only when a test asks for one of them.
"""

from __future__ import annotations

from pathlib import Path

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("walker", "walker collision tests")
    group.addoption("--walker-world", metavar="FILE", default=None,
                    help="the world file the walker_world fixture loads")
    parser.addini("walker_world", "the world file the walker_world fixture loads (relative to "
                  "the ini file)", default="")


@pytest.fixture(scope="session")
def walker_world(pytestconfig: pytest.Config):
    """The world named by ``--walker-world`` or the ``walker_world`` ini option."""
    import walker.testing

    name = pytestconfig.getoption("walker_world")
    if not name:
        ini = pytestconfig.getini("walker_world")
        if ini:
            base = pytestconfig.inipath.parent if pytestconfig.inipath else Path.cwd()
            name = str(base / ini)
    if not name:
        pytest.skip("no world given: pytest --walker-world FILE (or ini walker_world = FILE)")
    return walker.testing.world_of(name)


@pytest.fixture
def walker_box():
    """:func:`walker.testing.box_world`."""
    import walker.testing

    return walker.testing.box_world


@pytest.fixture
def walker_walk():
    """:func:`walker.testing.walk`."""
    import walker.testing

    return walker.testing.walk
