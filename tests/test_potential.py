"""Tests for walker.geometry.potential: the P2R potential U = Σ 1/d (docs/model.md#potential) and its
three descent directions, against hand-computed values, finite differences and an
independent brute-force reading of the authors' 120-sample rule."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import EXP1_PHYSICAL, EXP2_PHYSICAL, box, env, moving

from walker.geometry.potential import (
    CANDIDATE_STEP_M,
    N_CANDIDATES,
    FieldLayout,
    descent_at,
    descent_direction,
    neg_gradient,
    potential,
)
from walker.world import Environment

SQUARE = Environment(env(box(-5, -5, 5, 5)))
CORRIDOR = Environment(env(box(-10, -1, 10, 1)))
# an L-shaped room: the edge (10, 4) → (4, 4) has the vertical arm on its outer side
L_ROOM = Environment(env([[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10]]))


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


# --- an independent reference: shapely for legality, numpy for distances ------------------------
def _objects(e: Environment, centres=None, moving_mode="centre"):
    """Each proximity object as (segments (k, 4)) or ('point', xy)."""
    objs = []
    b = e.boundary
    for i in range(len(b)):
        objs.append(np.array([[*b[i], *b[(i + 1) % len(b)]]]))
    for ring in e.obstacles:
        objs.append(np.hstack([ring, np.roll(ring, -1, axis=0)]))
    for k, m in enumerate(e.moving_obstacles):
        c = np.asarray(centres[k] if centres is not None else m.trajectory[0], dtype=float)
        if moving_mode == "centre":
            objs.append(c)
        else:
            ang = 2 * np.pi * np.arange(m.sides) / m.sides
            ring = c + m.radius_m * np.column_stack([np.cos(ang), np.sin(ang)])
            objs.append(np.hstack([ring, np.roll(ring, -1, axis=0)]))
    return objs


def _distance(q, obj):
    """Distances from points q (n, 2) to one object."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if obj.ndim == 1:
        return np.hypot(*(q - obj).T)
    a, b = obj[:, :2], obj[:, 2:]
    e = b - a
    w = q[:, None, :] - a[None]
    t = np.clip(np.einsum("nij,ij->ni", w, e) / np.einsum("ij,ij->i", e, e), 0, 1)
    return np.min(np.hypot(*(w - t[..., None] * e).transpose(2, 0, 1)), axis=1)


def _reference_potential(e, q, centres=None, moving_mode="centre"):
    """U at points q (n, 2) (or one point: a float)."""
    u = sum(1.0 / _distance(q, o) for o in _objects(e, centres, moving_mode))
    return float(u[0]) if np.ndim(q) == 1 else u


def _legal(e: Environment, q, centres=None):
    """Strictly inside the boundary and not strictly inside an obstacle, for points q (n, 2)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    ok = shapely.contains_xy(e.boundary_polygon, q[:, 0], q[:, 1])
    rings = list(e.obstacles)
    for k, m in enumerate(e.moving_obstacles):
        c = np.asarray(centres[k] if centres is not None else m.trajectory[0], dtype=float)
        ang = 2 * np.pi * np.arange(m.sides) / m.sides
        rings.append(c + m.radius_m * np.column_stack([np.cos(ang), np.sin(ang)]))
    for r in rings:
        ok &= ~shapely.contains_xy(shapely.Polygon(r), q[:, 0], q[:, 1])
    return ok


def _reference_sampled(e, q, centres=None, moving_mode="centre"):
    """(k, U values) of the authors' rule: smallest U over the legal candidates, later k on ties."""
    a = 2 * np.pi * np.arange(N_CANDIDATES) / N_CANDIDATES
    c = np.asarray(q, dtype=float) + CANDIDATE_STEP_M * np.column_stack([np.cos(a), np.sin(a)])
    us = np.where(_legal(e, c, centres), _reference_potential(e, c, centres, moving_mode), np.nan)
    best = np.nanmin(us)
    return int(np.flatnonzero(us == best)[-1]), us


def _random_points(e: Environment, rng, n, near=0.15):
    """Legal points, half of them within ``near`` + 0.7 m of an edge (where resets happen)."""
    x0, y0, x1, y1 = e.bounds
    walls = shapely.union_all([shapely.LineString(np.vstack([r, r[:1]]))
                               for r in (e.boundary, *e.obstacles)])
    out = []
    while len(out) < n:
        q = rng.uniform([x0, y0], [x1, y1])
        if not _legal(e, q)[0]:
            continue
        if len(out) % 2 and shapely.distance(walls, shapely.Point(q)) > 0.7 + near:
            continue
        out.append(q)
    return out


