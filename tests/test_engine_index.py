"""The engine's switch to walker.geometry.visindex: big worlds query through the index, with the
same results as the plain sweeps; small worlds keep the sweeps (the pinned paper trials of
tests/test_regression.py stay as they are).

``INDEX_MIN_STATIC_EDGES`` is patched to force the index on the bundled worlds (moving obstacles,
other users' bodies) and off on a generated big world; the trials must not change either way.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point
from test_visibility import _check_oracle, _free, worlds

import walker
import walker.geometry.visindex as vi
from walker.analysis.bench import with_waypoints
from walker.controllers.vispoly import explain_frame
from walker.defaults import INDEX_MIN_STATIC_EDGES
from walker.files.bigworlds import big_environment, world_yaml
from walker.files.worldfile import bundled_world, load_world, loads_world
from walker.geometry import is_legal, nearest_object, ray_cast
from walker.geometry.visibility import max_vertices
from walker.types import EnvironmentSpec, Pose

IGNORED = ("wall_time_s",)


def _rows(world, controller, paths, **kw):
    out = []
    for r in walker.simulate(world, controller, paths=paths, seed=0, **kw):
        row = r.row()
        for k in IGNORED:
            row.pop(k, None)
        out.append(row)
    return out


def _big_world(edges: int = 400, waypoints: int = 4):
    room = np.array([[-6.0, -6.0], [6.0, -6.0], [6.0, 6.0], [-6.0, 6.0]])
    text = world_yaml(big_environment("office", edges, seed=3), EnvironmentSpec(boundary=room))
    return with_waypoints(loads_world(text), waypoints)


def test_switch_follows_the_static_edge_count():
    small = load_world(bundled_world("exp1"))
    big = _big_world()
    assert small.virtual.n_static_segs < INDEX_MIN_STATIC_EDGES <= big.virtual.n_static_segs
    assert not vi.engine_index(small.virtual).use
    assert vi.engine_index(big.virtual).use
    assert not vi.engine_index(big.physical).use
    forced = vi.engine_index(small.virtual, use=True, workspace=True)
    assert forced.use and forced.arrays.iparam[2] == small.virtual.n_static_segs
    assert forced.ws.cand.shape[0] >= small.virtual.n_static_segs


@pytest.mark.parametrize("controller", ["vispoly", "arc"])
@pytest.mark.parametrize("name", ["exp1", "exp4"])  # exp4: ORCA walkers in the virtual room
def test_forced_index_gives_the_same_trials_on_the_paper_worlds(monkeypatch, name, controller):
    world = load_world(bundled_world(name))
    if world.path.model == "waypoints":
        world = with_waypoints(world, 12)
    paths = [0, 1] if name == "exp1" else [0]
    plain = _rows(world, controller, paths)
    monkeypatch.setattr(vi, "INDEX_MIN_STATIC_EDGES", 0)
    assert vi.engine_index(world.virtual).use
    assert _rows(world, controller, paths) == plain


@pytest.mark.parametrize("controller", ["vispoly", "arc"])
def test_forced_index_sees_the_other_users(monkeypatch, controller):
    # three users in one room: each user's physical world holds the other two bodies
    world = with_waypoints(load_world(bundled_world("exp2")), 8)
    plain = _rows(world, controller, [0], users=3)
    monkeypatch.setattr(vi, "INDEX_MIN_STATIC_EDGES", 0)
    assert _rows(world, controller, [0], users=3) == plain


@pytest.mark.parametrize("controller", ["vispoly", "arc"])
def test_big_world_trials_equal_the_sweep(monkeypatch, controller):
    world = _big_world()
    indexed = _rows(world, controller, [0, 1])
    monkeypatch.setattr(vi, "INDEX_MIN_STATIC_EDGES", 10**9)
    assert not vi.engine_index(world.virtual).use
    assert _rows(world, controller, [0, 1]) == indexed


def test_explain_frame_on_a_big_world_equals_the_sweep(monkeypatch):
    world = _big_world()
    env = world.virtual
    rng = np.random.default_rng(2)
    poses = []
    while len(poses) < 5:
        x0, y0, x1, y1 = env.bounds
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if is_legal(x, y, env.ring_xy, env.ring_off, env.n_rings):
            poses.append(Pose(x_m=x, y_m=y, heading_rad=rng.uniform(-math.pi, math.pi)))
    phys = Pose(x_m=0.5, y_m=0.25, heading_rad=0.3)
    got = [explain_frame(world, phys, v) for v in poses]
    monkeypatch.setattr(vi, "INDEX_MIN_STATIC_EDGES", 10**9)
    want = [explain_frame(world, phys, v) for v in poses]
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a.virtual_polygon, b.virtual_polygon)
        np.testing.assert_array_equal(a.steer_direction, b.steer_direction)
        assert (a.rotation_gain, a.translation_gain, a.curvature_rad_per_s) == (
            b.rotation_gain, b.translation_gain, b.curvature_rad_per_s)


# --- the index path against the independent oracle (dense ray casting with shapely) ------------


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(worlds(), st.integers(0, 2**32 - 1))
def test_property_engine_index_path_against_the_oracle(world, seed):
    env, p = world
    free = _free(env)
    e = vi.engine_index(env, use=True, workspace=True)
    out = np.empty((max(int(max_vertices(env.n_segs, env.n_static_segs)), 1), 2))
    segs = np.ascontiguousarray(env.segs)
    k = vi.engine_visibility(float(p[0]), float(p[1]), e.use, e.arrays, e.ws, segs, env.n_segs,
                             env.n_static_segs, out, np.empty((15, 1)),
                             np.empty((13, 1), dtype=np.int64))
    if not free.covers(Point(p)):
        assert k == 0
        return
    assert k > 0
    _check_oracle(free, p, out[:k].copy(), np.random.default_rng(seed), n_points=120,
                  n_rays=16, on_boundary=free.boundary.distance(Point(p)) == 0.0)


@pytest.mark.parametrize("kind", ["office", "city"])
def test_engine_ray_cast_and_nearest_equal_the_kernels_on_big_worlds(kind):
    env = loads_world(world_yaml(big_environment(kind, 3000, seed=4))).virtual
    e = vi.engine_index(env)
    assert e.use
    rng = np.random.default_rng(6)
    x0, y0, x1, y1 = env.bounds
    segs = np.ascontiguousarray(env.segs)
    for _ in range(300):
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        a = rng.uniform(0, 2 * math.pi)
        dx, dy = math.cos(a), math.sin(a)
        assert vi.engine_ray_cast(x, y, dx, dy, True, e.arrays, segs, env.n_segs) == \
            ray_cast(x, y, dx, dy, segs, env.n_segs)
        assert vi.engine_nearest_object(x, y, True, e.arrays, segs, env.seg_obj, env.n_segs) == \
            nearest_object(x, y, segs, env.seg_obj, env.n_segs)
