"""Reset policies, registered by name (docs/model.md#resets, docs/plugins.md).

Like controllers, policies come bundled, from the entry-point group ``walker.resets``, from
:func:`register_reset_policy`, or by import path ``package.module:Class``.
"""

from __future__ import annotations

from typing import Any

from walker.errors import ConfigError
from walker.registry import Registry, object_kind
from walker.resets.apf import APFReset
from walker.resets.base import ResetPolicy
from walker.resets.freeze import FreezeTurn
from walker.resets.gradient import R2G, SFR2G
from walker.resets.mr2c import MR2C
from walker.resets.r2c import R2C
from walker.resets.r2fd import R2FD
from walker.resets.two_one import TwoOneTurn

__all__ = ["RESET_POLICIES", "ResetPolicy", "make_reset_policy", "register_reset_policy"]


def _check_policy(obj: Any, what: str) -> None:
    if not (isinstance(obj, type) and issubclass(obj, ResetPolicy)):
        raise ConfigError(f"{what}: {object_kind(obj)} is not a reset policy class (expected a "
                          "walker.resets.ResetPolicy subclass)")


RESET_POLICIES: Registry[type[ResetPolicy]] = Registry(
    "reset policy", "walker.resets",
    {"r2fd": R2FD, "mr2c": MR2C, "r2g": R2G, "sfr2g": SFR2G, "two_one": TwoOneTurn,
     "apf": APFReset, "r2c": R2C, "freeze": FreezeTurn},
    _check_policy,
)
"""Reset-policy classes by name: bundled, from entry points, registered, or ``module:Class``."""


def register_reset_policy(cls=None, *, name: str | None = None, replace: bool = False):
    """Register a reset-policy class under ``name`` (default: ``cls.name``); a decorator too."""
    return RESET_POLICIES.register(cls, name=name, replace=replace)


def make_reset_policy(name: str, **params: Any) -> ResetPolicy:
    """Build the reset policy registered as ``name`` (ConfigError with a suggestion if unknown)."""
    return RESET_POLICIES.resolve(name)(**params)