# --- hand-computed values -----------------------------------------------------------------------
def test_square_room_values():
    # four walls at 5 m from the centre
    assert potential(SQUARE, (0.0, 0.0)) == pytest.approx(0.8, abs=1e-15)
    # at (3, 0): 1/2 + 1/8 + 2/5 (the nearest points of the walls y = ±5 are (3, ±5))
    assert potential(SQUARE, (3.0, 0.0)) == pytest.approx(0.5 + 0.125 + 2 / 5, abs=1e-14)
    # −∇U = (−2)/2³ + 8/8³ = −0.234375 (a worked example)
    assert neg_gradient(SQUARE, (3.0, 0.0)) == pytest.approx([-0.234375, 0.0], abs=1e-15)
    g, k = descent_direction(SQUARE, (3.0, 0.0), return_index=True)
    assert k == 60
    assert g == pytest.approx([-1.0, 0.0], abs=1e-15)
    assert descent_direction(SQUARE, (3.0, 0.0), mode="analytic") == pytest.approx([-1.0, 0.0])


def test_potential_on_an_edge_is_infinite():
    assert potential(SQUARE, (5.0, 1.0)) == math.inf


def test_potential_matches_an_independent_distance_computation():
    rng = np.random.default_rng(7)
    for spec in (EXP1_PHYSICAL, EXP2_PHYSICAL):
        e = Environment(spec)
        for q in _random_points(e, rng, 20):
            assert potential(e, q) == pytest.approx(_reference_potential(e, q), rel=1e-12)


def test_each_boundary_edge_is_its_own_object_each_obstacle_one():
    # a box obstacle counts once (its nearest edge), a wall per edge: at (0, 0) in the square
    # with a 2×2 box centred at (3, 0): 0.8 + 1/(3 − 1)
    e = Environment(env(box(-5, -5, 5, 5), [box(2, -1, 4, 1)]))
    assert potential(e, (0.0, 0.0)) == pytest.approx(0.8 + 0.5, abs=1e-15)


def test_symmetric_room_has_zero_gradient_at_its_centre():
    for e in (SQUARE, Environment(EXP1_PHYSICAL)):
        assert neg_gradient(e, (0.0, 0.0)) == pytest.approx([0.0, 0.0], abs=1e-15)
        assert descent_direction(e, (0.0, 0.0), mode="analytic").tolist() == [0.0, 0.0]
        # the field is symmetric under the room's mirror images
        rng = np.random.default_rng(3)
        for x, y in rng.uniform(-0.9, 0.9, (20, 2)):
            u = potential(e, (x, y))
            for q in ((-x, y), (x, -y), (y, x), (-y, -x)):
                assert potential(e, q) == pytest.approx(u, rel=1e-13)
            gx, gy = neg_gradient(e, (x, y))
            assert neg_gradient(e, (-x, y)) == pytest.approx([-gx, gy], rel=1e-12, abs=1e-15)
            assert neg_gradient(e, (y, x)) == pytest.approx([gy, gx], rel=1e-12, abs=1e-15)


def test_analytic_gradient_matches_finite_differences():
    # the exact −∇U option against a central difference of U itself
    rng = np.random.default_rng(11)
    h = 1e-6
    for spec in (EXP1_PHYSICAL, EXP2_PHYSICAL):
        e = Environment(spec)
        for q in _random_points(e, rng, 30):
            fd = [-(potential(e, q + d) - potential(e, q - d)) / (2 * h)
                  for d in (np.array([h, 0.0]), np.array([0.0, h]))]
            g = neg_gradient(e, q)
            assert np.linalg.norm(g - fd) <= 1e-6 * max(1.0, np.linalg.norm(g)), q


def test_sampled_descent_follows_the_gradient_for_small_steps():
    # with a 10 µm step the sampled minimiser is the 3° candidate nearest −∇U
    e = Environment(EXP1_PHYSICAL)
    lay = FieldLayout.from_env(e)
    iscr, fscr = lay.scratch()
    rng = np.random.default_rng(5)
    for q in _random_points(e, rng, 20):
        g = neg_gradient(e, q)
        _, _, k = descent_at(q[0], q[1], lay.field(e.segs, np.zeros((0, 2)), 0), e.ring_xy,
                             e.ring_off, e.n_rings, 0, lay.cand, 1e-5, iscr, fscr)
        nearest = round(math.atan2(g[1], g[0]) / (2 * math.pi) * N_CANDIDATES) % N_CANDIDATES
        assert (k - nearest) % N_CANDIDATES in (0, 1, N_CANDIDATES - 1), q


