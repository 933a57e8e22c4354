"""Ray casts and nearest edges on a uniform grid of the static edges.

A ray walks the cells it crosses (Amanatides & Woo, "A fast voxel traversal algorithm for ray
tracing", Eurographics 1987, doi:10.2312/egtp.19871000) and stops once the best hit lies before
the next cell; nearest queries visit square rings of cells until no untested edge can be as near.
Edges are registered in every cell they come within a small margin of, and the kernels of
:mod:`walker.geometry` are evaluated on the caller's ``segs``, so the minima are the reference's
values (:func:`walker.geometry.ray_cast`, :func:`~walker.geometry.clearance`,
:func:`~walker.geometry.nearest_object`, bit for bit); ties keep the reference's lowest index.
Moving edges (``segs[n_static:n]``) are always tested.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from walker.defaults import NO_HIT_DISTANCE_M
from walker.geometry import clearance_range, point_segment_distance, ray_segment_distance
from walker.geometry.visindex.arrays import IndexArrays

__all__ = ["index_ray_cast", "index_clearance", "index_nearest_object"]


@njit(cache=True)
def _cell_of(ix, x, y):
    # the grid cell (i, j) holding (x, y); (-1, -1) outside the grid
    x0, y0, cs = ix.fparam[0], ix.fparam[1], ix.fparam[2]
    nx, ny = ix.iparam[0], ix.iparam[1]
    fx = (x - x0) / cs
    fy = (y - y0) / cs
    if not (0.0 <= fx <= nx and 0.0 <= fy <= ny):
        return -1, -1
    i = min(int(fx), nx - 1)
    j = min(int(fy), ny - 1)
    return i, j


@njit(cache=True)
def index_ray_cast(ox: float, oy: float, dx: float, dy: float, ix: IndexArrays,
                   segs: np.ndarray, n: int) -> float:
    """:func:`walker.geometry.ray_cast` over ``segs[:n]`` (equal value), walking the grid."""
    ns = min(ix.iparam[2], n)
    best = NO_HIT_DISTANCE_M
    for i in range(ns, n):
        t = ray_segment_distance(ox, oy, dx, dy, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
        if t < best:
            best = t
    ci, cj = _cell_of(ix, ox, oy)
    if ci < 0 or (dx == 0.0 and dy == 0.0):  # outside the grid: test every static edge
        for i in range(ns):
            t = ray_segment_distance(ox, oy, dx, dy, segs[i, 0], segs[i, 1], segs[i, 2],
                                     segs[i, 3])
            if t < best:
                best = t
        return best
    x0, y0, cs, margin = ix.fparam[0], ix.fparam[1], ix.fparam[2], ix.fparam[3]
    nx, ny = ix.iparam[0], ix.iparam[1]
    tm = margin / math.hypot(dx, dy)
    sx = 1 if dx > 0.0 else -1
    sy = 1 if dy > 0.0 else -1
    tdx = cs / abs(dx) if dx != 0.0 else np.inf
    tdy = cs / abs(dy) if dy != 0.0 else np.inf
    tx = ((x0 + (ci + (1 if dx > 0.0 else 0)) * cs) - ox) / dx if dx != 0.0 else np.inf
    ty = ((y0 + (cj + (1 if dy > 0.0 else 0)) * cs) - oy) / dy if dy != 0.0 else np.inf
    while True:
        c = cj * nx + ci
        for q in range(ix.cseg_off[c], ix.cseg_off[c + 1]):
            i = ix.cseg[q]
            if i >= ns:
                continue
            t = ray_segment_distance(ox, oy, dx, dy, segs[i, 0], segs[i, 1], segs[i, 2],
                                     segs[i, 3])
            if t < best:
                best = t
        t_exit = min(tx, ty)
        if best < t_exit - tm:
            return best
        if tx < ty:
            ci += sx
            tx += tdx
        else:
            cj += sy
            ty += tdy
        if ci < 0 or ci >= nx or cj < 0 or cj >= ny:
            return best


@njit(cache=True)
def _cell_nearest(px, py, ix, segs, ns, c, best_s, best_d, want_index):
    for q in range(ix.cseg_off[c], ix.cseg_off[c + 1]):
        s = ix.cseg[q]
        if s >= ns:
            continue
        d = point_segment_distance(px, py, segs[s, 0], segs[s, 1], segs[s, 2], segs[s, 3])
        if d < best_d or (want_index and d == best_d and s < best_s):
            best_d = d
            best_s = s
    return best_s, best_d


@njit(cache=True)
def _nearest_static(px, py, ix, segs, ns, want_index):
    """Nearest of the static edges ``[0, ns)`` (lowest index on ties), by square rings of cells."""
    best_d = np.inf
    best_s = -1
    ci, cj = _cell_of(ix, px, py)
    if ci < 0:  # outside the grid: every static edge
        for i in range(ns):
            d = point_segment_distance(px, py, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
            if d < best_d:
                best_d = d
                best_s = i
        return best_s, best_d
    x0, y0, cs, margin = ix.fparam[0], ix.fparam[1], ix.fparam[2], ix.fparam[3]
    nx, ny = ix.iparam[0], ix.iparam[1]
    r = 0
    while True:
        i0, i1, j0, j1 = ci - r, ci + r, cj - r, cj + r
        for j in range(max(j0, 0), min(j1, ny - 1) + 1):
            if j == j0 or j == j1:  # a full row of the ring
                for i in range(max(i0, 0), min(i1, nx - 1) + 1):
                    best_s, best_d = _cell_nearest(px, py, ix, segs, ns, j * nx + i, best_s,
                                                   best_d, want_index)
            else:  # its two side cells
                if i0 >= 0:
                    best_s, best_d = _cell_nearest(px, py, ix, segs, ns, j * nx + i0, best_s,
                                                   best_d, want_index)
                if i1 <= nx - 1 and i1 != i0:
                    best_s, best_d = _cell_nearest(px, py, ix, segs, ns, j * nx + i1, best_s,
                                                   best_d, want_index)
        # every untested edge lies outside the covered block (grid sides have nothing beyond)
        dbox = np.inf
        if i0 > 0:
            dbox = min(dbox, px - (x0 + i0 * cs))
        if i1 < nx - 1:
            dbox = min(dbox, x0 + (i1 + 1) * cs - px)
        if j0 > 0:
            dbox = min(dbox, py - (y0 + j0 * cs))
        if j1 < ny - 1:
            dbox = min(dbox, y0 + (j1 + 1) * cs - py)
        if dbox == np.inf or best_d < dbox - margin:
            return best_s, best_d
        r += 1


@njit(cache=True)
def index_clearance(px: float, py: float, ix: IndexArrays, segs: np.ndarray, n: int) -> float:
    """:func:`walker.geometry.clearance` over ``segs[:n]`` (equal value)."""
    ns = min(ix.iparam[2], n)
    _, best = _nearest_static(px, py, ix, segs, ns, False)
    return min(best, clearance_range(px, py, segs, ns, n))


@njit(cache=True)
def index_nearest_object(px: float, py: float, ix: IndexArrays, segs: np.ndarray,
                         seg_obj: np.ndarray, n: int):
    """:func:`walker.geometry.nearest_object` over ``segs[:n]``: ``(object, segment, distance)``
    with the same tie rule (the lowest segment index among equally near ones)."""
    ns = min(ix.iparam[2], n)
    best_s, best_d = _nearest_static(px, py, ix, segs, ns, True)
    for i in range(ns, n):
        d = point_segment_distance(px, py, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
        if d < best_d:
            best_d = d
            best_s = i
    if best_s < 0:
        return -1, -1, np.inf
    return seg_obj[best_s], best_s, best_d
