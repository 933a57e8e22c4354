"""Messinger et al.'s multi-user artificial potential field (APF) steering, as in OpenRDW.

Messinger, Hodgson & Bachmann 2019 (IEEE VR 2019, "Effects of tracking area shape and size on
artificial potential field redirected walking"; the multi-user APF of Bachmann et al. 2019,
doi:10.1109/TVCG.2019.2899230), in OpenRDW's reading (github.com/yaoling1997/OpenRDW,
``Redirection/Redirectors/MessingerAPF_Redirector.cs``; docs/model.md#messinger-apf). Every
normal-mode frame, from the pre-update physical pose, the force F of
:func:`walker.geometry.forces.messinger_force` (walls and obstacles cut into 1 m pieces, other
users weighted by how much the two walk toward each other) gives the side to steer toward:

* Walking frame: curvature toward F's side at the user's walking rate ``v/R_c``, raised toward
  ``proximity_rate_deg_per_s`` (15 °/s) as the nearest wall or static obstacle comes closer than
  R_c (weight ``1 − m/R_c``), capped at ``curvature_cap_deg_per_s``.
* Turning frame: the turn toward F's side is amplified, away from it damped, as OpenRDW's
  rotation injections (0.20 and 0.49 of the physical turn, capped at 30 °/s) turned into
  physical/virtual ratios (1.25 and 0.671 uncapped). OpenRDW also injects at least 1.5 °/s while
  the user stands still; walker's paths never stand still without turning or walking, and as a
  ratio the floor would be unbounded on tiny turns, so it is left out.
* No translation gain.

Reset: ``apf``, toward the same force (OpenRDW's ``APF_Resetter``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

from walker.controllers.base import BaseController, param_table
from walker.controllers.common import GainArrays, KernelCall, ObservedArrays, start_slot
from walker.defaults import CURVATURE_RADIUS_M
from walker.geometry import clearance, signed_angle
from walker.geometry.forces import messinger_force
from walker.observation import Gains, Observation
from walker.params import Param
from walker.resets.apf import ForceField, ForceParams, force_edges
from walker.world import World

__all__ = ["MessingerAPF"]

@njit(cache=True)
def _rotation_gain(dth, toward, k_toward, k_away, cap):
    """P/V gain of an OpenRDW rotation injection on a virtual turn ``dth`` (rad).

    OpenRDW injects k·P into the virtual heading against the physical turn P toward the force
    (V = P − 0.20·P: P/V = 1.25) and with it away from the force (V = P + 0.49·P: P/V = 0.671),
    at most ``cap`` per frame.
    """
    v = abs(dth)
    if toward:
        return (v + min(v / (1.0 - k_toward) - v, cap)) / v
    return (v - min(v - v / (1.0 + k_away), cap)) / v


class MessingerParams(NamedTuple):
    """The steering constants of :class:`MessingerAPF` (angles in rad, rates in rad/s)."""

    curvature_radius_m: float
    proximity_rate: float
    curvature_cap: float
    rotation_cap: float
    rotation_toward: float
    rotation_away: float
    dt: float
    """The world's timestep (s)."""


class MessingerArrays(NamedTuple):
    """:func:`_kernel`'s arrays; the first ``n_static`` edges of the field's are static."""

    obs: ObservedArrays
    field: ForceField
    n_static: int
    gains: GainArrays


@njit(cache=True)
def _kernel(a, prm):
    decide, _, phys, _, delta = a.obs
    segs, n_edges, others, present, c = a.field
    n_static = a.n_static
    g_rot, g_trans, g_curv = a.gains
    radius = prm.curvature_radius_m
    dt = prm.dt
    for b in range(decide.shape[0]):
        redirect, dth, dpos = start_slot(decide, delta, g_rot, g_trans, g_curv, b)
        if not redirect:
            continue
        px = phys[b, 0]
        py = phys[b, 1]
        fx, fy = messinger_force(px, py, phys[b, 2], segs[b], n_edges, others[b], present[b],
                                 c.wall_weight, c.wall_exponent, c.user_exponent, c.piece_m)
        phi = signed_angle(math.cos(phys[b, 2]), math.sin(phys[b, 2]), fx, fy)
        side = 1.0 if phi > 0.0 else -1.0  # Unity's sign(0) = +1 in OpenRDW: a tie is "right"
        if dth != 0.0:
            toward = (dth > 0.0) == (side > 0.0)
            g_rot[b] = _rotation_gain(dth, toward, prm.rotation_toward, prm.rotation_away,
                                           prm.rotation_cap * dt)
        else:
            rate = dpos / dt / radius
            m = clearance(px, py, segs[b], n_static)
            if m < radius:
                t = 1.0 - m / radius
                rate = (1.0 - t) * rate + t * prm.proximity_rate
            g_curv[b] = side * min(rate, prm.curvature_cap)