def test_sampled_and_analytic_in_a_corridor():
    # corridor y ∈ [-1, 1], x ∈ [-10, 10], at (-5, 0.4): −∇U = (5/125 − 15/3375, −0.6/0.6³ +
    # 1.4/1.4³) → 89.1° below +x; U on the 0.1 m circle is lowest straight down (k = 90; the
    # quadratic model puts the optimum 1.4° toward +x, and 273° is worse by ~1e-5)
    q = (-5.0, 0.4)
    g = neg_gradient(CORRIDOR, q)
    assert g == pytest.approx([0.04 - 15 / 3375, -0.6 / 0.216 + 1.4 / 1.4**3])
    assert math.degrees(math.atan2(g[1], g[0])) == pytest.approx(-89.1, abs=0.01)
    s, k = descent_direction(CORRIDOR, q, return_index=True)
    assert k == 90
    assert s == pytest.approx([0.0, -1.0], abs=1e-15)


def test_sampled_matches_brute_force_reading():
    rng = np.random.default_rng(1)
    for spec in (EXP1_PHYSICAL, EXP2_PHYSICAL, L_ROOM.spec):
        e = Environment(spec)
        for q in _random_points(e, rng, 40):
            g, k = descent_direction(e, q, return_index=True)
            ref, us = _reference_sampled(e, q)
            assert k == ref or us[k] == pytest.approx(us[ref], rel=1e-12), (q, k, ref)
            a = 2 * math.pi * k / N_CANDIDATES
            assert g == pytest.approx([math.cos(a), math.sin(a)], abs=1e-15)


def test_sampled_ties_go_to_the_later_candidate():
    # exact ties need exact arithmetic: a room 8 × 1.5 m, two candidates straight up and down at
    # 0.25 m from the centre; every distance (0.5, 1, 4) and every 1/d is a power of two, so
    # U = 0.25 + 0.25 + 2 + 1 for both, bit for bit. The later candidate wins (docs/model.md#potential)
    e = Environment(env(box(-4, -0.75, 4, 0.75)))
    lay = FieldLayout.from_env(e)
    iscr, fscr = lay.scratch()
    for cand, k_expect in (([[0.0, 1.0], [0.0, -1.0]], 1), ([[0.0, -1.0], [0.0, 1.0]], 1)):
        c = np.array(cand)
        gx, gy, k = descent_at(0.0, 0.0, lay.field(e.segs, np.zeros((0, 2)), 0), e.ring_xy,
                               e.ring_off, e.n_rings, 0, c, 0.25, iscr, fscr)
        assert k == k_expect
        assert (gx, gy) == tuple(c[k_expect])
    assert potential(e, (0.0, 0.25)) == potential(e, (0.0, -0.25)) == 3.5


def test_sampled_matches_brute_force_at_corners_and_in_a_notch():
    # where several edges of one obstacle compete (the kernel prunes the far ones): around the
    # corners of a box and inside the notch of a U-shaped obstacle
    u_shape = [[1, 1], [3, 1], [3, 3], [2.6, 3], [2.6, 1.4], [1.4, 1.4], [1.4, 3], [1, 3]]
    e = Environment(env(box(-5, -5, 5, 5), [box(-3, -3, -1, -1), u_shape]))
    rng = np.random.default_rng(9)
    corners = [(-3, -3), (-1, -3), (-1, -1), (-3, -1), (1, 1), (3, 1), (3, 3), (1, 3)]
    points = [np.array(c) + rng.uniform(-0.4, 0.4, 2) for c in corners for _ in range(12)]
    points += [np.array([rng.uniform(1.45, 2.55), rng.uniform(1.45, 3.2)]) for _ in range(40)]
    n = 0
    for q in points:
        if not _legal(e, q)[0]:
            continue
        n += 1
        _, k = descent_direction(e, q, return_index=True)
        ref, us = _reference_sampled(e, q)
        assert k == ref or us[k] == pytest.approx(us[ref], rel=1e-12), (q, k, ref)
    assert n > 80


def test_sampled_skips_illegal_candidates():
    # 0.05 m from the wall x = 5 the half circle beyond the wall is illegal; the lowest U of the
    # legal half is straight back (k = 60), never a candidate past the wall
    g, k = descent_direction(SQUARE, (4.95, 0.3), return_index=True)
    assert k == 60
    # in a corner pocket only candidates inside the room count
    g, k = descent_direction(SQUARE, (4.96, 4.97), return_index=True)
    assert 4.96 + CANDIDATE_STEP_M * g[0] < 5 and 4.97 + CANDIDATE_STEP_M * g[1] < 5
    assert k == _reference_sampled(SQUARE, (4.96, 4.97))[0]


