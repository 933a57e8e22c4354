"""The reset-policy protocol: where to turn the user when a reset starts.

A policy only chooses a direction; executing the reset (the virtual 360° turn with the long-way
physical turn, docs/model.md#reset-execution) is shared by all policies and lives in
:mod:`walker.simulation.frame`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from walker.observation import Observation
from walker.params import Param, Scalar, resolve_params
from walker.world import World

__all__ = ["ResetPolicy"]


class ResetPolicy(ABC):
    """Base class of reset policies (``directions(obs, slots) -> (len(slots), 2)``).

    ``obs`` holds the post-step poses of the frame in which the reset starts (docs/model.md#resets); the
    returned rows are target directions in the physical world frame (any length > 0).
    """

    name: ClassVar[str] = ""
    PARAMS: ClassVar[Mapping[str, Param]] = {}
    execution: ClassVar[str] = "turn"
    """How the engine executes the reset: ``"turn"``, the virtual 360° turn with the long-way
    physical turn, whose last virtual step the controller redirects (docs/model.md#reset-execution);
    ``"exact"``, the same turn played wholly in reset mode, so the physical turn ends exactly at
    the target (docs/model.md#exact-turn); or ``"freeze"``, the freeze-turn (docs/model.md#freeze).
    A policy may make it depend on its parameters (a property)."""

    repeats: ClassVar[bool] = True
    """Whether the policy chooses the same direction when asked again at the same place (its
    direction depends on where the user stands, not on their heading: R2C, MR2C, R2FD, the
    gradient policies). The reset escape then turns a direction that faces a nearby edge away at
    once, since the trigger would fire again and the policy choose it again; for a policy that
    turns the user by their heading (the 2:1 turn) it waits until the policy repeats a direction
    in a chain of resets (docs/model.md#escape). A policy may make it depend on its parameters
    (a property)."""

    def __init__(self, **params: Any) -> None:
        self.params: Mapping[str, Scalar] = resolve_params(
            self.PARAMS, params, owner=f"reset policy {self.name!r}"
        )
        self.world: World | None = None

    def bind(self, world: World, n_slots: int) -> None:
        self.world = world

    def start_trial(self, slot: int) -> None:
        """A new trial starts in ``slot``: forget that slot's memory (if the policy has any)."""
        return None

    @abstractmethod
    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        """Target direction (len(slots), 2) for each slot starting a reset."""

    def guarded(self) -> np.ndarray | None:
        """Which of the last :meth:`directions` call's slots a rescue rule of this policy decided
        (a rule that is not the published method's, added to end a loop the method cannot
        leave), as a boolean (len(slots),) array; ``None`` for a policy without such a rule.
        ``trials.csv`` counts them per trial in ``guarded_resets`` (docs/model.md#rescues)."""
        return None
