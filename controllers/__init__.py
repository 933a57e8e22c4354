"""Redirection controllers, registered by name (installed as ``walker.controllers``).

The bundled controllers are listed in :data:`CONTROLLERS`. Another package adds its own through
the entry-point group ``walker.controllers`` (``myctrl = "mypkg.mod:MyController"`` in its
``pyproject.toml``), at run time with :func:`register_controller`, or by import path
(``--controller mypkg.mod:MyController``); see docs/plugins.md. Adding a bundled controller: one
module here with a :class:`~walker.controllers.base.BaseController` subclass, and its name in
:data:`CONTROLLERS`.
"""

from __future__ import annotations

from typing import Any

from walker.controllers.apf import APF
from walker.controllers.arc import ARC
from walker.controllers.base import BaseController, Controller
from walker.controllers.messinger_apf import MessingerAPF
from walker.controllers.none import NoRedirection
from walker.controllers.s2c import S2C
from walker.controllers.s2o import S2O
from walker.controllers.vispoly import VisPoly
from walker.errors import ConfigError
from walker.registry import Registry, object_kind

__all__ = ["CONTROLLERS", "Controller", "BaseController", "make_controller",
           "register_controller"]


def _check_controller(obj: Any, what: str) -> None:
    if not (isinstance(obj, type) and all(hasattr(obj, a) for a in ("decide", "bind",
                                                                    "start_trial", "PARAMS"))):
        raise ConfigError(f"{what}: {object_kind(obj)} is not a controller class (expected a "
                          "walker.controllers.BaseController subclass, or a class with decide, "
                          "bind, start_trial and PARAMS)")


CONTROLLERS: Registry[type[BaseController]] = Registry(
    "controller", "walker.controllers",
    {"none": NoRedirection, "vispoly": VisPoly, "arc": ARC, "s2c": S2C, "apf": APF,
     "messinger_apf": MessingerAPF, "s2o": S2O},
    _check_controller,
)
"""Controller classes by name: bundled, from entry points, registered, or ``module:Class``."""


def register_controller(cls=None, *, name: str | None = None, replace: bool = False):
    """Register a controller class under ``name`` (default: ``cls.name``); a decorator too."""
    return CONTROLLERS.register(cls, name=name, replace=replace)


def make_controller(name: str, **params: Any) -> BaseController:
    """Build the controller registered as ``name`` (or imported from ``module:Class``) with
    parameter overrides.

    Raises :class:`~walker.errors.ConfigError` for an unknown name (with a suggestion) or a bad
    parameter.
    """
    return CONTROLLERS.resolve(name)(**params)
