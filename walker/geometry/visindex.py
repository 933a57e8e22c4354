"""Accelerated exact visibility, ray casts and nearest-edge queries for big static worlds.

:func:`walker.geometry.visibility.visibility_kernel_ws` sweeps over every edge of an environment, so its
cost grows with the world. :class:`VisibilityIndex` is prepared once per environment (its static
edges) and answers the same queries at a cost that grows with what the observer can see:

``index_visibility``
    the visibility polygon, with the output contract of ``visibility_kernel_ws`` (same vertices,
    same start vertex, same degenerate-observer rules, ``0`` outside the free space, moving
    obstacles ``segs[n_static:n]`` crossing anything).
``index_ray_cast``, ``index_clearance``, ``index_nearest_object``
    :func:`walker.geometry.ray_cast`, :func:`~walker.geometry.clearance` and
    :func:`~walker.geometry.nearest_object` over ``segs[:n]``, equal to them bit for bit.

Visibility algorithm
--------------------
1. *Constrained triangulation* (build). The static edges, split at every vertex lying exactly on
   them (T-junctions, flush obstacles; collinear overlaps become one shared piece), are the
   constraints of a constrained Delaunay triangulation of the boundary's interior (obstacle
   interiors included) made by Shewchuk's Triangle (the ``triangle`` package; J. R. Shewchuk,
   "Triangle: engineering a 2D quality mesh generator and Delaunay triangulator", 1996,
   doi:10.1007/BFb0014497), without Steiner points.
2. *Triangular expansion* (query; Bungiu, Hemmer, Hershberger, Huang & Kröller, "Efficient
   computation of visibility polygons", EuroCG 2014, doi:10.48550/arXiv.1403.3905). From every
   triangle whose
   closure contains p, open view wedges bounded by rays through triangulation vertices are pushed
   through the non-constraint edges, split at the apex of each triangle entered; a wedge that
   reaches a constraint edge stops there and the original edges of that piece become
   *candidates*. All decisions are orientation signs of (p, vertex, vertex), evaluated exactly
   (Shewchuk's orient2d filter with exact expansion arithmetic as fallback, "Adaptive precision
   floating-point arithmetic and fast robust geometric predicates", 1997,
   doi:10.1007/PL00009321), so the candidate set is
   exactly the set of static edges that some open set of rays from p reaches without crossing
   a static edge, plus the edges near p's triangles (those through p). The work is proportional
   to the number of triangles the visible region crosses, not to the size of the world.
3. *Direct emission* (generic observers in a static world: p at least 1e-9 (relative) inside
   one free triangle, no moving edges). The records come in counter-clockwise order; runs of
   records on the same facing edge are the visible pieces of the ring, and where the run's edge
   changes, at the wedge vertex V between them, the reference emits the old edge's point and the
   new edge's point at V: V itself when it lies on the edge (its snapping test), else the shadow
   point by its formula. These are written with the reference's expressions and duplicate rules,
   starting at the change of smallest pseudo-angle. Anything the reference could treat
   differently -- changes or edge endpoints within 1e-12 of one direction (its 1e-13 merging and
   snapping), a change at angle 0, a piece without exactly one facing edge -- defers to step 4.
4. *Exact sweep over the candidates* (otherwise): the reference's own angular sweep,
   :func:`walker.geometry.visibility.sweep_kernel`, walking a
   :class:`~walker.geometry.visibility.SweepSubset`: the candidates (the original edges of the
   recorded pieces and the edges near p's triangles) and the moving edges.

Exactness. The reference picks, for every open interval of directions, the nearest *facing* edge;
for p in the free space that edge is reached by the ray before any other static edge is crossed
(a ray leaving free space crosses a facing edge first; flush pairs tie), so it is a candidate.
Hidden edges only add critical directions inside intervals whose nearest edge does not change,
which emit nothing. Two more points keep the output equal, not just equivalent:

* Points are sorted by (pseudo-angle, the rank the reference would have inserted them with), and
  equal distances pick the lower edge index, so the stable order of the reference is reproduced.
  Every output coordinate is computed by the reference's expressions from the same inputs. (The
  unit vectors that aim each interval's probe ray are normalised with ``sqrt`` instead of
  ``hypot``: they only pick a direction strictly inside the interval, never an output value.)
* The winding number that decides which intervals are free is not summed over all edges. For the
  triangle T containing p, the rings (boundary, obstacles) within ``delta`` of T are summed with
  the reference's own ray-crossing test; all other rings do not come near p, so their winding is
  precomputed at T's centroid (``tri_wind``); moving edges are summed as in the reference.

Hidden points can still matter at the level of rounding, for observers exactly collinear with
edges: an edge seen edge-on or hidden, lying exactly on a critical ray, adds points to that
direction's group in the reference, and the reference computes the group's shadow point from
its first point (a different point of the same ray); a hidden endpoint within 1e-13 rad of
visible critical directions could also bridge two direction groups. Such results differ by
rounding (about 1e-15 m). In the tests every random observer gives the reference's ring bit for
bit, and about 1 % of the degenerate ones (vertices, midpoints of axis-aligned edges, points on
lines through two vertices) differ in the last bits of a coordinate.

If the expansion stack or the start-triangle list would overflow its workspace, every static edge
becomes a candidate (the reference sweep, still exact).

Ray casts and nearest edges use a uniform grid of the static edges: a ray walks the cells it
crosses (Amanatides & Woo, "A fast voxel traversal algorithm for ray tracing", Eurographics
1987, doi:10.2312/egtp.19871000) and stops once the best hit lies before the next cell; nearest
queries visit square rings of cells until no untested edge can be as near. Edges are registered
in every cell they come within a small margin of, and the kernels of :mod:`walker.geometry` are
evaluated on the caller's ``segs``, so the minima are the reference's values; ties keep the
reference's lowest index. Moving edges (``segs[n_static:n]``) are always tested.
"""

from __future__ import annotations

