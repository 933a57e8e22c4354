"""The arrays of a visibility index and the scratch of one query, as the compiled kernels take them.

Both are NamedTuples of numpy arrays (numba passes them as one argument);
:mod:`walker.geometry.visindex.build` makes them
(:meth:`~walker.geometry.visindex.build.VisibilityIndex.build`,
:func:`~walker.geometry.visindex.build.index_workspace`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["IndexArrays", "IndexWorkspace"]


class IndexArrays(NamedTuple):
    """The prepared arrays of a :class:`~walker.geometry.visindex.build.VisibilityIndex` (passed to
    the kernels as one tuple).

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
    """Caller-owned scratch of :func:`~walker.geometry.visindex.expansion.index_visibility` (see
    :func:`~walker.geometry.visindex.build.index_workspace`)."""

    fw: np.ndarray  # (15, P) float64, rows as in walker.geometry.visibility
    iw: np.ndarray  # (14, P) int64: the reference's 13 rows and the points' ranks
    cand: np.ndarray  # (n_static,) candidate edges of one query
    mark: np.ndarray  # (n_static,) stamp of the query that took each edge
    stack: np.ndarray  # (S, 4) expansion stack: triangle, edge, right and left vertex
    rec: np.ndarray  # (S, 4) wedges that reached a static edge: piece, right / left vertex, edge
    starts: np.ndarray  # (_MAX_STARTS,) triangles whose closure holds p
    state: np.ndarray  # (1,) int64: query stamp of ``mark``
    ex: np.ndarray  # (16,) float64 exact-arithmetic scratch
