"""The freeze-turn (Williams et al. 2007, doi:10.1145/1272582.1272590; docs/model.md#freeze).

While the user turns physically, the virtual view holds still: no virtual 360° turn and no
rotation gain. The user turns the short way to the target at the user's turn speed, then walks on
facing it, with the virtual world as they left it. The target comes from another policy
(``toward``: by default the 2:1 turn's, a half turn, the classic freeze-turn; any registered
policy, e.g. ``r2fd`` or ``apf``). The reset lasts ``ceil(|a|/δ) + 1`` frames for a turn of a
(δ the turn step), and the virtual moving obstacles pause for as long.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy
from walker.world import World

__all__ = ["FreezeTurn"]


class FreezeTurn(ResetPolicy):
    """Turn the user physically toward another policy's target while the virtual view freezes."""

    name = "freeze"
    execution: ClassVar[str] = "freeze"
    PARAMS = {
        "toward": Param(name="toward", default="two_one", kind=str,
                        cite="Williams et al. 2007 (a half turn); docs/model.md#freeze",
                        doc="the reset policy whose direction the user turns to (not 'freeze')"),
    }

    def __init__(self, **params) -> None:
        super().__init__(**params)
        from walker.errors import ConfigError
        from walker.resets import make_reset_policy

        if self.params["toward"] == "freeze":
            raise ConfigError("reset policy 'freeze': toward must name another policy")
        self.inner = make_reset_policy(str(self.params["toward"]))

    def bind(self, world: World, n_slots: int) -> None:
        super().bind(world, n_slots)
        self.inner.bind(world, n_slots)

    def start_trial(self, slot: int) -> None:
        self.inner.start_trial(slot)

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        return self.inner.directions(obs, slots)

    def guarded(self) -> np.ndarray | None:
        """The target policy's rescues (e.g. MR2C's stall guard)."""
        return self.inner.guarded()

    @property
    def repeats(self) -> bool:  # type: ignore[override]
        """Whether the target policy repeats its direction at the same place."""
        return self.inner.repeats