import functools
import math
import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import shapely
from numba import njit
from numpy.typing import ArrayLike

from walker.defaults import INDEX_MIN_STATIC_EDGES, NO_HIT_DISTANCE_M
from walker.geometry import (
    clearance_range,
    nearest_object,
    orientation,
    point_segment_distance,
    ray_cast,
    ray_segment_distance,
)
from walker.geometry.visibility import (
    SweepSubset,
    _emit_vertex,
    _pseudo_angle,
    _rel_cross,
    _ring_count,
    sweep_kernel,
    visibility_kernel_ws,
)
from walker.types import EnvironmentSpec
from walker.world import Environment

__all__ = [
    "VisibilityIndex",
    "index_for",
    "IndexArrays",
    "IndexWorkspace",
    "index_workspace",
    "index_visibility",
    "index_ray_cast",
    "index_clearance",
    "index_free",
    "index_nearest_object",
    "orient_exact",
    "EngineIndex",
    "engine_index",
    "engine_visibility",
    "engine_ray_cast",
    "engine_nearest_object",
]

_SPLITTER = 134217729.0  # 2^27 + 1 (Dekker split)
_EPS = 2.0 ** -53
_CCW_ERR_A = (3.0 + 16.0 * _EPS) * _EPS  # Shewchuk's orient2d error bound A
_STACK_PER_TRI = 4  # expansion stack rows per triangle before falling back to all edges
_MAX_STARTS = 512  # triangles around p (a vertex of high degree) before falling back


class IndexArrays(NamedTuple):
    """The prepared arrays of a :class:`VisibilityIndex` (passed to the kernels as one tuple).

    Triangulation: ``vxy`` vertices, ``tri`` (T, 3) counter-clockwise vertex indices, ``nbr`` the
    triangle opposite vertex j (-1 none), ``con`` the constraint piece of the edge opposite vertex
    j (-1: passable), whose original edges are ``con_seg[con_off[c]:con_off[c + 1]]``.
    ``tri_wind``: winding number at the centroid over the rings that do not come within
    ``delta`` of the triangle; ``tring_*``: those that do, as ranges ``rseg_off`` of ``segs``;
    ``tri_free``: 1 where the triangle is free space (static winding 1); ``touch_*``: static
    edges within ``delta`` of the triangle. ``hop_i`` / ``hop_f``, row ``3 t + j``: what the
    expansion needs at that edge (constraint piece, the neighbour, its exits (right, apex) and
    (apex, left), the apex; the original edge of the piece with t on its free side, -1 none, -2
    several; the apex's coordinates).
    Grid: ``fparam`` = (x0, y0, cell, margin), ``iparam`` = (nx, ny, n_static); cells hold the
    triangles (``ctri_*``) and static edges (``cseg_*``) that come within ``margin`` of them.
    """

    vxy: np.ndarray
    tri: np.ndarray
    nbr: np.ndarray
    con: np.ndarray
    hop_i: np.ndarray
    hop_f: np.ndarray
    con_off: np.ndarray
    con_seg: np.ndarray
    tri_wind: np.ndarray
    tri_free: np.ndarray
    tring_off: np.ndarray
    tring: np.ndarray
    rseg_off: np.ndarray
    touch_off: np.ndarray
    touch: np.ndarray
    fparam: np.ndarray
    iparam: np.ndarray
    ctri_off: np.ndarray
    ctri: np.ndarray
    cseg_off: np.ndarray
    cseg: np.ndarray


class IndexWorkspace(NamedTuple):
    """Caller-owned scratch of :func:`index_visibility` (see :func:`index_workspace`)."""

    fw: np.ndarray  # (15, P) float64, rows as in walker.geometry.visibility
    iw: np.ndarray  # (14, P) int64: the reference's 13 rows and the points' ranks
    cand: np.ndarray  # (n_static,) candidate edges of one query
    mark: np.ndarray  # (n_static,) stamp of the query that took each edge
    stack: np.ndarray  # (S, 4) expansion stack: triangle, edge, right and left vertex
    rec: np.ndarray  # (S, 4) wedges that reached a static edge: piece, right / left vertex, edge
    starts: np.ndarray  # (_MAX_STARTS,) triangles whose closure holds p
    state: np.ndarray  # (1,) int64: query stamp of ``mark``
    ex: np.ndarray  # (16,) float64 exact-arithmetic scratch


# --- exact orientation -----------------------------------------------------------------------------


@njit(cache=True)
def _two_sum(a, b):
    x = a + b
    bv = x - a
    av = x - bv
    return x, (a - av) + (b - bv)


@njit(cache=True)
def _two_prod(a, b):
    x = a * b
    c = _SPLITTER * a
    ahi = c - (c - a)
    alo = a - ahi
    c = _SPLITTER * b
    bhi = c - (c - b)
    blo = b - bhi
    err = x - ahi * bhi
    err -= alo * bhi
    err -= ahi * blo
    return x, alo * blo - err


@njit(cache=True)
def _grow(h, k, b):
    # Shewchuk's grow_expansion_zeroelim in place: h[:k] + b as a nonoverlapping expansion
    q = b
    m = 0
    for i in range(k):
        q, hh = _two_sum(q, h[i])
        if hh != 0.0:
            h[m] = hh
            m += 1
    if q != 0.0:
        h[m] = q
        m += 1
    return m


@njit(cache=True)
def _grow_prod(h, k, a, b, sign):
    x, y = _two_prod(a, b)
    k = _grow(h, k, sign * y)
    return _grow(h, k, sign * x)


@njit(cache=True)
def _orient_expansion(ax, ay, bx, by, cx, cy, h) -> int:
    # (b - a) x (c - a) = bx cy - bx ay - ax cy - by cx + by ax + ay cx, summed exactly
    k = _grow_prod(h, 0, bx, cy, 1.0)
    k = _grow_prod(h, k, bx, ay, -1.0)
    k = _grow_prod(h, k, ax, cy, -1.0)
    k = _grow_prod(h, k, by, cx, -1.0)
    k = _grow_prod(h, k, by, ax, 1.0)
    k = _grow_prod(h, k, ay, cx, 1.0)
    if k == 0:
        return 0
    return 1 if h[k - 1] > 0.0 else -1


