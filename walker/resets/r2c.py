"""Reset to centre (R2C; Razzaque 2005, as RDWT and OpenRDW name it): face the room's centre.

The plain rule (docs/model.md#r2c), whatever lies between the user and the centre: the target is
the centre C (``center``: the room's centre by default, docs/model.md#center) seen from the
post-step physical position. With the user exactly on C it has no direction: a half turn. (Under
the default rules the reset escape replaces a direction the user cannot walk in,
docs/model.md#escape; MR2C is the variant that walks around an obstacle in the way.)
"""

from __future__ import annotations

import numpy as np

from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy
from walker.world import CENTER_CHOICES, World

__all__ = ["R2C"]


class R2C(ResetPolicy):
    """Face the centre of the room."""

    name = "r2c"
    PARAMS = {
        "center": Param(name="center", default="room", kind=str, choices=CENTER_CHOICES,
                        cite="docs/model.md#center",
                        doc="the centre C: the room's centre, (0, 0), or the bounding-box centre"),
    }

    def bind(self, world: World, n_slots: int) -> None:
        super().bind(world, n_slots)
        self._center = np.array(world.physical.named_center(str(self.params["center"])))

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        pose = obs.physical_pose[np.asarray(slots, dtype=np.int64)]
        d = self._center[None, :] - pose[:, :2]
        on = np.hypot(d[:, 0], d[:, 1]) == 0.0
        d[on] = -np.column_stack([np.cos(pose[on, 2]), np.sin(pose[on, 2])])
        return d
