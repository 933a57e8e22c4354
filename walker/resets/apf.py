"""Reset toward the artificial potential field's force (``apf``; docs/model.md#apf-reset).

OpenRDW's ``APF_Resetter`` (github.com/yaoling1997/OpenRDW,
``Redirection/Reseters/APF_Resetter.cs``) turns the user, the long way round, to face the total
force of its APF redirector. walker computes the force inside the policy, so it works with any
controller: Messinger et al.'s multi-user field (:func:`walker.geometry.forces.messinger_force`:
walls and obstacles in 1 m pieces, other users by how much they walk toward the user) at the
post-step physical pose. The turn itself is the shared reset execution (docs/model.md#reset-execution:
the long way round, gain ≤ 1 over the virtual 360° turn). A zero force (measure zero) turns the
user around.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from walker.geometry.forces import messinger_force
from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy
from walker.world import World

__all__ = ["APFReset"]

@njit(cache=True)
def _kernel(slots, phys, segs, n_edges, others, present, c_w, lam, gamma, piece, out):
    for i in range(slots.shape[0]):
        b = slots[i]
        fx, fy = messinger_force(phys[b, 0], phys[b, 1], phys[b, 2], segs[b], n_edges, others[b],
                                 present[b], c_w, lam, gamma, piece)
        if fx == 0.0 and fy == 0.0:
            fx = -math.cos(phys[b, 2])
            fy = -math.sin(phys[b, 2])
        out[i, 0] = fx
        out[i, 1] = fy


class APFReset(ResetPolicy):
    """Face the direction of the APF force (Messinger et al.'s field, other users included)."""

    name = "apf"
    PARAMS = {
        "wall_weight": Param(name="wall_weight", default=0.00897, kind=float, low=0.0,
                             cite="OpenRDW APF_Resetter.cs",
                             doc="C: weight of a 1 m piece of wall or obstacle"),
        "wall_exponent": Param(name="wall_exponent", default=2.656, kind=float, low=0.0,
                               cite="OpenRDW APF_Resetter.cs", doc="λ: the walls' force falls off as 1/d^λ"),
        "user_exponent": Param(name="user_exponent", default=3.091, kind=float, low=0.0,
                               cite="OpenRDW APF_Resetter.cs",
                               doc="γ: another user's force falls off as 1/d^γ"),
        "piece_m": Param(name="piece_m", default=1.0, kind=float, low=0.0, low_open=True,
                         unit="m", cite="OpenRDW APF_Resetter.cs",
                         doc="edges are cut into pieces of at most this"),
    }

    def bind(self, world: World, n_slots: int) -> None:
        super().bind(world, n_slots)
        env = world.physical
        bodies = int(env.moving_sides[len(env.moving_obstacles) - env.n_users_bodies:].sum())
        self._n_edges = env.n_segs - bodies
        self._none = (np.zeros((n_slots, 0, 3)), np.zeros((n_slots, 0), dtype=np.bool_))

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        others, present = ((obs.others_pose, obs.others_present)
                           if obs.others_pose is not None else self._none)
        if self.world is None:
            raise ValueError("reset policy 'apf': call bind(world, n_slots) before directions()")
        out = np.empty((len(slots), 2))
        p = self.params
        _kernel(np.asarray(slots, dtype=np.int64), obs.physical_pose, obs.physical.segs,
                self._n_edges, others, present, p["wall_weight"], p["wall_exponent"],
                p["user_exponent"], p["piece_m"], out)
        return out

