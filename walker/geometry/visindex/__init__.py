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

The package re-exports the names of its modules, each of which states its part of the method:

:mod:`walker.geometry.visindex.build`
    preparing an environment: the constrained triangulation of its static edges, the rings near
    each triangle, the grid (:class:`VisibilityIndex`, :func:`index_for`,
    :func:`index_workspace`).
:mod:`walker.geometry.visindex.expansion`
    visibility queries: point location, triangular expansion, the direct emission of generic
    observers and the exact sweep over the candidates, with the exactness argument
    (:func:`index_visibility`, :func:`index_free`).
:mod:`walker.geometry.visindex.grid`
    ray casts and nearest edges on the grid.
:mod:`walker.geometry.visindex.exact`
    the exact orientation predicate (:func:`orient_exact`).
:mod:`walker.geometry.visindex.arrays`
    the index's arrays and a query's scratch, as the kernels take them (:class:`IndexArrays`,
    :class:`IndexWorkspace`).

This module itself holds the engine's switch (:class:`EngineIndex`, :func:`engine_index` and the
``engine_*`` kernels): the index on big worlds, the plain sweeps on small ones.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.defaults import INDEX_MIN_STATIC_EDGES
from walker.geometry import nearest_object, ray_cast
from walker.geometry.visibility import visibility_kernel_ws
from walker.geometry.visindex.arrays import IndexArrays, IndexWorkspace
from walker.geometry.visindex.build import VisibilityIndex, index_for, index_workspace
from walker.geometry.visindex.exact import orient_exact
from walker.geometry.visindex.expansion import index_free, index_visibility
from walker.geometry.visindex.grid import index_clearance, index_nearest_object, index_ray_cast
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
