"""Reset to gradient (R2G) and step-forward reset to gradient (SFR2G), Thomas et al. 2019.

Both face down the physical potential U = Σ 1/d of :mod:`walker.geometry.potential`
(docs/model.md#r2g, docs/model.md#sfr2g), from the post-step physical position p:

* R2G: the descent direction ĝ(p) (sampled by default: the best of 120 legal points at 0.1 m).
* SFR2G: from d₀ = p take 5 steps d_i = d_{i−1} + 0.1 m·ĝ(d_{i−1}) (candidates and legality
  re-evaluated around each point) and face d₅: direction unit(d₅ − p) (``heading="to_point"``,
  the authors'), or ĝ(d₅) (``heading="gradient_at_point"``, OpenRDW2 ``SFR2G_Resetter.cs``).

``wall_fallback`` (OpenRDW2, off by default): when the chosen direction d points toward the
nearest physical edge (n·d ≤ 0, n = unit(p − nearest point)), face n instead. A direction that
is undefined (a zero analytic gradient, measure zero) falls back to a half turn (−heading).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from walker.geometry import closest_point_on_segment, nearest_object
from walker.geometry.potential import (
    CANDIDATE_STEP_M,
    GRADIENT_MODES,
    MOVING_MODES,
    Field,
    FieldLayout,
    descent_at,
)
from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy
from walker.world import World

__all__ = ["R2G", "SFR2G"]

_TO_POINT = 0
_GRADIENT_AT_POINT = 1


@njit(cache=True)
def _gradient_kernel(slots, phys, segs, seg_obj, n_segs, ring_xy, ring_off, n_rings, obj_start,
                     obj_kind, first_moving, centres, moving_mode, grad_mode, cand, cand_step,
                     iscr, fscr, n_steps, step_m, heading_mode, wall_fallback, out):
    for i in range(slots.shape[0]):
        b = slots[i]
        px = phys[b, 0]
        py = phys[b, 1]
        qx = px
        qy = py
        gx = 0.0
        gy = 0.0
        field = Field(segs[b], obj_start, obj_kind, first_moving, centres[b], moving_mode)
        if n_steps == 0:
            gx, gy, _ = descent_at(px, py, field, ring_xy[b], ring_off, n_rings, grad_mode, cand,
                                   cand_step, iscr, fscr)
        else:
            for _s in range(n_steps):
                sx, sy, _ = descent_at(qx, qy, field, ring_xy[b], ring_off, n_rings, grad_mode,
                                       cand, cand_step, iscr, fscr)
                if sx == 0.0 and sy == 0.0:
                    break
                qx += step_m * sx
                qy += step_m * sy
            if heading_mode == _TO_POINT:
                gx = qx - px
                gy = qy - py
            else:
                gx, gy, _ = descent_at(qx, qy, field, ring_xy[b], ring_off, n_rings, grad_mode,
                                       cand, cand_step, iscr, fscr)
        if wall_fallback:
            _, s, _ = nearest_object(px, py, segs[b], seg_obj, n_segs)
            qx, qy = closest_point_on_segment(px, py, segs[b, s, 0], segs[b, s, 1],
                                              segs[b, s, 2], segs[b, s, 3])
            nx = px - qx
            ny = py - qy
            if nx * gx + ny * gy <= 0.0 and (nx != 0.0 or ny != 0.0):
                gx = nx
                gy = ny
        if gx == 0.0 and gy == 0.0:
            gx = -math.cos(phys[b, 2])
            gy = -math.sin(phys[b, 2])
        out[i, 0] = gx
        out[i, 1] = gy


_COMMON = {
    "gradient": Param(name="gradient", default="sampled", kind=str, choices=tuple(GRADIENT_MODES),
                      cite="docs/model.md#potential (the APF's 120-sample descent)",
                      doc="descent direction: sampled (authors), analytic, openrdw2"),
    "moving": Param(name="moving", default="centre", kind=str, choices=tuple(MOVING_MODES),
                    cite="docs/model.md#potential (the authors: a dynamic obstacle is its centre)",
                    doc="how a physical moving obstacle enters U: centre (authors) or polygon"),
    "wall_fallback": Param(name="wall_fallback", default=False, kind=bool,
                           cite="docs/model.md#r2g (OpenRDW2; off in the authors' code)",
                           doc="face away from the nearest edge when the direction points at it"),
}


class _GradientReset(ResetPolicy):
    """Shared binding of R2G and SFR2G."""

    def bind(self, world: World, n_slots: int) -> None:
        super().bind(world, n_slots)
        self._layout = FieldLayout.from_env(world.physical)
        self._iscr, self._fscr = self._layout.scratch()

    def _run(self, obs: Observation, slots: np.ndarray, n_steps: int, step_m: float,
             heading_mode: int) -> np.ndarray:
        p = obs.physical
        lay = self._layout
        out = np.empty((len(slots), 2))
        _gradient_kernel(np.asarray(slots, dtype=np.int64), obs.physical_pose, p.segs,
                         p.seg_obj, p.n_segs, p.ring_xy, p.ring_off, p.n_rings, lay.obj_start,
                         lay.obj_kind, lay.first_moving, p.moving_centres,
                         MOVING_MODES[str(self.params["moving"])],
                         GRADIENT_MODES[str(self.params["gradient"])], lay.cand,
                         CANDIDATE_STEP_M, self._iscr, self._fscr, n_steps, step_m,
                         heading_mode, bool(self.params["wall_fallback"]), out)
        return out


class R2G(_GradientReset):
    """Reset to gradient: face the descent direction of U at p (docs/model.md#r2g)."""

    name = "r2g"
    PARAMS = dict(_COMMON)

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        return self._run(obs, slots, 0, 0.0, _TO_POINT)


class SFR2G(_GradientReset):
    """Step-forward reset to gradient: face the point 5 × 0.1 m down the gradient (docs/model.md#sfr2g)."""

    name = "sfr2g"
    PARAMS = {
        **_COMMON,
        "steps": Param(name="steps", default=5, kind=int, low=1, high=1000,
                       cite="docs/model.md#sfr2g", doc="greedy descent steps"),
        "step_m": Param(name="step_m", default=0.1, kind=float, low=0.0, low_open=True,
                        unit="m", cite="docs/model.md#sfr2g", doc="length of one descent step"),
        "heading": Param(name="heading", default="to_point", kind=str,
                         choices=("to_point", "gradient_at_point"),
                         cite="docs/model.md#sfr2g (to_point: the authors'; gradient_at_point: OpenRDW2)",
                         doc="face the stepped point, or the descent direction evaluated there"),
    }

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        mode = _TO_POINT if self.params["heading"] == "to_point" else _GRADIENT_AT_POINT
        return self._run(obs, slots, int(self.params["steps"]), float(self.params["step_m"]),
                         mode)
