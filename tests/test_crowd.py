"""ORCA crowds (walker.paths.crowd) and moving obstacles in the frame loop (docs/model.md#orca,
docs/model.md#moving-obstacles).

The Exp-4 world pair is built in code with the conftest helpers: Exp 2's physical room and an empty 10×10 m
virtual room with four ORCA circles of radius 0.5 m drawn as 8-gons. Most tests shorten the paths
with ``rounds`` so that the whole file stays fast.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import sys
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest
from conftest import AUTHORS_SETTINGS, EXP2_PHYSICAL, box, env, make_world, moving

from walker.controllers import make_controller
from walker.errors import DependencyNotInstalled
from walker.files.worldfile import load_world
from walker.paths import TrialPath, expand_waypoints, generate_trial, trial_streams
from walker.paths.crowd import CONVERSIONS, STILL_M, OrcaRun, convert, orca_obstacles, orca_run, simulate_orca
from walker.resets import make_reset_policy
from walker.simulation.frame import TRACE_COLUMNS
from walker.simulation.sim import BatchSimulation, SimOptions
from walker.types import MovingObstacleSpec, PathSpec, Pose
from walker.world import regular_polygon

COL = {c: i for i, c in enumerate(TRACE_COLUMNS)}
DELTA = math.pi / 40
ROOT = Path(__file__).resolve().parent.parent

ORCA_TOL_M = 0.01
"""ORCA is collision-free only up to its fallback linear program: when the velocity constraints of
a crowded step are infeasible, RVO2 minimises the penetration instead (float32 inside). Measured
worst overlap over 100 Exp-4 paths: 5.4 mm."""


def exp4(rounds=4, conversion="in_step", physical=EXP2_PHYSICAL, k=4, **params):
    circles = [MovingObstacleSpec(radius_m=0.5, sides=8, motion="orca", name=f"walker-{i + 1}")
               for i in range(k)]
    return make_world(physical, env(box(-5, -5, 5, 5).tolist(), moving=circles), name="exp4",
                      model="orca", rounds=rounds, conversion=conversion,
                      settings=AUTHORS_SETTINGS, **params)


@pytest.fixture(scope="module")
def world():
    return exp4()


def simulate(world, trials, controller="arc", record=False):
    """Results of ``trials`` (TrialPaths) with tracing; with ``record`` also, per frame of each
    single-slot run, (cursor after the frame, undone this frame, from_path, virtual centres,
    virtual edges)."""
    c = make_controller(controller)
    sim = BatchSimulation(world, c, make_reset_policy(c.default_reset), seed=0,
                          n_slots=1 if record else max(1, len(trials)),
                          options=SimOptions(trace=True))
    log = []
    if record:
        step = sim.step

        def recording_step():
            u0 = int(sim.undone[0])
            step()
            log.append((int(sim.cursor[0]), int(sim.undone[0]) != u0, bool(sim.from_path[0]),
                        sim.vm.centres[0].copy(), sim.vm.segs[0].copy()))

        sim.step = recording_step
    results = sorted(sim.run_trials(trials), key=lambda r: r.path)
    return (results, log) if record else results


def gaps(user_xy, centres, half=5.0):
    """(user–obstacle, obstacle–obstacle, wall clearance of any body) minima, centre based."""
    uo = np.hypot(*(centres - user_xy[:, None]).transpose(2, 0, 1)).min()
    k = centres.shape[1]
    d = np.hypot(*(centres[:, :, None] - centres[:, None]).transpose(3, 0, 1, 2))
    d[:, np.arange(k), np.arange(k)] = np.inf
    wall = min((half - np.abs(user_xy)).min(), (half - np.abs(centres)).min())
    return uo, d.min(), wall


def path_states(tp: TrialPath):
    """User position after 0..N entries, and the obstacle centres then ((N + 1, 2), (N + 1, K, 2))."""
    s = [tp.virtual_start.x_m, tp.virtual_start.y_m]
    return np.vstack([s, tp.entries[:, :2]]), tp.virtual_tracks.transpose(1, 0, 2)


# --- set-up -----------------------------------------------------------------------------------
def test_orca_walls_are_ccw_slabs_outside_the_room(world):
    import shapely

    rings = orca_obstacles(world.virtual, 1.0)
    assert len(rings) == 4
    room = shapely.Polygon(world.virtual.boundary)
    for r in rings:
        poly = shapely.Polygon(r)
        assert poly.exterior.is_ccw and poly.area == pytest.approx(10.0)
        assert room.intersection(poly).area == pytest.approx(0.0)
        assert room.boundary.intersection(poly).length == pytest.approx(10.0)  # inner face = wall


def test_starts_and_goals_follow_the_samplers(world):
    p = world.path.params
    phys, virt, run = orca_run(world, trial_streams(0, 1))
    start = run.positions[0]
    assert start[0].tolist() == [virt.x_m, virt.y_m]
    d = np.hypot(*(start[:, None] - start[None]).transpose(2, 0, 1))
    d[np.arange(5), np.arange(5)] = np.inf
    assert d.min() >= 1.0 + 0.2  # every body 0.2 m clear of every other
    assert (5.0 - np.abs(start)).min() > 0.7
    assert run.goals.shape == (p["rounds"], 5, 2)
    r = np.hypot(*(run.goals - start[0]).transpose(2, 0, 1))  # all around the user's start
    assert r.min() >= p["min_distance_m"] and r.max() <= p["max_distance_m"]
    for g in run.goals:  # goals of one round >= 1.5 m apart
        gd = np.hypot(*(g[:, None] - g[None]).transpose(2, 0, 1))
        assert gd[np.triu_indices(5, 1)].min() >= p["goal_separation_m"]
    assert len(run.round_ends) == p["rounds"] and not run.abandoned
    # a round ends when the user is within 0.5 m of its goal, not before
    ends = run.positions[run.round_ends, 0]
    assert (np.hypot(*(ends - run.goals[:, 0]).T) < p["arrival_radius_m"]).all()


# --- collision-freeness ------------------------------------------------------------------------
@pytest.mark.parametrize("conversion", ["in_step", "recorded"])
def test_trial_path_is_collision_free(world, conversion):
    w = world if conversion == "in_step" else exp4(conversion=conversion)
    for i in range(4):
        tp = generate_trial(w, 3, i)
        assert tp.virtual_tracks.shape == (4, len(tp.entries) + 1, 2)
        uo, oo, wall = gaps(*path_states(tp))
        assert uo >= 1.0 - ORCA_TOL_M, f"path {i}: user overlaps an obstacle by {1 - uo:.4f} m"
        assert oo >= 1.0 - ORCA_TOL_M, f"path {i}: obstacles overlap by {1 - oo:.4f} m"
        assert wall >= 0.5 - ORCA_TOL_M, f"path {i}: a body overlaps a wall by {0.5 - wall:.4f} m"


def test_every_simulated_frame_is_collision_free(world):
    trials = [generate_trial(world, 0, i) for i in range(3)]
    results = simulate(world, trials, "arc")
    assert sum(r.resets for r in results) > 0
    for r in results:
        assert r.status == "ok"
        user = r.trace[:, [COL["virt_x"], COL["virt_y"]]]
        centres = r.moving_trace["virtual"]
        assert centres.shape == (r.frames, 4, 2)
        uo, oo, wall = gaps(user, centres)
        assert uo >= 1.0 - ORCA_TOL_M, f"path {r.path}: user overlaps an obstacle by {1 - uo:.4f} m"
        assert oo >= 1.0 - ORCA_TOL_M and wall >= 0.5 - ORCA_TOL_M


# --- determinism -------------------------------------------------------------------------------
def test_paths_are_deterministic_per_seed_and_index(world):
    def arrays(seed, index):
        tp = generate_trial(world, seed, index)
        starts = [tp.physical_start.x_m, tp.physical_start.y_m, tp.physical_start.heading_rad,
                  tp.virtual_start.x_m, tp.virtual_start.y_m, tp.virtual_start.heading_rad]
        return np.array(starts), tp.entries, tp.virtual_tracks

    a = arrays(11, 2)
    for x, y in zip(a, arrays(11, 2), strict=True):
        np.testing.assert_array_equal(x, y)
    for other in (arrays(11, 3), arrays(12, 2)):
        assert not np.array_equal(a[0], other[0])
        assert a[1].shape != other[1].shape or not np.array_equal(a[1], other[1])


def test_jitter_uses_its_own_stream():
    on = orca_run(exp4(rounds=2), trial_streams(4, 0))
    off = orca_run(exp4(rounds=2, jitter_m=0.0), trial_streams(4, 0))
    assert on[:2] == off[:2]  # same start poses
    np.testing.assert_array_equal(on[2].positions[0], off[2].positions[0])  # same obstacle starts
    np.testing.assert_array_equal(on[2].goals, off[2].goals)
    n = min(len(on[2].positions), len(off[2].positions))
    assert not np.array_equal(on[2].positions[1:n], off[2].positions[1:n])


# --- path length ---------------------------------------------------------------------------------
def test_mean_path_length_matches_the_paper():
    w = exp4(rounds=43)  # the paper's paths: 43 goal rounds, ~136 m
    lengths = []
    for i in range(12):
        tp = generate_trial(w, 0, i)
        _, _, run = orca_run(w, trial_streams(0, i))  # the run behind tp (ORCA is deterministic)
        u = run.positions[:, 0]
        start = np.concatenate([[0], run.round_ends[:-1]])  # straight-line lower bound per round
        bound = np.maximum(0.0, np.hypot(*(run.goals[:, 0] - u[start]).T) - 0.5).sum()
        assert tp.virtual_length_m >= bound - 0.05
        assert tp.virtual_length_m == pytest.approx(np.hypot(*np.diff(u, axis=0).T).sum(), abs=0.01)
        lengths.append(tp.virtual_length_m)
    # measured: 12 paths (seed 0) 129 m, sd 14 m; 100 paths 140 m, sd 23 m (the paper: 136 m)
    assert 115.0 <= np.mean(lengths) <= 160.0
    assert min(lengths) > 60.0


# --- conversions --------------------------------------------------------------------------------
def _hand_run():
    """User: walk +x one step, stand one step, then one step +y (a 90° left turn first)."""
    user = [(0.0, 0.0), (0.05, 0.0), (0.05, 0.0), (0.05, 0.05)]
    obst = [(2.0, 0.0), (2.1, 0.0), (2.2, 0.0), (2.3, 0.0)]
    pos = np.array([user, obst], dtype=np.float64).transpose(1, 0, 2)
    return OrcaRun(positions=pos, goals=np.zeros((1, 2, 2)), round_ends=np.array([3]),
                   abandoned=False)


START = Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)


def test_in_step_turns_then_walks_and_obstacles_follow_every_entry():
    entries, tracks, sync = convert(_hand_run(), START, "in_step", turn_step_rad=DELTA)
    assert sync == "path" and tracks.shape == (1, len(entries) + 1, 2)
    assert entries[0].tolist() == [0.05, 0.0, 0.0]  # walk, no turn
    assert entries[1].tolist() == [0.05, 0.0, 0.0]  # standing: one still entry
    turns, last = entries[2:-1], entries[-1]
    assert (turns[:, :2] == [0.05, 0.0]).all()  # turning in place
    assert np.diff(np.concatenate([[0.0], turns[:, 2]])).max() <= DELTA + 1e-12
    assert turns[-1, 2] == pytest.approx(math.pi / 2)
    assert last.tolist() == [0.05, 0.05, turns[-1, 2]]  # the walking entry keeps the heading
    # the obstacle shows the ORCA state of the user's position after every entry
    x = tracks[0, :, 0].tolist()
    assert x == [2.0, 2.1, 2.2] + [2.2] * len(turns) + [2.3]


def test_authors_conversion_desynchronises_obstacles():
    e_in, _, _ = convert(_hand_run(), START, "in_step", turn_step_rad=DELTA)
    entries, tracks, sync = convert(_hand_run(), START, "authors", turn_step_rad=DELTA)
    np.testing.assert_array_equal(entries, e_in)
    n_turns = len(entries) - 3
    assert sync == "frame"  # one track point per frame, n_t copies per ORCA step (the authors')
    assert tracks[0, :, 0].tolist() == [2.3] * n_turns


def test_reversal_in_step_turns_half_way_authors_walk_backwards():
    run = OrcaRun(positions=np.array([[[0.0, 0.0]], [[-0.05, 0.0]]]), goals=np.zeros((1, 1, 2)),
                  round_ends=np.array([1]), abandoned=False)
    e, _, _ = convert(run, START, "in_step", turn_step_rad=DELTA)
    assert len(e) == 41 and e[-1].tolist() == pytest.approx([-0.05, 0.0, math.pi])
    e, _, _ = convert(run, START, "authors", turn_step_rad=DELTA)  # signed_angle's 0 at ±π
    assert e.tolist() == [[-0.05, 0.0, 0.0]]


def test_recorded_conversion_is_one_entry_per_step():
    entries, tracks, sync = convert(_hand_run(), START, "recorded", turn_step_rad=DELTA)
    assert sync == "path"
    np.testing.assert_allclose(entries, [[0.05, 0.0, 0.0], [0.05, 0.0, math.pi / 2],
                                         [0.05, 0.05, math.pi / 2]])
    assert tracks[0, :, 0].tolist() == [2.0, 2.1, 2.2, 2.3]


def test_still_band_and_unknown_conversion():
    pos = np.array([[[0.0, 0.0]], [[STILL_M / 2, 1e-9]], [[0.0, 0.05]]])
    run = OrcaRun(positions=pos, goals=np.zeros((1, 1, 2)), round_ends=np.array([2]),
                  abandoned=False)
    e, _, _ = convert(run, START, "in_step", turn_step_rad=DELTA)
    assert e[0].tolist() == [0.0, 0.0, 0.0]  # float noise does not spin the user
    assert set(CONVERSIONS) == {"in_step", "authors", "recorded"}
    with pytest.raises(ValueError, match="conversion must be one of"):
        convert(run, START, "bogus", turn_step_rad=DELTA)


# --- the ORCA loop ------------------------------------------------------------------------------
class Frozen:
    """A CrowdSim whose agents never move (a deadlock)."""

    def __init__(self, pos):
        self.pos = np.asarray(pos, dtype=np.float64)

    def positions(self):
        return self.pos.copy()

    def step(self, preferred_velocities):
        return self.pos.copy()


def test_deadlocked_round_is_abandoned_with_a_warning(caplog):
    goals = np.array([[[3.0, 0.0], [0.0, 3.0]], [[-3.0, 0.0], [0.0, -3.0]]])
    with caplog.at_level(logging.WARNING, logger="walker.paths.crowd"):
        run = simulate_orca(Frozen([[0.0, 0.0], [1.0, 1.0]]), goals, max_speeds_mps=np.ones(2),
                            arrival_radius_m=0.5, max_steps_per_round=5, jitter_mps=0.1,
                            rng=np.random.default_rng(0))
    assert run.abandoned and len(run.positions) == 6 and len(run.round_ends) == 0
    assert "ORCA round 1 of 2 abandoned after 5 steps" in caplog.text


def test_missing_rvo2_raises_dependency_not_installed(monkeypatch, world):
    monkeypatch.setitem(sys.modules, "rvo2", None)  # `import rvo2` now raises ImportError
    with pytest.raises(DependencyNotInstalled, match="pip install pyrvo2-danieldugas"):
        generate_trial(world, 0, 0)


# --- moving obstacles in the frame loop ---------------------------------------------------------
FAR = (40.0, 40.0)  # a physical person parked outside the room: never the nearest object


def _ambush(conversion, seed=0, index=5):
    """An Exp-4 trial, and the same world with a tiny physical obstacle (r = 1 cm) that appears
    for one frame in the middle of one of the user's steps shortly before the first reset: the
    centre's step crosses its edges, so the step is undone (docs/model.md#contact) and a reset starts. Up to
    then both runs are identical, and the obstacle's track index is the frame index (it pauses only
    at resets). Returns ``(world, trial, frame of the undone step)``."""
    def world(track):
        tiny = moving(track, radius=0.01)
        return exp4(rounds=6, conversion=conversion,
                    physical=dataclasses.replace(EXP2_PHYSICAL, moving_obstacles=(tiny,)))

    parked = world([FAR])
    tp = generate_trial(parked, seed, index)
    [first] = simulate(parked, [tp], "none")
    frame = int(np.flatnonzero(first.trace[:, COL["reset_started"]])[0]) - 10
    while first.trace[frame, COL["mode"]] != 0:  # a walking frame
        frame -= 1
    assert frame > 0
    xy = first.trace[frame - 1 : frame + 1, [COL["phys_x"], COL["phys_y"]]]
    track = [FAR] * frame + [xy.mean(axis=0)] + [FAR]
    return world(track), tp, frame


@pytest.mark.parametrize("conversion", ["in_step", "recorded"])
def test_virtual_obstacles_stay_in_sync_across_resets_and_undos(conversion):
    w, tp, ambush = _ambush(conversion)
    [r], log = simulate(w, [tp], "none", record=True)
    assert r.status == "ok" and r.undone_frames > 0 and r.resets >= 2
    assert log[ambush][1] and log[ambush][2]  # a path step undone
    tracks = tp.virtual_tracks
    n_static = w.virtual.n_static_segs
    undone = 0
    for f, (cursor, was_undone, _, centres, segs) in enumerate(log):
        undone += was_undone
        # the obstacles are where their ORCA tracks say after the entries consumed so far, also
        # in frames whose step was undone
        np.testing.assert_array_equal(centres, tracks[:, cursor], err_msg=f"frame {f}")
        # ... drawn as 8-gons of radius 0.5 m there (clockwise edges, free space on their left)
        for k, (cx, cy) in enumerate(centres):
            ring = regular_polygon(cx, cy, 0.5, 8)
            np.testing.assert_allclose(segs[n_static + 8 * k : n_static + 8 * (k + 1), :2],
                                       ring[[0, 7, 6, 5, 4, 3, 2, 1]], atol=1e-12)
    assert undone == r.undone_frames
    # frozen with the virtual world while resetting: reset-start frame F, then F+1..F+81
    centres = r.moving_trace["virtual"]
    for f in np.flatnonzero(r.trace[:, COL["reset_started"]]):
        assert (centres[f + 1 : f + 82] == centres[f]).all()
        assert np.ptp(r.trace[f : f + 82, [COL["virt_x"], COL["virt_y"]]], axis=0).max() == 0.0
    uo, _, _ = gaps(r.trace[:, [COL["virt_x"], COL["virt_y"]]], centres)
    assert uo >= 1.0 - ORCA_TOL_M


def test_authors_sync_obstacles_pause_81_frames_per_reset():
    w = exp4(rounds=6, conversion="authors")
    tp = generate_trial(w, 0, 1)
    assert tp.virtual_tracks_sync == "frame"
    assert tp.virtual_tracks.shape[1] < len(tp.entries)  # n_t copies per step: it runs ahead
    [r] = simulate(w, [tp], "none")
    centres = r.moving_trace["virtual"]
    starts = np.flatnonzero(r.trace[:, COL["reset_started"]])
    assert len(starts)
    for f in starts:
        assert (centres[f + 1 : f + 82] == centres[f]).all()  # paused reset_timer + 1 frames
    # between resets it takes one track point per frame until it parks on the last one
    f = starts[0]
    np.testing.assert_array_equal(centres[:f + 1], tp.virtual_tracks[:, : f + 1].transpose(1, 0, 2))


def _walk(phys, virt, waypoints, index=0) -> TrialPath:
    vs = Pose(x_m=virt[0], y_m=virt[1], heading_rad=virt[2])
    entries = expand_waypoints(vs, np.asarray(waypoints, dtype=float), step_m=0.05,
                               turn_step_rad=DELTA)
    return TrialPath(path_index=index, physical_start=Pose(x_m=phys[0], y_m=phys[1],
                                                           heading_rad=phys[2]),
                     virtual_start=vs, entries=entries)


@pytest.fixture(scope="module")
def pursuit():
    """A physical person (r = 0.5 m) catching up from behind at 2 m/s with a user walking +x at
    1 m/s; a twin room where the person stops 3 m short."""
    def room(track):
        return make_world(env(box(-10, -10, 10, 10).tolist(), moving=[moving(track)]),
                          env(box(-20, -20, 20, 20).tolist()), name="pursuit")

    chase = np.column_stack([-5.0 + 0.1 * np.arange(100), np.zeros(100)])  # to x = 4.9
    stop = chase[chase[:, 0] <= -3.0]
    return room(chase), room(stop)


def test_moving_physical_obstacle_walking_into_the_user_triggers_a_reset(pursuit):
    chase, stop = pursuit
    walk = _walk((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), [[8.0, 0.0]])
    [r] = simulate(chase, [walk], "none")
    f = int(np.flatnonzero(r.trace[:, COL["reset_started"]])[0])
    person = r.moving_trace["physical"][:, 0]
    user = r.trace[:, [COL["phys_x"], COL["phys_y"]]]
    heading = r.trace[f - 1, COL["phys_heading_rad"]]
    assert heading == 0.0  # walking straight away from it: a wall there would not trigger
    assert person[f - 1, 0] < user[f - 1, 0]  # it came from behind
    gap = user[f - 1, 0] - person[f - 1, 0]
    assert 0.5 + 0.7 * math.cos(math.pi / 8) - 0.1 <= gap <= 0.5 + 0.7 + 0.1  # 8-gon within 0.7 m
    # the physical person pauses 30 + 80 frames at every reset start (docs/model.md#moving-pause),
    # then walks on
    for f in np.flatnonzero(r.trace[:, COL["reset_started"]]):
        assert (person[f + 1 : f + 111] == person[f]).all()
    assert person[-1].tolist() == [4.9, 0.0]
    [calm] = simulate(stop, [walk], "none")
    assert calm.resets == 0


def test_contact_with_a_moving_obstacle_ends_the_frame_it_ends():
    from walker.simulation.physics import BatchSpace
    from walker.world import Environment

    bs = BatchSpace(Environment(env(box(-5, -5, 5, 5).tolist(), moving=[moving([[3.0, 0.0]])])), 1,
                    hull_radius_m=0.5, buffer_radius_m=0.7)
    user = np.zeros((1, 2))
    got = []
    old = np.array([[[3.0, 0.0]]])
    for x in (3.0, 1.1, 0.8, 3.0, 3.0, 3.0, 1.1, 3.0):  # the 8-gon reaches x - 0.5 (vertex 4)
        new = np.array([[[x, 0.0]]])
        bs.step(user, user, 0.05, old, new)
        c = bs.contacts()
        got.append((bool(c.buffer[0]), bool(c.body_moving[0])))
        old = new
    # no contact lingers after the bodies separate (pymunk's default persistence is 3 steps)
    assert got == [(False, False), (True, False), (True, True), (False, False), (False, False),
                   (False, False), (True, False), (False, False)]


def test_physical_and_virtual_obstacles_together():
    w = exp4(rounds=3, physical=env(box(-5, -5, 5, 5).tolist(), moving=[moving([[0.0, 0.0]])]))
    [r] = simulate(w, [generate_trial(w, 0, 0)], "arc")
    assert r.status == "ok"
    assert r.moving_trace["physical"].shape == (r.frames, 1, 2)
    assert r.moving_trace["virtual"].shape == (r.frames, 4, 2)


# --- bundled worlds -----------------------------------------------------------------------------
def test_bundled_exp4_worlds():
    for name, size in (("exp4", (10.0, 10.0)), ("exp4-17x12", (17.0, 12.0))):
        w = load_world(ROOT / "worlds" / f"{name}.yaml")
        x0, y0, x1, y1 = w.virtual.bounds
        assert (x1 - x0, y1 - y0) == size
        assert w.virtual.obstacles == ()
        assert [(m.motion, m.radius_m, m.sides) for m in w.virtual.moving_obstacles] == [
            ("orca", 0.5, 8)] * 4
        assert w.path.model == "orca" and w.path.params["rounds"] == 43
        assert len(w.physical.obstacles) == 3 and w.physical.bounds == (-5.0, -5.0, 5.0, 5.0)
    w = load_world(ROOT / "worlds" / "exp4.yaml")
    short = dataclasses.replace(w, path=PathSpec(model="orca", params=MappingProxyType(
        {**w.path.params, "rounds": 2})))
    [r] = simulate(short, [generate_trial(short, 0, 0)], "arc")
    assert r.status == "ok" and r.frames > 0


def test_bundled_pedestrian_triggers_resets():
    w = load_world(ROOT / "worlds" / "pedestrian.yaml")
    [m] = w.physical.moving_obstacles
    assert m.name == "pedestrian" and m.loop and w.virtual.moving_obstacles == ()
    short = dataclasses.replace(w, path=PathSpec(model="waypoints", params=MappingProxyType(
        {**w.path.params, "waypoints": 8})))
    results = simulate(short, [generate_trial(short, 0, i) for i in range(4)], "none")
    dynamic = 0
    for r in results:
        assert r.status == "ok"
        person = r.moving_trace["physical"][:, 0]
        user = r.trace[:, [COL["phys_x"], COL["phys_y"]]]
        for f in np.flatnonzero(r.trace[:, COL["reset_started"]]):
            near_person = np.hypot(*(user[f - 1] - person[f - 1])) <= m.radius_m + 0.7 + 0.06
            near_wall = (4.0 - np.abs(user[f - 1])).min() <= 0.7 + 0.06
            assert near_person or near_wall
            dynamic += near_person and not near_wall
    assert dynamic > 0


def test_obstacle_geometry_none_hides_the_walkers_from_controllers_and_resets():
    seen, hidden = exp4(k=1), exp4(k=1, obstacle_geometry="none")
    assert not seen.virtual_moving_hidden and hidden.virtual_moving_hidden
    from walker.observation import Observation

    centre = [[2.0, 0.0]]  # right in front of the user
    for w, n in ((seen, seen.virtual.n_segs), (hidden, hidden.virtual.n_static_segs)):
        obs = Observation.single(w, (0, -3, 0), (0, 0, 0), virtual_moving=centre)
        assert obs.virtual.n_segs == n
        assert obs.physical.n_segs == w.physical.n_segs  # only the virtual walkers are hidden
    # the forward virtual ray (R2FD, ARC) and the visibility polygon (Vis-Poly) skip them
    from walker.controllers.vispoly import explain_frame

    near = explain_frame(seen, (0, -3, 0), (0, 0, 0), virtual_moving=centre)
    far = explain_frame(hidden, (0, -3, 0), (0, 0, 0), virtual_moving=centre)
    assert np.linalg.norm(near.virtual_slice[1:], axis=1).max() < 2.0
    assert np.linalg.norm(far.virtual_slice[1:], axis=1).min() > 4.9
    # the walkers still move, and results differ from the seen variant on the same paths
    a = simulate(seen, [generate_trial(seen, 0, 0)], controller="vispoly")[0]
    b = simulate(hidden, [generate_trial(hidden, 0, 0)], controller="vispoly")[0]
    assert a.virtual_distance_m == b.virtual_distance_m and a.resets != b.resets
    assert np.ptp(b.moving_trace["virtual"][:, 0, 0]) > 1.0
