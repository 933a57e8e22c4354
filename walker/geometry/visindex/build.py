"""Building a visibility index: what :class:`VisibilityIndex` prepares once per environment.

1. *Constraint pieces.* The static edges, split at every vertex lying exactly on them
   (T-junctions, flush obstacles; collinear overlaps become one shared piece, tested with the
   exact :func:`~walker.geometry.visindex.exact.orient_exact`).
2. *Constrained triangulation.* The pieces are the constraints of a constrained Delaunay
   triangulation of the boundary's interior (obstacle interiors included) made by Shewchuk's
   Triangle (the ``triangle`` package; J. R. Shewchuk, "Triangle: engineering a 2D quality mesh
   generator and Delaunay triangulator", 1996, doi:10.1007/BFb0014497), without Steiner points.
   Each triangle edge records what the expansion needs when a wedge reaches it (the
   ``hop_*`` rows of :class:`~walker.geometry.visindex.arrays.IndexArrays`).
3. *Near rings.* The rings (boundary, obstacles) and static edges within ``delta`` of each
   triangle; the winding number of all other rings is precomputed at the triangle's centroid
   (``tri_wind``), as is whether the triangle is free space.
4. *The grid* of cells holding the triangles and static edges that come within a small margin of
   them (point location, :mod:`walker.geometry.visindex.grid`).

:func:`index_for` keeps one index per environment; :func:`index_workspace` sizes a query's
scratch.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
import shapely
from numba import njit
from numpy.typing import ArrayLike

from walker.geometry.visindex.arrays import IndexArrays, IndexWorkspace
from walker.geometry.visindex.exact import orient_exact
from walker.geometry.visindex.expansion import index_visibility
from walker.world import Environment

__all__ = ["VisibilityIndex", "index_for", "index_workspace"]

_STACK_PER_TRI = 4  # expansion stack rows per triangle before falling back to all edges
_MAX_STARTS = 512  # triangles around p (a vertex of high degree) before falling back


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
