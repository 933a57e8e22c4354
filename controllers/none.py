"""No redirection: the physical motion copies the virtual motion (``no_rdw``, docs/model.md#none)."""

from __future__ import annotations

from walker.controllers.base import BaseController
from walker.observation import Gains, Observation


class NoRedirection(BaseController):
    """Identity gains every frame; resets with R2FD (the engine's default policy, docs/model.md#r2fd)."""

    name = "none"
    default_reset = "r2fd"
    PARAMS = {}

    def decide(self, obs: Observation) -> Gains:
        return self.gains