@njit(cache=True, inline="always")
def orient_exact(ax, ay, bx, by, cx, cy, h) -> int:
    """Exact sign of ``(b - a) x (c - a)`` (1 counter-clockwise, -1 clockwise, 0 collinear).

    Shewchuk's orient2d: the floating-point value is returned when it exceeds the error bound
    ``(3 + 16 eps) eps (|l| + |r|)``; otherwise the determinant is expanded into six exact
    products (``h`` is a scratch of >= 13 floats) and summed without error.
    """
    detl = (bx - ax) * (cy - ay)
    detr = (by - ay) * (cx - ax)
    det = detl - detr
    bound = _CCW_ERR_A * (abs(detl) + abs(detr))
    if det > bound:
        return 1
    if -det > bound:
        return -1
    return _orient_expansion(ax, ay, bx, by, cx, cy, h)


@njit(cache=True, inline="always")
def _orient_v(px, py, vxy, u, v, h) -> int:
    # sign of (u - p) x (v - p) for vertices u, v
    return orient_exact(px, py, vxy[u, 0], vxy[u, 1], vxy[v, 0], vxy[v, 1], h)


# --- point location and triangular expansion --------------------------------------------------------


@njit(cache=True)
def _cell_of(ix, x, y):
    x0, y0, cs = ix.fparam[0], ix.fparam[1], ix.fparam[2]
    nx, ny = ix.iparam[0], ix.iparam[1]
    fx = (x - x0) / cs
    fy = (y - y0) / cs
    if not (0.0 <= fx <= nx and 0.0 <= fy <= ny):
        return -1, -1
    i = min(int(fx), nx - 1)
    j = min(int(fy), ny - 1)
    return i, j


@njit(cache=True, inline="always")
def _holds(px, py, ix, t, h) -> bool:
    # the closure of triangle t holds p (exactly)
    for e in range(3):
        if _orient_v(px, py, ix.vxy, ix.tri[t, (e + 1) % 3], ix.tri[t, (e + 2) % 3], h) < 0:
            return False
    return True


@njit(cache=True)
def _locate(px, py, ix, starts, h) -> int:
    """Triangles whose closure holds p into ``starts``; their count, or -1 on overflow."""
    i, j = _cell_of(ix, px, py)
    if i < 0:
        return 0
    c = j * ix.iparam[0] + i
    k = 0
    for q in range(ix.ctri_off[c], ix.ctri_off[c + 1]):
        t = ix.ctri[q]
        if _holds(px, py, ix, t, h):
            if k >= starts.shape[0]:
                return -1
            starts[k] = t
            k += 1
    return k


@njit(cache=True)
def _take(cand, nc, mark, stamp, off, lst, c, n_static) -> int:
    for q in range(off[c], off[c + 1]):
        s = lst[q]
        if s < n_static and mark[s] != stamp:
            mark[s] = stamp
            cand[nc] = s
            nc += 1
    return nc


@njit(cache=True)
def _expand(px, py, ix, ws, nstart) -> int:
    """Triangular expansion from the ``nstart`` triangles in ``ws.starts``.

    Every wedge that reaches a static edge is recorded in ``ws.rec`` as (piece, right vertex,
    left vertex, the piece's edge facing the wedge's side or -1/-2 for none/several), in
    counter-clockwise order. Returns the record count, or -1 if the stack or the records overflow.
    """
    h = ws.ex
    stack, rec = ws.stack, ws.rec
    vxy, tri, hop_i, hop_f = ix.vxy, ix.tri, ix.hop_i, ix.hop_f
    nrec = 0
    top = 0
    cap = stack.shape[0]
    rcap = rec.shape[0]
    for q in range(nstart - 1, -1, -1):
        t = ws.starts[q]
        for e in range(2, -1, -1):  # pushed in reverse: popped counter-clockwise
            u, v = tri[t, (e + 1) % 3], tri[t, (e + 2) % 3]
            if _orient_v(px, py, vxy, u, v, h) > 0:
                if top >= cap:
                    return -1
                stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = t, e, u, v
                top += 1
    while top > 0:
        top -= 1
        t, e, R, L = stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3]
        rx, ry, lx, ly = vxy[R, 0], vxy[R, 1], vxy[L, 0], vxy[L, 1]
        rdx, rdy, ldx, ldy = rx - px, ry - py, lx - px, ly - py
        while True:  # follow one wedge; a split pushes its counter-clockwise part
            row = 3 * t + e
            c = hop_i[row, 0]
            if c >= 0:  # a static edge: the wedge stops here
                if nrec >= rcap:
                    return -1
                rec[nrec, 0], rec[nrec, 1], rec[nrec, 2], rec[nrec, 3] = c, R, L, hop_i[row, 5]
                nrec += 1
                break
            t = hop_i[row, 1]
            if t < 0:
                break
            cx, cy = hop_f[row, 0], hop_f[row, 1]
            cdx, cdy = cx - px, cy - py  # orient_exact's filter, sharing the apex's differences
            dl, dr = rdx * cdy, rdy * cdx
            o = dl - dr
            bound = _CCW_ERR_A * (abs(dl) + abs(dr))
            if not (o > bound or -o > bound):
                o = _orient_expansion(px, py, rx, ry, cx, cy, h)
            if o <= 0:  # apex at or clockwise of R
                e = hop_i[row, 3]
                continue
            dl, dr = ldx * cdy, ldy * cdx
            o = dl - dr
            bound = _CCW_ERR_A * (abs(dl) + abs(dr))
            if not (o > bound or -o > bound):
                o = _orient_expansion(px, py, lx, ly, cx, cy, h)
            if o >= 0:  # apex at or counter-clockwise of L
                e = hop_i[row, 2]
                continue
            if top >= cap:
                return -1
            apex = hop_i[row, 4]
            stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = t, hop_i[row, 3], apex, L
            top += 1
            e = hop_i[row, 2]
            L, lx, ly, ldx, ldy = apex, cx, cy, cdx, cdy
    return nrec


