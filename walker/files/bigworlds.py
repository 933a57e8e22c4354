"""Procedurally generated large environments for scaling tests and benchmarks.

Two families, each built to an exact edge count (boundary + static obstacle edges) from a numpy
``Generator``, so the same seed always gives the same world:

* :func:`office_floor` -- a rectangular floor of bands ``rooms | corridor | rooms``. Walls are thin
  rectangles (0.25 m) that touch the boundary and each other (T-junctions, flush ends), each room
  has a 1 m door onto its corridor, and rooms hold furniture: axis-aligned and rotated boxes and
  small regular polygons.
* :func:`city_block` -- a square boundary with a grid of blocks separated by 12 m streets; each
  block is cut into lots whose buildings are flush rectangles sharing walls with their neighbours
  (row houses), with some lots left empty (courtyards) and some holding free-standing rotated
  footprints.

Both are valid worlds in the sense of :mod:`walker.worldfile`: rings are simple, obstacles lie
inside the boundary and do not overlap (they may touch along edges and at vertices).
:func:`world_yaml` writes one as world-file text for :func:`walker.loads_world`.

Exact edge counts: items are added while they fit the budget; the remainder (fewer edges than the
smallest item) is made up by cutting free corners of boxes (each cut adds one edge). Structural
coordinates are multiples of 1/8 m, exact in binary, so T-junctions are exact.
"""

from __future__ import annotations

import math

import numpy as np

from walker.types import EnvironmentSpec, frozen_array

__all__ = ["office_floor", "city_block", "big_environment", "world_yaml", "KINDS", "MIN_EDGES"]

KINDS = ("office", "city")
MIN_EDGES = 20
WALL_M = 0.25
ROOM_W_M = 4.0
ROOM_D_M = 5.0
CORRIDOR_M = 2.0
DOOR_M = 1.0
BLOCK_M = 40.0
STREET_M = 12.0


