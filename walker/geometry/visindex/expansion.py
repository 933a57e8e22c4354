"""Visibility polygons through the index (:func:`index_visibility`), equal to the full sweep's.

Visibility algorithm
--------------------
1. *Constrained triangulation* (built once, :mod:`walker.geometry.visindex.build`): the static
   edges, split where vertices lie on them, constrain a triangulation of the boundary's interior.
2. *Triangular expansion* (query; Bungiu, Hemmer, Hershberger, Huang & Kröller, "Efficient
   computation of visibility polygons", EuroCG 2014, doi:10.48550/arXiv.1403.3905). From every
   triangle whose closure contains p, open view wedges bounded by rays through triangulation
   vertices are pushed through the non-constraint edges, split at the apex of each triangle
   entered; a wedge that reaches a constraint edge stops there and the original edges of that
   piece become *candidates*. All decisions are orientation signs of (p, vertex, vertex),
   evaluated exactly (:mod:`walker.geometry.visindex.exact`), so the candidate set is exactly the
   set of static edges that some open set of rays from p reaches without crossing a static edge,
   plus the edges near p's triangles (those through p). The work is proportional to the number
   of triangles the visible region crosses, not to the size of the world.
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
"""

from __future__ import annotations

import numpy as np
from numba import njit

from walker.geometry import orientation
from walker.geometry.visibility import (
    SweepSubset,
    _pseudo_angle,
    _rel_cross,
    sweep_kernel,
)
from walker.geometry.visindex.arrays import IndexArrays, IndexWorkspace
from walker.geometry.visindex.exact import _CCW_ERR_A, _orient_expansion, _orient_v
from walker.geometry.visindex.grid import _cell_of

__all__ = ["index_visibility", "index_free"]


@njit(cache=True, inline="always")
def _holds(px, py, vxy, tri, t, h) -> bool:
    # the closure of triangle t holds p (exactly); vxy, tri: the index's (taken out of the
    # IndexArrays once by the caller, not per triangle)
    for e in range(3):
        if _orient_v(px, py, vxy, tri[t, (e + 1) % 3], tri[t, (e + 2) % 3], h) < 0:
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
    vxy, tri = ix.vxy, ix.tri
    for q in range(ix.ctri_off[c], ix.ctri_off[c + 1]):
        t = ix.ctri[q]
        if _holds(px, py, vxy, tri, t, h):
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
    cap = out.shape[0]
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
    vxy, tri = ix.vxy, ix.tri
    for q in range(ix.ctri_off[c], ix.ctri_off[c + 1]):
        t = ix.ctri[q]
        if _holds(px, py, vxy, tri, t, h):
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


@njit(cache=True)
def index_free(px: float, py: float, ix: IndexArrays, h: np.ndarray) -> bool:
    """Whether p lies in the static free space: in the closure of a free triangle (outside the
    grid: no). ``h`` is (16,) float64 scratch for the exact orientation test. Where p lies on an
    edge between a free and a solid triangle the answer may be either; it is then on a wall, at
    distance 0 from it (callers compare distances with a margin)."""
    t = _first_triangle(px, py, ix, h)
    return t >= 0 and ix.tri_free[t] == 1
