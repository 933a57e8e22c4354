"""Tests for controllers.arc (docs/model.md#arc): hand-computed losses in corridors, the authors' degenerate
rotation smoothing and the working one, batch semantics, and a short simulation."""

from __future__ import annotations

import math

import pytest
from conftest import box, env, make_world, moving, stack_observations

from walker.controllers import CONTROLLERS, make_controller
from walker.controllers.arc import ARC
from walker.errors import ConfigError
from walker.observation import Observation
from walker.resets import make_reset_policy
from walker.simulation.sim import BatchSimulation

FULL_RAD_PER_S = 1.0 / 7.5  # the authors' 7.6394 °/s
TURN = math.pi / 40  # 4.5° turning frame
WALK = (0.05, 0.0, 0.0)  # 5 cm step along +x


def test_full_curvature_is_the_authors_degrees_per_second():
    assert math.degrees(FULL_RAD_PER_S) == pytest.approx(7.6394, abs=1e-4)


# --- worlds: a 2 m wide physical corridor and a 4 m wide virtual one (and the reverse) ----------
@pytest.fixture(scope="module")
def narrow_phys():
    """Physical corridor y ∈ [-1, 1], virtual y ∈ [-2, 2]; both x ∈ [-10, 10]."""
    return make_world(env(box(-10, -1, 10, 1)), env(box(-10, -2, 10, 2)), name="narrow")


@pytest.fixture(scope="module")
def wide_phys():
    """Physical corridor y ∈ [-2, 2], virtual y ∈ [-1, 1]."""
    return make_world(env(box(-10, -2, 10, 2)), env(box(-10, -1, 10, 1)), name="wide")


@pytest.fixture(scope="module")
def same_world():
    return make_world(env(box(-10, -1, 10, 1)), env(box(-10, -1, 10, 1)), name="same")


@pytest.fixture(scope="module")
def moving_world():
    """The narrow corridor with a moving obstacle (radius 0.5 octagon) in the physical one."""
    phys = env(box(-10, -1, 10, 1), moving=[moving([[3.0, 0.0]])])
    return make_world(phys, env(box(-10, -2, 10, 2)), name="moving")


def bound(world, n=1, **params) -> ARC:
    c = ARC(**params)
    c.bind(world, n)
    c.start_trial(0)
    return c


def gains(c, obs):
    g = c.decide(obs)
    return float(g.rotation[0]), float(g.translation[0]), float(g.curvature_rad_per_s[0])


# --- walking frames: losses, curvature side and size, translation --------------------------------
def test_walking_right_curvature_and_translation(narrow_phys):
    # physical (1, 0.5) heading +x: P_N = 9, P_W = 0.5, P_E = 1.5
    # virtual (2, 0) heading +x:    V_N = 8, V_W = 2,   V_E = 2
    # L_N = 1, L_W = -1.5, L_E = -0.5 -> L_E > L_W: right, 7.6394·min(1, 0.5) °/s; g_t = 9/8
    c = bound(narrow_phys)
    obs = Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), WALK)
    rot, trans, curv = gains(c, obs)
    assert rot == 1.0
    assert trans == pytest.approx(9 / 8)
    assert curv == pytest.approx(-0.5 * FULL_RAD_PER_S)
    assert math.degrees(curv) == pytest.approx(-3.8197, abs=1e-4)
    assert c.prev_loss_m[0] == pytest.approx(1 + 1.5 + 0.5)


def test_walking_left_curvature(narrow_phys):
    # physical (1, -0.8): P_W = 1.8, P_E = 0.2; virtual (2, 0): V_W = V_E = 2
    # L_W = -0.2 > L_E = -1.8: left, magnitude min(1, |-0.2|) = 0.2
    c = bound(narrow_phys)
    obs = Observation.single(narrow_phys, (1.0, -0.8, 0.0), (2.0, 0.0, 0.0), WALK)
    _, _, curv = gains(c, obs)
    assert curv == pytest.approx(0.2 * FULL_RAD_PER_S)


def test_walking_full_strength_above_one_metre(wide_phys):
    # physical (1, -1.5) in the 4 m corridor: P_W = 3.5, P_E = 0.5; virtual (2, 0): V_W = V_E = 1
    # L_W = 2.5 > L_E = -0.5: left at full strength (min(1, 2.5) = 1)
    c = bound(wide_phys)
    obs = Observation.single(wide_phys, (1.0, -1.5, 0.0), (2.0, 0.0, 0.0), WALK)
    _, _, curv = gains(c, obs)
    assert curv == pytest.approx(FULL_RAD_PER_S)


def test_walking_equal_sides_no_curvature(narrow_phys):
    # centred in both corridors: L_W = L_E = -1, so no curvature; P_N = 9, V_N = 8
    c = bound(narrow_phys)
    obs = Observation.single(narrow_phys, (1.0, 0.0, 0.0), (2.0, 0.0, 0.0), WALK)
    _, trans, curv = gains(c, obs)
    assert curv == 0.0
    assert trans == pytest.approx(9 / 8)