@njit(cache=True)
def _candidates(ix, ws, nstart, nrec, n_static) -> int:
    """The sweep's candidates into ``ws.cand``: the edges near p's triangles (those through p,
    spokes, guards) and the original edges of every recorded piece, each once."""
    cand, mark = ws.cand, ws.mark
    ws.state[0] += 1
    stamp = ws.state[0]
    nc = 0
    for q in range(nstart):
        nc = _take(cand, nc, mark, stamp, ix.touch_off, ix.touch, ws.starts[q], n_static)
    for q in range(nrec):
        nc = _take(cand, nc, mark, stamp, ix.con_off, ix.con_seg, ws.rec[q, 0], n_static)
    return nc


_DEGENERATE = -(2 ** 62)  # _direct: this observer needs the sweep
_ROBUST = 1e-9  # relative distance from p to its triangle's edges for the direct path
_KEY_GAP = 1e-12  # pseudo-angle gaps below this are left to the sweep (reference merges <= 1e-13)
_ANGLE_GAP = 4e-12  # the same in radians, generously (pseudo-angle / angle lies in [1/2, 1])


@njit(cache=True)
def _point_on(px, py, x0, y0, x1, y1, vx, vy):
    """The point the reference emits on facing edge (x0, y0)-(x1, y1) at the change direction
    through vertex (vx, vy), when that vertex is not an endpoint of the edge: the vertex itself if
    it lies on the edge (the reference's snapping test), else the shadow point by the reference's
    formula; ``nan`` when an endpoint of the edge lies within _ANGLE_GAP of that direction (the
    reference might snap to it: left to the sweep). Scalars only, so it compiles inline."""
    if (orientation(x0, y0, x1, y1, vx, vy) == 0 and min(x0, x1) <= vx <= max(x0, x1)
            and min(y0, y1) <= vy <= max(y0, y1)):
        return vx, vy
    ax, ay = x0 - px, y0 - py
    bx, by = x1 - px, y1 - py
    rx, ry = vx - px, vy - py
    lim = _ANGLE_GAP * _ANGLE_GAP * (rx * rx + ry * ry)
    ca, cb = ax * ry - ay * rx, bx * ry - by * rx
    if ((ca * ca <= lim * (ax * ax + ay * ay) and ax * rx + ay * ry > 0.0)
            or (cb * cb <= lim * (bx * bx + by * by) and bx * rx + by * ry > 0.0)):
        return np.nan, np.nan
    sex, sey = bx - ax, by - ay
    u = (rx * ay - ry * ax) / (sex * ry - sey * rx)
    u = min(max(u, 0.0), 1.0)
    return x0 + u * sex, y0 + u * sey


@njit(cache=True)
def _direct(px, py, ix, segs, out, ws, nrec) -> int:
    """The ring from the expansion's wedges, for a generic observer in a static world.

    Consecutive wedges (counter-clockwise) that stop at pieces of the same facing edge are one
    visible run; where the run's edge changes, at the vertex shared by the two wedges, the
    reference emits the old edge's point and the new edge's point (one vertex when they are equal),
    computed here by the reference's own expressions (:func:`_point_on`), starting at the change
    of smallest pseudo-angle, with its duplicate rules. Returns ``_DEGENERATE`` when the reference
    might merge directions or snap to other points (changes or endpoints closer than _KEY_GAP in
    pseudo-angle, a change not at an endpoint of either edge, a piece without exactly one facing
    edge, a record overflow): the caller then runs the sweep.
    """
    rec, fw, iw = ws.rec, ws.fw, ws.iw
    if nrec <= 1:
        return _DEGENERATE
    # runs: (facing edge, first record); fw/iw rows are free scratch here
    run_f, run_r = iw[0], iw[1]
    nrun = 0
    for q in range(nrec):
        f = rec[q, 3]
        if f < 0:
            return _DEGENERATE
        if q > 0 and rec[q, 1] != rec[q - 1, 2]:
            return _DEGENERATE  # not contiguous (cannot happen for an interior observer)
        if nrun > 0 and run_f[nrun - 1] == f:
            continue
        if _rel_cross(px, py, segs, f) <= 0.0:
            return _DEGENERATE  # the reference's float test must agree that f faces p
        run_f[nrun] = f
        run_r[nrun] = q
        nrun += 1
    if rec[0, 1] != rec[nrec - 1, 2]:
        return _DEGENERATE
    if nrun > 1 and run_f[nrun - 1] == run_f[0]:
        run_r[0] = run_r[nrun - 1]  # the last run goes on into the first: one run, starting there
        nrun -= 1
    if nrun < 2:
        return _DEGENERATE
    # change k: from run k-1 to run k at the right vertex of run k's first record
    key, cvx, cvy = fw[4], fw[5], fw[6]
    kmin = 0
    for k in range(nrun):
        v = rec[run_r[k], 1]
        cvx[k], cvy[k] = ix.vxy[v, 0], ix.vxy[v, 1]
        key[k] = _pseudo_angle(cvx[k] - px, cvy[k] - py)
        if key[k] < key[kmin]:
            kmin = k
    for k in range(nrun):
        kn = k + 1 if k + 1 < nrun else 0
        gap = key[kn] - key[k]
        if gap < 0.0:
            gap += 4.0
        if gap <= _KEY_GAP:
            return _DEGENERATE
    if key[kmin] <= _KEY_GAP or key[kmin] + 4.0 - key[kmin - 1 if kmin > 0 else nrun - 1] \
            <= _KEY_GAP:
        return _DEGENERATE  # a change at angle 0: the reference's groups may straddle it
    cnt = 0
    for step in range(nrun):
        k = kmin + step
        if k >= nrun:
            k -= nrun
        vx, vy = cvx[k], cvy[k]
        fp = run_f[k - 1 if k > 0 else nrun - 1]
        fn = run_f[k]
        p0, p1, p2, p3 = segs[fp, 0], segs[fp, 1], segs[fp, 2], segs[fp, 3]
        n0, n1, n2, n3 = segs[fn, 0], segs[fn, 1], segs[fn, 2], segs[fn, 3]
        on_p = (vx == p0 and vy == p1) or (vx == p2 and vy == p3)
        on_n = (vx == n0 and vy == n1) or (vx == n2 and vy == n3)
        if not (on_p or on_n):
            return _DEGENERATE
        for e in range(2):
            if e == 0:
                x, y = (vx, vy) if on_p else _point_on(px, py, p0, p1, p2, p3, vx, vy)
            else:
                x, y = (vx, vy) if on_n else _point_on(px, py, n0, n1, n2, n3, vx, vy)
            if x != x:
                return _DEGENERATE
            cnt = _emit_vertex(out, cnt, x, y)
    return _ring_count(out, cnt)


