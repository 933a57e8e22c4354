"""Steer-to-orbit (docs/model.md#s2o): the tangent point of an orbit around the room's centre."""

from __future__ import annotations

import math

import pytest
from conftest import bound_controller, box, env, make_world, slot0_gains

from walker.controllers import CONTROLLERS, make_controller
from walker.controllers.s2c import _orbit_target
from walker.controllers.s2o import S2O
from walker.observation import Observation


@pytest.fixture(scope="module")
def room():
    """A 10×10 m room (an orbit of 2 m: a fifth of its shorter side) and a big virtual room."""
    return make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-20, -20, 20, 20).tolist()))


def test_the_tangent_point_nearer_the_heading():
    # from (-4, 0) the tangents to the orbit of radius 2 touch it 60° from -x: (-1, ±1.732)
    x, y = _orbit_target(-4.0, 0.0, math.cos(0.1), math.sin(0.1), 0.0, 0.0, 2.0, math.pi / 3)
    assert (x, y) == pytest.approx((-1.0, math.sqrt(3.0)))
    x, y = _orbit_target(-4.0, 0.0, math.cos(-0.1), math.sin(-0.1), 0.0, 0.0, 2.0, math.pi / 3)
    assert (x, y) == pytest.approx((-1.0, -math.sqrt(3.0)))
    # inside the orbit: 60° around it from the user's side
    x, y = _orbit_target(-1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, math.pi / 3)
    assert (x, y) == pytest.approx((-1.0, math.sqrt(3.0)))


def test_orbit_radius_follows_the_room(room):
    c = bound_controller(S2O, room)
    assert c._prm.orbit_radius_m == pytest.approx(2.0)  # a fifth of 10 m
    big = make_world(env(box(-10, -10, 10, 10).tolist()), env(box(-30, -30, 30, 30).tolist()))
    assert bound_controller(S2O, big)._prm.orbit_radius_m == pytest.approx(5.0)


def test_walking_steers_toward_the_tangent_side(room):
    c = bound_controller(S2O, room)
    for heading, side in ((0.1, 1.0), (-0.1, -1.0)):
        obs = Observation.single(room, (-4.0, 0.0, heading), (0.0, 0.0, 0.0),
                                 (0.05 * math.cos(heading), 0.05 * math.sin(heading), 0.0))
        _, trans, curv = slot0_gains(c, obs)
        assert trans == 1.0 and math.copysign(1.0, curv) == side


def test_registered_with_cited_parameters():
    assert CONTROLLERS["s2o"] is S2O and make_controller("s2o").default_reset == "two_one"
    assert all(p.cite for p in S2O.PARAMS.values())
    assert "mode" not in S2O.PARAMS