@pytest.mark.parametrize(
    ("phys_x", "virt_x", "expected"),
    [(8.0, 0.0, 0.86),  # P_N/V_N = 2/10 -> clamped up
     (1.0, 8.0, 1.26),  # 9/2 -> clamped down
     (0.0, 0.0, 1.0)],  # L_N = 0 -> no translation gain
)
def test_translation_clamp(narrow_phys, phys_x, virt_x, expected):
    c = bound(narrow_phys)
    obs = Observation.single(narrow_phys, (phys_x, 0.5, 0.0), (virt_x, 0.0, 0.0), WALK)
    _, trans, _ = gains(c, obs)
    assert trans == pytest.approx(expected)


def test_rays_see_moving_obstacles(moving_world):
    # the octagon at (3, 0) has a vertex at (2.5, 0): P_N = 1.5 instead of 9 -> 1.5/8 -> 0.86
    c = bound(moving_world)
    obs = Observation.single(moving_world, (1.0, 0.0, 0.0), (2.0, 0.0, 0.0), WALK)
    _, trans, _ = gains(c, obs)
    assert trans == pytest.approx(0.86)
    away = Observation.single(moving_world, (1.0, 0.0, 0.0), (2.0, 0.0, 0.0), WALK,
                              physical_moving=[(3.0, 5.0)])  # moved out of the corridor
    _, trans, _ = gains(c, away)
    assert trans == pytest.approx(9 / 8)


# --- identity cases -------------------------------------------------------------------------------
@pytest.mark.parametrize("delta", [WALK, (0.0, 0.0, TURN), (0.0, 0.0, 0.0)])
def test_below_threshold_is_identity(same_world, delta):
    # L = |10 - 9.98| + 0 + 0 = 0.02 < 0.1
    c = bound(same_world)
    obs = Observation.single(same_world, (0.0, 0.0, 0.0), (0.02, 0.0, 0.0), delta)
    assert gains(c, obs) == (1.0, 1.0, 0.0)
    assert c.prev_loss_m[0] == pytest.approx(0.02)  # remembered even below the threshold


@pytest.mark.parametrize("delta", [WALK, (0.0, 0.0, TURN)])
def test_first_frame_is_identity(narrow_phys, delta):
    c = bound(narrow_phys)
    obs = Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), delta,
                             first_frame=True)
    assert gains(c, obs) == (1.0, 1.0, 0.0)
    assert c.prev_loss_m[0] == pytest.approx(3.0)  # the loss is remembered on frame 0 too


def test_no_motion_is_identity(narrow_phys):
    c = bound(narrow_phys)
    obs = Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert gains(c, obs) == (1.0, 1.0, 0.0)


def test_turn_with_displacement_uses_rotation_only(narrow_phys):
    c = bound(narrow_phys)
    obs = Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), (0.05, 0.0, TURN))
    rot, trans, curv = gains(c, obs)
    assert rot == pytest.approx(0.95875)
    assert (trans, curv) == (1.0, 0.0)


# --- rotation gains ------------------------------------------------------------------------------
def turn_obs(world, phys_x, delta_theta=TURN):
    """Physical (x, 0.5) heading +x, virtual (2, 0): L = |(10 - x) - 8| + 1.5 + 0.5 = |2 - x| + 2."""
    return Observation.single(world, (phys_x, 0.5, 0.0), (2.0, 0.0, 0.0), (0.0, 0.0, delta_theta))


def test_authors_rotation_gain_is_degenerate(narrow_phys):
    c = bound(narrow_phys)
    xs = (1.0, 1.0, 1.5, 0.0, 0.0, 1.0)  # L = 3, 3, 2.5, 4, 4, 3
    rot = [gains(c, turn_obs(narrow_phys, x))[0] for x in xs]
    # -1 -> 3 worse; equal; better; worse; equal; better
    assert rot == pytest.approx([0.95875, 1.03, 1.03, 0.95875, 1.03, 1.03])
    assert c.prev_rotation_gain[0] == 1.0  # never updated


def test_rotation_gain_better_after_walking(narrow_phys):
    # L_prev comes from any controller call, walking frames included
    c = bound(narrow_phys)
    gains(c, Observation.single(narrow_phys, (0.0, 0.5, 0.0), (2.0, 0.0, 0.0), WALK))  # L = 4
    assert gains(c, turn_obs(narrow_phys, 1.0))[0] == pytest.approx(1.03)  # 3 < 4: better
    assert gains(c, turn_obs(narrow_phys, 0.0, -TURN))[0] == pytest.approx(0.95875)  # 4 > 3


def test_working_smoothing_sequence(narrow_phys):
    c = bound(narrow_phys, smoothing="working")
    g = 1.0
    expected = []
    for target in (0.67, 1.24, 1.24):
        g = 0.875 * g + 0.125 * target
        expected.append(g)
    got = [gains(c, turn_obs(narrow_phys, 1.0))[0] for _ in range(3)]
    assert got == pytest.approx(expected)
    assert expected[0] == pytest.approx(0.95875)
    assert expected[1] == pytest.approx(0.99390625)
    # a walking frame leaves g_prev alone; a worse turn pulls toward 0.67 from there
    gains(c, Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), WALK))
    assert c.prev_rotation_gain[0] == pytest.approx(expected[2])
    got = gains(c, turn_obs(narrow_phys, 0.0))[0]  # L = 4 > 3
    assert got == pytest.approx(0.875 * expected[2] + 0.125 * 0.67)
    # a below-threshold or first-frame turn applies 1 and the smoothing restarts from 1
    gains(c, Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), (0, 0, TURN),
                                first_frame=True))
    assert c.prev_rotation_gain[0] == 1.0


