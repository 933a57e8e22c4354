"""Visibility polygons and their slices (docs/model.md#visibility; paper "ComputeVisibilityPolygon").

The polygon is computed by an exact angular sweep over the prepared segment array of an
:class:`~walker.world.Environment` (``walker.geometry`` conventions: rows ``(ax, ay, bx, by)`` with
free space on the left). Rings are counter-clockwise around the observer, not closed, in world
coordinates; the start vertex is the first one counter-clockwise from the +x direction.

Algorithm. Only segments *facing* the observer p (p strictly on their free side) can be seen
first along a ray. Their endpoints, the proper crossings between facing segments of which one is a
moving-obstacle edge, and the directions of segments through p are the *critical
directions*; they are ordered by an exact pseudo-angle (no trigonometry) and directions closer than
about 1e-13 rad are merged, so no interval is empty. Each interval between consecutive directions
gets the nearest facing segment that spans it. Whether an interval is free at all comes from the
winding number just beside p (1 in free space: +1 for the boundary, -1 per obstacle containing the
point), so p on an edge, at a vertex, or where obstacles touch needs no special case; a p with no
free interval is reported as outside the free space.

Vertex rule (docs/model.md#visibility). A vertex is emitted at a critical direction only where the
nearest segment changes: one vertex when the old and the new segment meet at the same point, two
(old then new, in CCW order) when they do not -- the farther is a *shadow point* and the edge
between them is radial. So a collinear vertex where two wall segments meet is kept (the visible
segment changes), whereas a point inside a radial polygon edge (e.g. the far end of an environment
edge pointing at p) is not. When an environment vertex or crossing point of that direction lies on
the segment, it is emitted with its stored coordinates (the nearest such point); otherwise the
shadow point is the ray/segment intersection. Consecutive duplicates are removed.

Degenerate observers. A segment through p blocks only the rays pointing strictly into its solid
side; rays along it are free. Where p sits on the free-space boundary its solid wedges collapse to p,
which then appears as a vertex (twice where two free wedges meet at p). "On a segment" and
"collinear" use the same floating-point orientation test as ``walker.geometry.orientation``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from walker.geometry import clamped_cosine, orientation, signed_angle, signed_angle_norms
from walker.world import Environment, place_moving_obstacles

__all__ = [
    "visibility_kernel",
    "visibility_kernel_ws",
    "visibility_workspace",
    "sweep_kernel",
    "SweepSubset",
    "max_vertices",
    "visibility_polygon",
    "slices_kernel",
    "slice_rows",
    "slice_offset",
    "sort_rows",
    "slices",
    "Slices",
    "BISECTOR_MODES",
    "NARROW_MODES",
    "SLICE_COLUMNS",
]

_DIR_EPS = 1e-13  # pseudo-angle gap under which two directions are one critical direction
_SMALL_SORT = 64  # insertion sort below this many points (no allocation), numpy argsort above
BISECTOR_MODES = ("midpoint", "angular")  # kernel codes 0, 1 (docs/differences.md#vispoly)
NARROW_MODES = ("drop", "merge")  # kernel codes 0, 1 (docs/differences.md#vispoly)
SLICE_COLUMNS = 9  # slices_kernel rows: start xy, end xy, bisector xy, offset, area, mean length


@njit(cache=True)
def _max_points(n: int, n_static: int) -> int:
    # two directions per segment (endpoints or spokes) plus one per possible moving crossing
    return 2 * n + (n - n_static) * n


@njit(cache=True)
def max_vertices(n: int, n_static: int) -> int:
    """Capacity of ``out`` that :func:`visibility_kernel` never exceeds for ``segs[:n]``."""
    return 2 * _max_points(n, n_static)


@njit(cache=True)
def visibility_workspace(n: int, n_static: int) -> tuple[np.ndarray, np.ndarray]:
    """Scratch ``(float64, int64)`` arrays for :func:`visibility_kernel_ws`, worst-case sized.

    Allocate once and reuse: the kernel keeps no state in them between calls.
    """
    p = _max_points(n, n_static) + 1
    return np.empty((15, p)), np.empty((13, p), dtype=np.int64)


@njit(cache=True)
def _rel_cross(px, py, segs, i) -> float:
    # (a - p) x (b - p): > 0 iff segment i faces p (p on its free, left side)
    ax, ay, bx, by = segs[i, 0] - px, segs[i, 1] - py, segs[i, 2] - px, segs[i, 3] - py
    return ax * by - ay * bx


@njit(cache=True)
def _add_point(fw, iw, m, x, y, px, py, own, end, step) -> int:
    # a critical point: world and p-relative position; owner facing segment and which end (>= 0),
    # -1 for spokes and guards, -2 - f with end = h for the crossing of facing segments f and h;
    # winding step of a spoke
    fw[0, m], fw[1, m], fw[2, m], fw[3, m] = x, y, x - px, y - py
    iw[0, m], iw[1, m], iw[2, m] = own, end, step
    return m + 1


@njit(cache=True)
def _pseudo_angle(x: float, y: float) -> float:
    # monotone in the polar angle of (x, y) != 0, in [0, 4); exact case split, no trigonometry
    if y >= 0.0:
        if x > 0.0:
            return y / (x + y)
        return 1.0 + (-x) / (y - x)
    if x < 0.0:
        return 2.0 + (-y) / (-x - y)
    return 3.0 + x / (x - y)


@njit(cache=True)
def _properly_cross(segs, i, j) -> bool:
    # bounding boxes first: this is all it costs when nothing crosses
    if (max(segs[i, 0], segs[i, 2]) < min(segs[j, 0], segs[j, 2])
            or max(segs[j, 0], segs[j, 2]) < min(segs[i, 0], segs[i, 2])
            or max(segs[i, 1], segs[i, 3]) < min(segs[j, 1], segs[j, 3])
            or max(segs[j, 1], segs[j, 3]) < min(segs[i, 1], segs[i, 3])):
        return False
    a = segs[i]
    b = segs[j]
    return (orientation(a[0], a[1], a[2], a[3], b[0], b[1])
            * orientation(a[0], a[1], a[2], a[3], b[2], b[3]) < 0
            and orientation(b[0], b[1], b[2], b[3], a[0], a[1])
            * orientation(b[0], b[1], b[2], b[3], a[2], a[3]) < 0)


@njit(cache=True, inline="always")
def _order_by(key, m, order) -> None:
    """``order[:m]``: the indices ``0 … m−1`` by ascending ``key`` (an insertion sort, stable, up
    to ``_SMALL_SORT`` of them, numpy's argsort above)."""
    if m <= _SMALL_SORT:
        for r in range(m):
            order[r] = r
        for r in range(1, m):
            j = order[r]
            kj = key[j]
            s = r - 1
            while s >= 0 and key[order[s]] > kj:
                order[s + 1] = order[s]
                s -= 1
            order[s + 1] = j
    else:
        srt = np.argsort(key[:m])
        for r in range(m):
            order[r] = srt[r]


@njit(cache=True)
def _crossing_pairs(segs, n_static, nf, fidx, x0, x1, y0, y1, order, keys) -> int:
    """The pairs of facing segments ``(f, h)``, ``f`` a moving one and ``h`` static or an earlier
    moving one, that cross properly, as sorted keys ``f·nf + h`` in ``keys``; their count.

    Sweep and prune: the boxes sorted by their left side, each is compared with those that start
    before it ends, so disjoint obstacles cost no pair test (segments ``fidx[:nf]``, scratch rows
    ``x0 … order`` of length ``nf``); -1 if ``keys`` cannot hold them all."""
    for f in range(nf):
        i = fidx[f]
        x0[f], x1[f] = min(segs[i, 0], segs[i, 2]), max(segs[i, 0], segs[i, 2])
        y0[f], y1[f] = min(segs[i, 1], segs[i, 3]), max(segs[i, 1], segs[i, 3])
    _order_by(x0, nf, order)
    nk = 0
    for a in range(nf):
        u = order[a]
        mu = fidx[u] >= n_static
        for b in range(a + 1, nf):
            v = order[b]
            if x0[v] > x1[u]:
                break  # this box and every later one start right of u's box
            if y0[v] > y1[u] or y0[u] > y1[v]:
                continue
            mv = fidx[v] >= n_static
            if mu and mv:
                f, h = max(u, v), min(u, v)
            elif mu:
                f, h = u, v
            elif mv:
                f, h = v, u
            else:
                continue  # static segments do not cross each other
            if _properly_cross(segs, fidx[f], fidx[h]):
                if nk == keys.shape[0]:
                    return -1
                keys[nk] = f * nf + h
                nk += 1
    for r in range(1, nk):  # crossings are few: insertion sort
        k = keys[r]
        s = r - 1
        while s >= 0 and keys[s] > k:
            keys[s + 1] = keys[s]
            s -= 1
        keys[s + 1] = k
    return nk


@njit(cache=True)
def visibility_kernel(px: float, py: float, segs: np.ndarray, n: int, n_static: int,
                      out: np.ndarray) -> int:
    """Visibility polygon of p among ``segs[:n]`` into ``out`` (cap, 2) (docs/model.md#visibility).

    Segments ``[0, n_static)`` must not cross each other (touching, T-junctions and collinear
    overlaps are fine); later ones (moving obstacles) may cross anything: proper crossings of
    segments facing p become critical directions. Returns the vertex count ``k`` (``out[:k]`` is
    the ring, see the module notes), ``0`` when p is not in the closure of the free space, or
    ``-k`` when ``out`` is too small, ``k`` rows being enough (:func:`max_vertices` always is).
    Allocates a scratch sized for this query; loops should call :func:`visibility_kernel_ws`.
    """
    extra = 0
    if n > n_static:  # size the scratch by the actual crossings, not the worst case
        fac = np.empty(n, dtype=np.int64)
        nf = 0
        for i in range(n):
            if _rel_cross(px, py, segs, i) > 0.0:
                fac[nf] = i
                nf += 1
        for f in range(nf):
            for h in range(nf):
                if fac[f] >= n_static and (fac[h] < n_static or h < f) and _properly_cross(
                        segs, fac[f], fac[h]):
                    extra += 1
    p = 2 * n + extra + 1
    return visibility_kernel_ws(px, py, segs, n, n_static, out, np.empty((15, p)),
                                np.empty((13, p), dtype=np.int64))


class SweepSubset(NamedTuple):
    """The part of the static edges a sweep walks (:func:`sweep_kernel`), for callers that know
    which static edges can matter (the candidates of :mod:`walker.geometry.visindex`).

    ``edges``: static edges of ``segs`` (each at most once, in any order); the moving edges
    ``segs[n_static:n]`` are always walked too. The winding number just beside p is ``wind`` (that
    of the static rings not listed) plus the crossing test over the static rings ``rings``
    (ring ``r`` is ``segs[ring_off[r]:ring_off[r + 1]]``) and the moving edges.
    """

    edges: np.ndarray
    wind: int
    rings: np.ndarray
    ring_off: np.ndarray


@njit(cache=True)
def visibility_kernel_ws(px: float, py: float, segs: np.ndarray, n: int, n_static: int,
                         out: np.ndarray, fw: np.ndarray, iw: np.ndarray) -> int:
    """:func:`visibility_kernel` with caller-owned scratch from :func:`visibility_workspace`."""
    if fw.shape[0] < 15 or iw.shape[0] < 13 or min(fw.shape[1], iw.shape[1]) < 2 * n + 1:
        raise ValueError("workspace too small: use visibility_workspace(n, n_static)")
    return sweep_kernel(px, py, segs, n, n_static, out, fw, iw, None)


@njit(cache=True, inline="always")
def _workspace_too_small(sub) -> None:
    if sub is None:
        raise ValueError("workspace too small: use visibility_workspace(n, n_static)")
    raise ValueError("workspace too small: use index_workspace(index, n, n_static)")


@njit(cache=True)
def _wind_seg(px, py, ddx, ddy, segs, i) -> int:
    # segment i's step of the winding number along p + t d, t > 0: half-open side test, so shared
    # ring vertices count once
    ax, ay, bx, by = segs[i, 0] - px, segs[i, 1] - py, segs[i, 2] - px, segs[i, 3] - py
    sa = ddx * ay - ddy * ax > 0.0
    sb = ddx * by - ddy * bx > 0.0
    if sa != sb:
        c = ax * by - ay * bx
        if c > 0.0 and sb:
            return 1
        if c < 0.0 and sa:
            return -1
    return 0


@njit(cache=True)
def _before(key, rank, a, b) -> bool:
    # (written with ifs: numba compiles a returned `x or y` expression into slow code)
    ka = key[a]
    kb = key[b]
    if ka < kb:
        return True
    if ka > kb:
        return False
    return rank[a] < rank[b]


@njit(cache=True)
def _sort_points(order, cnt, m, key, rank) -> None:
    """``order[:m]`` = the points sorted by (pseudo-angle, rank), without allocation.

    A stable counting sort into ``m`` buckets of equal pseudo-angle width (``cnt`` needs m + 1
    slots), then an insertion pass by (key, rank) that only reorders within buckets: expected
    O(m); the result is the unique (key, rank) order whatever the input order.
    """
    if m <= 16:
        for r in range(m):
            order[r] = r
    else:
        scale = m / 4.0
        for b in range(m + 1):
            cnt[b] = 0
        for r in range(m):
            b = min(int(key[r] * scale), m - 1)
            cnt[b + 1] += 1
        for b in range(m):
            cnt[b + 1] += cnt[b]
        for r in range(m):
            b = min(int(key[r] * scale), m - 1)
            order[cnt[b]] = r
            cnt[b] += 1
    for r in range(1, m):
        j = order[r]
        s = r - 1
        while s >= 0 and _before(key, rank, j, order[s]):
            order[s + 1] = order[s]
            s -= 1
        order[s + 1] = j


@njit(cache=True)
def sweep_kernel(px: float, py: float, segs: np.ndarray, n: int, n_static: int, out: np.ndarray,
                 fw: np.ndarray, iw: np.ndarray, sub: SweepSubset | None) -> int:
    """The angular sweep of the module notes over ``segs[:n]`` (``sub`` None: the contract of
    :func:`visibility_kernel_ws`), or over ``sub.edges`` and the moving edges (:class:`SweepSubset`).

    The workspace must hold ``2 n + 1`` points (the caller checks); with ``sub`` it has a 14th
    integer row, the rank each point would have in the full sweep (``2 i`` and ``2 i + 1`` for the
    points of edge ``i`` in the order the full sweep adds them, ``2 n + i n + j`` for the crossing
    of edges ``i`` and ``j``). Points of equal pseudo-angle are then ordered by rank and equal
    distances pick the lower edge index, so that a subset holding every edge that can be seen
    gives the full sweep's order, intervals and ring; the directions that aim each interval's
    probe ray are normalised with ``sqrt`` rather than ``hypot`` there (they never become an
    output value). Compiled separately for ``sub`` None and a subset (the branches on it are
    pruned at compile time).
    """
    P = min(fw.shape[1], iw.shape[1])
    # per point: absolute / relative position, pseudo-angle; per group: unit direction, interval
    # direction, nearest distance; per facing segment: relative start, edge vector, a x b
    qx, qy, rx, ry, key, ux, uy, dx, dy, best = (fw[0], fw[1], fw[2], fw[3], fw[4], fw[5],
                                                 fw[6], fw[7], fw[8], fw[9])
    sax, say, sex, sey, snum = fw[10], fw[11], fw[12], fw[13], fw[14]
    pown, pend, pstep, order, rot, pgrp = iw[0], iw[1], iw[2], iw[3], iw[4], iw[5]
    gstep, near, free, gstart, fidx, ga, gb = iw[6], iw[7], iw[8], iw[9], iw[10], iw[11], iw[12]

    # 1. classify segments; collect critical points (absolute and observer-relative)
    m = 0
    nf = 0
    if sub is None:
        nc = n
    else:
        edges = sub.edges  # (taken out of the tuple once: not per edge)
        nc = edges.shape[0]
    nm = 0 if sub is None or n <= n_static else n - n_static  # moving edges after the subset
    for q in range(nc + nm):
        if sub is None:
            i = q
        else:
            i = edges[q] if q < nc else n_static + q - nc
        x0, y0, x1, y1 = segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3]
        ax, ay, bx, by = x0 - px, y0 - py, x1 - px, y1 - py
        if ax == bx and ay == by:
            continue
        c = _rel_cross(px, py, segs, i)
        if c > 0.0:  # faces p: free side towards p, sweeps counter-clockwise from a to b
            fidx[nf] = i
            sax[nf], say[nf], sex[nf], sey[nf], snum[nf] = ax, ay, bx - ax, by - ay, c
            if sub is not None:
                iw[13, m], iw[13, m + 1] = 2 * i, 2 * i + 1
            m = _add_point(fw, iw, m, x0, y0, px, py, nf, 0, 0)
            m = _add_point(fw, iw, m, x1, y1, px, py, nf, 1, 0)
            nf += 1
        elif c == 0.0:
            on = ax * bx + ay * by <= 0.0  # p on the closed segment: its directions are spokes
            # spoke towards b: crossing it counter-clockwise enters the segment's left (+1);
            # towards a: enters its right (-1). Radial segments off p only guard directions.
            if bx != 0.0 or by != 0.0:
                if sub is not None:
                    iw[13, m] = 2 * i
                m = _add_point(fw, iw, m, x1, y1, px, py, -1, -1, 1 if on else 0)
            if ax != 0.0 or ay != 0.0:
                if sub is not None:
                    iw[13, m] = 2 * i + 1
                m = _add_point(fw, iw, m, x0, y0, px, py, -1, -1, -1 if on else 0)
    # proper crossings of facing segments where at least one is a moving obstacle edge, added in
    # the order (f, h) of a loop over every pair f > h; only pairs whose bounding boxes overlap can
    # cross, found by sweeping the boxes along x (the scratch rows are not in use yet)
    if n > n_static and nf > 1:
        nk = _crossing_pairs(segs, n_static, nf, fidx, fw[5], fw[6], fw[7], fw[8], iw[3], iw[4])
        if nk < 0:
            _workspace_too_small(sub)
        keys = iw[4]
        for q in range(nk):
            f = keys[q] // nf
            h = keys[q] - f * nf
            j = fidx[h]
            # along j (the static one, if any) so the point lies on it as exactly as possible
            s = (sax[f] - sax[h]) * sey[f] - (say[f] - say[h]) * sex[f]
            s /= sex[h] * sey[f] - sey[h] * sex[f]
            x = segs[j, 0] + s * sex[h]
            y = segs[j, 1] + s * sey[h]
            if x == px and y == py:
                continue
            if m + 1 >= P:
                _workspace_too_small(sub)
            if sub is not None:
                iw[13, m] = 2 * n + fidx[f] * n + j
            m = _add_point(fw, iw, m, x, y, px, py, -2 - f, h, 0)  # remembers both segments
    if m == 0:
        return 0

    # 2. sort by pseudo-angle (and rank); group directions closer than _DIR_EPS (cyclically)
    for r in range(m):
        key[r] = _pseudo_angle(rx[r], ry[r])
    if sub is None:
        _order_by(key, m, order)
    else:
        _sort_points(order, free, m, key, iw[13])  # free: scratch here
    start = 0
    if key[order[0]] + 4.0 - key[order[m - 1]] <= _DIR_EPS:  # a group straddles angle 0
        start = m - 1
        while start > 0 and key[order[start]] - key[order[start - 1]] <= _DIR_EPS:
            start -= 1
    G = 0
    gstart[0] = 0
    prev = -1
    for r in range(m):
        j = order[start + r if start + r < m else start + r - m]  # (no integer %: it is slow)
        rot[r] = j
        if r > 0:
            gap = key[j] - key[prev]
            if gap < 0.0:
                gap += 4.0
            if gap > _DIR_EPS:
                G += 1
                gstart[G] = r
        pgrp[j] = G
        prev = j
    G += 1
    gstart[G] = m
    for g in range(G):
        gstep[g] = 0
        j = rot[gstart[g]]
        if sub is None:
            ln = math.hypot(rx[j], ry[j])
        else:
            ln = math.sqrt(rx[j] * rx[j] + ry[j] * ry[j])
        ux[g], uy[g] = rx[j] / ln, ry[j] / ln
    for f in range(nf):
        ga[f] = -1
    for r in range(m):
        j = rot[r]
        gstep[pgrp[j]] += pstep[j]
        if pown[j] >= 0:
            if pend[j] == 0:
                ga[pown[j]] = pgrp[j]
            else:
                gb[pown[j]] = pgrp[j]

    # 3. an interior direction per interval k (group k -> k+1); the widest one anchors the winding
    k0 = 0
    widest = -1.0
    for k in range(G):
        k1 = k + 1 if k + 1 < G else 0
        ax, ay, bx, by = ux[k], uy[k], ux[k1], uy[k1]
        dot = ax * bx + ay * by
        crs = ax * by - ay * bx
        if G == 1:
            dx[k], dy[k], w = -ax, -ay, 4.0
        elif dot >= 0.0 and crs > 0.0:
            dx[k], dy[k], w = ax + bx, ay + by, 1.0 - dot
        elif dot < 0.0:
            dx[k], dy[k], w = by - ay, ax - bx, (1.0 - dot) if crs >= 0.0 else (3.0 + dot)
        else:
            dx[k], dy[k], w = -(ax + bx), -(ay + by), 3.0 + dot
        if w > widest:
            widest = w
            k0 = k
    # winding number just beside p along interval k0: a free point has 1 (boundary +1, each
    # obstacle containing it -1)
    ddx, ddy = dx[k0], dy[k0]
    if sub is None:
        wind = 0
        for i in range(n):
            wind += _wind_seg(px, py, ddx, ddy, segs, i)
    else:
        wind = sub.wind
        rings, ring_off = sub.rings, sub.ring_off
        for q in range(rings.shape[0]):
            r = rings[q]
            for i in range(ring_off[r], ring_off[r + 1]):
                wind += _wind_seg(px, py, ddx, ddy, segs, i)
        for i in range(n_static, n):
            wind += _wind_seg(px, py, ddx, ddy, segs, i)
    cum = 0
    for k in range(G):
        cum += gstep[k]
        free[k] = cum
    base = wind - free[k0]
    any_free = False
    for k in range(G):
        free[k] = 1 if base + free[k] == 1 else 0
        any_free = any_free or free[k] == 1
        near[k] = -1
        best[k] = np.inf
    if not any_free:
        return 0

    # 4. nearest facing segment per free interval, over the intervals each segment spans; equal
    # distances keep the lower edge index (the full sweep meets its edges in index order)
    for f in range(nf):
        k = ga[f]
        if k < 0 or k == gb[f]:
            continue
        while k != gb[f]:
            if free[k] == 1:
                den = dx[k] * sey[f] - dy[k] * sex[f]
                if den > 0.0:
                    t = snum[f] / den
                    if sub is None:
                        nearer = t < best[k]
                    else:
                        nearer = t < best[k] or (t == best[k] and fidx[f] < fidx[near[k]])
                    if nearer:
                        best[k] = t
                        near[k] = f
            k += 1
            if k == G:
                k = 0

    # 5. emit vertices where the nearest segment changes
    cnt = 0
    cap = out.shape[0]
    for g in range(G):
        fp = near[g - 1 if g > 0 else G - 1]
        fn = near[g]
        if fp == fn:
            continue
        for e in range(2):
            f = fp if e == 0 else fn
            x, y = px, py
            if f >= 0:
                # the nearest stored point of this direction lying on the segment (exactly);
                # nearest, because merged directions may hold several on a nearly radial one
                i = fidx[f]
                x0, y0, x1, y1 = segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3]
                dmin = np.inf
                for r in range(gstart[g], gstart[g + 1]):
                    j = rot[r]
                    if ((pown[j] <= -2 and (pend[j] == f or -2 - pown[j] == f))
                            or (orientation(x0, y0, x1, y1, qx[j], qy[j]) == 0
                                and min(x0, x1) <= qx[j] <= max(x0, x1)
                                and min(y0, y1) <= qy[j] <= max(y0, y1))):
                        d = rx[j] * rx[j] + ry[j] * ry[j]
                        if d < dmin:
                            dmin = d
                            x, y = qx[j], qy[j]
                if dmin == np.inf:  # shadow point, parametrised on the segment so it stays on it
                    j = rot[gstart[g]]
                    u = (rx[j] * say[f] - ry[j] * sax[f]) / (sex[f] * ry[j] - sey[f] * rx[j])
                    u = min(max(u, 0.0), 1.0)
                    x, y = segs[i, 0] + u * sex[f], segs[i, 1] + u * sey[f]
            if cnt > 0 and cnt <= cap and out[cnt - 1, 0] == x and out[cnt - 1, 1] == y:
                continue
            if cnt < cap:
                out[cnt, 0], out[cnt, 1] = x, y
            cnt += 1
    if cnt > cap:
        return -cnt
    if cnt > 1 and out[0, 0] == out[cnt - 1, 0] and out[0, 1] == out[cnt - 1, 1]:
        cnt -= 1
    return cnt


