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
from typing import NamedTuple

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
from walker.observation import EnvView, Observation
from walker.params import Param
from walker.resets.base import ResetPolicy
from walker.world import World

__all__ = ["R2G", "SFR2G", "PotentialField"]



class PotentialField(NamedTuple):
    """The physical potential U of a batch as :func:`walker.geometry.potential.descent_at` takes
    it (the R2G policies and the APF controller): each slot's edges ``segs`` (B, M, 4), rings
    ``ring_xy`` (B, R, 2) and moving centres ``centres`` (B, K, 2) at their current place, the
    environment's :class:`~walker.geometry.potential.FieldLayout`, the modes' kernel codes and
    the layout's scratch."""

    segs: np.ndarray
    n_segs: int
    ring_xy: np.ndarray
    ring_off: np.ndarray
    n_rings: int
    obj_start: np.ndarray
    obj_kind: np.ndarray
    first_moving: int
    centres: np.ndarray
    moving_mode: int
    """:data:`walker.geometry.potential.MOVING_MODES` code."""
    gradient_mode: int
    """:data:`walker.geometry.potential.GRADIENT_MODES` code."""
    cand: np.ndarray
    cand_step: float
    iscr: np.ndarray
    fscr: np.ndarray

    @classmethod
    def of(cls, view: EnvView, layout: FieldLayout, scratch: tuple[np.ndarray, np.ndarray],
           gradient: str, moving: str) -> PotentialField:
        """``view``'s field with ``layout`` (its environment's) and ``layout.scratch()``."""
        iscr, fscr = scratch
        return cls(view.segs, view.n_segs, view.ring_xy, view.ring_off, view.n_rings,
                   layout.obj_start, layout.obj_kind, layout.first_moving, view.moving_centres,
                   MOVING_MODES[moving], GRADIENT_MODES[gradient], layout.cand,
                   CANDIDATE_STEP_M, iscr, fscr)


class _Descent(NamedTuple):
    """How R2G / SFR2G turn the descent into a direction (see the module docstring)."""

    steps: int
    """Greedy steps before facing (0: R2G, the descent at p)."""
    step_m: float
    to_point: bool
    """Face the stepped point (else the descent there)."""
    wall_fallback: bool


@njit(cache=True, inline="always")
def _descent(f, b, x, y):
    """``descent_at`` of slot ``b``'s field ``f`` at ``(x, y)``: ``(gx, gy, k)``."""
    field = Field(f.segs[b], f.obj_start, f.obj_kind, f.first_moving, f.centres[b], f.moving_mode)
    return descent_at(x, y, field,
                      f.ring_xy[b], f.ring_off, f.n_rings, f.gradient_mode, f.cand, f.cand_step,
                      f.iscr, f.fscr)


@njit(cache=True)
def _gradient_kernel(slots, phys, f, seg_obj, rule, out):
    """The direction of each slot of ``slots`` into ``out`` (``f`` a :class:`PotentialField`,
    ``rule`` a :class:`_Descent`)."""
    segs = f.segs
    for i in range(slots.shape[0]):
        b = slots[i]
        px = phys[b, 0]
        py = phys[b, 1]
        qx = px
        qy = py
        gx = 0.0
        gy = 0.0
        if rule.steps == 0:
            gx, gy, _ = _descent(f, b, px, py)
        else:
            for _s in range(rule.steps):
                sx, sy, _ = _descent(f, b, qx, qy)
                if sx == 0.0 and sy == 0.0:
                    break
                qx += rule.step_m * sx
                qy += rule.step_m * sy
            if rule.to_point:
                gx = qx - px
                gy = qy - py
            else:
                gx, gy, _ = _descent(f, b, qx, qy)
        if rule.wall_fallback:
            _, s, _ = nearest_object(px, py, segs[b], seg_obj, f.n_segs)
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
        self._scratch = self._layout.scratch()

    def _run(self, obs: Observation, slots: np.ndarray, rule: _Descent) -> np.ndarray:
        p = obs.physical
        out = np.empty((len(slots), 2))
        field = PotentialField.of(p, self._layout, self._scratch, str(self.params["gradient"]),
                                  str(self.params["moving"]))
        _gradient_kernel(np.asarray(slots, dtype=np.int64), obs.physical_pose, field, p.seg_obj,
                         rule, out)
        return out


class R2G(_GradientReset):
    """Reset to gradient: face the descent direction of U at p (docs/model.md#r2g)."""

    name = "r2g"
    PARAMS = dict(_COMMON)

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        return self._run(obs, slots, _Descent(0, 0.0, True, bool(self.params["wall_fallback"])))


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
        p = self.params
        return self._run(obs, slots, _Descent(int(p["steps"]), float(p["step_m"]),
                                              p["heading"] == "to_point", bool(p["wall_fallback"])))