class MessingerAPF(BaseController):
    """Multi-user APF steering (Messinger et al. 2019, OpenRDW's MessingerAPF).

    See the module docstring; other users are seen through ``obs.others_pose``.
    """

    name = "messinger_apf"
    default_reset = "apf"
    PARAMS = param_table(
        Param(name="wall_weight", default=0.00897, kind=float, low=0.0,
              cite="OpenRDW MessingerAPF_Redirector.cs",
              doc="C: weight of a 1 m piece of wall or obstacle"),
        Param(name="wall_exponent", default=2.656, kind=float, low=0.0,
              cite="OpenRDW MessingerAPF_Redirector.cs",
              doc="λ: the walls' force falls off as 1/d^λ"),
        Param(name="user_exponent", default=3.091, kind=float, low=0.0,
              cite="OpenRDW MessingerAPF_Redirector.cs",
              doc="γ: another user's force falls off as 1/d^γ"),
        Param(name="piece_m", default=1.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="OpenRDW MessingerAPF_Redirector.cs",
              doc="edges are cut into equal pieces of at most this length"),
        Param(name="curvature_radius_m", default=CURVATURE_RADIUS_M, kind=float, low=0.0,
              low_open=True, unit="m", cite="docs/model.md#thresholds; OpenRDW MessingerAPF_Redirector.cs",
              doc="R_c: the walking curvature rate is v/R_c"),
        Param(name="proximity_rate_deg_per_s", default=15.0, kind=float, low=0.0,
              unit="deg/s", cite="OpenRDW MessingerAPF_Redirector.cs (M)",
              doc="the steering rate near walls blends toward this (weight 1 - m/R_c)"),
        Param(name="curvature_cap_deg_per_s", default=15.0, kind=float, low=0.0, unit="deg/s",
              cite="OpenRDW MessingerAPF_Redirector.cs", doc="largest curvature rate"),
        Param(name="rotation_cap_deg_per_s", default=30.0, kind=float, low=0.0, unit="deg/s",
              cite="OpenRDW MessingerAPF_Redirector.cs", doc="largest rotation injection"),
        Param(name="rotation_toward", default=0.20, kind=float, low=0.0, high=1.0,
              high_open=True, cite="OpenRDW MessingerAPF_Redirector.cs (MIN_ROT_GAIN)",
              doc="injected fraction of a physical turn toward the force (P/V 1/(1-k))"),
        Param(name="rotation_away", default=0.49, kind=float, low=0.0,
              cite="OpenRDW MessingerAPF_Redirector.cs (MAX_ROT_GAIN)",
              doc="injected fraction of a physical turn away from the force (P/V 1/(1+k))"),
    )

    def bind(self, world: World, n_slots: int) -> None:
        """Fix the constants for ``world``; the edges exclude other users' bodies."""
        super().bind(world, n_slots)
        self._n_edges = force_edges(world.physical)
        self._n_static = world.physical.n_static_segs
        self._call = KernelCall()
        p = self.params
        self._force = ForceParams.of(p)
        rad = math.radians
        self._prm = MessingerParams(
            float(p["curvature_radius_m"]), rad(p["proximity_rate_deg_per_s"]),
            rad(p["curvature_cap_deg_per_s"]), rad(p["rotation_cap_deg_per_s"]),
            float(p["rotation_toward"]), float(p["rotation_away"]), float(world.user.timestep_s))

    def decide(self, obs: Observation) -> Gains:
        self._call(obs, self._kernel_call)
        return self.gains

    def _kernel_call(self, obs: Observation) -> tuple:
        field = ForceField.of(obs, self._n_edges, self._force)
        arrays = MessingerArrays(ObservedArrays.of(obs), field, self._n_static,
                                 GainArrays.of(self.gains))
        return _kernel, arrays, self._prm