def _as_point(point: ArrayLike) -> tuple[float, float]:
    p = np.asarray(point, dtype=np.float64)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ValueError(f"point must be two finite numbers (x, y), got {point!r}")
    return float(p[0]), float(p[1])


def visibility_polygon(env: Environment, point: ArrayLike, *,
                       moving_centres: ArrayLike | None = None,
                       include_moving: bool = True) -> np.ndarray:
    """Visibility polygon of ``point`` in ``env`` (docs/model.md#visibility), (N, 2) float64, CCW, not closed.

    Parameters
    ----------
    env : Environment
        Boundary, static obstacles and moving obstacles (``World.physical`` / ``World.virtual``).
    point : (2,) array_like
        The observer. It may lie on an edge or a vertex (it then appears in the ring, see the
        module notes) but not strictly inside an obstacle or outside the boundary.
    moving_centres : (K, 2) array_like, optional
        Centres of the K moving obstacles; by default where ``env.segs`` holds them (the first
        trajectory point).
    include_moving : bool
        False: the static geometry only (moving obstacles without geometry, e.g. the authors'
        Experiment 4 agents, ``World.virtual_moving_hidden``).

    Raises
    ------
    ValueError
        If ``point`` is not in the closure of the free space, or ``moving_centres`` is malformed.

    Examples
    --------
    Observer on the bottom edge of a 4 m square: the ring contains the observer itself.

    >>> from walker.types import EnvironmentSpec, frozen_array
    >>> room = Environment(EnvironmentSpec(boundary=frozen_array([[0, 0], [4, 0], [4, 4], [0, 4]])))
    >>> visibility_polygon(room, (2.0, 0.0)).tolist()
    [[2.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [0.0, 0.0]]
    """
    px, py = _as_point(point)
    segs = env.segs
    if moving_centres is not None:
        k = len(env.moving_obstacles)
        centres = np.ascontiguousarray(moving_centres, dtype=np.float64)
        if centres.shape != (k, 2) or not np.all(np.isfinite(centres)):
            raise ValueError(f"moving_centres must be finite of shape ({k}, 2), "
                             f"got shape {centres.shape}")
        segs = env.segs.copy()
        place_moving_obstacles(segs, env.ring_xy.copy(), centres, env.moving_radii,
                               env.moving_sides, env.n_static_segs,
                               int(env.ring_off[env.n_static_rings]))
    n = segs.shape[0] if include_moving else env.n_static_segs
    out = np.empty((4 * n + 8, 2))  # enough unless many moving edges cross
    cnt = visibility_kernel(px, py, segs, n, env.n_static_segs, out)
    if cnt < 0:
        out = np.empty((-cnt, 2))
        cnt = visibility_kernel(px, py, segs, n, env.n_static_segs, out)
    if cnt == 0:
        raise ValueError(f"point ({px!r}, {py!r}) is not in the free space (it is outside the "
                         "boundary or strictly inside an obstacle)")
    return out[:cnt].copy()