@njit(cache=True)
def _robustly_inside(px, py, ix, t) -> bool:
    # p at least _ROBUST (relative) from the edges of triangle t: no edge passes closer
    for e in range(3):
        u, v = ix.tri[t, (e + 1) % 3], ix.tri[t, (e + 2) % 3]
        ux, uy = ix.vxy[u, 0], ix.vxy[u, 1]
        ex, ey = ix.vxy[v, 0] - ux, ix.vxy[v, 1] - uy
        c = ex * (py - uy) - ey * (px - ux)
        if c <= _ROBUST * (ex * ex + ey * ey + abs(ex * (px - ux)) + abs(ey * (py - uy))):
            return False
    return True


@njit(cache=True)
def _first_triangle(px, py, ix, h) -> int:
    i, j = _cell_of(ix, px, py)
    if i < 0:
        return -1
    c = j * ix.iparam[0] + i
    for q in range(ix.ctri_off[c], ix.ctri_off[c + 1]):
        t = ix.ctri[q]
        if _holds(px, py, ix, t, h):
            return t
    return -1


@njit(cache=True)
def index_visibility(px: float, py: float, ix: IndexArrays, segs: np.ndarray, n: int,
                     n_static: int, out: np.ndarray, ws: IndexWorkspace) -> int:
    """Visibility polygon of p into ``out``: the contract of ``visibility_kernel_ws``.

    ``segs[:n_static]`` must be the static edges the index was built from (the caller's copy,
    e.g. one slot's ``segs`` with its moving obstacles placed); ``segs[n_static:n]`` are moving
    edges. Returns the vertex count, ``0`` if p is not in the closure of the free space, or
    ``-k`` when ``out`` is too small. ``ws`` comes from :func:`index_workspace`.
    """
    if n_static != ix.iparam[2] or n < n_static:
        raise ValueError("index_visibility: n_static differs from the index's static edge count")
    if (ws.fw.shape[0] < 15 or ws.iw.shape[0] < 14 or min(ws.fw.shape[1], ws.iw.shape[1])
            < 2 * n + 1 or ws.cand.shape[0] < n_static):
        raise ValueError("workspace too small: use index_workspace(index, n, n_static)")
    nstart = _locate(px, py, ix, ws.starts, ws.ex)
    if nstart == 0:
        return 0  # outside the triangulated boundary: not in the free space
    nrec = -1
    if nstart > 0:
        t0 = ws.starts[0]
        nrec = _expand(px, py, ix, ws, nstart)
    else:
        t0 = _first_triangle(px, py, ix, ws.ex)
    if (nrec > 0 and n == n_static and nstart == 1 and ix.tri_free[t0] == 1
            and _robustly_inside(px, py, ix, t0)):
        k = _direct(px, py, ix, segs, out, ws, nrec)
        if k != _DEGENERATE:
            return k
    if nrec >= 0:
        nc = _candidates(ix, ws, nstart, nrec, n_static)
    else:  # a workspace list overflowed: every static edge is a candidate
        for i in range(n_static):
            ws.cand[i] = i
        nc = n_static
    sub = SweepSubset(ws.cand[:nc], ix.tri_wind[t0],
                      ix.tring[ix.tring_off[t0]:ix.tring_off[t0 + 1]], ix.rseg_off)
    return sweep_kernel(px, py, segs, n, n_static, out, ws.fw, ws.iw, sub)


# --- ray casts and nearest edges on the grid --------------------------------------------------------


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
def index_free(px: float, py: float, ix: IndexArrays, h: np.ndarray) -> bool:
    """Whether p lies in the static free space: in the closure of a free triangle (outside the
    grid: no). ``h`` is (16,) float64 scratch for the exact orientation test. Where p lies on an
    edge between a free and a solid triangle the answer may be either; it is then on a wall, at
    distance 0 from it (callers compare distances with a margin)."""
    t = _first_triangle(px, py, ix, h)
    return t >= 0 and ix.tri_free[t] == 1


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


# --- building ----------------------------------------------------------------------------------------


@njit(cache=True)
def _on_segment_exact(segs, s, vxy, cands, h):
    # candidate vertices strictly inside segment s (exactly collinear, between the endpoints)
    ax, ay, bx, by = segs[s, 0], segs[s, 1], segs[s, 2], segs[s, 3]
    keep = np.zeros(cands.shape[0], dtype=np.bool_)
    for q in range(cands.shape[0]):
        v = cands[q]
        x, y = vxy[v, 0], vxy[v, 1]
        if (x == ax and y == ay) or (x == bx and y == by):
            continue
        if not (min(ax, bx) <= x <= max(ax, bx) and min(ay, by) <= y <= max(ay, by)):
            continue
        if orient_exact(ax, ay, bx, by, x, y, h) == 0:
            keep[q] = True
    return keep


