"""Geometry kernels: pure functions over plain floats and prepared segment arrays.

All kernels are compiled with numba (``nopython``) so that the frame loop, the controllers and the
visibility module can call them without Python overhead. Their semantics follow the authors'
simulator exactly (docs/model.md#geometry; pasumi@c942b8e include/geometry.h); where that
matters it is stated.

Array conventions
-----------------
``segs``
    (M, 4) float64 rows ``(ax, ay, bx, by)``; only the first ``n`` rows are used. Segments are
    oriented so that free space lies on their **left** (boundary rings counter-clockwise, obstacle
    rings clockwise).
``seg_obj``
    (M,) int64: the proximity object each segment belongs to. Every boundary edge is its own object;
    an obstacle polygon is one object (docs/model.md#geometry). Object indices increase along ``segs``.
``ring_xy`` / ``ring_off``
    All rings' vertices stacked, ring ``r`` is ``ring_xy[ring_off[r]:ring_off[r + 1]]``. Ring 0 is
    the boundary; the others are obstacles (static, then moving).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from walker.defaults import NO_HIT_DISTANCE_M

__all__ = [
    "wrap_angle",
    "signed_angle",
    "signed_angle_norms",
    "clamped_cosine",
    "orientation",
    "segments_intersect",
    "closest_point_on_segment",
    "point_segment_distance",
    "ray_segment_distance",
    "MovingPolygons",
    "PRUNE_MARGIN_M",
    "placed_polygon_centre",
    "scene_ray_cast",
    "ray_cast",
    "point_in_ring",
    "is_legal",
    "clearance",
    "clearance_range",
    "nearest_object",
    "line_normal_toward",
    "facing_normal",
    "ring_segments",
]

_RAY_PARALLEL_EPS = 1e-4  # |den| < 1e-4 counts as parallel (the float abs, docs/differences.md#int-abs)


@njit(cache=True)
def wrap_angle(a: float) -> float:
    """Wrap an angle into [-π, π).

    >>> round(wrap_angle(3 * math.pi / 2), 12) == round(-math.pi / 2, 12)
    True
    """
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def signed_angle(ax: float, ay: float, bx: float, by: float) -> float:
    """Signed angle from vector a to vector b, in (-π, π), CCW positive (docs/model.md#conventions).

    Magnitude ``acos(clamp(â·b̂))``, sign of the cross product ``a × b``. As in the authors' code,
    exactly parallel **and antiparallel** vectors give 0 (the cross product is 0), and a zero vector
    gives 0.

    >>> round(signed_angle(1.0, 0.0, 0.0, 2.0), 12) == round(math.pi / 2, 12)
    True
    >>> signed_angle(1.0, 0.0, -1.0, 0.0)  # antiparallel: 0, the authors' quirk
    0.0
    """
    return signed_angle_norms(ax, ay, bx, by, math.hypot(ax, ay), math.hypot(bx, by))


@njit(cache=True, inline="always")
def clamped_cosine(ax: float, ay: float, bx: float, by: float, na: float, nb: float) -> float:
    """``clamp(a·b / (|a|·|b|), −1, 1)`` for nonzero norms ``na = |a|``, ``nb = |b|``."""
    d = (ax * bx + ay * by) / (na * nb)
    if d > 1.0:
        return 1.0
    if d < -1.0:
        return -1.0
    return d


@njit(cache=True, inline="always")
def signed_angle_norms(ax: float, ay: float, bx: float, by: float, na: float,
                       nb: float) -> float:
    """:func:`signed_angle` with the norms ``na = |a|``, ``nb = |b|`` already known (for loops
    that meet each vector twice); the same operations, so the same result."""
    if na == 0.0 or nb == 0.0:
        return 0.0
    d = clamped_cosine(ax, ay, bx, by, na, nb)
    cross = ax * by - ay * bx
    if cross > 0.0:
        return math.acos(d)
    if cross < 0.0:
        return -math.acos(d)
    return 0.0


@njit(cache=True)
def orientation(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> int:
    """Sign of ``(b - a) × (c - a)``: 1 counter-clockwise, -1 clockwise, 0 collinear
    (docs/model.md#geometry)."""
    v = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if v > 0.0:
        return 1
    if v < 0.0:
        return -1
    return 0


@njit(cache=True)
def segments_intersect(
    p1x: float, p1y: float, p2x: float, p2y: float,
    q1x: float, q1y: float, q2x: float, q2y: float,
) -> bool:
    """Orientation-based segment test of the authors' code (docs/model.md#geometry).

    True iff the endpoints of each segment lie on different sides of the other. Touching an endpoint
    counts; collinear overlaps do not; a zero-length segment never intersects.
    """
    o1 = orientation(p1x, p1y, p2x, p2y, q1x, q1y)
    o2 = orientation(p1x, p1y, p2x, p2y, q2x, q2y)
    o3 = orientation(q1x, q1y, q2x, q2y, p1x, p1y)
    o4 = orientation(q1x, q1y, q2x, q2y, p2x, p2y)
    return o1 != o2 and o3 != o4


@njit(cache=True)
def closest_point_on_segment(px: float, py: float, ax: float, ay: float, bx: float,
                             by: float) -> tuple[float, float]:
    """The point of segment ab closest to p (projection clamped to [0, 1]; a for a zero-length
    segment, docs/model.md#geometry)."""
    ex = bx - ax
    ey = by - ay
    ll = ex * ex + ey * ey
    if ll == 0.0:
        return ax, ay
    t = ((px - ax) * ex + (py - ay) * ey) / ll
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return ax + t * ex, ay + t * ey


@njit(cache=True)
def point_segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Euclidean distance from p to segment ab (projection clamped to [0, 1], docs/model.md#geometry)."""
    qx, qy = closest_point_on_segment(px, py, ax, ay, bx, by)
    return math.hypot(px - qx, py - qy)


@njit(cache=True)
def ray_segment_distance(
    ox: float, oy: float, dx: float, dy: float, ax: float, ay: float, bx: float, by: float
) -> float:
    """Distance along the unit ray (o, d) to segment ab, or ``NO_HIT_DISTANCE_M`` (docs/model.md#geometry).

    The authors' test: with ``e = b - a``, ``w = o - a`` and ``d⊥ = (-d_y, d_x)``, a ray nearly
    parallel to the segment (``|e·d⊥| < 1e-4``) misses; otherwise it hits iff ``t >= 0`` and
    ``0 <= u <= 1``. (Their Linux build used the integer ``abs`` here, a bug this port does not copy.)
    """
    ex = bx - ax
    ey = by - ay
    den = ex * (-dy) + ey * dx
    if abs(den) < _RAY_PARALLEL_EPS:
        return NO_HIT_DISTANCE_M
    wx = ox - ax
    wy = oy - ay
    t = (ex * wy - ey * wx) / den
    u = (wx * (-dy) + wy * dx) / den
    if t >= 0.0 and 0.0 <= u <= 1.0:
        return t
    return NO_HIT_DISTANCE_M


@njit(cache=True)
def ray_cast(ox: float, oy: float, dx: float, dy: float, segs: np.ndarray, n: int) -> float:
    """Nearest hit of the unit ray (o, d) over ``segs[:n]`` (``NO_HIT_DISTANCE_M`` if none)."""
    best = NO_HIT_DISTANCE_M
    for i in range(n):
        t = ray_segment_distance(ox, oy, dx, dy, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
        if t < best:
            best = t
    return best


PRUNE_MARGIN_M = 1e-6
"""Slack of the moving polygons' bounding-circle prunes (:func:`scene_ray_cast`,
:func:`walker.simulation.frame.moving_clearance`): far above the rounding of the queries in
float64 at room scale and at the parking distance (below 1e-9 m), far below any distance the
simulation compares."""


class MovingPolygons(NamedTuple):
    """Where one environment's moving polygons are in its ``segs`` / ``ring_xy`` (the same for
    every slot): moving ring k (``n_static_rings <= k < n_rings``) is a regular polygon of
    circumradius ``radii[k - n_static_rings]`` placed by :func:`walker.world.place_polygon`, its
    edges following the ``n_static_segs`` static ones in ring order."""

    ring_off: np.ndarray
    n_static_segs: int
    n_static_rings: int
    n_rings: int
    radii: np.ndarray


@njit(cache=True, inline="always")
def placed_polygon_centre(ring_xy: np.ndarray, v: int, r: float) -> tuple[float, float]:
    """The centre of the polygon :func:`walker.world.place_polygon` put at ``ring_xy[v:]`` with
    radius r (its vertex 0 is centre + (r, 0)), to within an ulp of the coordinates."""
    return ring_xy[v, 0] - r, ring_xy[v, 1]


@njit(cache=True)
def scene_ray_cast(ox: float, oy: float, dx: float, dy: float, segs: np.ndarray,
                   ring_xy: np.ndarray, mp: MovingPolygons) -> float:
    """:func:`ray_cast` over the static edges and the moving polygons ``mp`` (one slot's ``segs``
    and ``ring_xy``), the same value.

    Every point q of a moving polygon lies within its radius r of its centre c, so a hit on it has
    ``t = (q - o)·d >= (c - o)·d - r`` and lies on the ray within r of c: a polygon whose circle
    the ray misses, or whose nearest possible hit is beyond the best found, by more than
    :data:`PRUNE_MARGIN_M`, cannot give the nearest hit and its edges are not tested."""
    best = ray_cast(ox, oy, dx, dy, segs, mp.n_static_segs)
    ring_off, radii = mp.ring_off, mp.radii
    e = mp.n_static_segs
    for k in range(mp.n_static_rings, mp.n_rings):
        a = ring_off[k]
        n = ring_off[k + 1] - a
        r = radii[k - mp.n_static_rings]
        cx, cy = placed_polygon_centre(ring_xy, a, r)
        wx = cx - ox
        wy = cy - oy
        along = wx * dx + wy * dy
        reach = r + PRUNE_MARGIN_M
        if abs(wx * dy - wy * dx) <= reach and along >= -reach and along - reach < best:
            for i in range(e, e + n):
                t = ray_segment_distance(ox, oy, dx, dy, segs[i, 0], segs[i, 1], segs[i, 2],
                                         segs[i, 3])
                if t < best:
                    best = t
        e += n
    return best


@njit(cache=True)
def point_in_ring(px: float, py: float, ring_xy: np.ndarray, start: int, stop: int) -> bool:
    """True iff p is strictly inside the ring ``ring_xy[start:stop]`` (false on its boundary)."""
    inside = False
    j = stop - 1
    for i in range(start, stop):
        ax = ring_xy[j, 0]
        ay = ring_xy[j, 1]
        bx = ring_xy[i, 0]
        by = ring_xy[i, 1]
        if (
            orientation(ax, ay, bx, by, px, py) == 0
            and min(ax, bx) <= px <= max(ax, bx)
            and min(ay, by) <= py <= max(ay, by)
        ):
            return False  # on the boundary
        if (ay > py) != (by > py):
            xc = ax + (py - ay) * (bx - ax) / (by - ay)
            if px < xc:
                inside = not inside
        j = i
    return inside


@njit(cache=True)
def is_legal(px: float, py: float, ring_xy: np.ndarray, ring_off: np.ndarray, n_rings: int) -> bool:
    """Legal position (docs/model.md#geometry): strictly inside the boundary, not strictly inside
    any obstacle."""
    if not point_in_ring(px, py, ring_xy, ring_off[0], ring_off[1]):
        return False
    for r in range(1, n_rings):
        if point_in_ring(px, py, ring_xy, ring_off[r], ring_off[r + 1]):
            return False
    return True


@njit(cache=True)
def clearance_range(px: float, py: float, segs: np.ndarray, start: int, stop: int) -> float:
    """Smallest distance from p to any of ``segs[start:stop]`` (``inf`` if the range is empty)."""
    best = np.inf
    for i in range(start, stop):
        d = point_segment_distance(px, py, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
        if d < best:
            best = d
    return best


@njit(cache=True)
def clearance(px: float, py: float, segs: np.ndarray, n: int) -> float:
    """Smallest distance from p to any of ``segs[:n]`` (docs/model.md#geometry)."""
    return clearance_range(px, py, segs, 0, n)


@njit(cache=True)
def nearest_object(px: float, py: float, segs: np.ndarray, seg_obj: np.ndarray, n: int):
    """Nearest proximity object to p: ``(object, segment, distance)`` (docs/model.md#geometry).

    An object's distance is the smallest over its edges; the first segment at that distance wins.
    That is the authors' tie rule: their proximity records keep the *later* of equally near edges
    ``v_i → v_{i+1}`` of an obstacle's ring (``<=``, pasumi@c942b8e src/proximity_container.cpp),
    and obstacle edges are stored here in reverse ring order (free space on the left), so their
    later edge is our earlier segment. Ties happen at every convex corner (a user beside the corner
    is equally far from both edges) and decide which edge's line normal the trigger and R2FD use.
    Between objects the lower index wins. Returns ``(-1, -1, inf)`` when ``n == 0``.
    """
    best_d = np.inf
    best_s = -1
    best_o = -1
    for i in range(n):
        d = point_segment_distance(px, py, segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3])
        if d < best_d:
            best_d = d
            best_s = i
            best_o = seg_obj[i]
    return best_o, best_s, best_d


@njit(cache=True)
def line_normal_toward(px: float, py: float, ax: float, ay: float, bx: float, by: float):
    """Unit normal of the infinite line through ab on the side of p (docs/model.md#geometry).

    For p exactly on the line the left normal of ab is returned.
    """
    ex = bx - ax
    ey = by - ay
    ll = math.hypot(ex, ey)
    if ll == 0.0:
        return 0.0, 0.0
    nx = -ey / ll
    ny = ex / ll
    if nx * (px - ax) + ny * (py - ay) < 0.0:
        return -nx, -ny
    return nx, ny


@njit(cache=True)
def facing_normal(px: float, py: float, ax: float, ay: float, bx: float, by: float,
                  corner_aware: bool):
    """Unit normal that says which way is "away" from edge ab for a user at p.

    The authors use the normal of the edge's infinite line (:func:`line_normal_toward`,
    docs/model.md#facing). With ``corner_aware``, when p's nearest point on the segment is an
    endpoint (p lies in the corner's region) the direction from that endpoint to p is used instead;
    elsewhere the two coincide.
    """
    if corner_aware:
        ex = bx - ax
        ey = by - ay
        ll = ex * ex + ey * ey
        if ll > 0.0:
            t = ((px - ax) * ex + (py - ay) * ey) / ll
            if t <= 0.0 or t >= 1.0:
                qx = ax if t <= 0.0 else bx
                qy = ay if t <= 0.0 else by
                d = math.hypot(px - qx, py - qy)
                if d > 0.0:
                    return (px - qx) / d, (py - qy) / d
    return line_normal_toward(px, py, ax, ay, bx, by)


def ring_segments(ring: np.ndarray, *, free_on_left: bool) -> np.ndarray:
    """Edges of a closed ring as (N, 4) rows, oriented so free space is on their left.

    ``ring`` must be counter-clockwise. For a boundary (free inside) the edges keep the ring's
    order; for an obstacle (free outside) they are reversed.

    >>> ring_segments(np.array([[0., 0.], [1., 0.], [0., 1.]]), free_on_left=True)[0].tolist()
    [0.0, 0.0, 1.0, 0.0]
    """
    a = np.asarray(ring, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    segs = np.hstack([a, b]) if free_on_left else np.hstack([b, a])[::-1]
    return np.ascontiguousarray(segs)