def test_no_legal_candidate_falls_back_to_the_analytic_direction():
    g, k = descent_direction(SQUARE, (6.0, 0.0), return_index=True)  # outside the room
    assert k == -1
    assert g == pytest.approx(descent_direction(SQUARE, (6.0, 0.0), mode="analytic"))


def test_openrdw2_weighs_by_one_over_d_squared_and_filters_outer_edges():
    # square at (3, 0): Σ (q − o)/d² = (−2)/4 + 8/64 → still straight back
    assert descent_direction(SQUARE, (3.0, 0.0), mode="openrdw2") == pytest.approx([-1.0, 0.0])
    # L room at (2, 6): the edge (10, 4) → (4, 4) is behind its own line (the user is above
    # y = 4 in the vertical arm) and is skipped; every other edge counts with weight 1/d²
    q = np.array([2.0, 6.0])
    nearest = {  # nearest point of each edge from (2, 6)
        "bottom": (2.0, 0.0), "right": (10.0, 4.0), "arm_inner": (4.0, 6.0),
        "top": (2.0, 10.0), "left": (0.0, 6.0),
    }
    expect = sum((q - o) / np.sum((q - np.array(o)) ** 2) for o in nearest.values())
    got = descent_direction(L_ROOM, q, mode="openrdw2")
    assert got == pytest.approx(_unit(expect))
    # the analytic direction keeps the skipped edge (nearest point (4, 4)) and uses 1/d³
    skipped = (q - (4.0, 4.0)) / 8**1.5
    full = sum((q - o) / np.sum((q - np.array(o)) ** 2) ** 1.5 for o in nearest.values()) + skipped
    assert descent_direction(L_ROOM, q, mode="analytic") == pytest.approx(_unit(full))
    assert not np.allclose(got, _unit(full), atol=1e-3)


def test_moving_obstacle_as_centre_or_polygon():
    e = Environment(env(box(-5, -5, 5, 5), moving=[moving([[2.0, 0.0]], radius=0.5, sides=8)]))
    # authors: the centre point, 2 m away; polygon: the octagon's vertex at 180°, 1.5 m away
    assert potential(e, (0.0, 0.0)) == pytest.approx(0.8 + 1 / 2.0)
    assert potential(e, (0.0, 0.0), moving="polygon") == pytest.approx(0.8 + 1 / 1.5)
    rng = np.random.default_rng(2)
    for q in _random_points(Environment(env(box(-5, -5, 5, 5))), rng, 30):
        if not _legal(e, q)[0]:
            continue
        for mode in ("centre", "polygon"):
            _, k = descent_direction(e, q, moving=mode, return_index=True)
            ref, us = _reference_sampled(e, q, moving_mode=mode)
            assert k == ref or us[k] == pytest.approx(us[ref], rel=1e-12), (q, mode)


def test_moving_obstacle_position_comes_from_the_observation():
    from conftest import make_world

    from walker.observation import Observation

    world = make_world(env(box(-10, -1, 10, 1), moving=[moving([[0.0, 0.0]])]),
                       env(box(-10, -1, 10, 1)))
    # the same query point with the obstacle 1 m ahead (+x) or 1 m behind
    for cx, expect in ((1.0, -1.0), (-1.0, 1.0)):
        obs = Observation.single(world, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                 physical_moving=np.array([[cx, 0.0]]))
        g = descent_direction(obs.physical, (0.0, 0.0))
        assert g == pytest.approx([expect, 0.0], abs=1e-12)


def test_bad_mode_names():
    with pytest.raises(ValueError, match="mode must be one of 'sampled', 'analytic', 'openrdw2'"):
        descent_direction(SQUARE, (0.0, 0.0), mode="exact")
    with pytest.raises(ValueError, match="moving must be one of"):
        potential(SQUARE, (0.0, 0.0), moving="disc")


def test_wrappers_do_not_mutate_or_depend_on_call_order():
    e = Environment(EXP2_PHYSICAL)
    before = (e.segs.copy(), e.ring_xy.copy())
    q = (0.3, -1.7)
    first = descent_direction(e, q)
    descent_direction(e, (4.0, 4.0))
    assert descent_direction(e, q).tolist() == first.tolist()
    assert np.array_equal(e.segs, before[0]) and np.array_equal(e.ring_xy, before[1])