def _csr(rows: np.ndarray, cols: np.ndarray, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    off = np.zeros(n_rows + 1, dtype=np.int64)
    np.add.at(off, rows + 1, 1)
    return np.cumsum(off), np.ascontiguousarray(cols, dtype=np.int64)


def _unique_pairs(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if len(a) == 0:
        return a.astype(np.int64), b.astype(np.int64)
    p = np.unique(np.column_stack([a, b]).astype(np.int64), axis=0)
    return p[:, 0], p[:, 1]


@dataclass(frozen=True, eq=False)
class VisibilityIndex:
    """Prepared static geometry of one :class:`~walker.world.Environment` (see module notes).

    Build with :meth:`build`; pass :attr:`arrays` to the kernels. ``n_static`` is the number of
    static edges (``env.n_static_segs``) the index covers; ``n_triangles`` and ``n_cells`` describe
    its size.
    """

    arrays: IndexArrays
    n_static: int
    n_triangles: int
    n_cells: int
    cell_m: float

    @classmethod
    def build(cls, env: Environment, *, cell_m: float | None = None,
              delta_m: float | None = None) -> VisibilityIndex:
        """Triangulate and grid ``env``'s static edges.

        ``cell_m``: grid cell size (default: about one static edge per cell); ``delta_m``: the
        distance within which rings count as near a triangle (default ``1e-6 * max(1, extent /
        100)``; far rings are summed at the centroid, so it only needs to dwarf rounding).

        Raises ``ValueError`` if the static edges cross each other (Triangle would add points).
        """
        import triangle

        ns = int(env.n_static_segs)
        segs = np.ascontiguousarray(env.segs[:ns], dtype=np.float64)
        n_rings = int(env.n_static_rings)
        rseg_off = np.ascontiguousarray(env.ring_off[:n_rings + 1], dtype=np.int64)
        seg_ring = np.repeat(np.arange(n_rings), np.diff(rseg_off))
        pts = np.vstack([segs[:, :2], segs[:, 2:]])
        vxy, inv = np.unique(pts, axis=0, return_inverse=True)
        vxy = np.ascontiguousarray(vxy)
        inv = inv.ravel()
        sa, sb = inv[:ns], inv[ns:]
        x0, y0 = vxy.min(axis=0)
        x1, y1 = vxy.max(axis=0)
        extent = float(max(x1 - x0, y1 - y0, 1e-9))
        delta = float(delta_m) if delta_m is not None else 1e-6 * max(1.0, extent / 100.0)
        margin = 1e-9 * max(1.0, extent)

        # 1. constraint pieces: every static edge split at the vertices lying exactly on it
        h = np.empty(16)
        vtree = shapely.STRtree(shapely.points(vxy))
        lines = shapely.linestrings(segs.reshape(-1, 2, 2))
        seg_idx, v_idx = vtree.query(lines)
        o = np.lexsort((v_idx, seg_idx))
        seg_idx, v_idx = seg_idx[o], v_idx[o]
        piece_u, piece_v, piece_s = [], [], []
        by_seg = np.split(v_idx, np.searchsorted(seg_idx, np.arange(1, ns)))
        for s in range(ns):
            cands = np.asarray(by_seg[s], dtype=np.int64)
            inner = cands[_on_segment_exact(segs, s, vxy, cands, h)] if len(cands) else cands
            chain = [sa[s], sb[s]]
            if len(inner):
                a, e = segs[s, :2], segs[s, 2:] - segs[s, :2]
                tt = (vxy[inner] - a) @ e / float(e @ e)
                chain = [sa[s], *inner[np.argsort(tt)].tolist(), sb[s]]
            for u, v in zip(chain[:-1], chain[1:], strict=True):
                piece_u.append(min(u, v))
                piece_v.append(max(u, v))
                piece_s.append(s)
        piece_u, piece_v = np.array(piece_u, np.int64), np.array(piece_v, np.int64)
        piece_s = np.array(piece_s, np.int64)
        nv = len(vxy)
        pkey = piece_u * nv + piece_v
        ukey, pinv = np.unique(pkey, return_inverse=True)
        con_off, con_seg = _csr(pinv.ravel(), piece_s, len(ukey))
        edges = np.column_stack([ukey // nv, ukey % nv])

        # 2. constrained Delaunay triangulation (no Steiner points allowed)
        res = triangle.triangulate({"vertices": vxy, "segments": edges}, "pnQ")
        if len(res["vertices"]) != nv or not np.array_equal(res["vertices"], vxy):
            raise ValueError("static edges cross each other: the triangulation needed new points")
        tri = np.ascontiguousarray(res["triangles"], dtype=np.int64)
        nbr = np.ascontiguousarray(res["neighbors"], dtype=np.int64)
        t_xy = vxy[tri]
        area2 = ((t_xy[:, 1, 0] - t_xy[:, 0, 0]) * (t_xy[:, 2, 1] - t_xy[:, 0, 1])
                 - (t_xy[:, 1, 1] - t_xy[:, 0, 1]) * (t_xy[:, 2, 0] - t_xy[:, 0, 0]))
        if np.any(area2 <= 0):
            raise ValueError("triangulation returned a triangle that is not counter-clockwise")
        nt = len(tri)
        nbe = np.zeros((nt, 3), dtype=np.int64)
        for j in range(3):
            has = nbr[:, j] >= 0
            t2 = nbr[has, j]
            mine = tri[has]
            for z in range(3):  # the neighbour's vertex that is not on the shared edge
                off = (tri[t2, z] != mine[:, (j + 1) % 3]) & (tri[t2, z] != mine[:, (j + 2) % 3])
                nbe[np.flatnonzero(has)[off], j] = z
        con = np.full((nt, 3), -1, dtype=np.int64)
        for j in range(3):
            u, v = tri[:, (j + 1) % 3], tri[:, (j + 2) % 3]
            k = np.minimum(u, v) * nv + np.maximum(u, v)
            pos = np.clip(np.searchsorted(ukey, k), 0, len(ukey) - 1)
            hit = ukey[pos] == k
            con[hit, j] = pos[hit]

        safe = np.maximum(nbr, 0)
        apex = tri[safe, nbe]
        # the original edge of each constraint piece that has triangle t on its free (left) side
        fseg = np.full((nt, 3), -1, dtype=np.int64)
        for j in range(3):
            rows = np.flatnonzero(con[:, j] >= 0)
            u, w = tri[rows, (j + 1) % 3], tri[rows, (j + 2) % 3]  # CCW in t: t on the left
            for r, c, a, b in zip(rows, con[rows, j], u, w, strict=True):
                for sgi in con_seg[con_off[c]:con_off[c + 1]]:
                    d = segs[sgi, 2:] - segs[sgi, :2]
                    if float(d @ (vxy[b] - vxy[a])) > 0.0:  # same direction as t's edge a -> b
                        fseg[r, j] = sgi if fseg[r, j] == -1 else -2
        hop_i = np.column_stack([con.ravel(), nbr.ravel(), ((nbe + 1) % 3).ravel(),
                                 ((nbe + 2) % 3).ravel(), apex.ravel(),
                                 fseg.ravel()]).astype(np.int64)
        hop_f = np.ascontiguousarray(vxy[apex.ravel()])

        # 3. rings and edges near each triangle; winding of the others at the centroid
        polys = shapely.polygons(t_xy)
        ti, si = shapely.STRtree(lines).query(polys, predicate="dwithin", distance=delta)
        touch_off, touch = _csr(ti.astype(np.int64), si.astype(np.int64), nt)
        rt, rr = _unique_pairs(ti, seg_ring[si])
        tring_off, tring = _csr(rt, rr, nt)
        rings = [shapely.Polygon(env.ring_xy[env.ring_off[r]:env.ring_off[r + 1]])
                 for r in range(n_rings)]
        cen = shapely.points(t_xy.mean(axis=1))
        ct, cr = shapely.STRtree(rings).query(cen, predicate="within")
        near_keys = rt * n_rings + rr
        far = ~np.isin(ct.astype(np.int64) * n_rings + cr, near_keys)
        tri_wind = np.zeros(nt, dtype=np.int64)
        np.add.at(tri_wind, ct[far], np.where(cr[far] == 0, 1, -1))
        total = np.zeros(nt, dtype=np.int64)
        np.add.at(total, ct, np.where(cr == 0, 1, -1))
        tri_free = (total == 1).astype(np.int64)

        # 4. the grid: triangles and edges per cell (within margin)
        if cell_m is None:
            cell_m = math.sqrt((x1 - x0 + 2 * margin) * (y1 - y0 + 2 * margin) / max(ns, 1))
        cell_m = float(cell_m)
        gx0, gy0 = x0 - 4 * margin, y0 - 4 * margin
        nx = max(1, math.ceil((x1 - gx0 + 4 * margin) / cell_m))
        ny = max(1, math.ceil((y1 - gy0 + 4 * margin) / cell_m))
        ii, jj = np.meshgrid(np.arange(nx), np.arange(ny))
        ii, jj = ii.ravel(), jj.ravel()
        cells = shapely.box(gx0 + ii * cell_m - margin, gy0 + jj * cell_m - margin,
                            gx0 + (ii + 1) * cell_m + margin, gy0 + (jj + 1) * cell_m + margin)
        cid = jj * nx + ii
        qc, qt = shapely.STRtree(polys).query(cells, predicate="intersects")
        ctri_off, ctri = _csr(cid[qc].astype(np.int64), qt.astype(np.int64), nx * ny)
        qc, qs = shapely.STRtree(lines).query(cells, predicate="intersects")
        cseg_off, cseg = _csr(cid[qc].astype(np.int64), qs.astype(np.int64), nx * ny)

        arrays = IndexArrays(
            vxy=vxy, tri=tri, nbr=nbr, con=con,
            hop_i=hop_i, hop_f=hop_f, con_off=con_off, con_seg=con_seg,
            tri_wind=tri_wind, tri_free=tri_free, tring_off=tring_off, tring=tring, rseg_off=rseg_off,
            touch_off=touch_off, touch=touch,
            fparam=np.array([gx0, gy0, cell_m, 4 * margin]),
            iparam=np.array([nx, ny, ns], dtype=np.int64),
            ctri_off=ctri_off, ctri=ctri, cseg_off=cseg_off, cseg=cseg)
        return cls(arrays=arrays, n_static=ns, n_triangles=nt, n_cells=nx * ny, cell_m=cell_m)

    def workspace(self, n: int | None = None, *, max_crossings: int | None = None
                  ) -> IndexWorkspace:
        """Scratch for :func:`index_visibility` with up to ``n`` edges (see :func:`index_workspace`)."""
        return index_workspace(self, self.n_static if n is None else n,
                               max_crossings=max_crossings)

    def visibility_polygon(self, env: Environment, point: ArrayLike, *,
                           segs: np.ndarray | None = None, n: int | None = None) -> np.ndarray:
        """The ring of :func:`index_visibility` at ``point`` as an (N, 2) array (Python helper).

        ``segs`` / ``n`` default to ``env.segs`` with its moving obstacles where they start.
        Raises ``ValueError`` if the point is not in the free space.
        """
        segs = env.segs if segs is None else segs
        n = env.n_segs if n is None else int(n)
        px, py = (float(v) for v in np.asarray(point, dtype=np.float64))
        ws = self.workspace(n)
        out = np.empty((4 * n + 8, 2))
        k = index_visibility(px, py, self.arrays, np.ascontiguousarray(segs), n, self.n_static,
                             out, ws)
        if k < 0:
            out = np.empty((-k, 2))
            k = index_visibility(px, py, self.arrays, np.ascontiguousarray(segs), n,
                                 self.n_static, out, ws)
        if k == 0:
            raise ValueError(f"point ({px!r}, {py!r}) is not in the free space")
        return out[:k].copy()


_INDEXES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def index_for(env: Environment) -> VisibilityIndex:
    """The :class:`VisibilityIndex` of ``env``, built on first use and kept while ``env`` lives.

    Environments are immutable, so one index serves every controller, reset policy and slot that
    uses ``env`` (each slot's ``segs`` shares its static part).
    """
    index = _INDEXES.get(env)
    if index is None:
        index = VisibilityIndex.build(env)
        _INDEXES[env] = index
    return index


def index_workspace(index: VisibilityIndex, n: int, n_static: int | None = None, *,
                    max_crossings: int | None = None) -> IndexWorkspace:
    """Scratch for :func:`index_visibility` over ``segs[:n]`` (allocate once, reuse).

    Point capacity ``2 n + max_crossings + 1``; the default ``max_crossings`` is the reference's
    worst case ``(n - n_static) n`` (each moving edge crossing every edge), which is what
    :func:`walker.geometry.visibility.visibility_workspace` allocates. A smaller value saves memory on big
    worlds; a query that needs more raises ``ValueError`` like the reference.
    """
    ns = index.n_static if n_static is None else int(n_static)
    if ns != index.n_static:
        raise ValueError(f"n_static {ns} differs from the index's {index.n_static}")
    n = int(n)
    if max_crossings is None:
        max_crossings = max(n - ns, 0) * n
    p = 2 * n + int(max_crossings) + 1
    return IndexWorkspace(
        fw=np.empty((15, p)), iw=np.empty((14, p), dtype=np.int64),
        cand=np.empty(max(ns, 1), dtype=np.int64), mark=np.zeros(max(ns, 1), dtype=np.int64),
        stack=np.empty((_STACK_PER_TRI * index.n_triangles + 64, 4), dtype=np.int64),
        rec=np.empty((_STACK_PER_TRI * index.n_triangles + 64, 4), dtype=np.int64),
        starts=np.empty(_MAX_STARTS, dtype=np.int64), state=np.zeros(1, dtype=np.int64),
        ex=np.empty(16))


# --- the engine's switch: the index on big worlds, the plain sweeps on small ones -----------------


class EngineIndex(NamedTuple):
    """What the engine's kernels take for one environment (see :func:`engine_index`).

    ``use``: ``True`` to query through the index (the environment has at least
    :data:`~walker.defaults.INDEX_MIN_STATIC_EDGES` static edges), ``None`` for the plain
    sweeps. ``None`` rather than ``False``: a kernel's ``if use is not None`` on a None-typed
    argument is pruned by numba at compile time, so small worlds never compile the index's
    kernels (``False`` also selects the sweeps, but compiles both branches). ``arrays`` / ``ws``:
    the index's arrays and a visibility workspace, or those of a placeholder that is never
    queried (the compiled kernels need arrays of the right types either way).
    """

    use: bool | None
    arrays: IndexArrays
    ws: IndexWorkspace


@functools.cache
def _placeholder() -> VisibilityIndex:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    return VisibilityIndex.build(Environment(EnvironmentSpec(boundary=square)))


def engine_index(env: Environment, n: int | None = None, *, use: bool | None = None,
                 workspace: bool = False) -> EngineIndex:
    """The index switch of ``env`` for the engine's kernels.

    ``workspace``: allocate a visibility workspace for ``n`` edges (default ``env.n_segs``:
    moving obstacles and other users included); ray casts and nearest edges need none. ``use``
    overrides the size rule (tests force the index on small worlds). Small worlds get
    ``use=None`` (see :class:`EngineIndex`) and the placeholder and never build a triangulation,
    so their queries run today's sweeps unchanged.
    """
    if use is None:
        use = env.n_static_segs >= INDEX_MIN_STATIC_EDGES
    if not use:
        return EngineIndex(None, _placeholder().arrays, _placeholder_workspace())
    index = index_for(env)
    ws = index.workspace(env.n_segs if n is None else n) if workspace else _placeholder_workspace()
    return EngineIndex(True, index.arrays, ws)


@functools.cache
def _placeholder_workspace() -> IndexWorkspace:
    return _placeholder().workspace(4)


@njit(cache=True)
def engine_visibility(px: float, py: float, use: bool, ix: IndexArrays, ws: IndexWorkspace,
                      segs: np.ndarray, n: int, n_static: int, out: np.ndarray, fw: np.ndarray,
                      iw: np.ndarray) -> int:
    """:func:`index_visibility` if ``use``, else :func:`~walker.geometry.visibility.visibility_kernel_ws`
    (``fw`` / ``iw`` its workspace); the same contract and ring either way. ``use``: ``True``,
    or ``None`` / ``False`` for the sweep (:class:`EngineIndex`: ``None`` compiles only the
    sweep)."""
    if use is not None and use:  # pruned at compile time when use is None
        return index_visibility(px, py, ix, segs, n, n_static, out, ws)
    return visibility_kernel_ws(px, py, segs, n, n_static, out, fw, iw)


@njit(cache=True)
def engine_ray_cast(ox: float, oy: float, dx: float, dy: float, use: bool, ix: IndexArrays,
                    segs: np.ndarray, n: int) -> float:
    """:func:`index_ray_cast` if ``use``, else :func:`walker.geometry.ray_cast` (equal values;
    ``use`` as in :func:`engine_visibility`)."""
    if use is not None and use:  # pruned at compile time when use is None
        return index_ray_cast(ox, oy, dx, dy, ix, segs, n)
    return ray_cast(ox, oy, dx, dy, segs, n)


@njit(cache=True)
def engine_nearest_object(px: float, py: float, use: bool, ix: IndexArrays, segs: np.ndarray,
                          seg_obj: np.ndarray, n: int):
    """:func:`index_nearest_object` if ``use``, else :func:`walker.geometry.nearest_object`
    (``use`` as in :func:`engine_visibility`)."""
    if use is not None and use:  # pruned at compile time when use is None
        return index_nearest_object(px, py, ix, segs, seg_obj, n)
    return nearest_object(px, py, segs, seg_obj, n)
