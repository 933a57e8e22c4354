"""Steer-to-orbit (S2O, Razzaque 2005; Hodgson & Bachmann 2013), as RDWT and OpenRDW implement it.

The shared steer-to rule of RDWT / OpenRDW (``Redirection/Redirectors/SteerToRedirector.cs``,
github.com/yaoling1997/OpenRDW; walker's ``S2C(mode="rdwt")``, docs/model.md#s2c) with the target of
``S2ORedirector.cs`` (docs/model.md#s2o): an orbit of radius R around the room's centre (5 m; in a
room whose bounding box has a side of at most 10 m, a fifth of its shorter side), the target being
the point where the user's tangent touches the orbit, c + R·rotate(−û, ±α) with α = acos(R/|u|)
(60° inside the orbit), on the side nearer the heading, recomputed every frame. Curvature and
rotation proposals, dampening and smoothing are S2C's (rdwt); no translation gain. Resets with the
2:1 turn, OpenRDW's shipped resetter.
"""

from __future__ import annotations

import math

from walker.controllers.base import param_table
from walker.controllers.s2c import S2C
from walker.params import Param
from walker.world import World

__all__ = ["S2O"]


class S2O(S2C):
    """Steer-to-orbit: steer toward the tangent point of an orbit around the room's centre."""

    name = "s2o"
    default_reset = "two_one"
    PARAMS = param_table(
        *(p for n, p in S2C.PARAMS.items()
          if n in ("center", "bearing_threshold_deg", "translation_gain_away")
          or n.startswith(("rdwt_", "dampening_"))),
        Param(name="orbit_radius_m", default=5.0, kind=float, low=0.0, low_open=True, unit="m",
              cite="OpenRDW S2ORedirector.cs", doc="radius of the orbit around the centre"),
        Param(name="small_room_m", default=10.0, kind=float, low=0.0, unit="m",
              cite="OpenRDW S2ORedirector.cs",
              doc="a room whose bounding box has a side this short or shorter gets an orbit of "
                  "a fifth of its shorter side instead"),
        Param(name="inside_angle_deg", default=60.0, kind=float, low=0.0, high=180.0,
              unit="deg", cite="OpenRDW S2ORedirector.cs",
              doc="inside the orbit the target is this far around it from the user's side"),
    )

    def _steers_as_rdwt(self) -> bool:
        return True

    def _orbit(self, world: World) -> tuple[float, float]:
        x0, y0, x1, y1 = world.physical.bounds
        w, h = x1 - x0, y1 - y0
        p = self.params
        radius = p["orbit_radius_m"]
        if min(w, h) <= p["small_room_m"]:
            radius = min(w, h) / 5.0
        return radius, math.radians(p["inside_angle_deg"])