@njit(cache=True, inline="always")
def slice_offset(rows, r, hx, hy):
    """Row ``r``'s offset to the heading ``(hx, hy) = (cos θ, sin θ)``, computed (and kept) if
    :func:`slice_rows` left it out (NaN); the same value as if it had been written."""
    o = rows[r, 6]
    if o != o:
        bx, by = rows[r, 4], rows[r, 5]
        o = math.atan2(abs(hx * by - hy * bx), hx * bx + hy * by)
        rows[r, 6] = o
    return o


class _Ray(NamedTuple):
    # the vector from the observer to a ring vertex and its length (computed once per vertex)
    x: float
    y: float
    norm: float


class _RowRule(NamedTuple):
    # how slice_rows writes its rows: bisector mode, the heading's unit vector, offsets left out
    bisector_mode: int
    hx: float
    hy: float
    lazy: bool


@njit(cache=True, inline="always")
def _write_slice(out, m, ring, i, j, c, e, width, area, rule):
    # row m: the slice from ring vertex i (ray c) to vertex j (ray e)
    if rule.bisector_mode == 0:  # direction to the midpoint of the outer chord (authors' code)
        bx, by = c.x + e.x, c.y + e.y
    else:  # angular bisector: rotate the first ray by half the width (robust past pi)
        cw, sw = math.cos(0.5 * width), math.sin(0.5 * width)
        bx, by = (cw * c.x - sw * c.y) / c.norm, (sw * c.x + cw * c.y) / c.norm
    ln = math.hypot(bx, by)
    bx, by = bx / ln, by / ln
    hx, hy = rule.hx, rule.hy
    out[m, 0], out[m, 1], out[m, 2], out[m, 3] = ring[i, 0], ring[i, 1], ring[j, 0], ring[j, 1]
    out[m, 4], out[m, 5] = bx, by
    out[m, 6] = np.nan if rule.lazy else math.atan2(abs(hx * by - hy * bx), hx * bx + hy * by)
    out[m, 7] = area
    out[m, 8] = 0.5 * (c.norm + e.norm)