# --- batch semantics -----------------------------------------------------------------------------
def test_batch_only_deciding_slots_are_written(narrow_phys):
    c = ARC()
    c.bind(narrow_phys, 3)
    for b in range(3):
        c.start_trial(b)
    c.gains.rotation[:] = 7.0
    c.gains.translation[:] = 7.0
    c.gains.curvature_rad_per_s[:] = 7.0
    obs = stack_observations([
        Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), WALK),
        Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), WALK, decide=False),
        Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), (0, 0, TURN)),
    ])
    g = c.decide(obs)
    assert g.translation[0] == pytest.approx(9 / 8)
    assert g.curvature_rad_per_s[0] == pytest.approx(-0.5 * FULL_RAD_PER_S)
    assert (g.rotation[1], g.translation[1], g.curvature_rad_per_s[1]) == (7.0, 7.0, 7.0)
    assert c.prev_loss_m[1] == -1.0  # not asked: memory untouched
    assert (g.rotation[2], g.translation[2], g.curvature_rad_per_s[2]) == (
        pytest.approx(0.95875), 1.0, 0.0)


def test_slots_are_independent_and_start_trial_resets_one(narrow_phys):
    c = ARC(smoothing="working")
    c.bind(narrow_phys, 2)
    for b in range(2):
        c.start_trial(b)
    turn = Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), (0, 0, TURN))
    idle = Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), (0, 0, TURN),
                              decide=False)
    for _ in range(3):
        c.decide(stack_observations([turn, idle]))
    assert c.prev_loss_m[1] == -1.0 and c.prev_rotation_gain[1] == 1.0
    assert c.prev_rotation_gain[0] != 1.0
    # slot 1's first turn sees a fresh memory, like slot 0's first did
    g = c.decide(stack_observations([idle, turn]))
    assert g.rotation[1] == pytest.approx(0.95875)
    c.start_trial(0)
    assert c.prev_loss_m[0] == -1.0 and c.prev_rotation_gain[0] == 1.0
    assert c.prev_loss_m[1] == pytest.approx(3.0)


def test_decide_needs_matching_bind(narrow_phys):
    c = ARC()
    c.bind(narrow_phys, 2)
    with pytest.raises(ValueError, match="bound to 2 slots"):
        c.decide(Observation.single(narrow_phys, (1.0, 0.5, 0.0), (2.0, 0.0, 0.0), WALK))


# --- parameters and registry ---------------------------------------------------------------------
def test_registry_and_defaults():
    assert CONTROLLERS["arc"] is ARC
    c = make_controller("arc")
    assert c.default_reset == "r2fd"
    assert c.params["threshold_m"] == 0.1
    assert c.params["smoothing"] == "authors"
    assert all(p.cite for p in ARC.PARAMS.values())


@pytest.mark.parametrize(
    ("params", "match"),
    [({"min_rotation_gain": 1.3}, r"min_rotation_gain \(1.3\) must not exceed max_rotation_gain"),
     ({"max_translation_gain": 0.5},
      r"min_translation_gain \(0.86\) must not exceed max_translation_gain \(0.5\)"),
     ({"smoothing": "work"}, "did you mean 'working'"),
     ({"treshold_m": 0.2}, "did you mean 'threshold_m'")],
)
def test_bad_parameters(params, match):
    with pytest.raises(ConfigError, match=match):
        ARC(**params)


# --- a short simulation ----------------------------------------------------------------------------
def test_simulation_smoke_fewer_resets_than_none(exp1_world):
    def run(controller):
        sim = BatchSimulation(exp1_world, controller, make_reset_policy("r2fd"), seed=0,
                              n_slots=2)
        return sorted(sim.run(range(2)), key=lambda r: r.path)

    arc = run(ARC())
    none = run(make_controller("none"))
    assert [r.path for r in arc] == [0, 1]
    assert all(r.controller == "arc" and r.resets > 0 for r in arc)
    assert all(r.virtual_distance_m > 300 for r in arc)  # the whole 100-waypoint path was walked
    assert sum(r.resets for r in arc) < sum(r.resets for r in none)


def test_exp1_resets_in_the_authors_range(exp1_world):
    # the authors' code gives ~143-157 resets per Exp-1 path for ARC (a Linux build,
    # docs/differences.md#int-abs; paper median 153); walker's hull check or corner-aware R2FD
    # normal as defaults gave ~230
    sim = BatchSimulation(exp1_world, ARC(), make_reset_policy("r2fd"), seed=0, n_slots=4)
    results = list(sim.run(range(4)))
    assert all(r.status == "ok" and r.undone_frames == 0 for r in results)
    mean = sum(r.resets for r in results) / len(results)
    assert 125 <= mean <= 175, mean
