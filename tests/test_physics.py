"""pymunk contacts: the buffer sensor and the hull, per slot (docs/model.md#facing)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import box, env, moving

from walker.simulation.physics import SLOTS_PER_SPACE, BatchSpace
from walker.world import Environment


def space(n_slots, with_moving=False):
    spec = env(box(-5, -5, 5, 5).tolist(), [box(-1, -1, 1, 1)],
               [moving([[3.0, 3.0]])] if with_moving else [])
    e = Environment(spec)
    return BatchSpace(e, n_slots, hull_radius_m=0.5, buffer_radius_m=0.7), e


def contacts(bs, xy, mov=None):
    xy = np.asarray(xy, dtype=float)
    k = bs.n_moving
    mov = np.zeros((len(xy), k, 2)) if mov is None else np.asarray(mov, dtype=float)
    bs.step(np.zeros_like(xy), xy, 0.05, mov, mov)
    return bs.contacts()


@pytest.mark.parametrize(
    ("x", "touch", "overlap"),
    [(4.0, False, False), (4.29, False, False), (4.31, True, False), (4.49, True, False),
     (4.51, True, True)],
)
def test_buffer_and_hull_against_a_wall(x, touch, overlap):
    bs, _ = space(1)
    t, o = contacts(bs, [[x, 0.0]])
    assert (t[0], o[0]) == (touch, overlap)


def test_corner_contact_uses_euclidean_distance():
    bs, _ = space(2)
    # 0.65 m from the obstacle corner (1, 1) along the diagonal: touching; 0.75 m: not
    d1, d2 = 1 + 0.65 / np.sqrt(2), 1 + 0.75 / np.sqrt(2)
    t, o = contacts(bs, [[d1, d1], [d2, d2]])
    assert t.tolist() == [True, False] and not o.any()


def test_slots_are_isolated_across_spaces():
    n = SLOTS_PER_SPACE + 5
    bs, _ = space(n)
    xy = np.full((n, 2), -3.0)
    xy[0] = xy[SLOTS_PER_SPACE + 1] = [4.4, 0.0]  # only these two touch a wall
    t, o = contacts(bs, xy)
    assert np.flatnonzero(t).tolist() == [0, SLOTS_PER_SPACE + 1]
    assert not o.any()


def test_moving_obstacle_touches_only_its_own_slot():
    bs, _ = space(3, with_moving=True)
    xy = [[3.0, 3.6], [3.0, 3.6], [-3.0, -3.0]]
    mov = [[[3.0, 3.0]], [[0.0, -3.0]], [[-3.0, -4.15]]]
    t, o = contacts(bs, xy, mov)
    # slot 0: its 8-gon (r 0.5, vertex at (3, 3.5)) is 0.1 m from the centre: hull overlap;
    # slot 1: its own obstacle is elsewhere (slot 0's sits at the same place) -> no contact;
    # slot 2: the 8-gon's top vertex is 0.65 m from the centre -> buffer only
    assert t.tolist() == [True, False, True]
    assert o.tolist() == [True, False, False]


def test_without_a_hull_only_the_buffer_reports():
    # the physical space of a default run has no hull (walker.simulation.sim.SimOptions.hull_check is off)
    e = Environment(env(box(-5, -5, 5, 5).tolist(), [box(-1, -1, 1, 1)]))
    bs = BatchSpace(e, 3, hull_radius_m=None, buffer_radius_m=0.7)
    t, o = contacts(bs, [[4.51, 0.0], [4.9, 0.0], [4.0, 0.0]])
    assert t.tolist() == [True, True, False]
    assert not o.any()


def test_no_contact_lingers_after_separation():
    # pymunk keeps an arbiter collision_persistence steps (default 3); contacts must end at once
    bs, _ = space(1)
    got = [tuple(bool(a[0]) for a in contacts(bs, [[x, 0.0]])) for x in (0.0, 4.4, 4.6, 3.0, 3.0)]
    assert got == [(False, False), (True, False), (True, True), (False, False), (False, False)]


@pytest.mark.parametrize("target", ["wall", "corner", "moving edge", "moving vertex"])
def test_a_contact_needs_the_body_within_its_radius(target):
    """What the fused loop's virtual margin relies on (walker.defaults.VIRTUAL_CONTACT_MARGIN_M):
    pymunk reports the hull's overlap only within its radius, also in the step right after an
    overlap, down to a gap of 1e-12 m, at coordinates away from the origin."""
    import math

    from walker.defaults import VIRTUAL_CONTACT_MARGIN_M

    off = np.array([350.0, -120.0])
    spec = env((box(-5, -5, 5, 5) + off).tolist(), [(box(-1, -1, 1, 1) + off).tolist()],
               [moving([(off + 3.0).tolist()])])
    e = Environment(spec)
    bs = BatchSpace(e, 1, hull_radius_m=0.5, buffer_radius_m=None)
    mov = np.array([[off + 3.0]])
    # a unit direction away from the nearest feature and the feature's distance from `base`
    base, u = {
        "wall": (off + [5.0, 0.0], np.array([-1.0, 0.0])),
        "corner": (off + [1.0, 1.0], np.array([1.0, 1.0]) / math.sqrt(2)),
        "moving edge": (off + 3.0 + 0.5 * math.cos(math.pi / 8) * np.array(
            [math.cos(math.pi / 8), math.sin(math.pi / 8)]),
            np.array([math.cos(math.pi / 8), math.sin(math.pi / 8)])),
        "moving vertex": (off + [3.5, 3.0], np.array([1.0, 0.0])),
    }[target]
    old = base + 0.4 * u
    for gap in (-1e-3, 1e-12, -1e-9, VIRTUAL_CONTACT_MARGIN_M, -1e-3, 1e-9, 1e-12):
        new = base + (0.5 + gap) * u
        bs.step(np.array([old]), np.array([new]), 0.05, mov, mov)
        assert bool(bs.contacts()[1][0]) == (gap < 0), gap
        old = new