COSINE_WINDOW = 1e-9
"""Where an angle's cosine is this close to a deciding value, the angle itself is computed:
acos is decreasing, so cosines further apart than this order their angles whatever their last
bits (far above acos's, cos's and atan2's errors). Used by :func:`slice_rows`' width test and by
Vis-Poly's lazily computed offsets."""


@njit(cache=True, inline="always")
def _wider_than(ax, ay, bx, by, na, nb, min_angle_rad, cos_min):
    # signed_angle_norms(...) > min_angle_rad, exactly, with acos only for cosines within the
    # window of cos_min (between 0 and 3 rad, where cos is a bijection onto [-1, 1])
    if na != 0.0 and nb != 0.0 and ax * by - ay * bx > 0.0 and 0.0 <= min_angle_rad < 3.0:
        d = clamped_cosine(ax, ay, bx, by, na, nb)
        if d < cos_min - COSINE_WINDOW:
            return True
        if d > cos_min + COSINE_WINDOW:
            return False
    return signed_angle_norms(ax, ay, bx, by, na, nb) > min_angle_rad


@njit(cache=True)
def slice_rows(ring: np.ndarray, n: int, px: float, py: float, heading_rad: float,
               bisector_mode: int, narrow_mode: int, min_angle_rad: float,
               out: np.ndarray, lazy: bool = False) -> int:
    """:func:`slices_kernel`'s rows in the ring's scan order, unsorted.

    For callers that only need the least offset or a best row with ties broken by
    ``(offset, row)``, which is the sorted order's first: no sort to pay for. ``lazy`` leaves the
    offsets out (NaN) for :func:`slice_offset` to compute where the cosine ``h·b`` cannot decide.
    """
    if out.shape[0] < n:
        return -n
    if n == 0:
        return 0
    hx, hy = math.cos(heading_rad), math.sin(heading_rad)
    rule = _RowRule(bisector_mode, hx, hy, lazy)
    cos_min = math.cos(min_angle_rad)
    m = 0
    start = 0
    if narrow_mode == 1:  # begin after a wide pair so no merge straddles the scan's start
        for i in range(n):
            j = (i + 1) % n
            cx, cy = ring[i, 0] - px, ring[i, 1] - py
            ex, ey = ring[j, 0] - px, ring[j, 1] - py
            if (orientation(0.0, 0.0, cx, cy, ex, ey) != 0
                    and signed_angle(cx, cy, ex, ey) > min_angle_rad):
                start = j
                break
    first = -1
    last = 0
    width = 0.0
    area = 0.0
    nfirst = 0.0
    ex, ey = ring[start, 0] - px, ring[start, 1] - py
    ne = math.hypot(ex, ey)
    n_start = ne
    for step in range(n):
        i = (start + step) % n
        j = (i + 1) % n
        cx, cy, nc = ex, ey, ne  # vertex i is the previous pair's vertex j
        ex, ey = ring[j, 0] - px, ring[j, 1] - py
        ne = n_start if j == start else math.hypot(ex, ey)
        if orientation(0.0, 0.0, cx, cy, ex, ey) == 0:
            continue  # radial or degenerate pair: no slice, contributes nothing
        if narrow_mode == 0 and bisector_mode == 0:  # w is only compared: skip most acos
            if _wider_than(cx, cy, ex, ey, nc, ne, min_angle_rad, cos_min):
                _write_slice(out, m, ring, i, j, _Ray(cx, cy, nc), _Ray(ex, ey, ne), 0.0,
                             0.5 * (cx * ey - cy * ex), rule)
                m += 1
            continue
        w = signed_angle_norms(cx, cy, ex, ey, nc, ne)
        if narrow_mode == 0:
            if w > min_angle_rad:
                _write_slice(out, m, ring, i, j, _Ray(cx, cy, nc), _Ray(ex, ey, ne), w,
                             0.5 * (cx * ey - cy * ex), rule)
                m += 1
            continue
        if first < 0:
            first, width, area, nfirst = i, 0.0, 0.0, nc
        width += w
        area += 0.5 * (cx * ey - cy * ex)
        last = j
        if width > min_angle_rad:
            _write_slice(out, m, ring, first, j, _Ray(ring[first, 0] - px, ring[first, 1] - py, nfirst),
                         _Ray(ex, ey, ne), width, area, rule)
            m += 1
            first = -1
    if first >= 0:  # only when no pair is wide: keep the leftover as a slice
        lx, ly = ring[last, 0] - px, ring[last, 1] - py
        _write_slice(out, m, ring, first, last, _Ray(ring[first, 0] - px, ring[first, 1] - py, nfirst),
                     _Ray(lx, ly, math.hypot(lx, ly)), width, area, rule)
        m += 1
    return m


