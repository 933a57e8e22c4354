"""The frame loop: reset trigger, undo, reset execution, gains, batching (docs/model.md#frame-loop)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import AUTHORS_RULES, box, env, make_world, moving

from walker.controllers import make_controller
from walker.controllers.base import BaseController
from walker.geometry import is_legal, point_segment_distance
from walker.paths import TrialPath, expand_waypoints
from walker.resets import make_reset_policy
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import Pose, UserSpec

COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}
DELTA = math.pi / 40


def trial(phys: tuple, virt: tuple, waypoints, index: int = 0) -> TrialPath:
    vs = Pose(x_m=virt[0], y_m=virt[1], heading_rad=virt[2])
    ps = Pose(x_m=phys[0], y_m=phys[1], heading_rad=phys[2])
    entries = expand_waypoints(vs, np.asarray(waypoints, dtype=float), step_m=0.05,
                               turn_step_rad=DELTA)
    return TrialPath(path_index=index, physical_start=ps, virtual_start=vs, entries=entries)


@pytest.fixture(scope="module")
def room():
    """10×10 physical room (walls at ±5), 40×40 empty virtual room."""
    return make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-20, -20, 20, 20).tolist()))


def run(world, trials, controller="none", policy=None, slots=1, **opts):
    c = make_controller(controller) if isinstance(controller, str) else controller
    p = make_reset_policy(policy or c.default_reset)
    sim = BatchSimulation(world, c, p, seed=0, n_slots=slots, options=SimOptions(trace=True, **opts))
    return sorted(sim.run_trials(trials), key=lambda r: r.path)


def first_reset_frame(result) -> int:
    started = np.flatnonzero(result.trace[:, COL["reset_started"]])
    return int(started[0]) if len(started) else -1


def test_reset_triggers_at_070_m_when_heading_into_the_wall(room):
    # walk +x from x = 0.01 toward the wall at x = 5; 0.05 m per frame
    [r] = run(room, [trial((0.01, 0.0, 0.0), (0.0, 0.0, 0.0), [[10.0, 0.0]])])
    x = r.trace[:, COL["phys_x"]]
    flag_frame = int(np.argmax(5.0 - x <= 0.70))  # first frame ending within 0.70 m
    assert 5.0 - x[flag_frame - 1] > 0.70
    start = first_reset_frame(r)
    assert start == flag_frame + 1  # one more (redirected) step, then the reset starts
    assert x[start] == pytest.approx(x[flag_frame] + 0.05)
    assert r.resets >= 1


def test_no_reset_when_walking_parallel_or_away(room):
    parallel = trial((-4.0, 4.45, 0.0), (0.0, 0.0, 0.0), [[8.0, 0.0]], 0)  # 0.55 m from y = 5
    away = trial((4.45, 0.0, math.pi), (0.0, 0.0, 0.0), [[8.0, 0.0]], 1)  # facing away at 0.55 m
    for r in run(room, [parallel, away], slots=2):
        assert r.resets == 0, r.path
        assert r.undone_frames == 0


def test_corner_contact_triggers(room):
    # walk diagonally into the corner (5, 5)
    [r] = run(room, [trial((3.0, 3.0, math.pi / 4), (0.0, 0.0, math.pi / 4), [[4.0, 4.0]])])
    start = first_reset_frame(r)
    assert start > 0
    p = r.trace[start - 1, [COL["phys_x"], COL["phys_y"]]]
    d = min(5 - p[0], 5 - p[1])
    assert d <= 0.70 and d > 0.70 - 0.06


def test_reset_lasts_80_plus_1_frames_and_turns_to_r2fd_direction(room):
    [r] = run(room, [trial((0.01, 0.0, 0.0), (0.0, 0.0, 0.0), [[10.0, 0.0]])])
    mode = r.trace[:, COL["mode"]]
    start = first_reset_frame(r)
    span = np.flatnonzero(mode[start:] != 2)[0]
    assert span == 81  # reset-start frame + 80 reset-mode frames (docs/model.md#reset-execution)
    assert r.reset_frames == 81 * r.resets
    # R2FD (docs/model.md#r2fd) from (4.36, 0) facing the wall x = 5, virtual forward distance 15.64 m: of
    # the directions pointing away (k = 6..14) 162° and 198° (9.84 m) match best, lowest k wins;
    # after the 360° virtual turn the heading is within the end-of-reset error
    heading = r.trace[start + 81, COL["phys_heading_rad"]]
    err = abs(math.remainder(heading - math.radians(162), 2 * math.pi))
    assert err <= abs(1.0 - 0.5) * DELTA + 1e-6  # (g_ctrl − g_reset)·4.5°, g_ctrl = 1 here


def test_r2fd_direction_on_hand_made_case(room):
    from walker.observation import Observation

    pol = make_reset_policy("r2fd")
    big = make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-10, -10, 10, 10).tolist()))
    pol.bind(big, 1)
    obs = Observation.single(big, (4.4, 0.0, 0.0), (0.0, 0.0, 0.0))
    [d] = pol.directions(obs, np.array([0]))
    # eligible k = 6..14; D_P(162°) = 9.4/cos 18° = 9.88 best matches D_V = 10; 198° ties, lowest k
    assert d == pytest.approx([math.cos(math.radians(162)), math.sin(math.radians(162))])


def _clearances(world, xy) -> np.ndarray:
    segs = world.physical.segs
    return np.array([min(point_segment_distance(x, y, *s) for s in segs) for x, y in xy])


def test_centre_never_enters_a_wall_or_obstacle(exp1_world):
    # the authors' check (docs/model.md#contact): the centre's step never crosses an edge and never ends
    # outside the boundary or inside an obstacle; the circle itself may overlap (next test)
    sim = BatchSimulation(exp1_world, make_controller("arc"), make_reset_policy("r2fd"), seed=3,
                          n_slots=2, options=SimOptions(trace=True))
    env_ = exp1_world.physical
    for r in sim.run(range(2)):
        assert r.status == "ok"
        xy = r.trace[:, [COL["phys_x"], COL["phys_y"]]]
        assert all(is_legal(x, y, env_.ring_xy, env_.ring_off, env_.n_rings) for x, y in xy)
        assert _clearances(exp1_world, xy[::3]).min() > 0.0


@pytest.fixture(scope="module")
def box_room():
    """12×12 physical room with the box [1, 4] × [−4, −1]; 40×40 empty virtual room."""
    return make_world(env(box(-6, -6, 6, 6).tolist(), [box(1, -4, 4, -1)]),
                      env(box(-20, -20, 20, 20).tolist()))


def _past_the_corner():
    # from (5, −0.9) walk 3 m heading left and 0.01 up: over the box's top-right corner (4, −1)
    # at 0.11 m, never facing the nearest edge the authors pick there (the top edge, docs/model.md#geometry)
    h = math.atan2(0.01, -1.0)
    return trial((5.0, -0.9, h), (0.0, 0.0, h), [[3.0 * math.cos(h), 3.0 * math.sin(h)]])


def test_walking_past_a_corner_is_no_reset_and_the_circle_may_overlap(box_room):
    authors = dataclasses.replace(box_room, rules=AUTHORS_RULES)
    [r] = run(authors, [_past_the_corner()])
    assert r.resets == 0 and r.undone_frames == 0
    d = _clearances(box_room, r.trace[:, [COL["phys_x"], COL["phys_y"]]])
    assert d.min() == pytest.approx(0.11, abs=0.01)  # the authors' user is a point here
    # ... and every frame of that overlap is counted: one contact event
    assert r.collisions == 1 and r.collision_frames == int((d < 0.5).sum()) > 0


def _hull_run(world, trials):
    sim = BatchSimulation(world, make_controller("none"), make_reset_policy("r2fd"), seed=0,
                          n_slots=1, options=SimOptions(trace=True, hull_check=True))
    return list(sim.run_trials(trials))


def test_the_corner_normal_resets_before_the_body_reaches_a_corner(box_room):
    # the default rules: heading toward the corner is facing it, so the trigger fires at 0.70 m
    [r] = _hull_run(box_room, [_past_the_corner()])
    assert r.status == "ok" and r.undone_frames == 0 and r.resets >= 1 and r.collisions == 0
    xy = r.trace[:, [COL["phys_x"], COL["phys_y"]]]
    assert _clearances(box_room, xy).min() >= 0.5


def test_the_whole_body_check_undoes_the_overlapping_step_and_resets():
    # a fast user (0.3 m per frame) gets from 0.75 m to 0.45 m of the wall in one step, before
    # the trigger (at 0.70 m) can fire: the step is undone and the reset starts in that frame
    fast = make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-20, -20, 20, 20).tolist()),
                      user=UserSpec(walk_speed_mps=6.0))
    vs = Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)
    entries = np.array([[0.3 * (i + 1), 0.0, 0.0] for i in range(20)])
    t = TrialPath(path_index=0, physical_start=Pose(x_m=3.95, y_m=0.0, heading_rad=0.0),
                  virtual_start=vs, entries=entries)
    [r] = run(fast, [t])
    xy = r.trace[:, [COL["phys_x"], COL["phys_y"]]]
    assert r.status == "ok" and r.undone_frames >= 1 and r.resets >= 1 and r.collisions == 0
    assert (5.0 - xy[:, 0]).min() >= 0.5
    assert xy[0, 0] == pytest.approx(4.25) and xy[1, 0] == pytest.approx(4.25)  # undone
    assert first_reset_frame(r) == 1  # in the undo frame itself, from the restored pose


def test_hull_check_option_keeps_the_body_out_of_walls(exp1_world):
    # forced in a world with the authors' rules: the whole body, the corner normal and the escape
    sim = BatchSimulation(exp1_world, make_controller("none"), make_reset_policy("r2fd"), seed=3,
                          n_slots=2, options=SimOptions(trace=True, hull_check=True))
    assert sim.rules.body and sim.rules.corner_normal and sim.rules.reset_escape
    for r in sim.run(range(2)):
        d = _clearances(exp1_world, r.trace[:, [COL["phys_x"], COL["phys_y"]]])
        assert d.min() >= 0.5, f"path {r.path}: body overlaps by {0.5 - d.min():.4f} m"
        assert r.status == "ok" and r.collisions == 0 and r.collision_frames == 0


def test_r2fd_normal_follows_the_world_rules(box_room):
    from walker.observation import Observation

    # beside the box's bottom-left corner (1, −4): the authors' nearest edge there is the left
    # edge (the later of v3→v0 and v0→v1), so with the line normal R2FD keeps directions with
    # d·(−1, 0) ≥ 1e-4 (docs/model.md#r2fd); the corner normal (the default rules) allows others
    authors = dataclasses.replace(box_room, rules=AUTHORS_RULES)
    obs = Observation.single(box_room, (0.6, -4.5, 0.0), (0.0, 0.0, -math.pi / 2))
    got = {}
    for name, world, normal in (("default", box_room, "auto"), ("authors", authors, "auto"),
                                ("corner", authors, "corner"), ("line", box_room, "line")):
        pol = make_reset_policy("r2fd", normal=normal)
        pol.bind(world, 1)
        got[name] = pol.directions(obs, np.array([0]))[0]
    assert got["authors"] == pytest.approx(got["line"])
    assert got["default"] == pytest.approx(got["corner"])
    assert got["line"][0] <= -1e-4
    assert got["corner"] != pytest.approx(got["line"])


class FixedGains(BaseController):
    name = "fixed"
    PARAMS = {}

    def decide(self, obs):
        self.gains.rotation[:] = 1.2
        self.gains.translation[:] = 0.9
        self.gains.curvature_rad_per_s[:] = 0.1
        return self.gains


def test_gains_are_applied_as_spec_section_4(room):
    # turn 90° left in place, then walk 1 m: rotation scales each 4.5° turn, translation each
    # 0.05 m step, curvature adds rate·dt per walking frame before the step
    [r] = run(room, [trial((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [[0.0, 1.0]])], controller=FixedGains())
    t = r.trace
    h = t[:, COL["phys_heading_rad"]]
    turning = t[:, COL["mode"]] == 1
    walking = t[:, COL["mode"]] == 0
    dh = np.diff(np.concatenate([[0.0], h]))
    assert dh[turning] == pytest.approx(1.2 * DELTA)
    assert dh[walking] == pytest.approx(0.1 * 0.05)
    step = np.hypot(*np.diff(np.vstack([[0, 0], t[:, [COL["phys_x"], COL["phys_y"]]]]), axis=0).T)
    assert step[walking] == pytest.approx(0.9 * 0.05)
    assert step[turning] == pytest.approx(0.0)


def test_results_do_not_depend_on_batch_size_or_slot(exp1_world):
    def results(slots, order):
        sim = BatchSimulation(exp1_world, make_controller("none"), make_reset_policy("r2fd"),
                              seed=5, n_slots=slots)
        return {r.path: r.row() for r in sim.run(order)}

    a = results(1, [0, 1, 2])
    b = results(3, [2, 0, 1])
    for k in a:
        a[k].pop("wall_time_s")
        b[k].pop("wall_time_s")
    assert a == b


def test_virtual_world_frozen_during_reset(room):
    [r] = run(room, [trial((0.01, 0.0, 0.0), (0.0, 0.0, 0.0), [[10.0, 0.0]])])
    start = first_reset_frame(r)
    v = r.trace[start + 1 : start + 81, [COL["virt_x"], COL["virt_y"], COL["virt_heading_rad"]]]
    assert np.ptp(v, axis=0) == pytest.approx([0, 0, 0])


def test_antiparallel_target_fix():
    from walker.simulation.frame import start_resets

    def reset(fix):
        world = make_world(env(box(-5, -5, 5, 5).tolist()), env(box(-20, -20, 20, 20).tolist()))
        sim = BatchSimulation(world, make_controller("none"), make_reset_policy("r2c"), seed=0,
                              n_slots=1)
        assert sim.n_turn == 80 and sim.queue.shape[1] == 81
        sim.phys[0] = (0.0, 0.0, 0.0)
        sim.virt[0] = (0.0, 0.0, 0.0)
        r = sim.r._replace(n_turn=80, turn_step=DELTA, antiparallel_fix=fix, freeze=False,
                           exact=False, authors=None)
        start_resets(np.array([0]), np.array([[-1.0, 0.0]]), np.zeros(1, dtype=np.bool_),
                     sim._reset_arrays, r, None)
        return sim.reset_gain[0], sim.queue[0, :81, 2]

    g, h = reset(True)
    assert g == pytest.approx(0.5)  # a half turn during the 360° virtual turn
    steps = np.array([math.remainder(b - a, 2 * math.pi) for a, b in zip(h[:-1], h[1:], strict=True)])
    assert np.allclose(np.abs(steps), DELTA) and len(set(np.sign(steps))) == 1  # one 360° turn
    g, h = reset(False)
    assert g == 0.0  # the authors' degenerate reset: nothing turns


def _pacing_person_beside_a_turning_user(moving_pause: str):
    """A user turning in place for 800 frames 0.9 m beside a person pacing along y = 0: the person
    comes within the trigger distance, every reset start pauses them, and the user keeps
    resetting as long as they stand there."""
    xs = np.arange(-3.0, 3.0, 0.04)
    track = np.column_stack([np.concatenate([xs, xs[::-1]]), np.zeros(2 * len(xs))])
    person = moving(track, radius=0.3, loop=True)
    world = make_world(env(box(-5, -5, 5, 5).tolist(), moving=[person]),
                       env(box(-20, -20, 20, 20).tolist()))
    world = dataclasses.replace(world, rules=dataclasses.replace(world.rules,
                                                                 moving_pause=moving_pause))
    turns = np.array([[0.0, 0.0, DELTA * (i + 1)] for i in range(800)])
    t = TrialPath(path_index=0, physical_start=Pose(x_m=0.0, y_m=0.9, heading_rad=0.0),
                  virtual_start=Pose(x_m=0.0, y_m=0.0, heading_rad=0.0), entries=turns)
    [r] = run(world, [t])
    centres = r.moving_trace["physical"][:, 0]
    still = np.all(centres[1:] == centres[:-1], axis=1)
    runs, n = [], 0
    for s in still:
        n = n + 1 if s else 0
        runs.append(n)
    return r, max(runs), still


def test_a_pacing_person_pauses_at_most_three_pauses_then_walks_on():
    from walker.defaults import MOVING_MAX_STILL_PAUSES, PHYSICAL_PAUSE_EXTRA_FRAMES

    pause = 80 + PHYSICAL_PAUSE_EXTRA_FRAMES
    r, longest, still = _pacing_person_beside_a_turning_user("bounded")
    assert r.status == "ok" and r.resets >= 4
    assert longest == MOVING_MAX_STILL_PAUSES * pause  # restarts up to the cap ...
    assert not still[-pause:].all()  # ... then it walks on


def test_the_authors_pacing_person_waits_as_long_as_the_user_resets():
    r, longest, still = _pacing_person_beside_a_turning_user("authors")
    assert r.status == "ok" and r.resets >= 4
    first = int(np.argmax(still))
    assert still[first:].all()  # from its first pause on it never moves again


def test_per_trial_metrics_by_hand(room):
    # the same 90° turn and 1 m walk with fixed gains: 20 turning frames of 4.5° at 1.2, 20
    # walking frames of 0.05 m at 0.9 with 0.1 rad/s; no reset
    [r] = run(room, [trial((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [[0.0, 1.0]])], controller=FixedGains())
    m = r.metrics
    assert r.resets == 0 and m["virtual_m_between_resets"] == pytest.approx(1.0)
    assert m["time_s_between_resets"] == pytest.approx(r.frames * 0.05) and m["reset_time_s"] == 0
    assert m["injected_rotation_deg"] == pytest.approx(0.2 * 90.0)
    assert m["injected_translation_m"] == pytest.approx(0.1 * 1.0)
    assert m["injected_curvature_deg"] == pytest.approx(math.degrees(0.1 * 0.05 * 20))
    assert (m["rotation_gain_min"], m["rotation_gain_max"], m["rotation_gain_mean"]) == \
        pytest.approx((1.2, 1.2, 1.2))
    assert (m["translation_gain_min"], m["translation_gain_mean"]) == pytest.approx((0.9, 0.9))
    assert m["curvature_mean_abs_deg_per_s"] == pytest.approx(math.degrees(0.1))
    # centre (0, 0) of the 10×10 room; the user starts on it and walks ~0.9 m away
    assert 0 < m["mean_distance_to_center_m"] < 0.9 and 4.0 < m["mean_distance_to_wall_m"] < 5.0
    assert r.row()["injected_rotation_deg"] == m["injected_rotation_deg"]


def test_metrics_of_no_redirection_are_identity(room):
    [r] = run(room, [trial((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [[0.0, 1.0], [3.0, 1.0]])])
    m = r.metrics
    assert m["injected_rotation_deg"] == m["injected_translation_m"] == 0.0
    assert m["rotation_gain_mean"] == m["translation_gain_mean"] == 1.0
    assert m["curvature_max_deg_per_s"] == 0.0
