"""Tests for walker.geometry.visibility (docs/model.md#visibility).

Hand-made rings, an independent shapely oracle (segment coverage and ray casting; it shares no code
with the kernel), hypothesis-generated worlds with touching / flush obstacles and degenerate
observers, moving obstacles crossing walls and each other, and slice values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from numba import njit
from shapely.geometry import LineString, Point, Polygon

from walker.geometry.visibility import (
    SLICE_COLUMNS,
    max_vertices,
    slices,
    slices_kernel,
    visibility_kernel,
    visibility_kernel_ws,
    visibility_polygon,
    visibility_workspace,
)
from walker.types import EnvironmentSpec, MovingObstacleSpec, frozen_array
from walker.world import Environment, place_moving_obstacles

# --- environments --------------------------------------------------------------------------------


def _ccw(ring) -> np.ndarray:
    a = np.asarray(ring, dtype=np.float64)
    area2 = float(np.dot(a[:, 0], np.roll(a[:, 1], -1)) - np.dot(np.roll(a[:, 0], -1), a[:, 1]))
    return frozen_array(a if area2 > 0 else a[::-1])


def _env(boundary, obstacles=(), moving=()) -> Environment:
    mov = tuple(MovingObstacleSpec(radius_m=r, sides=k, trajectory=frozen_array([c]))
                for c, r, k in moving)
    return Environment(EnvironmentSpec(boundary=_ccw(boundary),
                                       obstacles=tuple(_ccw(o) for o in obstacles),
                                       moving_obstacles=mov))


def _box(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


ROOM10 = _box(-5, -5, 5, 5)
SPEC_ROOM = _env(ROOM10, [_box(-2, -1, 2, 1)])
EXP1_PHYSICAL = _env(_box(-6, -6, 6, 6), [_box(-4, -4, -1, -1), _box(1, -4, 4, -1),
                                          _box(1, 1, 4, 4), _box(-4, 1, -1, 4)])
EXP2_VIRTUAL = _env([(10, -10), (10, 10), (-10, 10), (-10, -10)], [
    [(-4.5, -4.5), (-2.5, -4.5), (-3.5, -2.5)], [(0, 2), (2, 1), (1, -2), (-1, -2), (-2, 1)],
    [(-2, 4), (2, 4), (2, 5), (-2, 5)],
    [(-8.5, 8.5), (-8.5, 2.5), (-6.5, 2.5), (-7, 7), (-2.5, 6.5), (-2.5, 8.5)],
    [(-8, -1), (-8, -2), (-7, -2), (-7, -1)], [(-7, -3), (-7, -4), (-6, -4), (-6, -3)],
    [(-9, -5), (-9, -7), (-8, -7), (-8, -5)], [(-6, -9), (-3, -7), (-3, -6), (-7, -8)],
    [(3, -4), (3, -8), (7, -8), (7, -4)], [(5, 9), (4, 8), (8, 4), (8, 8)]])
L_ROOM = _env([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)])
DUMBBELL = _env([(0, 0), (4, 0), (4, 1.5), (8, 1.5), (8, 0), (12, 0), (12, 4), (8, 4),
                 (8, 2.5), (4, 2.5), (4, 4), (0, 4)])
FLUSH = _env(ROOM10, [_box(-5, -1.5, -3, 1.5), _box(-3, 2, -1, 5), _box(-1, 2, 1, 3)])
RADIAL = _env(ROOM10, [_box(1, -1, 2, 0)])
TOUCH = _env(ROOM10, [_box(0, 0, 1, 1), _box(1, 1, 2, 2), _box(2, 0, 3, 1)])  # corner contacts
TINY = _env(ROOM10, [[(1, 1), (2, 1), (1.5 + 1e-9, 2), (1.5, 2)], _box(-3, -3, -3 + 1e-9, -2)])


def _placed(env: Environment, centres=None):
    """Segments and obstacle polygons (static + moving) at ``centres``, rebuilt for the oracle."""
    segs, ring = env.segs.copy(), env.ring_xy.copy()
    if centres is not None:
        place_moving_obstacles(segs, ring, np.asarray(centres, dtype=np.float64), env.moving_radii,
                               env.moving_sides, env.n_static_segs,
                               int(env.ring_off[env.n_static_rings]))
    polys = [Polygon(ring[env.ring_off[r]:env.ring_off[r + 1]]) for r in range(1, env.n_rings)]
    return segs, polys


def _free(env: Environment, centres=None):
    _, polys = _placed(env, centres)
    free = Polygon(env.boundary)
    if polys:
        free = free.difference(shapely.union_all(polys))
    return free


def _same_ring(a, b, atol=0.0) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False
    return any(np.allclose(np.roll(a, s, axis=0), b, rtol=0, atol=atol) for s in range(len(a)))


# --- the independent oracle ----------------------------------------------------------------------


def _first_run(geom, p, far, scale) -> float:
    """Length from p along segment p->far until it first leaves ``geom`` (0 if it never enters)."""
    parts = [g for g in shapely.get_parts(geom.intersection(LineString([p, far])))
             if g.geom_type == "LineString" and not g.is_empty]
    best = (math.inf, 0.0)
    for g in shapely.get_parts(shapely.line_merge(shapely.union_all(parts))) if parts else []:
        c = np.asarray(g.coords)
        t = np.hypot(c[:, 0] - p[0], c[:, 1] - p[1])
        best = min(best, (t.min(), t.max()))
    return best[1] if best[0] == 0.0 else 0.0  # the piece must start at p itself


def _check_oracle(free, p, ring, rng, n_points=300, n_rays=48, on_boundary=False):
    p = np.asarray(p, dtype=float)
    ring = np.asarray(ring)
    x0, y0, x1, y1 = free.bounds
    scale = max(x1 - x0, y1 - y0)
    x, y = ring[:, 0], ring[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0  # counter-clockwise
    assert not np.any(np.all(ring == np.roll(ring, -1, axis=0), axis=1))  # no repeats, not closed
    poly = Polygon(ring)
    if not on_boundary:
        assert poly.is_valid, shapely.is_valid_reason(poly)
    poly = shapely.make_valid(poly)
    # contained in the free space (overlay predicates are fragile on slivers: test vertices)
    assert np.all(shapely.distance(free, shapely.points(ring)) <= 1e-9 * scale)
    assert poly.area <= free.area + 1e-9 * scale
    # visibility of sampled points: q visible <=> the closed segment pq lies in the free space
    q = np.column_stack([rng.uniform(x0, x1, n_points), rng.uniform(y0, y1, n_points)])
    pts = shapely.points(q)
    keep = shapely.distance(poly.boundary, pts) > 1e-7 * scale
    seen = shapely.covers(poly, pts[keep])
    vis = shapely.covers(free, shapely.linestrings(
        [[p, qq] for qq in q[keep]])) if keep.any() else np.zeros(0, bool)
    bad = np.flatnonzero(seen != vis)
    assert bad.size == 0, f"p={p.tolist()} q={q[keep][bad[:3]].tolist()}"
    # ray casting: first exit from the free space == distance to our boundary
    for th in rng.uniform(0.0, 2 * math.pi, n_rays):
        far = p + 3.0 * scale * np.array([math.cos(th), math.sin(th)])
        d_free, d_poly = _first_run(free, p, far, scale), _first_run(poly, p, far, scale)
        assert abs(d_free - d_poly) <= 1e-9 * scale, (p.tolist(), th, d_free, d_poly)


# --- hand-made rings -----------------------------------------------------------------------------


def test_spec_example_room_with_box():
    # docs/model.md#visibility: shadow points (±5, 2) are collinear with (0,-3) and the box corners (±2,-1)
    got = visibility_polygon(SPEC_ROOM, (0.0, -3.0))
    assert _same_ring(got, [(5, 2), (2, -1), (-2, -1), (-5, 2), (-5, -5), (5, -5)])


def test_empty_square_from_centre_is_its_corners():
    got = visibility_polygon(_env(_box(0, 0, 4, 4)), (2.0, 2.0))
    assert _same_ring(got, [(0, 0), (4, 0), (4, 4), (0, 4)])


@pytest.mark.parametrize(("p", "ring"), [
    ((2.0, 0.0), [(2, 0), (4, 0), (4, 4), (0, 4), (0, 0)]),  # on an edge: p is a vertex
    ((0.0, 0.0), [(0, 0), (4, 0), (4, 4), (0, 4)]),  # at a corner
    ((4.0, 3.0), [(4, 3), (4, 4), (0, 4), (0, 0), (4, 0)]),
])
def test_observer_on_the_boundary(p, ring):
    assert _same_ring(visibility_polygon(_env(_box(0, 0, 4, 4)), p), ring)


@pytest.mark.parametrize(("p", "ring"), [
    ((2.0, -1.0), [(5, 5), (2, 5), (2, -1), (-5, -1), (-5, -5), (5, -5)]),  # box corner
    ((0.0, -1.0), [(0, -1), (-5, -1), (-5, -5), (5, -5), (5, -1)]),  # on the box's bottom edge
    ((0.0, -5.0), [(0, -5), (5, -5), (5, 5), (2, -1), (-2, -1), (-5, 5), (-5, -5)]),
    ((-5.0, -5.0), [(-5, -5), (5, -5), (5, 5 / 7), (2, -1), (-2, -1), (-2, 1), (0, 5),
                    (-5, 5)]),
])
def test_observer_on_obstacle_or_wall(p, ring):
    assert _same_ring(visibility_polygon(SPEC_ROOM, p), ring, atol=1e-12)


def test_corridor_between_two_rooms():
    got = visibility_polygon(DUMBBELL, (6.0, 2.0))
    want = [(8, 1.5), (12, 0.5), (12, 3.5), (8, 2.5), (4, 2.5), (0, 3.5), (0, 0.5), (4, 1.5)]
    assert _same_ring(got, want)


def test_l_shaped_room():
    assert _same_ring(visibility_polygon(L_ROOM, (1.0, 1.0)), L_ROOM.boundary)
    # the shadow of the reflex corner (2, 2) lands exactly on the corner (0, 4)
    assert _same_ring(visibility_polygon(L_ROOM, (3.0, 1.0)),
                      [(0, 0), (4, 0), (4, 2), (2, 2), (0, 4)])


def test_obstacle_flush_with_wall():
    got = visibility_polygon(FLUSH, (0.0, -1.0))
    assert any(np.allclose(v, (-3, -1.5)) for v in got)
    _check_oracle(_free(FLUSH), (0.0, -1.0), got, np.random.default_rng(0))
    # observer at the T-junction of the flush box's corner and the wall
    got = visibility_polygon(_env(ROOM10, [_box(-5, -1.5, -3, 1.5)]), (-5.0, 1.5))
    assert _same_ring(got, [(-5, 1.5), (5, 1.5), (5, 5), (-5, 5)])


def test_radial_edge():
    # the box's top edge points at p; its far end (2, 0) is inside a radial polygon edge
    got = visibility_polygon(RADIAL, (0.0, 0.0))
    assert _same_ring(got, [(5, -5), (1, -1), (1, 0), (5, 0), (5, 5), (-5, 5), (-5, -5)])


def test_collinear_boundary_vertex_is_kept():
    env = _env([(0, 0), (2, 0), (4, 0), (4, 4), (0, 4)])
    assert _same_ring(visibility_polygon(env, (2.0, 2.0)), env.boundary)  # visible edge changes
    assert _same_ring(visibility_polygon(env, (2.0, 0.0)), [(2, 0), (4, 0), (4, 4), (0, 4),
                                                           (0, 0)])


def test_observer_where_two_obstacles_touch():
    # two free wedges meet at p, so p appears twice (the ring touches itself there)
    ring = visibility_polygon(TOUCH, (1.0, 1.0))
    assert sum(np.array_equal(v, (1.0, 1.0)) for v in ring) == 2
    _check_oracle(_free(TOUCH), (1.0, 1.0), ring, np.random.default_rng(5), on_boundary=True)


def test_big_coordinates_are_a_translation():
    shift = np.array([1000.25, -1000.5])
    env = _env(np.asarray(ROOM10) + shift, [np.asarray(_box(-2, -1, 2, 1)) + shift])
    got = visibility_polygon(env, shift + (0.3, -3.1))
    want = visibility_polygon(SPEC_ROOM, (0.3, -3.1)) + shift
    assert _same_ring(got, want, atol=1e-9)
    _check_oracle(_free(env), shift + (0.3, -3.1), got, np.random.default_rng(1))


@pytest.mark.parametrize("env", [SPEC_ROOM, EXP1_PHYSICAL, EXP2_VIRTUAL, L_ROOM, DUMBBELL, FLUSH,
                                 RADIAL, TOUCH, TINY],
                         ids=["spec", "exp1", "exp2", "L", "dumbbell", "flush", "radial", "touch",
                              "tiny"])
def test_oracle_on_fixed_worlds(env):
    rng = np.random.default_rng(7)
    free = _free(env)
    x0, y0, x1, y1 = env.bounds
    candidates = [tuple(v) for v in env.ring_xy]  # every vertex (reflex and convex corners)
    candidates += [(1e-12 + v[0], 1e-12 + v[1]) for v in env.ring_xy]  # just off a vertex
    candidates += [tuple(rng.uniform((x0, y0), (x1, y1))) for _ in range(12)]
    for p in candidates:
        on_boundary = free.boundary.distance(Point(p)) == 0.0
        if not free.covers(Point(p)):
            with pytest.raises(ValueError, match="not in the free space"):
                visibility_polygon(env, p)
            continue
        _check_oracle(free, p, visibility_polygon(env, p), rng, n_points=150, n_rays=24,
                      on_boundary=on_boundary)


def test_near_edge_and_near_vertex():
    rng = np.random.default_rng(3)
    free = _free(SPEC_ROOM)
    for p in [(0.0, -5.0 + 1e-12), (2.0 + 1e-12, -1.0 - 1e-12), (0.3, -1.0 - 1e-12),
              (-5.0 + 1e-12, 2.0), (2.0 + 1e-12, 0.0)]:
        _check_oracle(free, p, visibility_polygon(SPEC_ROOM, p), rng)


def test_nearly_radial_wall_next_to_a_flush_box():
    # from 1e-12 beside the corner, the left wall is nearly radial: directions to (-4, 0.5),
    # (-4, 1) and (-4, 4) differ by ~1e-13 rad; the wall must be entered at (-4, 0.5)
    env = _env(_box(-4, -4, 4, 4), [_box(-4, 0.5, -3.5, 1)])
    p = (-3.999999999999, -3.999999999999)
    ring = visibility_polygon(env, p)
    assert _same_ring(ring, [(4, 4), (-3.5 + 0.5 * 3.5 / 4.5, 4), (-3.5, 0.5), (-4, 0.5),
                             (-4, -4), (4, -4)], atol=1e-9)
    _check_oracle(_free(env), p, ring, np.random.default_rng(2))


def test_invalid_points_raise():
    for p in [(6.0, 0.0), (0.0, 0.0), (0.0, -1.0 + 1e-12)]:  # outside, inside box, just inside
        with pytest.raises(ValueError, match=r"point \(.*\) is not in the free space"):
            visibility_polygon(SPEC_ROOM, p)
    # on the shared edge of two flush obstacles: inside their union
    env = _env(ROOM10, [_box(-2, -1, 0, 1), _box(0, -1, 2, 1)])
    with pytest.raises(ValueError, match="not in the free space"):
        visibility_polygon(env, (0.0, 0.5))
    with pytest.raises(ValueError, match="two finite numbers"):
        visibility_polygon(SPEC_ROOM, (math.nan, 0.0))


def test_kernel_contracts():
    env = EXP2_VIRTUAL
    n, ns = env.n_segs, env.n_static_segs
    out = np.empty((max_vertices(n, ns), 2))
    k = visibility_kernel(0.5, 3.0, env.segs, n, ns, out)
    assert k > 0
    small = np.empty((3, 2))
    assert visibility_kernel(0.5, 3.0, env.segs, n, ns, small) < -3
    fw, iw = visibility_workspace(n, ns)
    out2 = np.empty_like(out)
    for p in [(-9.0, 9.0), (0.5, 3.0), (9.0, -9.0)]:  # reused scratch holds no state
        k2 = visibility_kernel_ws(p[0], p[1], env.segs, n, ns, out2, fw, iw)
        k1 = visibility_kernel(p[0], p[1], env.segs, n, ns, out)
        assert k1 == k2 and np.array_equal(out[:k1], out2[:k2])
    assert visibility_kernel(50.0, 0.0, env.segs, n, ns, out) == 0
    with pytest.raises(ValueError, match="workspace too small"):  # refused, never overrun
        visibility_kernel_ws(0.5, 3.0, env.segs, n, ns, out, np.empty((15, n)), iw)


# --- moving obstacles ----------------------------------------------------------------------------


MOVING = _env(ROOM10, [_box(-2, -1, 2, 1)],
              moving=[((4.6, 0.3), 1.0, 8), ((-3.0, 3.0), 0.8, 20), ((-2.2, 3.5), 0.7, 8)])


def test_moving_default_is_first_trajectory_point():
    got = visibility_polygon(MOVING, (0.0, -3.0))
    again = visibility_polygon(MOVING, (0.0, -3.0),
                               moving_centres=[(4.6, 0.3), (-3.0, 3.0), (-2.2, 3.5)])
    assert np.array_equal(got, again)
    with pytest.raises(ValueError, match="moving_centres"):
        visibility_polygon(MOVING, (0.0, -3.0), moving_centres=[(0.0, 0.0)])


@pytest.mark.parametrize("centres", [
    [(4.6, 0.3), (-3.0, 3.0), (-2.2, 3.5)],  # crosses the right wall; two overlap each other
    [(5.0, -5.0), (-1.5, 1.2), (-0.9, 1.6)],  # in a corner; one overlaps the static box
    [(0.0, -4.5), (4.5, 4.5), (3.9, 4.1)],
])
def test_moving_obstacles_crossing(centres):
    rng = np.random.default_rng(11)
    free = _free(MOVING, centres)
    segs, _ = _placed(MOVING, centres)
    pts = [tuple(rng.uniform(-5, 5, 2)) for _ in range(40)]
    pts += [tuple(v) for v in segs[MOVING.n_static_segs:, :2]]  # moving vertices (some outside)
    checked = 0
    for p in pts:
        if not free.covers(Point(p)):
            with pytest.raises(ValueError):
                visibility_polygon(MOVING, p, moving_centres=centres)
            continue
        ring = visibility_polygon(MOVING, p, moving_centres=centres)
        _check_oracle(free, p, ring, rng, n_points=150, n_rays=24,
                      on_boundary=free.boundary.distance(Point(p)) == 0.0)
        checked += 1
    assert checked > 10


def test_crossing_point_is_a_vertex():
    env = _env(ROOM10, moving=[((5.0, 0.0), 1.0, 4)])  # a diamond half through the wall
    ring = visibility_polygon(env, (0.0, 0.0))
    assert _same_ring(ring, [(5, -5), (5, -1), (4, 0), (5, 1), (5, 5), (-5, 5), (-5, -5)],
                      atol=1e-12)


# --- hypothesis worlds ---------------------------------------------------------------------------


@st.composite
def worlds(draw):
    w = draw(st.integers(4, 8))
    h = draw(st.integers(4, 8))
    room = Polygon(_box(-w, -h, w, h))
    obstacles: list[Polygon] = []
    for _ in range(draw(st.integers(0, 6))):
        if draw(st.booleans()):  # grid rectangles: touching and flush cases happen often
            x0 = draw(st.integers(-2 * w, 2 * w - 1)) / 2
            y0 = draw(st.integers(-2 * h, 2 * h - 1)) / 2
            cand = Polygon(_box(x0, y0, x0 + draw(st.integers(1, 6)) / 2,
                                y0 + draw(st.integers(1, 6)) / 2))
        else:
            c = (draw(st.floats(-w, w)), draw(st.floats(-h, h)))
            r, k = draw(st.floats(0.2, 2.0)), draw(st.integers(3, 7))
            a0 = draw(st.floats(0, 2 * math.pi))
            # rounded: features far below 1e-9 m are beyond what the shapely oracle resolves
            cand = Polygon([(round(c[0] + r * math.cos(a0 + 2 * math.pi * i / k), 9),
                             round(c[1] + r * math.sin(a0 + 2 * math.pi * i / k), 9))
                            for i in range(k)])
        if room.covers(cand) and all(cand.intersection(o).area == 0.0 for o in obstacles):
            obstacles.append(cand)
    shift = draw(st.sampled_from([0.0, 0.0, 1000.5]))  # big coordinates stay exact on the grid
    env = _env(np.asarray(room.exterior.coords[:-1]) + shift,
               [np.asarray(o.exterior.coords[:-1]) + shift for o in obstacles])
    rings = [env.boundary, *env.obstacles]
    kind = draw(st.sampled_from(["free", "vertex", "edge", "near"]))
    if kind == "free":
        p = (round(draw(st.floats(-w, w)) + shift, 9), round(draw(st.floats(-h, h)) + shift, 9))
    else:
        ring = draw(st.sampled_from(rings))
        i = draw(st.integers(0, len(ring) - 1))
        a, b = ring[i], ring[(i + 1) % len(ring)]
        p = (float(a[0]), float(a[1]))
        if kind == "edge" and (a[0] == b[0] or a[1] == b[1]):  # exactly on an axis-aligned edge
            t = draw(st.integers(1, 7)) / 8
            p = (float(a[0] + t * (b[0] - a[0])), float(a[1] + t * (b[1] - a[1])))
        elif kind == "near":  # ~1e4 ulps off: far below metres, within the oracle's reach
            eps = 1e-12 * (1.0 + shift)
            p = (p[0] + draw(st.sampled_from([-eps, eps])),
                 p[1] + draw(st.sampled_from([-eps, 0.0, eps])))
    return env, p


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(worlds(), st.integers(0, 2**32 - 1))
def test_property_against_oracle(world, seed):
    env, p = world
    free = _free(env)
    event("covered" if free.covers(Point(p)) else "not covered")
    event("on boundary" if free.boundary.distance(Point(p)) == 0.0 else "off boundary")
    if not free.covers(Point(p)):
        with pytest.raises(ValueError, match="not in the free space"):
            visibility_polygon(env, p)
        return
    ring = visibility_polygon(env, p)
    _check_oracle(free, p, ring, np.random.default_rng(seed), n_points=120, n_rays=16,
                  on_boundary=free.boundary.distance(Point(p)) == 0.0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(-5.5, 5.5), st.floats(-5.5, 5.5)), min_size=3, max_size=3),
       st.tuples(st.floats(-5, 5), st.floats(-5, 5)), st.integers(-1, 35),
       st.integers(0, 2**32 - 1))
def test_property_moving_obstacles(centres, q, vertex, seed):
    centres = np.round(centres, 9)
    segs, _ = _placed(MOVING, centres)
    # a random point, or a vertex of a placed moving polygon (may sit on a wall or inside another)
    p = tuple(segs[MOVING.n_static_segs + vertex, :2]) if vertex >= 0 else np.round(q, 9)
    free = _free(MOVING, centres)
    if not free.covers(Point(p)):
        with pytest.raises(ValueError, match="not in the free space"):
            visibility_polygon(MOVING, p, moving_centres=centres)
        return
    ring = visibility_polygon(MOVING, p, moving_centres=centres)
    _check_oracle(free, p, ring, np.random.default_rng(seed), n_points=120, n_rays=16,
                  on_boundary=free.boundary.distance(Point(p)) == 0.0)


# --- slices --------------------------------------------------------------------------------------

SQUARE = [(1, -1), (1, 1), (-1, 1), (-1, -1)]


def test_slices_square_sorted_stably():
    s = slices(SQUARE, (0.0, 0.0), 0.0)
    assert s.area_m2.tolist() == [1.0, 1.0, 1.0, 1.0]
    assert np.allclose(s.offset_rad, [0, math.pi / 2, math.pi / 2, math.pi])
    # the two π/2 slices keep ring order: (1,1)->(-1,1) before (-1,-1)->(1,-1)
    assert s.start.tolist() == [[1, -1], [1, 1], [-1, -1], [-1, 1]]
    assert np.allclose(s.bisector, [(1, 0), (0, 1), (0, -1), (-1, 0)])
    assert np.allclose(s.mean_length_m, math.sqrt(2))


def test_slices_bisector_modes_and_offsets():
    ring = [(1, 0), (0, 2), (-1, -1)]
    mid = slices(ring, (0.0, 0.0), math.pi / 4, bisector="midpoint")
    ang = slices(ring, (0.0, 0.0), math.pi / 4, bisector="angular")
    assert ang.offset_rad[0] == pytest.approx(0.0, abs=1e-15)
    assert ang.bisector[0] == pytest.approx([math.sqrt(0.5), math.sqrt(0.5)])
    i = int(np.flatnonzero(np.all(mid.start == (1, 0), axis=1))[0])
    assert mid.bisector[i] == pytest.approx(np.array([0.5, 1.0]) / math.hypot(0.5, 1.0))
    assert mid.offset_rad[i] == pytest.approx(math.atan2(1.0, 0.5) - math.pi / 4)
    assert mid.area_m2[i] == 1.0 and mid.mean_length_m[i] == 1.5
    assert np.all(np.diff(mid.offset_rad) >= 0) and np.all(mid.offset_rad <= math.pi)


def test_slices_areas_sum_to_polygon_area_and_radial_edges_are_skipped():
    ring = visibility_polygon(SPEC_ROOM, (0.0, -3.0))
    s = slices(ring, (0.0, -3.0), 1.0)
    assert len(s) == 4  # six vertices, two radial shadow edges
    assert s.area_m2.sum() == pytest.approx(Polygon(ring).area, rel=1e-12)
    on_edge = visibility_polygon(SPEC_ROOM, (0.0, -5.0))  # p itself is a vertex: no slice there
    s = slices(on_edge, (0.0, -5.0), 0.0)
    assert s.area_m2.sum() == pytest.approx(Polygon(on_edge).area, rel=1e-12)


def _fan(degrees):
    return [(math.cos(math.radians(a)), math.sin(math.radians(a))) for a in degrees]


def test_one_degree_rule_drop_and_merge():
    ring = _fan([0, 0.9, 90, 180, 270])
    drop = slices(ring, (0.0, 0.0), 0.0)
    assert len(drop) == 4 and [0.0, 0.0] not in drop.end.round(12).tolist()
    merge = slices(ring, (0.0, 0.0), 0.0, narrow="merge")
    assert len(merge) == 4
    assert merge.area_m2.sum() == pytest.approx(Polygon(ring).area, rel=1e-12)
    k = int(np.flatnonzero(np.all(merge.start == ring[0], axis=1))[0])
    assert np.allclose(merge.end[k], ring[2])  # 0.9° pair merged into the next one
    assert merge.mean_length_m[k] == pytest.approx(1.0)
    kept = slices(_fan([0, 1.1, 90, 180, 270]), (0.0, 0.0), 0.0)
    assert len(kept) == 5


def test_merge_accumulates_until_wider_than_min_angle():
    ring = _fan([0, 0.4, 0.8, 1.2, 90, 180, 270])
    s = slices(ring, (0.0, 0.0), 0.0, narrow="merge", bisector="angular")
    k = int(np.flatnonzero(np.all(s.start == ring[0], axis=1))[0])
    assert np.allclose(s.end[k], ring[3])
    assert s.bisector[k] == pytest.approx(_fan([0.6])[0])
    assert len(s) == 5
    # no pair wider than 1°: everything merges pairwise, nothing is lost
    fine = _fan(np.arange(400) * 0.9)
    assert len(slices(fine, (0.0, 0.0), 0.0)) == 0
    m = slices(fine, (0.0, 0.0), 0.0, narrow="merge")
    assert len(m) == 200
    assert m.area_m2.sum() == pytest.approx(Polygon(fine).area, rel=1e-12)


def test_slices_validation_and_kernel_capacity():
    with pytest.raises(ValueError, match="bisector must be one of"):
        slices(SQUARE, (0, 0), 0.0, bisector="mid")
    with pytest.raises(ValueError, match="narrow must be one of"):
        slices(SQUARE, (0, 0), 0.0, narrow="keep")
    with pytest.raises(ValueError, match="polygon must be"):
        slices([1, 2, 3], (0, 0), 0.0)
    ring = np.asarray(SQUARE, dtype=float)
    assert slices_kernel(ring, 4, 0.0, 0.0, 0.0, 0, 0, 0.01, np.empty((2, SLICE_COLUMNS))) == -4
    assert len(slices(np.empty((0, 2)), (0, 0), 0.0)) == 0


@njit
def _hypot(x, y):
    return math.hypot(x, y)


@settings(max_examples=400, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(0.0, 3.5),
       st.integers(-4, 4), st.floats(0.01, 100.0), st.floats(0.01, 100.0))
def test_slice_width_test_is_the_signed_angle_test(a, min_angle, ulps, la, lb):
    """slice_rows compares a slice's width with the threshold mostly without acos; the answer is
    always signed_angle(...) > min angle, also for widths a few ulps from the threshold."""
    from walker.geometry import signed_angle, signed_angle_norms
    from walker.geometry.visibility import _wider_than

    for width in (np.nextafter(min_angle, np.inf * np.sign(ulps)) if ulps else min_angle,
                  min_angle + ulps * 1e-12, a):
        ax, ay = la * math.cos(a), la * math.sin(a)
        bx, by = lb * math.cos(a + width), lb * math.sin(a + width)
        na, nb = _hypot(ax, ay), _hypot(bx, by)  # numba's (libm's), as the kernels compute it
        assert _wider_than(ax, ay, bx, by, na, nb, min_angle, math.cos(min_angle)) == (
            signed_angle_norms(ax, ay, bx, by, na, nb) > min_angle)
        assert signed_angle_norms(ax, ay, bx, by, na, nb) == signed_angle(ax, ay, bx, by)


@pytest.mark.parametrize("seed", range(6))
def test_crossing_pairs_are_those_of_every_pair(seed):
    """The sweep over bounding boxes finds exactly the crossing pairs (f, h) that a loop over every
    pair of facing segments finds, in that loop's order: overlapping, touching and nested moving
    polygons over a room with an obstacle."""
    from walker.geometry.visibility import _crossing_pairs, _properly_cross
    from walker.world import regular_polygon

    rng = np.random.default_rng(seed)
    room = np.array([[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]])
    box_ = np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, 1.0], [1.0, -1.0]])
    rings = [room, box_]
    for _ in range(12):
        c = rng.uniform(-4, 4, 2)
        rings.append(regular_polygon(c[0], c[1], rng.choice([0.3, 0.8, 1.5]),
                                     int(rng.choice([4, 8, 16])))[::-1])
    rings.append(rings[-1] + [0.0, 0.3])  # a shifted copy: many crossings
    segs = np.ascontiguousarray(np.vstack([np.hstack([r, np.roll(r, -1, axis=0)]) for r in rings]))
    n_static = 8
    fidx = np.array([i for i in range(len(segs)) if rng.random() < 0.8], dtype=np.int64)
    nf = len(fidx)
    scratch = [np.empty(nf) for _ in range(4)]
    order, keys = np.empty(nf, dtype=np.int64), np.empty(nf * nf, dtype=np.int64)
    nk = _crossing_pairs(segs, n_static, nf, fidx, *scratch, order, keys)
    every = [f * nf + h for f in range(nf) if fidx[f] >= n_static for h in range(nf)
             if (fidx[h] < n_static or h < f) and _properly_cross(segs, fidx[f], fidx[h])]
    assert len(every) > 0
    assert keys[:nk].tolist() == every