@njit(cache=True)
def sort_rows(rows: np.ndarray, m: int, col: int) -> None:
    """Stable insertion sort of ``rows[:m]`` by column ``col``, in place, allocating nothing
    (a row is held in scalars while the rows before it shift)."""
    w = rows.shape[1]
    for r in range(1, m):
        key = rows[r, col]
        s = r
        while s > 0 and rows[s - 1, col] > key:
            s -= 1
        if s == r:
            continue
        for c in range(w):  # rotate column c of rows[s:r+1] down by one
            held = rows[r, c]
            for q in range(r, s, -1):
                rows[q, c] = rows[q - 1, c]
            rows[s, c] = held


@njit(cache=True)
def slices_kernel(ring: np.ndarray, n: int, px: float, py: float, heading_rad: float,
                  bisector_mode: int, narrow_mode: int, min_angle_rad: float,
                  out: np.ndarray) -> int:
    """Slices of the CCW ring ``ring[:n]`` around p into ``out`` (cap, SLICE_COLUMNS)
    (docs/model.md#visibility).

    Row layout: start xy, end xy (world), unit bisector xy, offset to the heading in [0, π],
    area ½·(v_i × v_j) observer-centred, mean length (|v_i| + |v_j|)/2. Rows are sorted by offset
    (stable). ``bisector_mode``: 0 midpoint, 1 angular; ``narrow_mode``: 0 drop, 1 merge (see
    :func:`slices`). Returns the row count, or ``-n`` if ``out`` has fewer than ``n`` rows.
    """
    m = slice_rows(ring, n, px, py, heading_rad, bisector_mode, narrow_mode, min_angle_rad, out)
    if m > 0:
        sort_rows(out, m, 6)
    return m


