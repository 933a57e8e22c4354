"""Tests for controllers.s2c: the authors' S2C (docs/model.md#s2c) and the RDWT/OpenRDW reading
(OpenRDW ``SteerToRedirector.cs``, ``S2CRedirector.cs``), from poses in an empty 10 × 10 room with
hand-computed answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import bound_controller, box, env, make_world, slot0_gains, stack_observations

from walker.controllers import CONTROLLERS, make_controller
from walker.controllers.s2c import S2C
from walker.errors import ConfigError
from walker.observation import Observation
from walker.resets import RESET_POLICIES, make_reset_policy
from walker.simulation.sim import BatchSimulation

DT = 0.05
TURN = math.pi / 40  # 4.5°
WALK = (0.05, 0.0, 0.0)
FULL = math.radians(7.5)  # pasumi curvature rad/s
KAPPA = 0.05 / 7.5  # rdwt curvature proposal per 5 cm frame (rad)


def bound(world, n=1, **params) -> S2C:
    return bound_controller(S2C, world, n, **params)


def obs(world, pose, delta=WALK, **kw):
    return Observation.single(world, pose, (0.0, 0.0, 0.0), delta, **kw)


gains = slot0_gains


# --- pasumi (default) --------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("heading", "curv_sign", "left_gain", "right_gain"),
    [(math.pi / 2, 1.0, 1.35, 0.81),    # at (2, 0) facing +y: centre 90° to the left
     (-math.pi / 2, -1.0, 0.81, 1.35)],  # facing -y: centre 90° to the right
)
def test_pasumi_steers_toward_centre(square_world, heading, curv_sign, left_gain, right_gain):
    c = bound(square_world)
    # β = ±90°, D = 2 m: H = R = 1, full strength
    assert gains(c, obs(square_world, (2.0, 0.0, heading))) == (
        1.0, 1.0, pytest.approx(curv_sign * FULL))
    assert gains(c, obs(square_world, (2.0, 0.0, heading), (0, 0, TURN)))[0] == left_gain
    assert gains(c, obs(square_world, (2.0, 0.0, heading), (0, 0, -TURN)))[0] == right_gain
    # a turn with a displacement: rotation only
    assert gains(c, obs(square_world, (2.0, 0.0, heading), (0.05, 0, TURN))) == (
        left_gain, 1.0, 0.0)
    # no virtual motion: identity
    assert gains(c, obs(square_world, (2.0, 0.0, heading), (0, 0, 0))) == (1.0, 1.0, 0.0)


@pytest.mark.parametrize(
    ("pose", "h_f", "r_f", "sign"),
    [((0.5, 0.0, math.pi), 0.0, 0.4, 1.0),               # facing the centre 0.5 m away
     ((3.0, 0.0, math.pi - 0.3), 0.3 / (math.pi / 4), 1.0, 1.0),  # centre 0.3 rad to the left
     ((1.0, 0.0, math.pi + 0.2), 0.2 / (math.pi / 4), 0.8, -1.0),  # 0.2 rad right, 1 m away
     ((0.0, 0.6, 1.0), 1.0, 0.48, -1.0)],               # centre below, far off the heading
)
def test_pasumi_dampening_is_the_average(square_world, pose, h_f, r_f, sign):
    c = bound(square_world)
    _, _, curv = gains(c, obs(square_world, pose))
    assert curv == pytest.approx(sign * FULL * 0.5 * (h_f + r_f))


def test_pasumi_170_degrees_uses_a_side_target(square_world):
    # at (2, 0) heading 10°, the centre is at +170°: target 5 m to the left, β = 90°, D = 5, f = 1
    c = bound(square_world)
    heading = math.radians(10.0)
    _, _, curv = gains(c, obs(square_world, (2.0, 0.0, heading)))
    assert curv == pytest.approx(FULL)
    assert math.degrees(curv * DT) == pytest.approx(0.375)  # 7.5°·dt per walking frame
    assert gains(c, obs(square_world, (2.0, 0.0, heading), (0, 0, TURN)))[0] == 1.35
    assert gains(c, obs(square_world, (2.0, 0.0, heading), (0, 0, -TURN)))[0] == 0.81
    # next frame, turned 0.375° left and one step on: the target was rebuilt from the new pose,
    # so it is again exactly 90° to the side at 5 m (still full strength)
    h2 = heading + math.radians(0.375)
    p2 = (2.0 + 0.05 * math.cos(h2), 0.05 * math.sin(h2), h2)
    assert gains(c, obs(square_world, p2))[2] == pytest.approx(FULL)
    # mirrored: centre at -170° -> target to the right
    assert gains(c, obs(square_world, (2.0, 0.0, -heading)))[2] == pytest.approx(-FULL)


def test_pasumi_centre_exactly_behind_counts_as_ahead(square_world):
    # (2, 0) heading +x: the centre is antiparallel, signed angle 0 -> T = centre, β = 0 (left)
    c = bound(square_world)
    _, _, curv = gains(c, obs(square_world, (2.0, 0.0, 0.0)))
    assert curv == pytest.approx(FULL * 0.5 * (0.0 + 1.0))
    assert gains(c, obs(square_world, (2.0, 0.0, 0.0), (0, 0, TURN)))[0] == 1.35
    assert gains(c, obs(square_world, (2.0, 0.0, 0.0), (0, 0, -TURN)))[0] == 0.81


def test_pasumi_standing_on_the_centre(square_world):
    c = bound(square_world)
    # centre vector is zero: α = β = 0, D = 0 -> H = R = 0, no curvature; turns count as left
    assert gains(c, obs(square_world, (0.0, 0.0, 0.7)))[2] == 0.0
    assert gains(c, obs(square_world, (0.0, 0.0, 0.7), (0, 0, TURN)))[0] == 1.35


def test_center_bbox_differs_from_origin_off_centre_room():
    world = make_world(env(box(0, 0, 10, 10)), env(box(0, 0, 20, 20)), name="corner")
    pose = (5.0, 3.0, math.pi / 2)  # facing +y; bbox centre (5, 5) straight ahead 2 m away
    c = bound(world, center="bbox")
    assert gains(c, obs(world, pose))[2] == pytest.approx(FULL * 0.5 * (0.0 + 1.0))
    c = bound(world, center="origin")  # behind-left, at 121° -> full strength to the left
    assert gains(c, obs(world, pose))[2] == pytest.approx(FULL)
    c = bound(world)  # the room's centre: of an empty square, its middle (5, 5)
    assert world.physical.center == (5.0, 5.0)
    assert gains(c, obs(world, pose))[2] == pytest.approx(FULL * 0.5 * (0.0 + 1.0))


# --- rdwt ---------------------------------------------------------------------------------------
def test_rdwt_walking_frames_smooth_and_persist(square_world):
    # (2, 0) heading +y: centre 90° left, 2 m away: no dampening; φ = -κ (injection clockwise)
    c = bound(square_world, mode="rdwt")
    o = obs(square_world, (2.0, 0.0, math.pi / 2))
    phi = 0.0
    for _ in range(3):
        phi = 0.875 * phi + 0.125 * (-KAPPA)
        assert gains(c, o) == (1.0, 1.0, pytest.approx(-phi / DT))
    assert c.phi_last_rad[0] == pytest.approx(phi)
    assert -phi / DT > 0  # physical turns left, toward the centre


def test_rdwt_rotation_ratios_undampened(square_world):
    # no smoothing, so the proposals show directly: toward P/V = 1/(1 - 0.2), away 1/(1 + 0.49)
    # (away: 0.49·4.5° = 2.2° is capped to 30°/s·dt = 1.5°, so 4.5/6 = 0.75)
    c = bound(square_world, mode="rdwt", rdwt_smoothing_factor=1.0)
    pose = (2.0, 0.0, math.pi / 2)
    assert gains(c, obs(square_world, pose, (0, 0, TURN)))[0] == pytest.approx(1.25)
    assert gains(c, obs(square_world, pose, (0, 0, -TURN)))[0] == pytest.approx(4.5 / 6.0)
    c = bound(square_world, mode="rdwt", rdwt_smoothing_factor=1.0,
              rdwt_rotation_cap_deg_per_s=90.0)
    assert gains(c, obs(square_world, pose, (0, 0, -TURN)))[0] == pytest.approx(1 / 1.49)


def test_rdwt_smoothing_converges_to_the_ratio(square_world):
    c = bound(square_world, mode="rdwt")
    o = obs(square_world, (2.0, 0.0, math.pi / 2), (0, 0, TURN))
    first = gains(c, o)[0]
    assert first == pytest.approx(TURN / (TURN - 0.125 * 0.2 * TURN))
    for _ in range(100):
        g = gains(c, o)[0]
    assert g == pytest.approx(1.25, abs=1e-5)


def test_rdwt_smoothing_memory_is_shared_by_rotation_and_curvature(square_world):
    c = bound(square_world, mode="rdwt")
    # facing -y the centre is to the right; turning left is away: φ = +1.5° (capped), smoothed
    gains(c, obs(square_world, (2.0, 0.0, -math.pi / 2), (0, 0, TURN)))
    phi1 = 0.125 * math.radians(1.5)
    assert c.phi_last_rad[0] == pytest.approx(phi1)
    # then walking facing +y (centre to the left, φ = -κ): the memory bleeds in and the user is
    # still steered right, away from the centre (the memory is shared by rotation and curvature
    # frames, docs/model.md#s2c)
    _, _, curv = gains(c, obs(square_world, (2.0, 0.0, math.pi / 2)))
    phi2 = 0.875 * phi1 + 0.125 * (-KAPPA)
    assert curv == pytest.approx(-phi2 / DT)
    assert curv < 0


def test_rdwt_caps(square_world):
    c = bound(square_world, mode="rdwt", rdwt_smoothing_factor=1.0)
    pose = (2.0, 0.0, math.pi / 2)
    assert gains(c, obs(square_world, pose))[2] == pytest.approx(KAPPA / DT)  # 7.64°/s < 15
    c = bound(square_world, mode="rdwt", rdwt_smoothing_factor=1.0,
              rdwt_curvature_cap_deg_per_s=5.0)
    assert gains(c, obs(square_world, pose))[2] == pytest.approx(math.radians(5.0))


@pytest.mark.parametrize(
    ("delta", "moves"),
    [((0.01, 0.0, 0.0), False),                    # 0.2 m/s: not above the threshold
     ((0.0125, 0.0, 0.0), True),                   # 0.25 m/s
     ((0.0, 0.0, math.radians(1.4 * DT)), False),  # 1.4 °/s: below the rotation threshold
     ((0.0, 0.0, math.radians(1.5 * DT)), True)],  # 1.5 °/s: at the threshold counts
)
def test_rdwt_thresholds(square_world, delta, moves):
    c = bound(square_world, mode="rdwt")
    c.phi_last_rad[0] = 0.01
    got = gains(c, obs(square_world, (2.0, 0.0, math.pi / 2), delta))
    if moves:
        assert got != (1.0, 1.0, 0.0)
        assert c.phi_last_rad[0] != 0.01
    else:
        assert got == (1.0, 1.0, 0.0)
        assert c.phi_last_rad[0] == 0.01  # a frame without injection leaves the memory alone


def test_rdwt_dampening_is_the_product(square_world):
    # at (0.5, 0) with the centre 30° to the right (heading π + 30°), 0.5 m away:
    # sin(90°·30/45) · 0.5/1.25
    c = bound(square_world, mode="rdwt", rdwt_smoothing_factor=1.0)
    _, _, curv = gains(c, obs(square_world, (0.5, 0.0, math.pi + math.radians(30.0))))
    f = math.sin(math.radians(60.0)) * 0.4
    assert curv == pytest.approx(-KAPPA * f / DT)


def test_rdwt_temporary_target_persists(square_world):
    c = bound(square_world, mode="rdwt", rdwt_smoothing_factor=1.0)
    # centre exactly behind (180°; unsigned in rdwt): tie -> 4 m to the right, at (2, -4)
    _, _, curv = gains(c, obs(square_world, (2.0, 0.0, 0.0)))
    assert bool(c.temp_target_on[0])
    assert c.temp_target_xy[0] == pytest.approx([2.0, -4.0])
    assert curv == pytest.approx(-KAPPA / DT)  # 90° right, 4 m: undampened, to the right
    # 10° further right and a step on: the centre is still >= 160° off, the target stays put
    p = (2.05, -0.01, math.radians(-10.0))
    _, _, curv = gains(c, obs(square_world, p))
    assert c.temp_target_xy[0] == pytest.approx([2.0, -4.0])
    g = np.array([2.0 - p[0], -4.0 - p[1]])
    bearing = math.acos(np.dot(g / np.linalg.norm(g), [math.cos(p[2]), math.sin(p[2])]))
    assert bearing > math.radians(45.0)  # (a rebuilt target would be exactly 90° off)
    assert curv == pytest.approx(-KAPPA / DT)
    # the centre comes within 160°: the temporary target is dropped
    gains(c, obs(square_world, (2.0, 0.0, math.pi / 2)))
    assert not c.temp_target_on[0]
    # and a new one is made from the new pose next time (centre at -170°: to the right)
    gains(c, obs(square_world, (3.0, 0.0, math.radians(-10.0))))
    h = math.radians(-10.0)
    assert c.temp_target_xy[0] == pytest.approx([3.0 + 4 * math.sin(h), -4 * math.cos(h)])


def test_rdwt_rotation_gain_stays_bounded_for_tiny_turns(square_world):
    # memory larger than the frame's turn (ORCA-like frame): P/V clamped to [1/1.49, 1.25]
    c = bound(square_world, mode="rdwt")
    pose = (2.0, 0.0, math.pi / 2)
    for phi in (0.05, -0.05):
        for dth in (1e-3, -1e-3):
            c.phi_last_rad[0] = phi
            rot = gains(c, obs(square_world, pose, (0.05, 0.0, dth)))[0]
            assert 1 / 1.49 - 1e-12 <= rot <= 1.25 + 1e-12


# --- batch semantics, parameters, registry -----------------------------------------------------
@pytest.mark.parametrize("mode", ["pasumi", "rdwt"])
def test_batch_only_deciding_slots_are_written(square_world, mode):
    c = bound(square_world, n=3, mode=mode)
    c.gains.rotation[:] = 7.0
    c.gains.translation[:] = 7.0
    c.gains.curvature_rad_per_s[:] = 7.0
    pose = (2.0, 0.0, math.pi / 2)
    o = stack_observations([obs(square_world, pose, decide=False), obs(square_world, pose),
               obs(square_world, pose, (0, 0, TURN), decide=False)])
    g = c.decide(o)
    for b in (0, 2):
        assert (g.rotation[b], g.translation[b], g.curvature_rad_per_s[b]) == (7.0, 7.0, 7.0)
    assert g.curvature_rad_per_s[1] > 0 and g.rotation[1] == 1.0 and g.translation[1] == 1.0
    if mode == "rdwt":
        assert c.phi_last_rad[0] == 0.0 and c.phi_last_rad[2] == 0.0
        assert c.phi_last_rad[1] != 0.0


def test_rdwt_slots_independent_and_start_trial_resets_one(square_world):
    c = bound(square_world, n=2, mode="rdwt")
    behind = obs(square_world, (2.0, 0.0, 0.0))
    o = stack_observations([behind, behind])
    c.decide(o)
    assert c.temp_target_on.tolist() == [True, True]
    c.start_trial(1)
    assert c.temp_target_on.tolist() == [True, False]
    assert c.phi_last_rad[1] == 0.0 and c.phi_last_rad[0] != 0.0
    g = c.decide(stack_observations([behind, behind]))
    # slot 1 starts its smoothing afresh, slot 0 continues it
    assert abs(g.curvature_rad_per_s[0]) > abs(g.curvature_rad_per_s[1])
    assert g.curvature_rad_per_s[1] == pytest.approx(-0.125 * KAPPA / DT)


def test_registry_and_defaults():
    assert CONTROLLERS["s2c"] is S2C
    c = make_controller("s2c")
    assert c.default_reset == "mr2c"
    assert (c.params["mode"], c.params["center"]) == ("pasumi", "room")
    assert all(p.cite for p in S2C.PARAMS.values())


def test_bad_parameters():
    with pytest.raises(ConfigError, match="did you mean 'rdwt'"):
        S2C(mode="rdw")
    with pytest.raises(ConfigError, match="rdwt_rotation_toward"):
        S2C(rdwt_rotation_toward=1.0)


def test_simulation_smoke(exp1_world):
    policy = "mr2c" if "mr2c" in RESET_POLICIES else "r2fd"
    for mode in ("pasumi", "rdwt"):
        sim = BatchSimulation(exp1_world, S2C(mode=mode), make_reset_policy(policy), seed=0,
                              n_slots=2)
        results = list(sim.run(range(2)))
        assert sorted(r.path for r in results) == [0, 1]
        assert all(r.resets > 0 and r.virtual_distance_m > 300 for r in results)


@pytest.mark.parametrize(("side", "tie_deg", "pose", "target"), [
    ("left", 0.0, (2.0, 0.0, 0.0), [2.0, 4.0]),  # an exact tie, to the left on request
    ("right", 1.0, (2.0, 0.01, 0.0), [2.0, -3.99]),  # 0.29° from exactly behind: a tie
    ("left", 1.0, (2.0, -0.01, 0.0), [2.0, 3.99]),
    ("left", 0.1, (2.0, 0.01, 0.0), [2.0, -3.99]),  # outside the tolerance: its own side (right)
])
def test_rdwt_ties_take_the_chosen_side(square_world, side, tie_deg, pose, target):
    c = bound(square_world, mode="rdwt", rdwt_tie_side=side, rdwt_tie_deg=tie_deg)
    gains(c, obs(square_world, pose))
    assert bool(c.temp_target_on[0])
    assert c.temp_target_xy[0] == pytest.approx(target)


@pytest.mark.parametrize("name", ["s2c", "s2o"])
@pytest.mark.parametrize("mode", ["pasumi", "rdwt"])
def test_translation_gain_away_from_the_target(square_world, name, mode):
    """Off by default; with translation_gain_away the physical step shrinks while the user walks
    away from the steering target, and only then."""
    if name == "s2o" and mode == "pasumi":
        return  # S2O steers the RDWT way only
    params = {"mode": mode} if name == "s2c" else {}
    plain = bound_controller(CONTROLLERS.resolve(name), square_world, **params)
    shrink = bound_controller(CONTROLLERS.resolve(name), square_world, translation_gain_away=0.86,
                              **params)
    away = (2.0, 0.0, math.radians(60.0))  # at (2, 0): the centre 120° off, no temporary target
    toward = (2.0, 0.0, math.pi)
    assert gains(plain, obs(square_world, away))[1] == 1.0
    if name == "s2c":  # S2O's tangent target can lie ahead of both; the centre cannot
        assert gains(shrink, obs(square_world, away))[1] == 0.86
    assert gains(shrink, obs(square_world, toward))[1] == 1.0
    assert gains(shrink, obs(square_world, away, (0.0, 0.0, TURN)))[1] == 1.0  # turning frames


def test_translation_gain_must_be_a_shrink(square_world):
    with pytest.raises(ConfigError, match="translation_gain_away"):
        make_controller("s2c", translation_gain_away=1.2)
