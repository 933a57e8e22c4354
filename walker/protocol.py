"""What the frame loop needs from a redirection controller and from a reset policy, declared in
one place (docs/plugins.md).

The bundled controllers and policies, and plugins, derive from
:class:`walker.controllers.BaseController` and :class:`walker.resets.ResetPolicy`, which give
every member below a default; a class that implements the protocols directly must give them all.
The simulation checks a plugin against them once, when it is bound (:func:`check_protocol`), and
then uses every member as declared.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from walker.errors import ConfigError
from walker.observation import Gains, Observation
from walker.params import Param, Scalar
from walker.world import World

__all__ = ["ControllerProtocol", "ResetPolicyProtocol", "check_protocol", "members"]


@runtime_checkable
class ControllerProtocol(Protocol):
    """A redirection controller (docs/model.md#controllers)."""

    name: ClassVar[str]
    """Its registry name (``trials.csv``'s ``controller``)."""
    default_reset: ClassVar[str]
    """The reset policy it runs with unless told otherwise."""
    PARAMS: ClassVar[Mapping[str, Param]]
    """Its parameter table: defaults, ranges and a citation each."""
    authors_pose_cos: ClassVar[str]
    """With ``simulation.arithmetic: authors``: the ``cos`` of the pose update in the authors'
    build of this controller, ``"double"`` or ``"float"`` (docs/model.md#arithmetic)."""
    params: Mapping[str, Scalar]
    """The parameter values of this instance."""
    gains: Gains
    """The gain buffers (B slots, after :meth:`bind`) that :meth:`decide` returns and a compiled
    decision writes."""
    carries_memory: bool
    """Does a trial's memory pass on to the next trial of the run (ARC's ``memory="run"``)?
    Then a run walks its paths as one chain, in path order (docs/model.md#arc-memory)."""

    def bind(self, world: World, n_slots: int) -> None:
        """Prepare for ``world`` with ``n_slots`` slots (allocate per-slot state and ``gains``)."""

    def start_trial(self, slot: int) -> None:
        """A new trial starts in ``slot``: forget that slot's memory."""

    def decide(self, obs: Observation) -> Gains:
        """Gains for the slots with ``obs.decide``; others are ignored by the simulation."""

    def compiled_state(self, obs: Observation) -> tuple | None:
        """The state for :func:`walker.observation.compiled_decide` over ``obs`` (its arrays are
        refreshed in place), or ``None``: :meth:`decide` is called every frame."""

    def memory(self, slot: int) -> Any:
        """What ``slot``'s finished trial hands on to the next one (with ``carries_memory``)."""

    def restore_memory(self, slot: int, memory: Any) -> None:
        """Continue in ``slot`` from the :meth:`memory` of the previous trial of the run."""


@runtime_checkable
class ResetPolicyProtocol(Protocol):
    """A reset policy: where to turn the user when a reset starts (docs/model.md#resets)."""

    name: ClassVar[str]
    """Its registry name (``trials.csv``'s ``reset_policy``)."""
    PARAMS: ClassVar[Mapping[str, Param]]
    """Its parameter table."""
    params: Mapping[str, Scalar]
    """The parameter values of this instance."""
    execution: str
    """How the engine executes the reset: ``"turn"`` (the virtual 360° turn with the long-way
    physical turn), ``"exact"`` or ``"freeze"`` (docs/model.md#reset-execution)."""
    repeats: bool
    """Whether it chooses the same direction when asked again at the same place (the reset
    escape then turns a direction facing a nearby edge away at once, docs/model.md#escape)."""

    def bind(self, world: World, n_slots: int) -> None:
        """Prepare for ``world`` with ``n_slots`` slots."""

    def start_trial(self, slot: int) -> None:
        """A new trial starts in ``slot``: forget that slot's memory."""

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        """Target directions (len(slots), 2) in the physical frame for the slots starting a
        reset (``obs`` holds the post-step poses)."""

    def guarded(self) -> np.ndarray | None:
        """Which of the last :meth:`directions` call's slots a rescue rule decided (counted in
        ``guarded_resets``, docs/model.md#rescues), or ``None`` without such a rule."""


def members(protocol: type) -> tuple[str, ...]:
    """The attributes and methods ``protocol`` declares."""
    names = [n for n in vars(protocol) if not n.startswith("_")]
    return tuple(dict.fromkeys([*protocol.__annotations__, *names]))


def check_protocol(obj: object, protocol: type, what: str) -> None:
    """Refuse ``obj`` with one line naming what it lacks of ``protocol``."""
    missing = [m for m in members(protocol) if not hasattr(obj, m)]
    if missing:
        base = "walker.controllers.BaseController" if protocol is ControllerProtocol \
            else "walker.resets.ResetPolicy"
        raise ConfigError(f"{what} {type(obj).__name__!r} lacks {', '.join(missing)} "
                          f"(walker.protocol.{protocol.__name__}); derive it from {base}")
