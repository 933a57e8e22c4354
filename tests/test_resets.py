"""Tests for the reset policies MR2C (docs/model.md#mr2c), R2G and SFR2G (docs/model.md#r2g,
docs/model.md#sfr2g) and the 2:1 turn (docs/model.md#two-one): directions from hand-made poses with worked
answers, and the shared execution for the 2:1 turn and a reset target exactly behind the user."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import box, env, make_world, moving, stack_observations

from walker.controllers import make_controller
from walker.errors import ConfigError
from walker.geometry import signed_angle
from walker.geometry.potential import descent_direction
from walker.observation import Observation
from walker.paths import TrialPath, expand_waypoints
from walker.resets import RESET_POLICIES, make_reset_policy
from walker.resets.gradient import R2G, SFR2G
from walker.resets.mr2c import MR2C
from walker.resets.two_one import TwoOneTurn
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import Pose

COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}
DELTA = math.pi / 40  # 4.5°


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def direction(world, name, pose, moving_xy=None, **params):
    """Unit reset direction of policy ``name`` for one hand-made physical pose (with the world's
    settings for the policy, e.g. the authors' MR2C in the paper worlds, then ``params``)."""
    setting = world.resets.get(name)
    pol = make_reset_policy(name, **{**(dict(setting.params) if setting else {}), **params})
    pol.bind(world, 1)
    kw = {} if moving_xy is None else {"physical_moving": np.asarray(moving_xy, dtype=float)}
    obs = Observation.single(world, pose, (0.0, 0.0, 0.0), **kw)
    [d] = pol.directions(obs, np.array([0]))
    return _unit(d), pol


def angle_deg(d) -> float:
    return math.degrees(math.atan2(d[1], d[0]))


# --- MR2C (pasumi) -----------------------------------------------------------------------------
def test_mr2c_wall_nearest_faces_the_centre(square_world):
    d, _ = direction(square_world, "mr2c", (4.4, 1.0, 0.0))
    assert d == pytest.approx(_unit([-4.4, -1.0]))


def test_mr2c_obstacle_not_blocking_faces_the_centre(exp1_world):
    # 0.65 m below the bottom face of the box [1, 4]²: the corridor to (0, 0) runs clear of it
    d, pol = direction(exp1_world, "mr2c", (2.5, 0.35, math.pi / 2))
    assert d == pytest.approx(_unit([-2.5, -0.35]))
    assert pol.quirk_count == 0


def test_mr2c_worked_example_exp2(exp2_world):
    # worked example (docs/model.md#mr2c): (0, -1.6) below the central box [-2, 2]×[-1, 1], which contains C:
    # blocked; nearest edge (-2, -1) → (2, -1), e = +x, n = -y; |p ± e − C| tie → -e
    d, pol = direction(exp2_world, "mr2c", (0.0, -1.6, math.pi / 2))
    assert d == pytest.approx(_unit([-1.0, -0.1]))
    assert d == pytest.approx([-0.995, -0.0995], abs=5e-4)
    assert pol.quirk_count == 0


def test_mr2c_origin_line_quirk_exp2(exp2_world):
    # docs/differences.md#mr2c-normal: (-3.5, -2.2), 0.3 m above the corner box [-4.5, -2.5]²; the
    # obstacle-side rail starts inside the box: blocked. Top edge (-2.5, -2.5) → (-4.5, -2.5), e =
    # -x; the normal on p's side of the parallel line through the origin points down, into the box
    pose = (-3.5, -2.2, -math.pi / 2)
    d, pol = direction(exp2_world, "mr2c", pose)
    assert d == pytest.approx(_unit([1.0, -0.1]))
    assert pol.quirk_count == 1
    d, pol = direction(exp2_world, "mr2c", pose, normal="edge_side")
    assert d == pytest.approx(_unit([1.0, 0.1]))
    assert pol.quirk_count == 1


def test_mr2c_stall_guard_only_where_the_authors_would_loop(exp2_world):
    # the quirk case above: a second reset starting at exactly the same point (its first step was
    # undone) gets the edge-side normal; a reset anywhere else keeps the authors' direction
    pol = make_reset_policy("mr2c", **exp2_world.resets["mr2c"].params)  # the authors' MR2C
    pol.bind(exp2_world, 1)

    def at(pose):
        return _unit(pol.directions(Observation.single(exp2_world, pose, (0, 0, 0)),
                                    np.array([0]))[0])

    pose = (-3.5, -2.2, -math.pi / 2)
    assert at(pose) == pytest.approx(_unit([1.0, -0.1]))
    assert at(pose) == pytest.approx(_unit([1.0, 0.1]))
    assert pol.guard_count == 1 and pol.quirk_count == 2
    assert at((-3.45, -2.2, 0.0)) == pytest.approx(_unit([1.0, -0.1]))  # progress: authors' rule
    pol.start_trial(0)  # a new trial in the slot forgets the previous start
    assert at((-3.45, -2.2, 0.0)) == pytest.approx(_unit([1.0, -0.1]))
    off = make_reset_policy("mr2c", **exp2_world.resets["mr2c"].params, stall_guard=False)
    off.bind(exp2_world, 1)
    for _ in range(2):
        d = off.directions(Observation.single(exp2_world, pose, (0, 0, 0)), np.array([0]))[0]
        assert _unit(d) == pytest.approx(_unit([1.0, -0.1]))
    assert off.guard_count == 0


def test_mr2c_corner_region_exp1(exp1_world):
    # (4.4, 0.68) is 0.512 m from the corner (4, 1) of the box [1, 4]²; the rail p − o crosses its
    # right face at y ≈ 1.12: blocked. Both edges at the corner are equally near: the first in
    # vertex order, the bottom face (1, 1) → (4, 1), is used, e = +x; -e is nearer C; the
    # origin-line normal (+y) points toward the box's side of that face
    pose = (4.4, 0.68, 2.9)
    d, pol = direction(exp1_world, "mr2c", pose)
    assert d == pytest.approx(_unit([-1.0, 0.1]))
    assert pol.quirk_count == 1
    d, _ = direction(exp1_world, "mr2c", pose, normal="edge_side")
    assert d == pytest.approx(_unit([-1.0, -0.1]))


def test_mr2c_moving_obstacle_blocks_by_its_centre():
    world = make_world(env(box(-5, -5, 5, 5), moving=[moving([[0.0, 0.0]])]),
                       env(box(-10, -10, 10, 10)))
    pose = (3.1, 0.0, math.pi)
    # centre (2, 0.6) is 0.6 m from the segment p → C: not blocking (user radius 0.5)
    d, _ = direction(world, "mr2c", pose, moving_xy=[[2.0, 0.6]])
    assert d == pytest.approx([-1.0, 0.0])
    # centre (2, 0.3): blocking. Nearest octagon edge v7 → v0 (facet normal at -22.5°),
    # e = (cos 67.5°, sin 67.5°); p − e is nearer C; n = the facet normal
    d, _ = direction(world, "mr2c", pose, moving_xy=[[2.0, 0.3]])
    e = np.array([math.cos(math.radians(67.5)), math.sin(math.radians(67.5))])
    n = np.array([math.cos(math.radians(-22.5)), math.sin(math.radians(-22.5))])
    assert d == pytest.approx(_unit(-e + 0.1 * n))


def test_mr2c_centre_choice_in_an_off_centre_room():
    world = make_world(env(box(0, 0, 10, 10), [box(6, 4, 8, 6)]), env(box(0, 0, 20, 20)))
    pose = (9.4, 3.0, 0.0)  # the wall x = 10 nearest
    cx, cy = world.physical.center  # the default: the centre of the largest free circle
    assert direction(world, "mr2c", pose)[0] == pytest.approx(_unit([cx - 9.4, cy - 3.0]))
    assert direction(world, "mr2c", pose, center="bbox")[0] == pytest.approx(_unit([-4.4, 2.0]))
    assert direction(world, "mr2c", pose, center="origin")[0] == pytest.approx(_unit([-9.4, -3.0]))
    # (7, 3.4) under the box, whose bottom face is 0.6 m away, and the corridor to C = (5, 5)
    # crosses it: along the face toward C (-e), tilted away from the box. The normal's side is
    # taken about the parallel line through C (the authors' C is the origin), so it points down
    d, pol = direction(world, "mr2c", (7.0, 3.4, math.pi / 2), center="bbox",
                       normal="origin_line")
    assert d == pytest.approx(_unit([-1.0, -0.1]))
    assert pol.quirk_count == 0


def test_mr2c_standing_on_the_centre_turns_around(square_world):
    d, _ = direction(square_world, "mr2c", (0.0, 0.0, 0.3))
    assert d == pytest.approx([-math.cos(0.3), -math.sin(0.3)])


def test_mr2c_openrdw2(exp2_world, square_world):
    # wall nearest, centre in front of its tangent: face the centre
    d, _ = direction(square_world, "mr2c", (4.4, 1.0, 0.0), mode="openrdw2")
    assert d == pytest.approx(_unit([-4.4, -1.0]))
    # (0.5, -1.6) under the central box: n = -y and the centre is behind it (n·d < 0): n turned
    # 70° toward the side d lies on (-x, clockwise from n): -90° − 70° = -160°; mirrored: -20°
    d, _ = direction(exp2_world, "mr2c", (0.5, -1.6, math.pi / 2), mode="openrdw2")
    assert angle_deg(d) == pytest.approx(-160.0)
    d, _ = direction(exp2_world, "mr2c", (-0.5, -1.6, math.pi / 2), mode="openrdw2")
    assert angle_deg(d) == pytest.approx(-20.0)


# --- R2G / SFR2G ---------------------------------------------------------------------------------
def test_r2g_faces_the_descent_direction(square_world):
    d, _ = direction(square_world, "r2g", (4.4, 0.0, 0.0))
    assert d == pytest.approx([-1.0, 0.0], abs=1e-15)
    d, _ = direction(square_world, "r2g", (4.4, 4.4, 0.7))  # symmetric about the diagonal
    assert angle_deg(d) == pytest.approx(-135.0)


def test_r2g_and_sfr2g_match_the_potential_module(exp1_world):
    pol_r, pol_s = R2G(), SFR2G()
    pol_a = R2G(gradient="analytic")
    for p in (pol_r, pol_s, pol_a):
        p.bind(exp1_world, 1)
    rng = np.random.default_rng(0)
    poses = [(4.4, 0.68, 0.3), (0.5, 2.5, 1.0), (-5.3, 5.2, 2.0), (2.5, 4.6, -1.0)]
    poses += [(*rng.uniform(-0.9, 0.9, 2), 0.0) for _ in range(3)]
    for pose in poses:
        obs = Observation.single(exp1_world, pose, (0.0, 0.0, 0.0))
        q = np.array(pose[:2])
        assert pol_r.directions(obs, np.array([0]))[0] == pytest.approx(
            descent_direction(obs.physical, q), abs=1e-15)
        assert pol_a.directions(obs, np.array([0]))[0] == pytest.approx(
            descent_direction(obs.physical, q, mode="analytic"), abs=1e-15)
        x = q.copy()
        for _ in range(5):  # docs/model.md#sfr2g: five 0.1 m greedy steps, then face the point reached
            x = x + 0.1 * descent_direction(obs.physical, x)
        assert pol_s.directions(obs, np.array([0]))[0] == pytest.approx(x - q, abs=1e-12)


def test_sfr2g_steps_and_heading_modes(square_world):
    pol = SFR2G()
    pol.bind(square_world, 1)
    obs = Observation.single(square_world, (4.4, 0.0, 0.0), (0.0, 0.0, 0.0))
    # straight down the gradient: the point reached is 5 × 0.1 m back
    assert pol.directions(obs, np.array([0]))[0] == pytest.approx([-0.5, 0.0], abs=1e-12)
    pol3 = SFR2G(steps=3)
    pol3.bind(square_world, 1)
    assert pol3.directions(obs, np.array([0]))[0] == pytest.approx([-0.3, 0.0], abs=1e-12)
    # off the axis the descent path bends: the direction to the point differs from the gradient
    # evaluated there (OpenRDW2's reading)
    pose = (4.3, 3.4, 0.0)
    to_point, _ = direction(square_world, "sfr2g", pose)
    at_point, _ = direction(square_world, "sfr2g", pose, heading="gradient_at_point")
    assert abs(angle_deg(to_point) - angle_deg(at_point)) > 1.0
    obs = Observation.single(square_world, pose, (0.0, 0.0, 0.0))
    x = np.array(pose[:2])
    for _ in range(5):
        x = x + 0.1 * descent_direction(obs.physical, x)
    assert at_point == pytest.approx(descent_direction(obs.physical, x), abs=1e-12)


def test_wall_fallback_faces_away_from_the_nearest_edge():
    # the south wall y = -1.5 is split into 60 edges of 0.1 m, each its own object: together
    # they push the user at (0, 0) toward the small box 0.6 m above, the nearest object
    south = [[x, -1.5] for x in np.linspace(-3.0, 3.0, 61)]
    world = make_world(env([*south, [3.0, 5.0], [-3.0, 5.0]], [box(-0.05, 0.6, 0.05, 0.7)]),
                       env(box(-10, -10, 10, 10)))
    d, _ = direction(world, "r2g", (0.0, 0.0, math.pi / 2))
    assert angle_deg(d) == pytest.approx(90.0)
    d, _ = direction(world, "r2g", (0.0, 0.0, math.pi / 2), wall_fallback=True)
    assert d == pytest.approx([0.0, -1.0])
    d, _ = direction(world, "sfr2g", (0.0, 0.0, math.pi / 2), wall_fallback=True)
    assert d == pytest.approx([0.0, -1.0])


# --- the 2:1 turn and the shared execution ------------------------------------------------------
def test_two_one_targets_just_short_of_a_half_turn(square_world):
    pol = TwoOneTurn()
    pol.bind(square_world, 1)
    for h in (0.0, 0.3, math.pi, -2.0, math.pi / 2):
        obs = Observation.single(square_world, (1.0, 2.0, h), (0.0, 0.0, 0.0))
        [d] = pol.directions(obs, np.array([0]))
        assert d == pytest.approx([-math.cos(h), -math.sin(h)], abs=1e-8)
        a = signed_angle(math.cos(h), math.sin(h), d[0], d[1])
        assert a > 0.0 and math.pi - a < 3e-8  # a ≈ +π: the long way round is clockwise


@pytest.fixture(scope="module")
def room():
    """10×10 physical room (walls at ±5), 40×40 empty virtual room."""
    return make_world(env(box(-5, -5, 5, 5)), env(box(-20, -20, 20, 20)))


def _trial(phys, waypoints=((10.0, 0.0),)) -> TrialPath:
    vs = Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)
    ps = Pose(x_m=phys[0], y_m=phys[1], heading_rad=phys[2])
    entries = expand_waypoints(vs, np.asarray(waypoints, dtype=float), step_m=0.05,
                               turn_step_rad=DELTA)
    return TrialPath(path_index=0, physical_start=ps, virtual_start=vs, entries=entries)


