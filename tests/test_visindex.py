"""Tests for walker.geometry.visindex (accelerated exact visibility, ray casts, nearest edges) and
walker.files.bigworlds (generated large worlds).

The reference is the exhaustive sweep ``walker.geometry.visibility.visibility_kernel`` and the kernels of
``walker.geometry``; the index must give the *same* answers (compared bit for bit). The
independent shapely oracle and the hypothesis worlds with degenerate observers come from
tests/test_visibility.py.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point
from test_visibility import (
    DUMBBELL,
    EXP1_PHYSICAL,
    EXP2_VIRTUAL,
    FLUSH,
    L_ROOM,
    MOVING,
    RADIAL,
    ROOM10,
    SPEC_ROOM,
    TINY,
    TOUCH,
    _box,
    _check_oracle,
    _env,
    _free,
    _placed,
    worlds,
)

from walker import load_world, loads_world
from walker.files.bigworlds import KINDS, big_environment, city_block, office_floor, world_yaml
from walker.geometry import clearance, is_legal, nearest_object, ray_cast
from walker.geometry.visibility import max_vertices, visibility_kernel
from walker.geometry.visindex import (
    IndexWorkspace,
    VisibilityIndex,
    index_clearance,
    index_for,
    index_nearest_object,
    index_ray_cast,
    index_visibility,
    index_workspace,
    orient_exact,
)
from walker.world import Environment, place_moving_obstacles

WORLDS = Path(__file__).resolve().parent.parent / "worlds"
_CACHE: dict[int, tuple[Environment, VisibilityIndex]] = {}


def _index(env: Environment) -> VisibilityIndex:
    if id(env) not in _CACHE:
        _CACHE[id(env)] = (env, VisibilityIndex.build(env))
    return _CACHE[id(env)][1]


def _reference(env, segs, n, p):
    out = np.empty((max_vertices(n, env.n_static_segs) + 8, 2))
    k = visibility_kernel(float(p[0]), float(p[1]), segs, n, env.n_static_segs, out)
    return k, out[:max(k, 0)].copy()


def _indexed(ix, segs, n, p, ws=None):
    ws = ix.workspace(n) if ws is None else ws
    out = np.empty((max_vertices(n, ix.n_static) + 8, 2))
    k = index_visibility(float(p[0]), float(p[1]), ix.arrays, segs, n, ix.n_static, out, ws)
    return k, out[:max(k, 0)].copy()


TOL_M = 1e-9
_TALLY = {"equal": 0, "within": 0}


def _assert_same(env, points, segs=None, ix=None, exact=False):
    """index_visibility == visibility_kernel: the same vertex count, every coordinate within
    1e-9 m. Almost always they are equal bit for bit; they differ by rounding when a hidden edge
    lies exactly on a critical ray (the module notes of walker.geometry.visindex). ``exact``: demand
    equality (generic observers, where that case has probability zero)."""
    ix = _index(env) if ix is None else ix
    segs = env.segs if segs is None else np.ascontiguousarray(segs)
    n = len(segs)
    ws = ix.workspace(n)
    for p in points:
        k1, r1 = _reference(env, segs, n, p)
        k2, r2 = _indexed(ix, segs, n, p, ws)
        assert k1 == k2, (tuple(map(float, p)), k1, k2, r1, r2)
        if np.array_equal(r1, r2):
            _TALLY["equal"] += 1
        else:
            assert not exact, (tuple(map(float, p)), r1, r2)
            assert np.abs(r1 - r2).max() <= TOL_M, (tuple(map(float, p)), r1, r2)
            _TALLY["within"] += 1


def _degenerate_points(env: Environment, rng, count=0):
    """Vertices, points 1e-12 beside them, edge midpoints, points collinear with vertex pairs."""
    v = np.unique(env.ring_xy[:env.ring_off[env.n_static_rings]], axis=0)
    segs = env.segs[:env.n_static_segs]
    pts = [*v, *(v + 1e-12), *(v - [1e-12, 0.0]), *(0.5 * (segs[:, :2] + segs[:, 2:]))]
    for _ in range(count):
        a, b = v[rng.integers(len(v))], v[rng.integers(len(v))]
        pts += [a + t * (b - a) for t in (-0.5, 0.25, 0.5, 1.5)]
    return pts


def _random_points(env: Environment, rng, count, legal_only=False):
    x0, y0, x1, y1 = env.bounds
    pts = []
    while len(pts) < count:
        p = rng.uniform((x0 - 0.5, y0 - 0.5), (x1 + 0.5, y1 + 0.5))
        if not legal_only or is_legal(p[0], p[1], env.ring_xy, env.ring_off, env.n_rings):
            pts.append(p)
    return pts


# --- (a) the bundled and hand-made worlds ---------------------------------------------------------

BUNDLED = ["exp1", "exp2", "exp3", "exp4", "exp4-17x12"]


@pytest.mark.parametrize("name", BUNDLED)
@pytest.mark.parametrize("side", ["physical", "virtual"])
def test_bundled_worlds_equal_the_sweep(name, side):
    env = getattr(load_world(WORLDS / f"{name}.yaml"), side)
    rng = np.random.default_rng(1)
    _assert_same(env, _degenerate_points(env, rng, 60))
    _assert_same(env, _random_points(env, rng, 400), exact=True)


FIXED = {"spec": SPEC_ROOM, "exp1": EXP1_PHYSICAL, "exp2": EXP2_VIRTUAL, "L": L_ROOM,
         "dumbbell": DUMBBELL, "flush": FLUSH, "radial": RADIAL, "touch": TOUCH, "tiny": TINY}


@pytest.mark.parametrize("name", FIXED)
def test_hand_made_worlds_equal_the_sweep(name):
    env = FIXED[name]
    rng = np.random.default_rng(2)
    _assert_same(env, _degenerate_points(env, rng, 80))
    _assert_same(env, _random_points(env, rng, 300), exact=True)


def test_moving_obstacles_in_exp4():
    env = load_world(WORLDS / "exp4.yaml").virtual
    rng = np.random.default_rng(3)
    segs, ring = env.segs.copy(), env.ring_xy.copy()
    for _ in range(25):  # the four 8-gons anywhere: across walls, on top of each other
        centres = rng.uniform(-5.3, 5.3, (len(env.moving_obstacles), 2))
        place_moving_obstacles(segs, ring, centres, env.moving_radii, env.moving_sides,
                               env.n_static_segs, int(env.ring_off[env.n_static_rings]))
        _assert_same(env, _random_points(env, rng, 30), segs, exact=True)
        _assert_same(env, segs[env.n_static_segs:, :2], segs)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(-5.5, 5.5), st.floats(-5.5, 5.5)), min_size=3, max_size=3),
       st.tuples(st.floats(-5, 5), st.floats(-5, 5)), st.integers(-1, 35))
def test_property_moving_obstacles_equal_the_sweep(centres, q, vertex):
    segs, _ = _placed(MOVING, np.round(centres, 9))
    p = segs[MOVING.n_static_segs + vertex, :2] if vertex >= 0 else np.round(q, 9)
    _assert_same(MOVING, [p], segs)


# --- (c) degenerate observers (hypothesis worlds of tests/test_visibility.py) ----------------------


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(worlds())
def test_property_degenerate_observers_equal_the_sweep(world):
    env, p = world
    _assert_same(env, [p], ix=VisibilityIndex.build(env))


def test_observer_kinds_against_the_oracle():
    # on an edge, at a vertex, where obstacles touch, beside a tiny edge: oracle and sweep agree
    rng = np.random.default_rng(4)
    for env, p in [(SPEC_ROOM, (0.0, -1.0)), (SPEC_ROOM, (2.0, -1.0)), (TOUCH, (1.0, 1.0)),
                   (FLUSH, (-3.0, 1.5)), (TINY, (1.5, 2.0 + 1e-12)), (L_ROOM, (2.0, 2.0))]:
        k, ring = _indexed(_index(env), env.segs, env.n_segs, p)
        assert k > 0
        free = _free(env)
        _check_oracle(free, p, ring, rng, on_boundary=free.boundary.distance(Point(p)) == 0.0)
        _assert_same(env, [p])


def test_touching_obstacles_and_collinear_vertices():
    # a row of flush boxes on a wall, a box touching it at a corner, vertices on one line
    env = _env(ROOM10, [_box(-5, -5, -3, -4), _box(-3, -5, -1, -4), _box(-1, -5, 1, -4),
                        _box(1, -4, 2, -3), _box(3, 0, 4, 1), _box(-4, 0, -3, 1)])
    rng = np.random.default_rng(5)
    pts = _degenerate_points(env, rng, 200)
    pts += [(x, y) for x in np.arange(-5, 5.01, 0.5) for y in (-4.0, -3.0, 0.0, 1.0)]
    _assert_same(env, pts)
    _assert_same(env, _random_points(env, rng, 200), exact=True)


# --- (b) generated large worlds ---------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("edges", [20, 21, 22, 23, 37, 200, 2000])
def test_bigworlds_are_valid_world_files_with_exact_edge_counts(kind, edges):
    spec = big_environment(kind, edges, seed=edges)
    world = loads_world(world_yaml(spec), source=f"{kind}.yaml")  # the loader's checks
    assert world.virtual.n_static_segs == edges
    assert all(np.array_equal(a, b) for a, b in zip(world.virtual.obstacles, spec.obstacles,
                                                    strict=True))
    again = big_environment(kind, edges, seed=edges)
    assert all(np.array_equal(a, b) for a, b in zip(again.obstacles, spec.obstacles, strict=True))


def test_bigworlds_arguments():
    with pytest.raises(ValueError, match="target edge count"):
        office_floor(np.random.default_rng(0), 19)
    with pytest.raises(ValueError, match="kind must be one of"):
        big_environment("forest", 100)
    assert Environment(city_block(np.random.default_rng(0), 20000)).n_static_segs == 20000


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("edges", [20, 200, 2000])
def test_bigworlds_equal_the_sweep(kind, edges):
    env = Environment(big_environment(kind, edges, seed=7))
    rng = np.random.default_rng(edges)
    _assert_same(env, _degenerate_points(env, rng, 40)[:600])
    _assert_same(env, _random_points(env, rng, 200), exact=True)


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("edges", [10000, 20000])
def test_huge_worlds_equal_the_sweep(kind, edges):
    env = Environment(big_environment(kind, edges, seed=8))
    rng = np.random.default_rng(edges)
    deg = _degenerate_points(env, rng, 5)
    pts = [deg[i] for i in rng.choice(len(deg), 20, replace=False)]
    _assert_same(env, pts)
    _assert_same(env, _random_points(env, rng, 25, legal_only=True), exact=True)


@pytest.mark.parametrize("kind", KINDS)
def test_bigworlds_with_moving_obstacles_equal_the_sweep(kind):
    from dataclasses import replace

    from walker.types import MovingObstacleSpec, frozen_array

    spec = big_environment(kind, 2000, seed=5)
    x0, y0 = spec.boundary.min(axis=0)
    x1, y1 = spec.boundary.max(axis=0)
    r = 0.5 if kind == "office" else 3.0
    moving = tuple(MovingObstacleSpec(radius_m=r, sides=8, trajectory=frozen_array([[x0, y0]]))
                   for _ in range(5))
    env = Environment(replace(spec, moving_obstacles=moving))
    rng = np.random.default_rng(15)
    segs, ring = env.segs.copy(), env.ring_xy.copy()
    for _ in range(15):  # anywhere: across walls and buildings, overlapping each other
        pts = _random_points(env, rng, 20, legal_only=True)
        centres = np.array([p + rng.uniform(-3 * r, 3 * r, 2) for p in pts[:5]])
        place_moving_obstacles(segs, ring, centres, env.moving_radii, env.moving_sides,
                               env.n_static_segs, int(env.ring_off[env.n_static_rings]))
        _assert_same(env, pts, segs, exact=True)
        _assert_same(env, segs[env.n_static_segs:, :2], segs)


@pytest.mark.parametrize("kind", KINDS)
def test_bigworlds_against_the_shapely_oracle(kind):
    env = Environment(big_environment(kind, 2000, seed=9))
    free = _free(env)
    rng = np.random.default_rng(10)
    pts = _random_points(env, rng, 5, legal_only=True) + [tuple(env.ring_xy[7])]
    for p in pts:
        if not free.covers(Point(p)):
            continue
        k, ring = _indexed(_index(env), env.segs, env.n_segs, p)
        _check_oracle(free, p, ring, rng, n_points=150, n_rays=32,
                      on_boundary=free.boundary.distance(Point(p)) == 0.0)


# --- contracts ----------------------------------------------------------------------------------------


def test_kernel_contracts():
    env = EXP2_VIRTUAL
    ix = _index(env)
    n, ns = env.n_segs, env.n_static_segs
    ws = ix.workspace(n)
    small = np.empty((3, 2))
    k = index_visibility(0.5, 3.0, ix.arrays, env.segs, n, ns, small, ws)
    assert k < -3 and k == visibility_kernel(0.5, 3.0, env.segs, n, ns, small)
    assert index_visibility(50.0, 0.0, ix.arrays, env.segs, n, ns, small, ws) == 0
    assert index_visibility(0.0, 0.0, ix.arrays, env.segs, n, ns, small, ws) == 0  # in a box
    with pytest.raises(ValueError, match="n_static"):
        index_visibility(0.5, 3.0, ix.arrays, env.segs, n, ns - 1, small, ws)
    tiny = IndexWorkspace(*(np.empty((15, 3)) if f == "fw" else getattr(ws, f)
                            for f in IndexWorkspace._fields))
    with pytest.raises(ValueError, match="workspace too small"):
        index_visibility(0.5, 3.0, ix.arrays, env.segs, n, ns, small, tiny)
    with pytest.raises(ValueError, match="n_static"):
        index_workspace(ix, n, ns + 1)
    with pytest.raises(ValueError, match="not in the free space"):
        ix.visibility_polygon(env, (0.0, 0.0))
    assert np.array_equal(ix.visibility_polygon(env, (0.5, 3.0)), _reference(env, env.segs, n,
                                                                              (0.5, 3.0))[1])


def _direct_ring(env, p):
    """The fast path of index_visibility alone: the ring, or None if it defers to the sweep."""
    import walker.geometry.visindex.expansion as vi

    ix = _index(env)
    ws = ix.workspace(env.n_segs)
    out = np.empty((4 * env.n_segs + 8, 2))
    k = vi._locate(p[0], p[1], ix.arrays, ws.starts, ws.ex)
    nrec = vi._expand(p[0], p[1], ix.arrays, ws, k)
    if k != 1 or not vi._robustly_inside(p[0], p[1], ix.arrays, ws.starts[0]):
        return None
    d = vi._direct(p[0], p[1], ix.arrays, env.segs, out, ws, nrec)
    return None if d == vi._DEGENERATE else out[:d].copy()


@pytest.mark.parametrize("kind", KINDS)
def test_direct_path_is_taken_and_equals_the_sweep(kind):
    env = Environment(big_environment(kind, 2000, seed=4))
    rng = np.random.default_rng(14)
    pts = _random_points(env, rng, 300, legal_only=True)
    taken = 0
    for p in pts:
        ring = _direct_ring(env, p)
        if ring is not None:
            taken += 1
            k, ref = _reference(env, env.segs, env.n_segs, p)
            assert np.array_equal(ring, ref), p
    assert taken >= 0.9 * len(pts)
    # exact collinearities: shadows through box corners (taken), an edge pointing at p (left)
    assert np.array_equal(_direct_ring(SPEC_ROOM, (0.0, -3.0)),
                          _reference(SPEC_ROOM, SPEC_ROOM.segs, SPEC_ROOM.n_segs, (0.0, -3.0))[1])
    assert _direct_ring(RADIAL, (0.0, 0.0)) is None


def test_index_for_builds_once_per_environment():
    env = Environment(big_environment("city", 200, seed=2))
    assert index_for(env) is index_for(env)
    assert index_for(env).n_static == env.n_static_segs
    other = Environment(big_environment("city", 200, seed=2))
    assert index_for(other) is not index_for(env)


def test_overflowing_workspace_falls_back_to_every_edge():
    env = Environment(big_environment("office", 200, seed=1))
    ix = _index(env)
    ws = ix.workspace(env.n_segs)
    ws = ws._replace(stack=np.empty((2, 4), dtype=np.int64), starts=np.empty(1, dtype=np.int64))
    rng = np.random.default_rng(11)
    pts = _degenerate_points(env, rng)[:80] + _random_points(env, rng, 40)
    for p in pts:
        k1, r1 = _reference(env, env.segs, env.n_segs, p)
        k2, r2 = _indexed(ix, env.segs, env.n_segs, p, ws)
        assert k1 == k2 and np.array_equal(r1, r2)


def test_crossing_static_edges_are_refused():
    from walker.types import EnvironmentSpec, frozen_array

    bow = frozen_array([[0, 0], [4, 0], [4, 4], [0, 4]])
    spec = EnvironmentSpec(boundary=bow, obstacles=(frozen_array([[1, 1], [3, 1], [3, 3], [1, 3]]),
                                                    frozen_array([[2, 2], [3.5, 2], [3.5, 3.5]])))
    with pytest.raises(ValueError, match="cross"):
        VisibilityIndex.build(Environment(spec))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(-2**20, 2**20), min_size=6, max_size=6), st.integers(0, 60),
       st.sampled_from([1.0, 1e-3, 2.0 ** -30]))
def test_orient_exact_matches_rational_arithmetic(c, shift, scale):
    # nearly collinear triples: b, c on the line through a, perturbed by a few ulps
    ax, ay = c[0] * scale, c[1] * scale
    bx, by = ax + c[2] * scale, ay + c[3] * scale
    t = 0.5 + shift / 64
    cx = ax + t * (bx - ax) + c[4] * 2.0 ** -40 * scale
    cy = ay + t * (by - ay) + c[5] * 2.0 ** -40 * scale
    F = Fraction
    exact = (F(bx) - F(ax)) * (F(cy) - F(ay)) - (F(by) - F(ay)) * (F(cx) - F(ax))
    assert orient_exact(ax, ay, bx, by, cx, cy, np.empty(16)) == (exact > 0) - (exact < 0)


# --- ray casts, clearance, nearest objects --------------------------------------------------------


def _ray_cases(env, rng, count):
    v = env.ring_xy
    for _ in range(count):
        o = rng.uniform(*np.reshape(env.bounds, (2, 2)))
        kind = rng.integers(4)
        if kind == 0:
            th = rng.uniform(0, 2 * math.pi)
        elif kind == 1:
            th = rng.integers(4) * math.pi / 2  # axis-aligned
        elif kind == 2:  # through a vertex
            w = v[rng.integers(len(v))] - o
            th = math.atan2(w[1], w[0])
        else:  # from a vertex
            o = v[rng.integers(len(v))]
            th = rng.integers(20) * 2 * math.pi / 20  # R2FD's directions
        yield o, math.cos(th), math.sin(th)


@pytest.mark.parametrize(("kind", "edges"), [("office", 20), ("office", 2000), ("city", 200),
                                             ("city", 2000)])
def test_ray_cast_clearance_nearest_equal_the_reference(kind, edges):
    env = Environment(big_environment(kind, edges, seed=3))
    ix = _index(env)
    rng = np.random.default_rng(12)
    segs, n = env.segs, env.n_segs
    for o, dx, dy in _ray_cases(env, rng, 1500):
        assert index_ray_cast(o[0], o[1], dx, dy, ix.arrays, segs, n) == ray_cast(
            o[0], o[1], dx, dy, segs, n)
    pts = _random_points(env, rng, 800) + list(env.ring_xy) + [
        (x, y) for x in np.linspace(*env.bounds[::2], 13) for y in np.linspace(*env.bounds[1::2], 7)]
    for p in pts:
        px, py = float(p[0]), float(p[1])
        assert index_clearance(px, py, ix.arrays, segs, n) == clearance(px, py, segs, n)
        assert index_nearest_object(px, py, ix.arrays, segs, env.seg_obj, n) == nearest_object(
            px, py, segs, env.seg_obj, n)


def test_nearest_ties_and_moving_edges():
    env = load_world(WORLDS / "exp4.yaml").virtual
    ix = _index(env)
    rng = np.random.default_rng(13)
    segs, ring = env.segs.copy(), env.ring_xy.copy()
    for _ in range(20):
        centres = rng.uniform(-5.5, 5.5, (len(env.moving_obstacles), 2))
        place_moving_obstacles(segs, ring, centres, env.moving_radii, env.moving_sides,
                               env.n_static_segs, int(env.ring_off[env.n_static_rings]))
        for p in [*_random_points(env, rng, 40), (0.0, 0.0), (4.5, 4.5), (-4.5, 4.5), (5.0, 5.0)]:
            px, py = float(p[0]), float(p[1])  # (±4.5, 4.5): two walls equally near
            for n in (env.n_static_segs, env.n_segs):
                assert index_nearest_object(px, py, ix.arrays, segs, env.seg_obj, n) == \
                    nearest_object(px, py, segs, env.seg_obj, n)
                th = rng.uniform(0, 2 * math.pi)
                dx, dy = math.cos(th), math.sin(th)
                assert index_ray_cast(px, py, dx, dy, ix.arrays, segs, n) == ray_cast(
                    px, py, dx, dy, segs, n)
    # outside the grid: everything is tested
    for p in [(40.0, 3.0), (-7.0, -9.0)]:
        assert index_clearance(*p, ix.arrays, env.segs, env.n_segs) == clearance(
            *p, env.segs, env.n_segs)
        assert index_ray_cast(*p, -1.0, 0.0, ix.arrays, env.segs, env.n_segs) == ray_cast(
            *p, -1.0, 0.0, env.segs, env.n_segs)