def _box(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def _cut_corner(ring: np.ndarray, k: int, c: float) -> np.ndarray:
    """Replace vertex k of a CCW ring by two points at distance c along its two edges."""
    n = len(ring)
    v, a, b = ring[k], ring[k - 1], ring[(k + 1) % n]
    pa = v + c * (a - v) / np.hypot(*(a - v))
    pb = v + c * (b - v) / np.hypot(*(b - v))
    return np.vstack([ring[:k], pa, pb, ring[k + 1:]])


def _regular(cx: float, cy: float, r: float, k: int, a0: float) -> np.ndarray:
    a = a0 + 2.0 * math.pi * np.arange(k) / k
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def _item(rng: np.random.Generator, cx: float, cy: float, r: float, sides: int) -> np.ndarray:
    """A furniture / footprint polygon with ``sides`` edges inside the circle (cx, cy, r)."""
    if sides == 4 and rng.random() < 0.5:  # axis-aligned box, corners on the circle
        a = rng.uniform(0.3, 1.2)
        hx, hy = r * math.cos(a), r * math.sin(a)
        return _box(cx - hx, cy - hy, cx + hx, cy + hy)
    if sides == 4:  # rotated box
        a, rot = rng.uniform(0.3, 1.2), rng.uniform(0, math.pi)
        pts = np.array([[math.cos(t), math.sin(t)] for t in (a, math.pi - a, math.pi + a, -a)])
        c, s = math.cos(rot), math.sin(rot)
        return np.array([cx, cy]) + r * pts @ np.array([[c, s], [-s, c]])
    return _regular(cx, cy, r, sides, rng.uniform(0, 2 * math.pi))


def _make_up(rings: list[np.ndarray], cuttable: list[int], missing: int,
             rng: np.random.Generator) -> None:
    """Add ``missing`` edges by cutting free corners (0.05 m) of the rings listed in cuttable."""
    if missing and not cuttable:
        raise ValueError("no corner to cut for the last edges")
    order = list(rng.permutation(cuttable))
    i = 0
    while missing > 0:
        r = order[i % len(order)]
        k = int(rng.integers(len(rings[r])))
        rings[r] = _cut_corner(rings[r], k, 0.05)
        missing -= 1
        i += 1


def _edges(boundary: np.ndarray, rings: list[np.ndarray]) -> int:
    return len(boundary) + sum(len(r) for r in rings)


def _spec(boundary: np.ndarray, rings: list[np.ndarray]) -> EnvironmentSpec:
    return EnvironmentSpec(boundary=frozen_array(boundary),
                           obstacles=tuple(frozen_array(r) for r in rings))


def _check_target(edges: int) -> None:
    if not isinstance(edges, int | np.integer) or edges < MIN_EDGES:
        raise ValueError(f"target edge count must be an integer >= {MIN_EDGES}, got {edges!r}")


def office_floor(rng: np.random.Generator, edges: int) -> EnvironmentSpec:
    """An office floor with exactly ``edges`` static edges (boundary + obstacles), >= 20.

    Layout: ``B`` bands of height 12 m (5 m rooms, 2 m corridor, 5 m rooms), ``R`` rooms of 4 m
    per row; the walls (thin rectangles) cost ``4 + 4 (4 R B + B - 1)`` edges and furniture
    (about 5 items a room, circles of radius 0.25-0.6 m kept 0.3 m from walls and each other)
    makes up the rest. The boundary is the rectangle ``[0, 4 R] x [0, 12 B]``.
    """
    _check_target(edges)
    rooms = max(1.0, edges / 36.0)
    bands = max(1, round(math.sqrt(rooms / 6.0)))
    per_row = max(1, math.ceil(rooms / (2 * bands)))

    def skeleton(r: int, b: int) -> int:
        return 4 + 4 * (4 * r * b + b - 1)

    while skeleton(per_row, bands) > edges:
        if per_row > 1:
            per_row -= 1
        else:
            bands -= 1
    t, w, d, cw = WALL_M, ROOM_W_M, ROOM_D_M, CORRIDOR_M
    width, band_h = per_row * w, 2 * d + cw
    boundary = _box(0.0, 0.0, width, bands * band_h)
    rings: list[np.ndarray] = []
    door_side: list[int] = []  # wall pieces with free corners (at a door)
    rooms_xy: list[tuple[float, float, float, float]] = []
    for b in range(bands):
        y0 = b * band_h
        lo = y0 + (t / 2 if b > 0 else 0.0)  # top of the back wall below (or the boundary)
        hi = y0 + band_h - (t / 2 if b < bands - 1 else 0.0)
        if b > 0:
            rings.append(_box(0.0, y0 - t / 2, width, y0 + t / 2))  # back wall between bands
        for ya, yb in ((y0 + d - t, y0 + d), (y0 + d + cw, y0 + d + cw + t)):  # corridor walls
            xs = [0.0]
            for i in range(per_row):
                xs += [i * w + 1.0, i * w + 1.0 + DOOR_M]
            xs.append(width)
            for k in range(0, len(xs), 2):
                rings.append(_box(xs[k], ya, xs[k + 1], yb))
                door_side.append(len(rings) - 1)
        for i in range(1, per_row):  # partitions between rooms
            x = i * w
            rings.append(_box(x - t / 2, lo, x + t / 2, y0 + d - t))
            rings.append(_box(x - t / 2, y0 + d + cw + t, x + t / 2, hi))
        for i in range(per_row):
            xa = i * w + (t / 2 if i > 0 else 0.0)
            xb = (i + 1) * w - (t / 2 if i < per_row - 1 else 0.0)
            rooms_xy.append((xa, lo, xb, y0 + d - t))
            rooms_xy.append((xa, y0 + d + cw + t, xb, hi))
    # furniture: circles placed by rejection in random rooms, filled to the budget
    placed: list[list[tuple[float, float, float]]] = [[] for _ in rooms_xy]
    furniture: list[int] = []
    budget = edges - _edges(boundary, rings)
    gap = 0.3
    fails = 0
    while budget >= 3 and fails < 200 * len(rooms_xy):
        sides = 4 if budget >= 4 and rng.random() < 0.75 else int(rng.integers(3, 7))
        sides = min(sides, budget)
        k = int(rng.integers(len(rooms_xy)))
        xa, ya, xb, yb = rooms_xy[k]
        r = rng.uniform(0.25, 0.6)
        cx, cy = rng.uniform(xa + r + gap, xb - r - gap), rng.uniform(ya + r + gap, yb - r - gap)
        if any(math.hypot(cx - qx, cy - qy) < r + qr + gap for qx, qy, qr in placed[k]):
            fails += 1
            continue
        placed[k].append((cx, cy, r))
        rings.append(_item(rng, cx, cy, r, sides))
        furniture.append(len(rings) - 1)
        budget -= sides
    if budget >= 3:
        raise ValueError(f"could not place furniture for {edges} edges")
    _make_up(rings, furniture or door_side, budget, rng)
    assert _edges(boundary, rings) == edges
    return _spec(boundary, rings)


def city_block(rng: np.random.Generator, edges: int) -> EnvironmentSpec:
    """A city of blocks with exactly ``edges`` static edges (boundary + buildings), >= 20.

    ``nb x nb`` blocks of 40 m, 12 m streets around them (and along the boundary). Each block is
    a ``k x k`` lattice of lots; about 80 % of the lots are flush rectangular buildings (shared
    walls), the others are courtyards or hold one free-standing rotated footprint.
    """
    _check_target(edges)
    k = 2 if edges < 200 else 4
    per_block = 0.8 * k * k * 4.2
    nb = max(1, math.ceil(math.sqrt((edges - 4) / per_block)))
    lot = BLOCK_M / k
    size = nb * (BLOCK_M + STREET_M) + STREET_M
    boundary = _box(0.0, 0.0, size, size)
    rings: list[np.ndarray] = []
    boxes: list[int] = []
    budget = edges - 4
    lots = [(bi, bj, i, j) for bi in range(nb) for bj in range(nb) for i in range(k)
            for j in range(k)]
    order = rng.permutation(len(lots)) if edges >= 200 else np.arange(len(lots))
    for q in order:
        if budget < 3:
            break
        bi, bj, i, j = lots[q]
        x0 = STREET_M + bi * (BLOCK_M + STREET_M) + i * lot
        y0 = STREET_M + bj * (BLOCK_M + STREET_M) + j * lot
        u = rng.random() if edges >= 200 else 0.0
        if u < 0.8 and budget >= 4:
            rings.append(_box(x0, y0, x0 + lot, y0 + lot))  # flush with its neighbours
            boxes.append(len(rings) - 1)
            budget -= 4
        elif u < 0.9:
            continue  # courtyard
        else:
            sides = min(int(rng.integers(3, 9)), budget)
            rings.append(_item(rng, x0 + lot / 2, y0 + lot / 2, 0.4 * lot, sides))
            budget -= sides
    kiosks: list[tuple[float, float]] = []
    while budget >= 3:  # every lot used: free-standing kiosks (r = 1 m) in the streets
        sides = min(budget, 4)
        cx = STREET_M / 2 + rng.uniform(-1, 1) + int(rng.integers(nb + 1)) * (BLOCK_M + STREET_M)
        cy = rng.uniform(STREET_M, size - STREET_M)
        cx, cy = (cx, cy) if rng.random() < 0.5 else (cy, cx)
        if any(math.hypot(cx - qx, cy - qy) < 2.5 for qx, qy in kiosks):
            continue
        kiosks.append((cx, cy))
        rings.append(_item(rng, cx, cy, 1.0, sides))
        budget -= sides
    _make_up(rings, boxes, budget, rng)
    assert _edges(boundary, rings) == edges
    return _spec(boundary, rings)


def big_environment(kind: str, edges: int, seed: int = 0) -> EnvironmentSpec:
    """:func:`office_floor` or :func:`city_block` from ``numpy.random.default_rng(seed)``."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    rng = np.random.default_rng(seed)
    return (office_floor if kind == "office" else city_block)(rng, edges)


def _ring_yaml(ring: np.ndarray) -> str:
    return "[" + ", ".join(f"[{x!r}, {y!r}]" for x, y in ring.tolist()) + "]"


def world_yaml(virtual: EnvironmentSpec, physical: EnvironmentSpec | None = None, *,
               name: str = "big") -> str:
    """World-file text (schema 1) with ``virtual`` and a physical room (default: the same).

    Coordinates are written with ``repr`` so the loaded rings equal the generated ones exactly.
    """
    physical = virtual if physical is None else physical
    lines = ["schema: 1", f"name: {name}"]
    for key, spec in (("physical", physical), ("virtual", virtual)):
        lines += [f"{key}:", f"  boundary: {_ring_yaml(spec.boundary)}"]
        if spec.obstacles:
            lines.append("  obstacles:")
            lines += [f"    - {_ring_yaml(r)}" for r in spec.obstacles]
    return "\n".join(lines) + "\n"
