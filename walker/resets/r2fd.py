"""Reset to forward distance (R2FD, the ARC and Vis-Poly reset, docs/model.md#r2fd)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.defaults import R2FD_DIRECTIONS, R2FD_FACING_EPS
from walker.geometry import facing_normal, nearest_object
from walker.geometry.float32 import (
    normal_to_point_f32,
    r2fd_directions_f32,
    rad_2_vec_f32,
    ray_distance_f32,
    slot_walls_f32,
    wall_buffers_f32,
)
from walker.geometry.visindex import (
    EngineIndex,
    IndexArrays,
    engine_index,
    engine_nearest_object,
    engine_ray_cast,
)
from walker.observation import Observation
from walker.params import Param
from walker.resets.base import ResetPolicy


class _Edges(NamedTuple):
    """One environment's edges for :func:`_r2fd`: ``segs`` (B, M, 4), the first ``n`` used, and
    its engine index (:func:`walker.geometry.visindex.engine_index`)."""

    segs: np.ndarray
    seg_obj: np.ndarray
    n: int
    use: bool | None
    ix: IndexArrays


class _EdgesF32(NamedTuple):
    """One environment's edges for :func:`_r2fd_f32`: ``segs`` (B, M, 4), the first ``n`` used
    and ``n_static`` static, and :func:`walker.geometry.float32.wall_buffers_f32`'s ``static``
    walls and ``buf`` scratch."""

    segs: np.ndarray
    seg_obj: np.ndarray
    n: int
    n_static: int
    static: np.ndarray
    buf: np.ndarray


@njit(cache=True)
def _r2fd(slots, phys, virt, p, v, n_dirs, eps, corner_normal, out):
    # every array out of its struct once: a field read in the loop costs (reference counting)
    psegs, pseg_obj, pn, puse, pix = p
    vsegs, _, vn, vuse, vix = v
    for i in range(slots.shape[0]):
        b = slots[i]
        px = phys[b, 0]
        py = phys[b, 1]
        _, s, _ = engine_nearest_object(px, py, puse, pix, psegs[b], pseg_obj, pn)
        nx, ny = facing_normal(px, py, psegs[b, s, 0], psegs[b, s, 1], psegs[b, s, 2],
                               psegs[b, s, 3], corner_normal)
        dv = engine_ray_cast(virt[b, 0], virt[b, 1], math.cos(virt[b, 2]), math.sin(virt[b, 2]),
                             vuse, vix, vsegs[b], vn)
        best = np.inf
        bx = nx  # no eligible direction cannot happen (half the circle faces away); fall back to n
        by = ny
        for k in range(n_dirs):
            a = 2.0 * math.pi * k / n_dirs
            dx = math.cos(a)
            dy = math.sin(a)
            if dx * nx + dy * ny < eps:
                continue
            loss = abs(engine_ray_cast(px, py, dx, dy, puse, pix, psegs[b], pn) - dv)
            if loss < best:
                best = loss
                bx = dx
                by = dy
        out[i, 0] = bx
        out[i, 1] = by


_F32 = np.float32


@njit(cache=True)
def _r2fd_f32(slots, phys, virt, p, v, dirs, eps, corner_normal, out):
    """R2FD as the authors' ``reset_to_forward_distance::reset`` computes it, in float32.

    The nearest edge is walker's (the same edge as theirs); its normal is their
    ``normal_to_point`` in float32 (the corner normal, when the world asks for it, is walker's,
    rounded). Directions, ray distances and losses are float32; the first direction with the
    smallest loss wins (strict ``<``), as in their loop.
    """
    psegs, pseg_obj, pn, pns, pstatic, pbuf = p
    vsegs, _, vn, vns, vstatic, vbuf = v
    for i in range(slots.shape[0]):
        b = slots[i]
        px = _F32(phys[b, 0])
        py = _F32(phys[b, 1])
        _, s, _ = nearest_object(phys[b, 0], phys[b, 1], psegs[b], pseg_obj, pn)
        if corner_normal:
            n64x, n64y = facing_normal(phys[b, 0], phys[b, 1], psegs[b, s, 0], psegs[b, s, 1],
                                       psegs[b, s, 2], psegs[b, s, 3], True)
            nx = _F32(n64x)
            ny = _F32(n64y)
        else:
            nx, ny = normal_to_point_f32(_F32(psegs[b, s, 0]), _F32(psegs[b, s, 1]),
                                         _F32(psegs[b, s, 2]), _F32(psegs[b, s, 3]), px, py)
        mp = slot_walls_f32(pstatic, psegs[b], pns, pn, pbuf)
        mv = slot_walls_f32(vstatic, vsegs[b], vns, vn, vbuf)
        hx, hy = rad_2_vec_f32(_F32(virt[b, 2]))
        dv = ray_distance_f32(_F32(virt[b, 0]), _F32(virt[b, 1]), hx, hy, vbuf, mv)
        best = np.inf
        bx = np.float64(nx)  # no eligible direction cannot happen; fall back to n
        by = np.float64(ny)
        for k in range(dirs.shape[0]):
            dx = dirs[k, 0]
            dy = dirs[k, 1]
            if dx * nx + dy * ny < eps:
                continue
            loss = abs(ray_distance_f32(px, py, dx, dy, pbuf, mp) - dv)
            if loss < best:
                best = loss
                bx = np.float64(dx)
                by = np.float64(dy)
        out[i, 0] = bx
        out[i, 1] = by


class R2FD(ResetPolicy):
    """Turn toward the physical direction whose free distance best matches the virtual one.

    Of the 20 world directions k·18° that point away from the nearest physical edge (d·n ≥ 1e-4),
    take the one minimising |D_phys(d) − D_virt(heading)|, lowest k on ties (pasumi@c942b8e
    src/reset_to_forward_distance.cpp). Moving obstacles count at their current polygons. ``n`` is
    the facing normal of the nearest edge, the same one the reset trigger uses (``normal="auto"``:
    the world's ``simulation.facing_normal``): from the edge's nearest point to the user
    (``corner``, the default rules), or the normal of the edge's infinite line on the user's side
    (``line``, the authors' rule; see :func:`walker.geometry.facing_normal`). The two differ only
    beside a convex corner, where the line normal can let R2FD pick a direction into the corner's
    other edge.

    Notes
    -----
    Choosing a normal other than the trigger's makes the two disagree beside corners: with
    ``corner`` under the authors' line-normal trigger, 16 % of ARC's resets on Exp 1 (seed 0,
    10 paths) start within one frame of the previous reset's end, and ARC needs 205 resets per
    path instead of 153.
    """

    # its candidates point away from the nearest edge, which in a corner alternates between the
    # two walls as the user moves: it does not choose a facing direction again at once
    repeats = False
    name = "r2fd"
    PARAMS = {
        "normal": Param(
            name="normal", default="auto", kind=str, choices=("auto", "corner", "line"),
            cite="docs/model.md#r2fd; docs/model.md#facing (line: the authors' rule)",
            doc="which normal says 'away from the nearest edge': auto (the world's "
                "simulation.facing_normal, as the trigger), corner or line",
        ),
    }

    def __init__(self, **params) -> None:
        super().__init__(**params)
        # until bound: the default rules' normal, each environment's own index, float64
        self._corner: bool | None = None
        self._index: tuple[EngineIndex, EngineIndex] | None = None
        self._f32: tuple | None = None

    def bind(self, world, n_slots: int) -> None:
        super().bind(world, n_slots)
        choice = self.params["normal"]
        self._corner = (world.rules.corner_normal if choice == "auto" else choice == "corner")
        self._index = (engine_index(world.physical), engine_index(world.virtual))
        self._f32 = None
        if world.rules.authors_arithmetic:
            self._f32 = (wall_buffers_f32(world.physical), wall_buffers_f32(world.virtual),
                         r2fd_directions_f32(R2FD_DIRECTIONS))

    def directions(self, obs: Observation, slots: np.ndarray) -> np.ndarray:
        """Target directions; in float32 as the authors compute them when the bound world's
        ``simulation.arithmetic`` is ``authors`` (docs/model.md#arithmetic)."""
        out = np.empty((len(slots), 2))
        p, v = obs.physical, obs.virtual
        corner = self._corner if self._corner is not None else self.params["normal"] != "line"
        if self._f32 is not None:
            (pstatic, pbuf), (vstatic, vbuf), dirs = self._f32
            _r2fd_f32(slots, obs.physical_pose, obs.virtual_pose,
                      _EdgesF32(p.segs, p.seg_obj, p.n_segs, p.n_static_segs, pstatic, pbuf),
                      _EdgesF32(v.segs, v.seg_obj, v.n_segs, v.n_static_segs, vstatic, vbuf),
                      dirs, _F32(R2FD_FACING_EPS), corner, out)
            return out
        pi, vi = self._index or (engine_index(p.env), engine_index(v.env))
        _r2fd(slots, obs.physical_pose, obs.virtual_pose,
              _Edges(p.segs, p.seg_obj, p.n_segs, pi.use, pi.arrays),
              _Edges(v.segs, v.seg_obj, v.n_segs, vi.use, vi.arrays), R2FD_DIRECTIONS,
              R2FD_FACING_EPS, corner, out)
        return out
