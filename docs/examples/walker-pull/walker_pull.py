"""walker-pull: a redirection controller in a package of its own (docs/tutorials/own-controller.md)."""

import numpy as np

from walker.controllers import BaseController
from walker.params import Param


class CentrePull(BaseController):
    """Curve toward the room's centre while walking; turn faster toward it than away from it."""

    name = "pull"                 # its name in trials.csv
    default_reset = "r2fd"        # the reset policy unless the user chooses one
    PARAMS = {
        "radius_m": Param(name="radius_m", default=7.5, kind=float, low=1.0, unit="m",
                          doc="radius of the curve walked instead of a straight line",
                          cite="the curvature radius of the paper's controllers"),
        "toward": Param(name="toward", default=1.24, kind=float, low=1.0, high=2.0,
                        doc="rotation gain when turning toward the centre",
                        cite="the paper's largest rotation gain"),
        "away": Param(name="away", default=0.67, kind=float, low=0.5, high=1.0,
                      doc="rotation gain when turning away from the centre",
                      cite="the paper's smallest rotation gain"),
    }

    def bind(self, world, n_slots):
        super().bind(world, n_slots)                  # allocates self.gains for n_slots
        self.centre = np.array(world.physical.center)

    def decide(self, obs):
        g, p = self.gains, self.params
        x, y, heading = obs.physical_pose.T           # one row per trial slot
        bearing = np.arctan2(self.centre[1] - y, self.centre[0] - x) - heading
        side = np.where(np.sin(bearing) >= 0, 1.0, -1.0)   # +1: the centre is to the left
        turn = obs.virtual_delta[:, 2]                # the virtual turn of this frame
        g.reset_identity()
        g.curvature_rad_per_s[:] = np.where(turn == 0, side / p["radius_m"], 0.0)
        toward = np.sign(turn) == side
        g.rotation[:] = np.where(turn == 0, 1.0, np.where(toward, p["toward"], p["away"]))
        return g
