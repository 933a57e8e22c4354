"""The scaling rows of ``walker bench``: queries and Vis-Poly frames against the size of the world.

Generated worlds (:mod:`walker.files.bigworlds`: office floors and city blocks of an exact static
edge count) are measured with the plain kernels (the angular sweep over every edge,
:func:`walker.geometry.ray_cast`) and with :mod:`walker.geometry.visindex` side by side: µs per
visibility polygon and per ray cast at random legal observers, each kernel called from a compiled
loop with reused scratch (docs/visindex.md#speed). Vis-Poly's frames/s are measured on worlds whose
virtual environment is a generated city block and whose physical room is Exp 1's, with the
engine's own switch (:func:`walker.geometry.visindex.engine_index`).

Timing is measured here, never asserted in tests. Every figure is the median of ``repeats`` runs
in this one process (one core), after a warm-up that compiles the kernels.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from walker.files.bigworlds import KINDS, big_environment, world_yaml
from walker.geometry import is_legal, nearest_object, ray_cast
from walker.geometry.visibility import max_vertices, visibility_kernel_ws, visibility_workspace
from walker.geometry.visindex import (
    VisibilityIndex,
    index_nearest_object,
    index_ray_cast,
    index_visibility,
)
from walker.world import Environment, World

__all__ = ["SCALING_EDGES", "FRAMES_EDGES", "QueryTiming", "bench_queries", "scaling_world",
           "plot_scaling"]

SCALING_EDGES = (20, 200, 2000, 10000, 20000)
"""Static edge counts of the generated worlds of the scaling rows."""

FRAMES_EDGES = (200, 2000, 10000, 20000)
"""Edge counts of the generated virtual city blocks of the Vis-Poly frames/s rows."""


@njit  # not cached: numba's cache would not notice changes in the kernels it inlines
def sweep_loop(pts, segs, n, ns, out, fw, iw) -> int:
    total = 0
    for q in range(pts.shape[0]):
        total += visibility_kernel_ws(pts[q, 0], pts[q, 1], segs, n, ns, out, fw, iw)
    return total


@njit
def index_loop(pts, ix, segs, n, ns, out, ws) -> int:
    total = 0
    for q in range(pts.shape[0]):
        total += index_visibility(pts[q, 0], pts[q, 1], ix, segs, n, ns, out, ws)
    return total


@njit
def ray_loop(pts, dirs, segs, n) -> float:
    total = 0.0
    for q in range(pts.shape[0]):
        total += ray_cast(pts[q, 0], pts[q, 1], dirs[q, 0], dirs[q, 1], segs, n)
    return total


@njit
def index_ray_loop(pts, dirs, ix, segs, n) -> float:
    total = 0.0
    for q in range(pts.shape[0]):
        total += index_ray_cast(pts[q, 0], pts[q, 1], dirs[q, 0], dirs[q, 1], ix, segs, n)
    return total


@njit
def near_loop(pts, segs, seg_obj, n) -> float:
    total = 0.0
    for q in range(pts.shape[0]):
        total += nearest_object(pts[q, 0], pts[q, 1], segs, seg_obj, n)[2]
    return total


@njit
def index_near_loop(pts, ix, segs, seg_obj, n) -> float:
    total = 0.0
    for q in range(pts.shape[0]):
        total += index_nearest_object(pts[q, 0], pts[q, 1], ix, segs, seg_obj, n)[2]
    return total


def legal_points(env: Environment, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` uniform random points of ``env``'s free space (rejection sampling)."""
    x0, y0, x1, y1 = env.bounds
    pts = []
    while len(pts) < count:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if is_legal(x, y, env.ring_xy, env.ring_off, env.n_rings):
            pts.append((x, y))
    return np.array(pts)


def _time(fn, args, count: int, repeats: int, stat: Callable = statistics.median) -> float:
    fn(*args)  # compile and warm the caches
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn(*args)
        runs.append((time.perf_counter() - t) / count * 1e6)
    return stat(runs)


@dataclass(frozen=True, slots=True)
class QueryTiming:
    """µs per query of one generated world, old kernels and index side by side."""

    kind: str
    edges: int
    triangles: int
    build_s: float
    ring_vertices: float
    sweep_us: float
    index_us: float
    ray_us: float
    index_ray_us: float
    near_us: float = float("nan")
    """µs per nearest-edge query by every edge (``nearest=True`` only)."""
    index_near_us: float = float("nan")
    """µs per nearest-edge query through the index (``nearest=True`` only)."""


