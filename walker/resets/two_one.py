"""The classic 2:1 turn: a physical half turn during the virtual 360° turn (docs/model.md#two-one).

The target is the physical heading turned by π − ε (ε = 1e-9 rad, :data:`TWO_ONE_OFFSET_RAD`),
whatever the geometry. The shared reset execution (:func:`walker.simulation.frame.start_resets`) then sees
a = π (to within 3e-8 rad), so the physical turn is −π (clockwise, as OpenRDW's 2:1 turn) with
gain 0.5 over the 360° virtual turn. The tiny offset keeps the target from being *exactly*
behind the user, so the half turn happens whether or not the execution's antiparallel fix is on
(with ``--authors-antiparallel`` an exactly antiparallel target gets the authors' zero-gain
reset, docs/differences.md#antiparallel, and a 2:1 turn would not turn at all). Like every policy
the last of the 80 virtual 4.5° steps runs under the controller's rotation gain
(docs/model.md#reset-execution), so the physical turn ends (g_ctrl − 0.5)·4.5° past 180°.
``exact=True`` plays that step in reset mode too (:attr:`ResetPolicy.execution` ``"exact"``): the
physical turn is then a full 180° (to 1e-9 rad), as OpenRDW's, which injects rotation until the
user has turned exactly 180° (``Redirection/Reseters/TwoOneTurnResetter.cs``;
docs/model.md#exact-turn).
"""

from __future__ import annotations

import numpy as np

from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy

__all__ = ["TwoOneTurn", "TWO_ONE_OFFSET_RAD"]

TWO_ONE_OFFSET_RAD = 1e-9
"""The target is π − this from the heading: far above rounding (a cross product of ~1e-9 keeps its
sign), far below anything that changes a run (the turn misses 180° by < 2e-6°)."""


class TwoOneTurn(ResetPolicy):
    """Face (just short of) the opposite of the current physical heading: a 180° physical turn."""

    name = "two_one"
    PARAMS = {
        "exact": Param(name="exact", default=False, kind=bool,
                       cite="docs/model.md#exact-turn (OpenRDW TwoOneTurnResetter.cs: exactly "
                            "180°)",
                       doc="turn exactly 180°: the whole virtual 360° in reset mode, none of it "
                           "redirected by the controller (one more reset frame)"),
    }

    repeats = False  # the direction follows the heading: a second 2:1 turn turns the user back

    @property
    def execution(self) -> str:  # type: ignore[override]
        """``"exact"`` with ``exact=True``, else the shared ``"turn"``."""
        return "exact" if self.params["exact"] else "turn"

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        th = obs.physical_pose[np.asarray(slots, dtype=np.int64), 2] + (np.pi - TWO_ONE_OFFSET_RAD)
        return np.column_stack([np.cos(th), np.sin(th)])
