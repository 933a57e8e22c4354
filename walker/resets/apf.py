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

import functools
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.geometry.forces import messinger_force
from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy
from walker.world import Environment, World

__all__ = ["APFReset", "ForceParams", "ForceField", "force_edges"]


class ForceParams(NamedTuple):
    """The constants of Messinger et al.'s field (:func:`walker.geometry.forces.messinger_force`)."""

    wall_weight: float
    wall_exponent: float
    user_exponent: float
    piece_m: float

    @classmethod
    def of(cls, p) -> ForceParams:
        """From resolved parameters of these names (this policy's, the MessingerAPF controller's)."""
        return cls(float(p["wall_weight"]), float(p["wall_exponent"]), float(p["user_exponent"]),
                   float(p["piece_m"]))


class ForceField(NamedTuple):
    """A batch's Messinger field: each slot's edges ``segs`` (B, M, 4), of which the first
    ``n_edges`` push (:func:`force_edges`), the other users' poses ``others`` (B, K, 3) and
    presence ``present`` (B, K) (K = 0 for single-user trials), and the constants."""

    segs: np.ndarray
    n_edges: int
    others: np.ndarray
    present: np.ndarray
    force: ForceParams

    @classmethod
    def of(cls, obs: Observation, n_edges: int, force: ForceParams) -> ForceField:
        """``obs``'s field, with ``n_edges`` of :func:`force_edges`."""
        if obs.others_pose is not None:
            others, present = obs.others_pose, obs.others_present
        else:
            others, present = _no_others(obs.n_slots)
        return cls(obs.physical.segs, n_edges, others, present, force)


@functools.cache
def _no_others(n_slots: int) -> tuple[np.ndarray, np.ndarray]:
    """No other users in any of ``n_slots`` slots (empty, so safely shared)."""
    return np.zeros((n_slots, 0, 3)), np.zeros((n_slots, 0), dtype=np.bool_)


def force_edges(env: Environment) -> int:
    """How many of ``env``'s edges push: all but the other users' bodies (the last moving
    obstacles), which push as users."""
    bodies = int(env.moving_sides[len(env.moving_obstacles) - env.n_users_bodies:].sum())
    return env.n_segs - bodies


@njit(cache=True)
def _kernel(slots, phys, f, out):
    c = f.force
    for i in range(slots.shape[0]):
        b = slots[i]
        fx, fy = messinger_force(phys[b, 0], phys[b, 1], phys[b, 2], f.segs[b], f.n_edges,
                                 f.others[b], f.present[b], c.wall_weight, c.wall_exponent,
                                 c.user_exponent, c.piece_m)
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
        self._n_edges = force_edges(world.physical)
        self._force = ForceParams.of(self.params)

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        if self.world is None:
            raise ValueError("reset policy 'apf': call bind(world, n_slots) before directions()")
        out = np.empty((len(slots), 2))
        _kernel(np.asarray(slots, dtype=np.int64), obs.physical_pose,
                ForceField.of(obs, self._n_edges, self._force), out)
        return out