def bench_queries(kind: str, edges: int, *, queries: int = 2000, repeats: int = 5,
                  seed: int = 1, stat: Callable = statistics.median,
                  nearest: bool = False) -> QueryTiming:
    """Time both visibility kernels and both ray casts (and with ``nearest`` both nearest-edge
    queries) on ``big_environment(kind, edges, seed)``; ``stat`` over the repeats.

    The sweep costs milliseconds on the biggest worlds, so it (and the plain ray cast) is timed
    on fewer observers (about ``4e5 / edges``, at least 20).
    """
    env = Environment(big_environment(kind, edges, seed=seed))
    rng = np.random.default_rng(seed)
    n = ns = env.n_static_segs
    t = time.perf_counter()
    index = VisibilityIndex.build(env)
    build_s = time.perf_counter() - t
    pts = legal_points(env, queries, rng)
    th = rng.uniform(0.0, 2.0 * np.pi, queries)
    dirs = np.column_stack([np.cos(th), np.sin(th)])
    out = np.empty((max_vertices(n, ns), 2))
    fw, iw = visibility_workspace(n, ns)
    ws = index.workspace(n)
    segs = np.ascontiguousarray(env.segs)
    few = max(20, min(queries, int(4e5 / n)))
    many = min(queries, few * 20)
    verts = [index.visibility_polygon(env, p).shape[0] for p in pts[:200]]
    ix = index.arrays
    near = {}
    if nearest:
        near = {"near_us": _time(near_loop, (pts[:many], segs, env.seg_obj, n), many, repeats,
                                 stat),
                "index_near_us": _time(index_near_loop, (pts, ix, segs, env.seg_obj, n),
                                       queries, repeats, stat)}
    return QueryTiming(
        kind=kind, edges=n, triangles=index.n_triangles, build_s=build_s,
        ring_vertices=float(np.mean(verts)),
        sweep_us=_time(sweep_loop, (pts[:few], segs, n, ns, out, fw, iw), len(pts[:few]),
                       repeats, stat),
        index_us=_time(index_loop, (pts, ix, segs, n, ns, out, ws), queries, repeats, stat),
        ray_us=_time(ray_loop, (pts[:many], dirs[:many], segs, n), many, repeats, stat),
        index_ray_us=_time(index_ray_loop, (pts, dirs, ix, segs, n), queries, repeats, stat),
        **near,
    )


def scaling_world(edges: int, physical: Environment, *, kind: str = "city", seed: int = 1) -> World:
    """A world whose virtual environment is a generated city block (or office floor) of ``edges``
    static edges and whose physical room is ``physical``'s geometry (the default path model and
    user). City blocks by default: the default waypoint paths (a free 1 m corridor, 0.7 m
    clearance) get stuck in the small rooms of office floors, whose doors are 1 m wide."""
    from walker.files.worldfile import loads_world

    text = world_yaml(big_environment(kind, edges, seed=seed), physical.spec,
                      name=f"{kind}-{edges}")
    return loads_world(text, source=f"<generated {kind}, {edges} edges>")


def plot_scaling(timings: Sequence[QueryTiming], frames: Sequence[tuple[int, float]],
                 path: str | Path) -> Path:
    """Log-log plot: µs per query (sweep vs index, ray casts) and Vis-Poly frames/s vs edges."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    marks = {"office": "o", "city": "s"}
    for kind in KINDS:
        rs = [r for r in timings if r.kind == kind]
        if not rs:
            continue
        e = [r.edges for r in rs]
        m = marks[kind]
        ax.plot(e, [r.sweep_us for r in rs], m + "--", c="tab:red",
                label=f"visibility, sweep (old), {kind}")
        ax.plot(e, [r.index_us for r in rs], m + "-", c="tab:blue",
                label=f"visibility, index (new), {kind}")
        ax.plot(e, [r.ray_us for r in rs], m + ":", c="tab:orange", label=f"ray cast, old, {kind}")
        ax.plot(e, [r.index_ray_us for r in rs], m + "-.", c="tab:green",
                label=f"ray cast, index, {kind}")
    ax.axhline(10.0, c="0.5", lw=0.8)
    ax.text(min((r.edges for r in timings), default=20), 11.5, "10 µs", color="0.4")
    ax.set_ylabel("µs per query (one core, compiled)")
    ax.set_title("exact queries on generated worlds")
    if frames:
        bx.plot([e for e, _ in frames], [f for _, f in frames], "o-", c="tab:blue",
                label="Vis-Poly, virtual city block, Exp 1 physical room")
        bx.axhline(50_000, c="0.5", lw=0.8)
        bx.text(frames[0][0], 53_000, "50,000 frames/s", color="0.4")
    bx.set_ylabel("frames/s (batched, one core)")
    bx.set_title("Vis-Poly frames/s against the size of the virtual world")
    for a in (ax, bx):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("static edges")
        a.grid(True, which="both", lw=0.3)
        a.legend(fontsize=7)
    fig.suptitle("walker bench --rows scaling: the angular sweep vs walker.geometry.visindex")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