def _run(world, trial, policy, fix=True):
    sim = BatchSimulation(world, make_controller("none"), make_reset_policy(policy), seed=0,
                          n_slots=1, options=SimOptions(trace=True, antiparallel_fix=fix))
    [r] = list(sim.run_trials([trial]))
    return r


@pytest.mark.parametrize("fix", [True, False], ids=["fix", "authors"])
def test_two_one_turns_180_degrees_during_the_360_degree_virtual_turn(room, fix):
    r = _run(room, _trial((0.01, 0.0, 0.0)), "two_one", fix)
    t = r.trace
    start = int(np.flatnonzero(t[:, COL["reset_started"]])[0])
    h = t[:, COL["phys_heading_rad"]]
    dh = np.array([math.remainder(b - a, 2 * math.pi) for a, b in zip(h[:-1], h[1:], strict=True)])
    reset_rows = slice(start + 1, start + 81)  # the 80 reset-mode frames (docs/model.md#reset-execution)
    assert (t[reset_rows, COL["mode"]] == 2).all() and t[start + 81, COL["mode"]] != 2
    assert t[reset_rows, COL["g_r"]] == pytest.approx(0.5, abs=1e-8)
    steps = dh[start:start + 80]  # heading changes into rows start+1 .. start+80
    assert abs(steps[0]) < 1e-12  # the first entry repeats the current virtual heading
    assert steps[1:] == pytest.approx(-0.5 * DELTA, abs=1e-9)  # clockwise, half the virtual turn
    # the frame that ends the reset turns the last 4.5° under the controller's gain (1 here)
    total = math.remainder(h[start + 81] - h[start], 2 * math.pi)
    assert total == pytest.approx(math.remainder(-(0.5 * 79 + 1.0) * DELTA, 2 * math.pi), abs=1e-7)
    assert math.remainder(total + math.pi, 2 * math.pi) == pytest.approx(-0.5 * DELTA, abs=1e-7)
    # the virtual heading is back where it was: one full turn
    v = t[:, COL["virt_heading_rad"]]
    assert math.remainder(v[start + 81] - v[start], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert r.resets == 1 and r.status == "ok"


def test_target_exactly_behind_guard(room):
    # walking exactly along y = 0 into the wall x = 5, the MR2C target C = (0, 0) is exactly
    # behind: signed angle 0 by the authors' convention
    behind = _trial((0.01, 0.0, 0.0))
    fixed = _run(room, behind, "mr2c", fix=True)
    assert fixed.resets == 1 and fixed.status == "ok"
    t = fixed.trace
    start = int(np.flatnonzero(t[:, COL["reset_started"]])[0])
    assert t[start, COL["phys_y"]] == 0.0 and t[start, COL["phys_heading_rad"]] == 0.0
    h_end = t[start + 81, COL["phys_heading_rad"]]
    assert abs(math.remainder(h_end - math.pi, 2 * math.pi)) == pytest.approx(0.5 * DELTA)
    # the authors' degenerate reset: gain 0, no turn, the user faces the wall again and again
    broken = _run(room, behind, "mr2c", fix=False)
    assert broken.resets > 10 and broken.status.startswith("stuck")
    assert set(np.unique(broken.trace[:, COL["phys_heading_rad"]])) == {0.0}
    # any other pose: the guard changes nothing
    off = _trial((0.01, 0.3, 0.0))
    a, b = _run(room, off, "mr2c", fix=True), _run(room, off, "mr2c", fix=False)
    assert a.resets >= 1
    assert np.array_equal(a.trace, b.trace)


# --- batches, determinism, inputs, registry -----------------------------------------------------
@pytest.mark.parametrize("name", ["mr2c", "r2g", "sfr2g", "two_one"])
def test_policies_batched_deterministic_and_read_only(exp2_world, name):
    # (MR2C's stall guard remembers each slot's last reset start: asked again at the same point it
    # answers differently on purpose, see test_mr2c_stall_guard_only_where_the_authors_would_loop)
    params = {"stall_guard": False} if name == "mr2c" else {}
    pol = make_reset_policy(name, **params)
    pol.bind(exp2_world, 3)
    poses = [(0.0, -1.6, 1.5), (-3.5, -2.2, -1.5), (4.3, 0.2, 0.1)]
    single = []
    for pose in poses:
        p1 = make_reset_policy(name)
        p1.bind(exp2_world, 1)
        single.append(p1.directions(Observation.single(exp2_world, pose, (0, 0, 0)),
                                    np.array([0]))[0])
    obs = stack_observations([Observation.single(exp2_world, pose, (0, 0, 0)) for pose in poses])
    arrays = [obs.physical_pose, obs.virtual_pose, obs.physical.segs, obs.physical.ring_xy]
    before = [a.copy() for a in arrays]
    all3 = pol.directions(obs, np.array([0, 1, 2]))
    assert np.array_equal(all3, np.array(single))
    assert np.array_equal(pol.directions(obs, np.array([2, 0])), all3[[2, 0]])
    assert np.array_equal(pol.directions(obs, np.array([0, 1, 2])), all3)
    for a, b in zip(arrays, before, strict=True):
        assert np.array_equal(a, b)
    assert np.all(np.linalg.norm(all3, axis=1) > 0.1)


def test_registry_and_parameters():
    assert {k: RESET_POLICIES[k] for k in ("mr2c", "r2g", "sfr2g", "two_one")} == {
        "mr2c": MR2C, "r2g": R2G, "sfr2g": SFR2G, "two_one": TwoOneTurn}
    assert dict(MR2C().params) == {"mode": "pasumi", "center": "room", "normal": "edge_side",
                                   "stall_guard": True}
    assert dict(SFR2G().params) == {"gradient": "sampled", "moving": "centre",
                                    "wall_fallback": False, "steps": 5, "step_m": 0.1,
                                    "heading": "to_point"}
    for cls in (MR2C, R2G, SFR2G):
        assert all(p.cite and p.doc for p in cls.PARAMS.values())
    with pytest.raises(ConfigError, match="did you mean 'mr2c'"):
        make_reset_policy("mr2")
    with pytest.raises(ConfigError, match="did you mean 'edge_side'"):
        make_reset_policy("mr2c", normal="edge_sid")
    with pytest.raises(ConfigError, match="steps"):
        make_reset_policy("sfr2g", steps=0)


# --- R2C and the freeze-turn -------------------------------------------------------------------
def test_r2c_faces_the_centre_whatever_is_in_between(exp1_world, square_world):
    d, _ = direction(square_world, "r2c", (4.4, 1.0, 0.0))
    assert d == pytest.approx(_unit([-4.4, -1.0]))
    # beside a box of Exp 1, with the box between the user and the origin: still the origin
    d, _ = direction(exp1_world, "r2c", (2.5, 4.6, 0.0), center="origin")
    assert d == pytest.approx(_unit([-2.5, -4.6]))
    d, _ = direction(square_world, "r2c", (0.0, 0.0, 0.3))  # on the centre: a half turn
    assert d == pytest.approx([-math.cos(0.3), -math.sin(0.3)])


def test_freeze_turn_holds_the_virtual_view_and_turns_the_short_way(square_world):
    # walk +x into the wall at x = 5: the freeze-turn's 2:1 target is a half turn, done in 40
    # frames of 4.5° while the virtual pose stays exactly where it was
    h = 0.0
    t = TrialPath(path_index=0, physical_start=Pose(x_m=3.0, y_m=0.0, heading_rad=h),
                  virtual_start=Pose(x_m=0.0, y_m=0.0, heading_rad=h),
                  entries=expand_waypoints(Pose(x_m=0.0, y_m=0.0, heading_rad=h),
                                           np.array([[3.0, 0.0]]), step_m=0.05,
                                           turn_step_rad=DELTA))
    sim = BatchSimulation(square_world, make_controller("none"), make_reset_policy("freeze"),
                          seed=0, n_slots=1, options=SimOptions(trace=True))
    [r] = sim.run_trials([t])
    assert r.status == "ok" and r.resets >= 1
    start = int(np.flatnonzero(r.trace[:, COL["reset_started"]])[0])
    rows = r.trace[start: start + 42]
    virt = rows[:, [COL["virt_x"], COL["virt_y"], COL["virt_heading_rad"]]]
    assert np.ptp(virt, axis=0).max() == 0.0  # the virtual view holds still
    turn = np.diff(np.unwrap(rows[:, COL["phys_heading_rad"]]))
    assert np.abs(turn[:40]).sum() == pytest.approx(math.pi - 1e-9, abs=1e-6)
    assert np.allclose(np.abs(turn[turn != 0]), DELTA, atol=1e-6)
    assert (rows[:41, COL["mode"]] == 2).all() and rows[41, COL["mode"]] != 2
    assert r.reset_frames == 41 * r.resets


def test_freeze_turn_toward_another_policy():
    pol = make_reset_policy("freeze", toward="r2c")
    assert pol.execution == "freeze" and pol.inner.name == "r2c"
    with pytest.raises(ConfigError, match="toward must name another policy"):
        make_reset_policy("freeze", toward="freeze")
    with pytest.raises(ConfigError, match="unknown reset policy 'r2d"):
        make_reset_policy("freeze", toward="r2d")


def test_a_stalled_reset_escapes_even_under_the_authors_rules(exp1_world):
    # R2C faces the origin through a box: without the escape the first step after every reset
    # would be undone at the same pose for ever; the stalled reset gets a walkable direction
    results = list(BatchSimulation(exp1_world, make_controller("vispoly"),
                                   make_reset_policy("r2c", center="origin"), seed=0,
                                   n_slots=2).run(range(2)))
    assert all(r.status == "ok" for r in results)
    assert sum(r.escaped_resets for r in results) > 0
