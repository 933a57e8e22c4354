"""pymunk contacts: the buffer sensor and the body, per slot (docs/model.md#contact-truth)."""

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
    """(buffer touches, body overlaps) of every slot after a step to ``xy``."""
    xy = np.asarray(xy, dtype=float)
    k = bs.n_moving
    mov = np.zeros((len(xy), k, 2)) if mov is None else np.asarray(mov, dtype=float)
    bs.step(np.zeros_like(xy), xy, 0.05, mov, mov)
    c = bs.contacts()
    return c.buffer, c.body_static | c.body_moving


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


def test_static_and_moving_overlaps_are_told_apart():
    bs, _ = space(2, with_moving=True)
    bs.step(np.zeros((2, 2)), np.array([[4.6, 0.0], [3.0, 3.2]]), 0.05,
            np.array([[[3.0, 3.0]], [[3.0, 3.0]]]), np.array([[[3.0, 3.0]], [[3.0, 3.0]]]))
    c = bs.contacts()
    assert c.body_static.tolist() == [True, False]
    assert c.body_moving.tolist() == [False, True]
    assert c.buffer.tolist() == [True, True]


@pytest.mark.parametrize(("x", "y"), [(0.0, 0.0), (0.9, -0.9), (7.0, 0.0), (0.0, -300.0)])
def test_a_body_inside_an_obstacle_or_beyond_a_wall_is_in_contact(x, y):
    """The static geometry is solid: a centre deep inside an obstacle (the 2 m box) or outside
    the boundary overlaps it, though it is farther than the radius from every edge."""
    e = Environment(env(box(-5, -5, 5, 5).tolist(), [box(-1, -1, 1, 1)]))
    bs = BatchSpace(e, 1, hull_radius_m=0.1, buffer_radius_m=0.2)
    bs.place(np.array([[x, y]]), np.zeros((1, 0, 2)), 0.05)
    c = bs.contacts()
    assert c.body_static[0] and c.buffer[0] and not c.body_moving[0]


def test_a_body_inside_a_wide_moving_obstacle_is_in_contact():
    e = Environment(env(box(-5, -5, 5, 5).tolist(), moving=[moving([[0.0, 0.0]], radius=2.0)]))
    bs = BatchSpace(e, 1, hull_radius_m=0.5, buffer_radius_m=0.7)
    bs.place(np.array([[0.2, 0.1]]), np.array([[[0.0, 0.0]]]), 0.05)
    c = bs.contacts()
    assert c.body_moving[0] and c.buffer[0] and not c.body_static[0]


def test_no_contact_lingers_after_separation():
    # pymunk keeps an arbiter collision_persistence steps (default 3); contacts must end at once
    bs, _ = space(1)
    got = [tuple(bool(a[0]) for a in contacts(bs, [[x, 0.0]])) for x in (-3.0, 4.4, 4.6, 3.0, 3.0)]
    assert got == [(False, False), (True, False), (True, True), (False, False), (False, False)]


@pytest.mark.parametrize("target", ["wall", "corner", "moving edge", "moving vertex"])
def test_a_contact_needs_the_body_within_its_radius(target):
    """What the fused loop's margin relies on (walker.defaults.CONTACT_MARGIN_M): pymunk reports
    the body's overlap exactly within its radius, also in the step right after an overlap, down
    to a gap of 1e-12 m either way, at coordinates away from the origin."""
    import math

    from walker.defaults import CONTACT_MARGIN_M

    off = np.array([350.0, -120.0])
    spec = env((box(-5, -5, 5, 5) + off).tolist(), [(box(-1, -1, 1, 1) + off).tolist()],
               [moving([(off + 3.0).tolist()])])
    e = Environment(spec)
    bs = BatchSpace(e, 1, hull_radius_m=0.5, buffer_radius_m=0.7)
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
    for gap in (-1e-3, 1e-12, -1e-9, CONTACT_MARGIN_M, -1e-3, 1e-9, 1e-12, -1e-12):
        new = base + (0.5 + gap) * u
        bs.step(np.array([old]), np.array([new]), 0.05, mov, mov)
        c = bs.contacts()
        assert bool(c.body_static[0] or c.body_moving[0]) == (gap < 0), gap
        old = new
