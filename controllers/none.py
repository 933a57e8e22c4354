"""No redirection: the physical motion copies the virtual motion (``no_rdw``, docs/model.md#none)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from walker.controllers.base import BaseController
from walker.observation import Gains, Observation, compiled_decide


class NoRedirectionState(NamedTuple):
    """The (identity) gains, for :func:`walker.observation.compiled_decide`: nothing to compute."""

    rotation: np.ndarray


@overload(compiled_decide)
def _compiled_decide(state):
    if isinstance(state, types.BaseNamedTuple) and state.instance_class is NoRedirectionState:
        def identity(state):  # the gains stay the identity they were bound with
            pass
        return identity
    return None


class NoRedirection(BaseController):
    """Identity gains every frame; resets with R2FD (the engine's default policy, docs/model.md#r2fd)."""

    name = "none"
    default_reset = "r2fd"
    PARAMS = {}

    def decide(self, obs: Observation) -> Gains:
        return self.gains

    def compiled_state(self, obs: Observation) -> NoRedirectionState:
        """The fused loop's state (see :func:`walker.observation.compiled_decide`)."""
        return NoRedirectionState(self.gains.rotation)
