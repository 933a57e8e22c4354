"""Tests for controllers.apf: the authors' ``apf_grad`` gains (docs/model.md#apf) and OpenRDW's
ThomasAPF rule (OpenRDW ``ThomasAPF_Redirector.cs``), from poses in hand-made rooms whose descent
direction is known."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import (
    EXP1_PHYSICAL,
    EXP1_VIRTUAL,
    EXP2_PHYSICAL,
    EXP2_VIRTUAL,
    bound_controller,
    box,
    env,
    make_world,
    moving,
    slot0_gains,
    stack_observations,
)

from walker.controllers import CONTROLLERS, make_controller
from walker.controllers.apf import APF
from walker.errors import ConfigError
from walker.geometry import signed_angle
from walker.geometry.potential import descent_direction
from walker.observation import Observation
from walker.resets import make_reset_policy
from walker.simulation.sim import BatchSimulation

DT = 0.05
TURN = math.pi / 40  # 4.5° turning frame
WALK = (0.05, 0.0, 0.0)  # a 5 cm walking frame (its direction does not matter to APF)
FULL = 1.0 / 7.5  # 7.6394 °/s in rad/s
OPENRDW_TRANS = 1 / 1.14


@pytest.fixture(scope="module")
def corridor():
    """Physical corridor y ∈ [-1, 1], x ∈ [-10, 10]; virtual twice as wide."""
    return make_world(env(box(-10, -1, 10, 1)), env(box(-10, -2, 10, 2)), name="corridor")


@pytest.fixture(scope="module")
def moving_corridor():
    """The corridor with a moving obstacle (radius 0.5 octagon) in the physical one."""
    return make_world(env(box(-10, -1, 10, 1), moving=[moving([[1.0, 0.0]])]),
                      env(box(-10, -2, 10, 2)), name="moving")


def bound(world, n=1, **params) -> APF:
    return bound_controller(APF, world, n, **params)


def obs(world, pose, delta=WALK, **kw):
    return Observation.single(world, pose, (0.0, 0.0, 0.0), delta, **kw)


gains = slot0_gains


def test_full_curvature_is_the_authors_rate():
    assert math.degrees(FULL) == pytest.approx(7.6394, abs=1e-4)
    assert APF.PARAMS["curvature_deg_per_s"].default == pytest.approx(7.6394373, abs=1e-7)


# --- the authors' gains (docs/model.md#apf) --------------------------------------------------------
@pytest.mark.parametrize(
    ("heading", "curv", "left_turn", "right_turn"),
    [(math.pi / 2 + 0.2, FULL, 1.24, 0.67),     # facing +y (a little away from the wall at
     (-math.pi / 2 - 0.2, -FULL, 0.67, 1.24)],  # (4, 0)): ĝ = -x is to the left; facing -y: right
    ids=["facing+y", "facing-y"],
)
def test_steers_away_from_the_nearest_wall(square_world, heading, curv, left_turn, right_turn):
    # (4, 0) in the 10 × 10 room: the wall x = 5 is 1 m away, ĝ = (-1, 0) (candidate k = 60)
    c = bound(square_world)
    pose = (4.0, 0.0, heading)
    assert gains(c, obs(square_world, pose)) == (1.0, 1.0, pytest.approx(curv))
    assert gains(c, obs(square_world, pose, (0, 0, TURN))) == (left_turn, 1.0, 0.0)
    assert gains(c, obs(square_world, pose, (0, 0, -TURN))) == (right_turn, 1.0, 0.0)
    # a turn with a displacement is a turning frame: rotation only (docs/model.md#gains)
    assert gains(c, obs(square_world, pose, (0.05, 0.0, TURN))) == (left_turn, 1.0, 0.0)
    # no virtual motion: no redirection
    assert gains(c, obs(square_world, pose, (0, 0, 0))) == (1.0, 1.0, 0.0)


@pytest.mark.parametrize(
    ("heading", "trans", "curv"),
    [(0.1, 0.86, FULL),                # walking at the wall, ĝ 174° to the left: slowed, curved left
     (-0.1, 0.86, -FULL),              # the mirror image
     (math.pi - 0.2, 1.0, FULL),       # walking away (ĝ 11.5° to the left): full speed
     (-math.pi + 0.2, 1.0, -FULL)],
    ids=["at-wall-left", "at-wall-right", "away-left", "away-right"],
)
def test_translation_slows_walking_against_the_gradient(square_world, heading, trans, curv):
    c = bound(square_world)
    assert gains(c, obs(square_world, (4.0, 0.0, heading))) == (
        1.0, trans, pytest.approx(curv))


def test_corridor_steers_toward_the_lower_potential_side(corridor):
    # at (0, 0.5) the wall y = 1 is 0.5 m away and y = -1 1.5 m: ĝ = -y (k = 90)
    c = bound(corridor)
    assert gains(c, obs(corridor, (0.0, 0.5, -0.2))) == (1.0, 1.0, pytest.approx(-FULL))
    assert gains(c, obs(corridor, (0.0, 0.5, math.pi + 0.2))) == (1.0, 1.0, pytest.approx(FULL))
    # mirrored about y = 0: ĝ = +y
    assert gains(c, obs(corridor, (0.0, -0.5, 0.2))) == (1.0, 1.0, pytest.approx(FULL))
    # walking at the near wall is slowed; turning toward -y is amplified
    assert gains(c, obs(corridor, (0.0, 0.5, 1.2)))[1] == 0.86
    assert gains(c, obs(corridor, (0.0, 0.5, 0.2), (0, 0, -TURN)))[0] == 1.24
    assert gains(c, obs(corridor, (0.0, 0.5, 0.2), (0, 0, TURN)))[0] == 0.67


def test_gradient_option_uses_the_exact_gradient(corridor):
    # at (-5, 0.4) the sampled descent is k = 90 (-90°) but −∇U points -89.1°
    # (test_potential.test_sampled_and_analytic_in_a_corridor); a heading of -89.5° lies between
    heading = math.radians(-89.5)
    sampled = bound(corridor)
    analytic = bound(corridor, gradient="analytic")
    pose = (-5.0, 0.4, heading)
    assert gains(sampled, obs(corridor, pose)) == (1.0, 1.0, pytest.approx(-FULL))
    assert gains(analytic, obs(corridor, pose)) == (1.0, 1.0, pytest.approx(FULL))
    assert gains(sampled, obs(corridor, pose, (0, 0, TURN)))[0] == 0.67
    assert gains(analytic, obs(corridor, pose, (0, 0, TURN)))[0] == 1.24
    # openrdw2's direction agrees with the analytic one here
    assert gains(bound(corridor, gradient="openrdw2"), obs(corridor, pose))[2] == pytest.approx(FULL)


def test_undefined_direction_counts_as_left(square_world):
    # at the centre of the square −∇U = 0 exactly: φ = 0 counts as "left" (docs/model.md#apf), h·ĝ = 0
    c = bound(square_world, gradient="analytic")
    assert gains(c, obs(square_world, (0.0, 0.0, 0.7))) == (1.0, 1.0, pytest.approx(FULL))
    assert gains(c, obs(square_world, (0.0, 0.0, 0.7), (0, 0, TURN)))[0] == 1.24
    assert gains(c, obs(square_world, (0.0, 0.0, 0.7), (0, 0, -TURN)))[0] == 0.67


def test_moving_obstacle_repels_from_where_the_observation_puts_it(moving_corridor):
    c = bound(moving_corridor)
    pose = (0.0, 0.0, math.pi / 2 + 0.3)
    for centre, curv in ((1.0, FULL), (-1.0, -FULL)):  # obstacle at ±1 m on the x axis
        o = obs(moving_corridor, pose, physical_moving=np.array([[centre, 0.0]]))
        assert gains(c, o)[2] == pytest.approx(curv)


def test_moving_obstacle_as_centre_or_polygon():
    # corridor x ∈ [-1.6, 10]: at (0, 0) the end wall pushes +x by 1/1.6² = 0.39; the obstacle at
    # (2, 0) pushes -x by 1/2² = 0.25 as a point (authors), by 1/1.5² = 0.44 as an octagon
    world = make_world(env(box(-1.6, -1, 10, 1), moving=[moving([[2.0, 0.0]])]),
                       env(box(-10, -2, 10, 2)))
    pose = (0.0, 0.0, math.pi / 2 + 0.3)
    assert gains(bound(world), obs(world, pose))[2] == pytest.approx(-FULL)  # ĝ = +x: right
    assert gains(bound(world, moving="polygon"), obs(world, pose))[2] == pytest.approx(FULL)


def test_parameters_change_the_gains(square_world):
    c = bound(square_world, rotation_toward=1.1, rotation_away=0.9, curvature_deg_per_s=5.0,
              translation_against=0.95)
    pose = (4.0, 0.0, math.pi / 2)
    assert gains(c, obs(square_world, pose, (0, 0, TURN)))[0] == 1.1
    assert gains(c, obs(square_world, pose, (0, 0, -TURN)))[0] == 0.9
    assert gains(c, obs(square_world, pose))[2] == pytest.approx(math.radians(5.0))
    assert gains(c, obs(square_world, (4.0, 0.0, 0.1)))[1] == 0.95


# --- OpenRDW's ThomasAPF rule (docs/model.md#apf) ---------------------------------------------------
def test_openrdw_rotation_ratios_and_caps(square_world):
    c = bound(square_world, gains="openrdw")
    pose = (4.0, 0.0, math.pi / 2)  # ĝ to the left
    # toward: injection 0.2 of the physical turn (P/V 1.25), 1.125° < the 1.5° cap
    assert gains(c, obs(square_world, pose, (0, 0, TURN))) == (pytest.approx(1.25), 1.0, 0.0)
    # away: 0.49 of the physical turn (P/V 1/1.49), 1.48° < 1.5°
    assert gains(c, obs(square_world, pose, (0, 0, -TURN))) == (pytest.approx(1 / 1.49), 1.0, 0.0)
    # a 9° turn: both injections are capped at 30 °/s · dt = 1.5°
    assert gains(c, obs(square_world, pose, (0, 0, 2 * TURN)))[0] == pytest.approx(10.5 / 9)
    assert gains(c, obs(square_world, pose, (0, 0, -2 * TURN)))[0] == pytest.approx(7.5 / 9)


def test_openrdw_curvature_translation_and_larger_injection(square_world):
    c = bound(square_world, gains="openrdw")
    # walking across ĝ at 1 m/s: |Δp|/7.5 m per frame = 1/7.5 rad/s toward ĝ (left)
    assert gains(c, obs(square_world, (4.0, 0.0, math.pi / 2))) == (1.0, 1.0, pytest.approx(FULL))
    # walking at the wall: virtual step 1.14 × physical, curvature from the physical step
    assert gains(c, obs(square_world, (4.0, 0.0, 0.1))) == (
        1.0, pytest.approx(OPENRDW_TRANS), pytest.approx(OPENRDW_TRANS * FULL))
    # 3 m/s: capped at 15 °/s
    assert gains(c, obs(square_world, (4.0, 0.0, math.pi / 2), (0.15, 0.0, 0.0)))[2] == (
        pytest.approx(math.radians(15.0)))
    # turn and step together: the larger injection wins (rotation 1.125° > curvature 0.38°) ...
    assert gains(c, obs(square_world, (4.0, 0.0, math.pi / 2), (0.05, 0.0, TURN))) == (
        pytest.approx(1.25), 1.0, 0.0)
    # ... unless the turn is tiny (0.1° turn: injection 0.025°)
    small = math.radians(0.1)
    assert gains(c, obs(square_world, (4.0, 0.0, math.pi / 2), (0.05, 0.0, small))) == (
        1.0, 1.0, pytest.approx(FULL))


def test_openrdw_tie_counts_as_right(square_world):
    c = bound(square_world, gains="openrdw", gradient="analytic")  # ĝ = 0 at the centre
    assert gains(c, obs(square_world, (0.0, 0.0, 0.7)))[2] == pytest.approx(-FULL)


# --- bounds, consistency with the potential, batches, determinism ---------------------------------
def _random_cases(world, rng, n):
    e = world.physical
    x0, y0, x1, y1 = e.bounds
    deltas = [WALK, (0, 0, TURN), (0, 0, -TURN), (0.05, 0.0, TURN), (0, 0, 0)]
    while n:
        x, y = rng.uniform([x0, y0], [x1, y1])
        if not e.free_space.contains(shapely.Point(x, y)):
            continue
        n -= 1
        yield (x, y, rng.uniform(-math.pi, math.pi)), deltas[rng.integers(len(deltas))]


@pytest.mark.parametrize("spec", [(EXP1_PHYSICAL, EXP1_VIRTUAL), (EXP2_PHYSICAL, EXP2_VIRTUAL)],
                         ids=["exp1", "exp2"])
def test_gains_stay_in_their_sets_and_follow_the_descent_direction(spec):
    world = make_world(*spec)
    pas, ordw = bound(world), bound(world, gains="openrdw")
    rng = np.random.default_rng(4)
    for pose, delta in _random_cases(world, rng, 150):
        o = obs(world, pose, delta)
        r, t, k = gains(pas, o)
        g = descent_direction(o.physical, pose[:2])
        h = (math.cos(pose[2]), math.sin(pose[2]))
        right = signed_angle(h[0], h[1], g[0], g[1]) < 0
        if delta[2] != 0:
            assert (t, k) == (1.0, 0.0)
            assert r == (1.24 if (delta[2] > 0) != right else 0.67)
        elif delta[0] != 0:
            assert r == 1.0
            assert t == (0.86 if h[0] * g[0] + h[1] * g[1] < 0 else 1.0)
            assert k == pytest.approx(-FULL if right else FULL)
        else:
            assert (r, t, k) == (1.0, 1.0, 0.0)
        r, t, k = gains(ordw, o)
        assert 1 / 1.49 - 1e-12 <= r <= 1.25 + 1e-12
        assert t == 1.0 or t == pytest.approx(OPENRDW_TRANS)
        assert abs(k) <= FULL + 1e-12


def test_batch_only_deciding_slots_are_written_and_match_single(square_world):
    c = bound(square_world, n=3)
    c.gains.rotation[:] = 7.0
    c.gains.translation[:] = 7.0
    c.gains.curvature_rad_per_s[:] = 7.0
    a = obs(square_world, (4.0, 0.0, 0.1), decide=False)
    b = obs(square_world, (4.0, 0.0, 0.1))
    g = c.decide(stack_observations([a, b, obs(square_world, (3.0, 1.0, 2.0), (0, 0, TURN), decide=False)]))
    for s in (0, 2):
        assert (g.rotation[s], g.translation[s], g.curvature_rad_per_s[s]) == (7.0, 7.0, 7.0)
    assert (g.rotation[1], g.translation[1], g.curvature_rad_per_s[1]) == (
        1.0, 0.86, pytest.approx(FULL))
    # a batch of different poses equals the poses one at a time
    poses = [((4.0, 0.0, 0.1), WALK), ((-3.0, 2.0, 1.0), (0, 0, -TURN)), ((1.0, -4.2, 3.0), WALK)]
    single = [gains(bound(square_world), obs(square_world, p, d)) for p, d in poses]
    g = bound(square_world, n=3).decide(stack_observations([obs(square_world, p, d) for p, d in poses]))
    assert list(zip(g.rotation, g.translation, g.curvature_rad_per_s, strict=True)) == single


def test_decide_does_not_mutate_the_observation(square_world):
    c = bound(square_world)
    o = obs(square_world, (4.0, 0.0, 0.1))
    arrays = [o.physical_pose, o.virtual_pose, o.virtual_delta, o.decide, o.physical.segs,
              o.physical.ring_xy, o.physical.moving_centres]
    before = [a.copy() for a in arrays]
    first = gains(c, o)
    assert gains(c, o) == first  # no memory between frames
    for a, b in zip(arrays, before, strict=True):
        assert np.array_equal(a, b)


def test_registry_and_defaults():
    assert CONTROLLERS["apf"] is APF
    c = make_controller("apf")
    assert c.default_reset == "mr2c"
    assert dict(c.params) == {
        "gradient": "sampled", "moving": "centre", "gains": "pasumi", "rotation_toward": 1.24,
        "rotation_away": 0.67, "curvature_deg_per_s": pytest.approx(7.6394373),
        "translation_against": 0.86,
    }
    assert all(p.cite and p.doc for p in APF.PARAMS.values())


def test_bad_parameters():
    with pytest.raises(ConfigError, match="did you mean 'analytic'"):
        APF(gradient="analytc")
    with pytest.raises(ConfigError, match="rotation_away"):
        APF(rotation_away=0.0)
    with pytest.raises(ConfigError, match="unknown parameter 'gain'"):
        APF(gain="openrdw")


def test_simulation_is_deterministic():
    world = make_world(EXP1_PHYSICAL, EXP1_VIRTUAL, name="exp1-short", waypoints=12)

    def rows(seed):
        sim = BatchSimulation(world, APF(), make_reset_policy("mr2c"), seed=seed, n_slots=2)
        out = {r.path: r.row() for r in sim.run(range(2))}
        for r in out.values():
            r.pop("wall_time_s")
        return out

    a = rows(3)
    assert a == rows(3)
    assert a != rows(4)
    assert all(r["status"] == "ok" and r["resets"] > 0 and r["reset_policy"] == "mr2c"
               for r in a.values())