@dataclass(frozen=True, slots=True, kw_only=True)
class Slices:
    """Slices of a visibility polygon (docs/model.md#visibility), sorted by ``offset_rad`` ascending (stable).

    ``start`` / ``end`` (m, 2) are the outer vertices in world coordinates, ``bisector`` (m, 2)
    unit vectors, ``offset_rad`` (m,) in [0, π], ``area_m2`` (m,), ``mean_length_m`` (m,).
    """

    start: np.ndarray
    end: np.ndarray
    bisector: np.ndarray
    offset_rad: np.ndarray
    area_m2: np.ndarray
    mean_length_m: np.ndarray

    def __len__(self) -> int:
        return int(self.offset_rad.shape[0])


def slices(polygon: ArrayLike, point: ArrayLike, heading_rad: float, *, bisector: str = "midpoint",
           narrow: str = "drop", min_angle_rad: float = math.radians(1.0)) -> Slices:
    """Cut a visibility polygon into slices around the observer (docs/model.md#visibility).

    Parameters
    ----------
    polygon : (N, 2) array_like
        Counter-clockwise ring around ``point``, not closed (as :func:`visibility_polygon` returns).
    point : (2,) array_like
        The kernel (observer).
    heading_rad : float
        Heading whose unit vector the offsets are measured from.
    bisector : {"midpoint", "angular"}
        "midpoint" (authors' code): direction to the midpoint of the outer edge. "angular" (paper):
        the bisector of the slice's angle at the observer.
    narrow : {"drop", "merge"}
        For each consecutive pair (last to first included), pairs exactly collinear with the
        observer never form a slice. "drop" (authors' code): pairs whose signed angle is
        ``<= min_angle_rad`` are skipped. "merge" (paper): a narrow pair absorbs the following
        pairs until the accumulated angle exceeds ``min_angle_rad``; the merged slice runs from
        the first vertex to the last, its area is the sum of the triangles, its mean length and
        bisector come from its two outer vertices. The scan starts after a wide pair, so merges
        never wrap; if there is none, the final accumulation is kept as a slice.
    min_angle_rad : float
        Narrow-slice threshold (1°, docs/model.md#visibility).

    Returns
    -------
    Slices
        Sorted by offset (stable, so ties keep ring order); a vertex equal to ``point`` (observer
        on the boundary) only forms collinear pairs and hence no slice.

    Examples
    --------
    An empty ring gives no slices.

    >>> len(slices(np.empty((0, 2)), (0.0, 0.0), 0.0))
    0
    >>> s = slices([[1, -1], [1, 1], [-1, 1], [-1, -1]], (0.0, 0.0), 0.0)
    >>> s.area_m2.tolist(), s.offset_rad[0].item()
    ([1.0, 1.0, 1.0, 1.0], 0.0)
    """
    if bisector not in BISECTOR_MODES:
        raise ValueError(f"bisector must be one of {BISECTOR_MODES}, got {bisector!r}")
    if narrow not in NARROW_MODES:
        raise ValueError(f"narrow must be one of {NARROW_MODES}, got {narrow!r}")
    if not (math.isfinite(min_angle_rad) and min_angle_rad >= 0.0):
        raise ValueError(f"min_angle_rad must be finite and >= 0, got {min_angle_rad!r}")
    if not math.isfinite(heading_rad):
        raise ValueError(f"heading_rad must be finite, got {heading_rad!r}")
    ring = np.ascontiguousarray(polygon, dtype=np.float64)
    if ring.size == 0:
        ring = ring.reshape(0, 2)
    if ring.ndim != 2 or ring.shape[1] != 2 or not np.all(np.isfinite(ring)):
        raise ValueError(f"polygon must be a finite (N, 2) array, got shape {ring.shape}")
    px, py = _as_point(point)
    n = ring.shape[0]
    out = np.empty((n, SLICE_COLUMNS))
    m = slices_kernel(ring, n, px, py, float(heading_rad), BISECTOR_MODES.index(bisector),
                      NARROW_MODES.index(narrow), float(min_angle_rad), out)
    rows = out[:m]
    cols = [rows[:, 0:2], rows[:, 2:4], rows[:, 4:6], rows[:, 6], rows[:, 7], rows[:, 8]]
    cols = [np.ascontiguousarray(c) for c in cols]
    for c in cols:
        c.setflags(write=False)
    return Slices(start=cols[0], end=cols[1], bisector=cols[2], offset_rad=cols[3],
                  area_m2=cols[4], mean_length_m=cols[5])
