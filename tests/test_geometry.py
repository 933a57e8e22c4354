"""Geometry kernels against the authors' semantics (docs/model.md#geometry), on hand-made cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from walker import geometry as g
from walker.defaults import NO_HIT_DISTANCE_M

coords = st.floats(-50, 50, allow_nan=False)


def test_signed_angle_quadrants_and_quirk():
    assert g.signed_angle(1, 0, 0, 1) == pytest.approx(math.pi / 2)
    assert g.signed_angle(1, 0, 0, -1) == pytest.approx(-math.pi / 2)
    assert g.signed_angle(1, 0, 1, 1) == pytest.approx(math.pi / 4)
    assert g.signed_angle(1, 0, -1, 0) == 0.0  # antiparallel: authors' quirk (docs/model.md#conventions)
    assert g.signed_angle(0, 0, 1, 0) == 0.0


@settings(deadline=None)  # the first example may include numba's compilation
@given(st.floats(-10, 10), st.floats(-10, 10))
def test_signed_angle_matches_atan2_away_from_antiparallel(a, b):
    expected = math.remainder(b - a, 2 * math.pi)
    if abs(abs(expected) - math.pi) < 1e-6:
        return
    got = g.signed_angle(math.cos(a), math.sin(a), math.cos(b), math.sin(b))
    assert got == pytest.approx(expected, abs=1e-6)


def test_wrap_angle_range():
    for a in np.linspace(-20, 20, 101):
        w = g.wrap_angle(a)
        assert -math.pi <= w < math.pi
        assert math.cos(w) == pytest.approx(math.cos(a))


def test_segments_intersect_semantics():
    assert g.segments_intersect(0, 0, 2, 2, 0, 2, 2, 0)  # proper crossing
    assert g.segments_intersect(0, 0, 1, 1, 1, 1, 2, 0)  # touching an endpoint counts
    assert not g.segments_intersect(0, 0, 2, 0, 1, 0, 3, 0)  # collinear overlap does not
    assert not g.segments_intersect(0, 0, 0, 0, -1, -1, 1, 1)  # zero length never
    assert not g.segments_intersect(0, 0, 1, 0, 0, 1, 1, 1)


def test_point_segment_distance_clamps():
    assert g.point_segment_distance(0.5, 1, 0, 0, 1, 0) == pytest.approx(1)
    assert g.point_segment_distance(2, 0, 0, 0, 1, 0) == pytest.approx(1)
    assert g.point_segment_distance(-3, 4, 0, 0, 1, 0) == pytest.approx(5)
    assert g.point_segment_distance(1, 1, 2, 2, 2, 2) == pytest.approx(math.sqrt(2))


def test_ray_segment_distance():
    assert g.ray_segment_distance(0, 0, 1, 0, 3, -1, 3, 1) == pytest.approx(3)
    assert g.ray_segment_distance(0, 0, -1, 0, 3, -1, 3, 1) == NO_HIT_DISTANCE_M  # behind
    assert g.ray_segment_distance(0, 0, 1, 0, 3, 1, 3, 2) == NO_HIT_DISTANCE_M  # beside
    assert g.ray_segment_distance(0, 0, 1, 0, 3, 0, 5, 0) == NO_HIT_DISTANCE_M  # parallel
    # a short segment (projected span < 1 m) is hit: the authors' Linux int-abs bug is not copied
    assert g.ray_segment_distance(0, 0, 1, 0, 2, -0.1, 2, 0.1) == pytest.approx(2)


def test_point_in_ring_strict():
    ring = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    assert g.point_in_ring(1, 1, ring, 0, 4)
    assert not g.point_in_ring(3, 1, ring, 0, 4)
    assert not g.point_in_ring(2, 1, ring, 0, 4)  # on an edge: not strictly inside
    assert not g.point_in_ring(0, 0, ring, 0, 4)  # on a vertex


@settings(max_examples=200, deadline=None)
@given(coords, coords)
def test_point_in_ring_matches_shapely(x, y):
    import shapely

    ring = np.array([[-10.0, -10], [10, -10], [0, 0], [10, 10], [-10, 10]])  # non-convex
    poly = shapely.Polygon(ring)
    p = shapely.Point(x, y)
    if poly.boundary.distance(p) < 1e-9:
        return
    assert g.point_in_ring(x, y, ring, 0, len(ring)) == poly.contains(p)


def test_nearest_object_ties_go_to_the_first_segment():
    # two edges of one object meet at (1, 0); p is equally far from both
    segs = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 1.0], [5.0, 5.0, 6.0, 5.0]])
    obj = np.array([0, 0, 1])
    o, s, d = g.nearest_object(2.0, -1.0, segs, obj, 3)
    assert (o, s) == (0, 0)
    assert d == pytest.approx(math.sqrt(2))


@pytest.mark.parametrize(
    ("p", "edge"),
    [
        ((4.3, 4.4), ((4, 4), (1, 4))),  # corner v2: v1→v2 and v2→v3, the later is v2→v3
        ((4.3, 0.6), ((4, 1), (4, 4))),  # corner v1: v0→v1 and v1→v2 → v1→v2
        ((0.7, 0.6), ((1, 4), (1, 1))),  # v0: v0→v1 and the closing v3→v0 → v3→v0
        ((0.7, 4.4), ((1, 4), (1, 1))),  # v3: v2→v3, v3→v0 → v3→v0
    ],
)
def test_corner_ties_pick_the_authors_later_edge(p, edge):
    # the authors keep the later of equally near edges v_i→v_{i+1} of an obstacle's
    # counter-clockwise ring (docs/model.md#geometry, `<=`); our obstacle segments run in reverse ring order
    from walker.types import EnvironmentSpec, frozen_array
    from walker.world import Environment

    ring = frozen_array(np.array([[1.0, 1.0], [4.0, 1.0], [4.0, 4.0], [1.0, 4.0]]))
    room = frozen_array(np.array([[-6.0, -6.0], [6.0, -6.0], [6.0, 6.0], [-6.0, 6.0]]))
    e = Environment(EnvironmentSpec(boundary=room, obstacles=(ring,), moving_obstacles=()))
    o, s, _ = g.nearest_object(*p, e.segs, e.seg_obj, e.n_segs)
    assert o == 4
    assert {tuple(e.segs[s, :2]), tuple(e.segs[s, 2:])} == {tuple(map(float, v)) for v in edge}


def test_line_and_facing_normals():
    nx, ny = g.line_normal_toward(0.5, -2, 0, 0, 1, 0)
    assert (nx, ny) == pytest.approx((0, -1))
    # beyond the endpoint the line normal ignores the corner; the corner-aware one points at p
    assert g.facing_normal(2, 1, 0, 0, 1, 0, False) == pytest.approx((0, 1))
    assert g.facing_normal(2, 1, 0, 0, 1, 0, True) == pytest.approx((math.sqrt(0.5),) * 2)
    assert g.facing_normal(0.5, 1, 0, 0, 1, 0, True) == pytest.approx((0, 1))


def test_ring_segments_orientation():
    ring = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    inner = g.ring_segments(ring, free_on_left=True)
    outer = g.ring_segments(ring, free_on_left=False)
    # free on the left: the centre is left of boundary edges and right of obstacle edges
    for seg in inner:
        assert g.orientation(*seg, 0.5, 0.5) == 1
    for seg in outer:
        assert g.orientation(*seg, 0.5, 0.5) == -1
    assert len(inner) == len(outer) == 4


# --- the moving polygons' bounding-circle prunes (walker.geometry.scene_ray_cast,
# walker.simulation.frame.moving_clearance): the same values as testing every edge ---------------

def _placed_scene(polys):
    """A unit-square room (static edges) and the regular polygons ``polys`` ((cx, cy, r, sides))
    placed by walker.world.place_polygon: ``(segs, ring_xy, MovingPolygons)``."""
    from walker.world import place_polygon, unit_polygon

    room = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float)
    n_static = 4
    sides = [p[3] for p in polys]
    segs = np.zeros((n_static + sum(sides), 4))
    ring_xy = np.zeros((4 + sum(sides), 2))
    ring_xy[:4] = room
    segs[:4] = np.hstack([room, np.roll(room, -1, axis=0)])
    ring_off = np.cumsum([0, 4] + sides).astype(np.int64)
    unit = np.empty((max(sides, default=3), 2))
    s0, v0 = n_static, 4
    for cx, cy, r, n in polys:
        unit_polygon(n, unit)
        place_polygon(segs, ring_xy, cx, cy, r, unit, n, s0, v0)
        s0 += n
        v0 += n
    mp = g.MovingPolygons(ring_off, n_static, 1, 1 + len(polys),
                          np.array([p[2] for p in polys], dtype=float))
    return segs, ring_xy, mp


_polygons = st.lists(st.tuples(st.floats(-5, 15), st.floats(-5, 15), st.floats(0.05, 3.0),
                               st.integers(3, 32))
                     | st.just((1000.0, 1000.0, 0.25, 16)),  # a parked user
                     min_size=0, max_size=8)


@settings(max_examples=300, deadline=None)
@given(_polygons, st.floats(-5, 15), st.floats(-5, 15), st.floats(-4, 4),
       st.integers(-1, 7), st.integers(0, 31))
def test_scene_ray_cast_equals_every_edge(polys, ox, oy, angle, aim, vertex):
    segs, ring_xy, mp = _placed_scene(polys)
    if 0 <= aim < len(polys):  # aim at a vertex of one polygon: grazing and corner hits
        v = mp.ring_off[1 + aim] + vertex % polys[aim][3]
        angle = math.atan2(ring_xy[v, 1] - oy, ring_xy[v, 0] - ox)
    dx, dy = math.cos(angle), math.sin(angle)
    assert g.scene_ray_cast(ox, oy, dx, dy, segs, ring_xy, mp) == g.ray_cast(
        ox, oy, dx, dy, segs, len(segs))


@settings(max_examples=300, deadline=None)
@given(_polygons, st.floats(-5, 15), st.floats(-5, 15), st.integers(-1, 7), st.integers(0, 31))
def test_moving_clearance_equals_every_edge(polys, px, py, near, vertex):
    from walker.simulation.frame import moving_clearance

    segs, ring_xy, mp = _placed_scene(polys)
    if 0 <= near < len(polys):  # on a vertex of one polygon
        v = mp.ring_off[1 + near] + vertex % polys[near][3]
        px, py = ring_xy[v]
    expected = np.inf
    for k in range(1, mp.n_rings):
        a, b = mp.ring_off[k], mp.ring_off[k + 1]
        d = g.clearance_range(px, py, segs, a, b)  # 4 static edges and 4 static ring vertices
        expected = min(expected, -d if g.point_in_ring(px, py, ring_xy, a, b) else d)
    assert moving_clearance(px, py, segs, ring_xy, mp.ring_off, 4, 1, mp.n_rings,
                            mp.radii) == expected
