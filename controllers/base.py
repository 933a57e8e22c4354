"""The controller protocol and a small base class (docs/model.md#controllers).

A controller is a small class with a name, a parameter table (defaults with citations), a default
reset policy, and ``decide(obs) -> Gains``. It sees only the :class:`~walker.observation.Observation`
(poses, virtual deltas, the environments' prepared arrays) and never touches physics or the
simulation. Observations and gains are batched over trial slots, so a controller's compiled kernel
runs once per frame for the whole batch.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

from walker.errors import ConfigError
from walker.observation import Gains, Observation
from walker.params import Param, Scalar, resolve_params
from walker.protocol import ControllerProtocol
from walker.world import World

__all__ = ["Controller", "BaseController", "param_table"]


def param_table(*params: Param) -> dict[str, Param]:
    """A parameter table keyed by name."""
    return {p.name: p for p in params}


Controller = ControllerProtocol
"""The controller protocol (declared with the reset policy's in :mod:`walker.protocol`)."""


class BaseController(ABC):
    """Parameter validation, gain buffers and a default for every member of
    :class:`walker.protocol.ControllerProtocol`, shared by the bundled controllers.

    Subclasses set ``name``, ``PARAMS``, ``default_reset`` and implement :meth:`decide`. Keyword
    arguments override ``PARAMS`` defaults; unknown names, out-of-range values and bounds in the
    wrong order (``ORDERED`` pairs ``(low, high)``, e.g. min/max gains) raise
    :class:`walker.errors.ConfigError`.
    """

    name: ClassVar[str] = ""
    default_reset: ClassVar[str] = "r2fd"
    PARAMS: ClassVar[Mapping[str, Param]] = {}
    ORDERED: ClassVar[tuple[tuple[str, str], ...]] = ()
    authors_pose_cos: ClassVar[str] = "double"
    """With ``simulation.arithmetic: authors``: the ``cos`` of the pose update in the authors'
    build of this controller, ``"double"`` (C's ``cos``, double product) or ``"float"``
    (``cosf``); their ARC and Vis-Poly binaries differ (docs/model.md#arithmetic)."""

    def __init__(self, **params: Any) -> None:
        self.params: Mapping[str, Scalar] = resolve_params(
            self.PARAMS, params, owner=f"controller {self.name!r}"
        )
        p = self.params
        for low, high in self.ORDERED:
            if p[low] > p[high]:
                raise ConfigError(f"controller {self.name!r}: {low} ({p[low]!r}) must not exceed "
                                  f"{high} ({p[high]!r})")
        self.world: World | None = None
        self.gains = Gains.identity(0)

    def bind(self, world: World, n_slots: int) -> None:
        self.world = world
        self.gains = Gains.identity(n_slots)

    def start_trial(self, slot: int) -> None:
        return None

    def compiled_state(self, obs: Observation) -> tuple | None:
        """The state for :func:`walker.observation.compiled_decide` over ``obs`` (its arrays are
        refreshed in place, so the state is built once per simulation), or ``None``: the
        controller is called through :meth:`decide` every frame (the default)."""
        return None

    @property
    def carries_memory(self) -> bool:
        """Does a trial's memory pass on to the next trial of the run (the authors' run-long
        state, e.g. ARC's ``memory="run"``)? Then :meth:`walker.simulation.sim.BatchSimulation.run`
        walks the paths of a run as one chain, in path order (docs/model.md#arc-memory)."""
        return False

    def memory(self, slot: int):
        """What ``slot``'s finished trial hands on to the next one (when :attr:`carries_memory`)."""
        return None

    def restore_memory(self, slot: int, memory) -> None:
        """Continue in ``slot`` from the :meth:`memory` of the previous trial of the run."""
        return None

    @abstractmethod
    def decide(self, obs: Observation) -> Gains:
        """Gains for the slots with ``obs.decide`` (returns the reused ``self.gains``)."""

    def __repr__(self) -> str:
        changed = {k: v for k, v in self.params.items() if v != self.PARAMS[k].default}
        args = ", ".join(f"{k}={v!r}" for k, v in changed.items())
        return f"{type(self).__name__}({args})"
