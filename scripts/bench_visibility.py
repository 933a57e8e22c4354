"""Time walker.geometry.visibility on the paper's Exp-1 physical and Exp-2 virtual rooms.

Also an Exp-4-like room with four moving obstacles (crossings are critical directions).

Prints the median over repeats of µs per query, for the public function and for the kernel called
from a numba loop with a reused workspace. Observers are random legal points (seeded).

    python scripts/bench_visibility.py [--queries 2000] [--repeats 7] [--seed 1]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from numba import njit

from walker.geometry import is_legal
from walker.geometry.visibility import (
    max_vertices,
    visibility_kernel_ws,
    visibility_polygon,
    visibility_workspace,
)
from walker.types import EnvironmentSpec, MovingObstacleSpec, frozen_array
from walker.world import Environment

# paper supplementary tables (williams2021 tex, "Experiment 1/2")
EXP1_PHYSICAL = ([(-6, -6), (6, -6), (6, 6), (-6, 6)], [
    [(-4, -4), (-1, -4), (-1, -1), (-4, -1)], [(1, -4), (4, -4), (4, -1), (1, -1)],
    [(1, 1), (4, 1), (4, 4), (1, 4)], [(-4, 1), (-1, 1), (-1, 4), (-4, 4)]])
EXP2_VIRTUAL = ([(10, -10), (10, 10), (-10, 10), (-10, -10)], [
    [(-4.5, -4.5), (-2.5, -4.5), (-3.5, -2.5)], [(0, 2), (2, 1), (1, -2), (-1, -2), (-2, 1)],
    [(-2, 4), (2, 4), (2, 5), (-2, 5)],
    [(-8.5, 8.5), (-8.5, 2.5), (-6.5, 2.5), (-7, 7), (-2.5, 6.5), (-2.5, 8.5)],
    [(-8, -1), (-8, -2), (-7, -2), (-7, -1)], [(-7, -3), (-7, -4), (-6, -4), (-6, -3)],
    [(-9, -5), (-9, -7), (-8, -7), (-8, -5)], [(-6, -9), (-3, -7), (-3, -6), (-7, -8)],
    [(3, -4), (3, -8), (7, -8), (7, -4)], [(5, 9), (4, 8), (8, 4), (8, 8)]])


def _ccw(ring) -> np.ndarray:
    a = np.asarray(ring, dtype=np.float64)
    x, y = a[:, 0], a[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return frozen_array(a if area2 > 0 else a[::-1])


# Exp-4-like: empty 10 x 10 room, four 8-gons (r = 0.5 m); two overlap, one crosses a wall
EXP4_VIRTUAL = ([(-5, -5), (5, -5), (5, 5), (-5, 5)], [])
EXP4_MOVING = [(-1.0, 0.0), (-0.4, 0.3), (4.8, 2.0), (2.0, -3.0)]


def make_env(table, moving=()) -> Environment:
    boundary, obstacles = table
    mov = tuple(MovingObstacleSpec(radius_m=0.5, sides=8, trajectory=frozen_array([c]))
                for c in moving)
    return Environment(EnvironmentSpec(boundary=_ccw(boundary),
                                       obstacles=tuple(_ccw(o) for o in obstacles),
                                       moving_obstacles=mov))


def legal_points(env: Environment, count: int, rng: np.random.Generator) -> np.ndarray:
    x0, y0, x1, y1 = env.bounds
    pts = []
    while len(pts) < count:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if is_legal(x, y, env.ring_xy, env.ring_off, env.n_rings):
            pts.append((x, y))
    return np.array(pts)


@njit  # not cached: numba would not notice changes in the kernel it inlines
def _kernel_loop(pts, segs, n, n_static, out, fw, iw) -> int:
    total = 0
    for q in range(pts.shape[0]):
        total += visibility_kernel_ws(pts[q, 0], pts[q, 1], segs, n, n_static, out, fw, iw)
    return total


def bench(env: Environment, pts: np.ndarray, repeats: int) -> tuple[float, float]:
    n, ns = env.n_segs, env.n_static_segs
    out = np.empty((max_vertices(n, ns), 2))
    fw, iw = visibility_workspace(n, ns)
    _kernel_loop(pts[:2], env.segs, n, ns, out, fw, iw)  # compile / load the cache
    visibility_polygon(env, pts[0])
    kern, pub = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        _kernel_loop(pts, env.segs, n, ns, out, fw, iw)
        kern.append((time.perf_counter() - t) / len(pts) * 1e6)
        t = time.perf_counter()
        for p in pts:
            visibility_polygon(env, p)
        pub.append((time.perf_counter() - t) / len(pts) * 1e6)
    return statistics.median(kern), statistics.median(pub)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    print(f"{'environment':<16}{'edges':>6}{'kernel µs':>12}{'public µs':>12}")
    cases = [("exp1 physical", make_env(EXP1_PHYSICAL), "(target ≤ 10 µs)"),
             ("exp2 virtual", make_env(EXP2_VIRTUAL), "(target ≤ 25 µs)"),
             ("exp4 + moving", make_env(EXP4_VIRTUAL, EXP4_MOVING), "(4 moving 8-gons)")]
    for name, env, note in cases:
        kern, pub = bench(env, legal_points(env, args.queries, rng), args.repeats)
        print(f"{name:<16}{env.n_segs:>6}{kern:>12.2f}{pub:>12.2f}   {note}")


if __name__ == "__main__":
    main()
