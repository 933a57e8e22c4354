"""OpenRDW's path generators and the replay of a recorded walk (docs/model.md#openrdw-paths,
docs/model.md#replay): length, shape, determinism, fitting, the entries contract, load-time errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import walker
from walker.errors import SamplingError, WorldError
from walker.paths import PATH_MODELS, generate_trial
from walker.paths.openrdw import SHAPES, expand_legs, replay_entries
from walker.types import Pose

OPEN = "[[-500, -500], [500, -500], [500, 500], [-500, 500]]"
ROOM = "[[-10, -10], [10, -10], [10, 10], [-10, 10]]"
SHAPE_MODELS = tuple(SHAPES)
STEP, TURN = 0.05, math.pi / 40  # the default user's step and turn per frame


def world(model: str, virtual: str = OPEN, extra: str = "", base_dir=None, **params):
    p = ", ".join([f"model: {model}", *(f"{k}: {v}" for k, v in params.items())])
    text = f"schema: 1\nphysical: {{boundary: {ROOM}}}\nvirtual: {{boundary: {virtual}}}\n" \
           f"path: {{{p}}}\n{extra}"
    return walker.loads_world(text, source="w.yaml", base_dir=base_dir)


def corners(entries: np.ndarray, start: Pose) -> np.ndarray:
    """The start and the ends of the walking legs (an entry after which the heading changes)."""
    xy = np.vstack([[start.x_m, start.y_m], entries[:, :2]])
    moves = np.hypot(*np.diff(xy, axis=0).T) > 0
    ends = np.append(~moves[1:], True) & moves
    return np.vstack([xy[:1], entries[ends, :2]])


def check_contract(trial, world_):
    """One entry per frame: a turn in place of at most 4.5° or a step of at most 0.05 m."""
    e = trial.entries
    assert e.ndim == 2 and e.shape[1] == 3 and e.dtype == np.float64 and len(e)
    xy = np.vstack([[trial.virtual_start.x_m, trial.virtual_start.y_m], e[:, :2]])
    h = np.concatenate([[trial.virtual_start.heading_rad], e[:, 2]])
    d, dh = np.hypot(*np.diff(xy, axis=0).T), np.abs(np.diff(h))
    assert d.max() <= STEP + 1e-9 and dh.max() <= TURN + 1e-9  # unwrapped: no 2π jumps
    assert not ((d > 1e-12) & (dh > 1e-12)).any()  # turn then walk, never both
    assert ((d > 1e-12) | (dh > 1e-12)).all()  # no empty entries
    walk = d > 1e-12
    heading = np.arctan2(*np.diff(xy, axis=0)[walk][:, ::-1].T)
    assert np.allclose(np.angle(np.exp(1j * (heading - e[walk, 2]))), 0.0, atol=1e-6)
    # the path keeps the waypoint sampler's tests: the body inside the virtual free space
    free = world_.virtual.free_space
    line = shapely.LineString(xy)
    assert free.buffer(1e-9).contains(line) and free.boundary.distance(line) >= 0.5 - 1e-6


@pytest.mark.parametrize("model", SHAPE_MODELS)
def test_shape_models_deterministic_and_seeded(model):
    w = world(model)
    a, b = generate_trial(w, 3, 5), generate_trial(w, 3, 5)
    assert np.array_equal(a.entries, b.entries) and a.virtual_start == b.virtual_start
    assert a.physical_start == b.physical_start
    c = generate_trial(w, 3, 6)
    assert c.virtual_start != a.virtual_start
    check_contract(a, w)
    # the first entry walks along the start heading: OpenRDW lays the first leg along it
    assert a.entries[0, 2] == a.virtual_start.heading_rad
    assert math.hypot(a.entries[0, 0] - a.virtual_start.x_m,
                      a.entries[0, 1] - a.virtual_start.y_m) == pytest.approx(STEP)


@pytest.mark.parametrize("model", SHAPE_MODELS)
def test_registered_and_listed(model):
    from walker.cli.listing import listing

    assert model in PATH_MODELS and "replay" in PATH_MODELS
    text = listing("paths")
    assert f"  {model}  " in text and "length_m = 400.0 m" in text


@pytest.mark.parametrize("model", ["random_turn", "turn_90", "straight", "sawtooth"])
def test_length_is_400_m(model):
    t = generate_trial(world(model), 0, 0)
    assert t.virtual_length_m == pytest.approx(400.0, abs=1e-6)


@pytest.mark.parametrize("model", ["circle", "figure_eight"])
def test_circles_walk_their_chords(model):
    t = generate_trial(world(model), 0, 0)
    assert t.virtual_length_m == pytest.approx(400.0 * 20 / math.pi * math.sin(math.pi / 20))
    assert t.virtual_length_m == pytest.approx(398.357, abs=1e-3)


def test_random_turn_shape():
    t = generate_trial(world("random_turn"), 1, 0)
    c = corners(t.entries, t.virtual_start)
    legs = np.hypot(*np.diff(c, axis=0).T)
    assert (legs[:-1] >= 2 - 1e-9).all() and (legs[:-1] <= 8 + 1e-9).all() and legs[-1] <= 8
    assert 50 < len(legs) < 200  # about 80 legs for 400 m
    turns = np.diff(np.concatenate([[t.virtual_start.heading_rad],
                                    t.entries[np.r_[True, np.diff(t.entries[:, 2]) == 0], 2]]))
    assert np.abs(turns).max() <= math.pi + 1e-9


def _turn_angles(t) -> np.ndarray:
    """The turn between consecutive legs: heading change over each run of turning entries."""
    c = corners(t.entries, t.virtual_start)
    d = np.diff(c, axis=0)
    h = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return np.diff(h)


def test_turn_90_turns_are_right_angles():
    t = generate_trial(world("turn_90"), 2, 0)
    turns = _turn_angles(t)
    assert np.allclose(np.abs(turns), math.pi / 2, atol=1e-6)
    assert (turns > 0).any() and (turns < 0).any()  # random signs
    assert len(t.entries[np.diff(np.r_[t.virtual_start.heading_rad, t.entries[:, 2]]) != 0]) \
        == 20 * len(turns)  # 90° = 20 × 4.5°: no remainder entry


def test_straight_is_one_line():
    t = generate_trial(world("straight"), 0, 1)
    s = t.virtual_start
    assert np.all(t.entries[:, 2] == s.heading_rad) and len(t.entries) == 8000
    end = t.entries[-1, :2]
    assert end == pytest.approx([s.x_m + 400 * math.cos(s.heading_rad),
                                 s.y_m + 400 * math.sin(s.heading_rad)])


def test_sawtooth_alternates_right_then_left():
    t = generate_trial(world("sawtooth"), 0, 2)
    turns = _turn_angles(t)
    assert len(turns) == 79
    assert np.allclose(turns, np.where(np.arange(79) % 2 == 0, -1, 1) * math.radians(140))
    legs = np.hypot(*np.diff(corners(t.entries, t.virtual_start), axis=0).T)
    assert np.allclose(legs, 5.0)


def test_circle_and_figure_eight_shapes():
    r = 400 / (2 * math.pi)
    t = generate_trial(world("circle"), 0, 3)
    s = t.virtual_start
    # the first chord leaves the start 9° (half a chord's turn) left of the circle's tangent
    a = s.heading_rad + math.pi / 2 - math.pi / 20
    left = (s.x_m + math.cos(a) * r, s.y_m + math.sin(a) * r)
    c = corners(t.entries, s)
    assert len(c) == 21
    # the corners lie on a circle of radius 400/2π; the start's chord turns left (counter-clockwise)
    centre = c[:-1].mean(axis=0)
    assert np.hypot(*(c - centre).T) == pytest.approx(np.full(21, r))
    assert centre == pytest.approx(left)
    assert c[-1] == pytest.approx(c[0])
    assert (_turn_angles(t) > 0).all()
    f = generate_trial(world("figure_eight"), 0, 3)
    turns = _turn_angles(f)
    # the last chord of the first loop and the first of the second are one straight line
    assert len(turns) == 38 and (turns[:19] > 0).all() and (turns[19:] < 0).all()
    fc = corners(f.entries, f.virtual_start)
    assert fc[-1] == pytest.approx(fc[0])
    s = f.virtual_start
    assert np.hypot(f.entries[:, 0] - s.x_m, f.entries[:, 1] - s.y_m)[:-1].min() < 1e-9  # crossing


def test_expand_legs_keeps_a_drawn_half_turn():
    """A ±180° turn stays ±180° (a signed angle of antiparallel vectors would give 0)."""
    for sign in (1, -1):
        e = expand_legs(Pose(x_m=0, y_m=0, heading_rad=0), np.array([1.0, 1.0]),
                        np.array([sign * math.pi]), step_m=0.5, turn_step_rad=math.pi / 4)
        assert e[:, 2].tolist() == pytest.approx([0, 0, *(sign * math.pi / 4 * np.arange(1, 5)),
                                                  sign * math.pi, sign * math.pi])
        assert e[-1, :2] == pytest.approx([0.0, 0.0])


def test_parameters_change_the_shape():
    t = generate_trial(world("circle", chords=40, length_m=100), 0, 0)
    assert len(corners(t.entries, t.virtual_start)) == 41
    assert t.virtual_length_m == pytest.approx(100 * 40 / math.pi * math.sin(math.pi / 40))
    t = generate_trial(world("random_turn", min_leg_m=1, max_leg_m=1, max_turn_deg=0,
                             length_m=30), 0, 0)
    assert np.all(t.entries[:, 2] == t.virtual_start.heading_rad) and len(t.entries) == 600


@pytest.mark.parametrize(("params", "match"), [
    ({"min_leg_m": 9}, r"w.yaml:4 path.min_leg_m: expected min_leg_m <= max_leg_m, got min_leg_m "
                       r"= 9 > max_leg_m = 8"),
    ({"max_turn_deg": 200}, r"path.max_turn_deg: expected a number in \[0, 180\], got 200"),
    ({"chords": 2}, r"path.chords: unknown key 'chords' for path model 'random_turn' \('chords' "
                    r"is a parameter of path model 'circle'\)"),
    ({"length_m": 0}, r"path.length_m: expected a number in \(0, 10000\], got 0"),
])
def test_load_time_errors(params, match):
    with pytest.raises(WorldError, match=match):
        world("random_turn", **params)


def test_a_path_that_cannot_fit_is_refused_at_load_time():
    with pytest.raises(WorldError, match=r"w.yaml:3 virtual: the straight path \(400 m\) is 400 m "
                       r"across and cannot fit: the virtual regions where the user fits .* are at "
                       r"most 26.3 m across; OpenRDW's paths assume an open virtual space"):
        world("straight", virtual=ROOM)
    with pytest.raises(WorldError, match=r"w.yaml:4 path.length_m: the circle path \(40 m\) is "
                       r"12.7 m across"):
        world("circle", virtual="[[0, 0], [10, 0], [10, 10], [0, 10]]", length_m=40)
    with pytest.raises(WorldError, match=r"shortest leg of the random turn path is 30 m across"):
        world("random_turn", virtual=ROOM, min_leg_m=30, max_leg_m=30)
    world("circle", virtual=ROOM, length_m=40)  # 12.7 m across fits a 20 m room


def test_a_path_that_fits_nowhere_is_a_sampling_error():
    w = world("random_turn", virtual=ROOM)  # 400 m of random legs do not fit a 20 m room
    with pytest.raises(SamplingError, match=r"virtual path: the random turn path \(400 m, .*\) "
                       r"fits nowhere in the virtual room: 10000 start poses tried"):
        generate_trial(w, 0, 0)


def test_small_paths_fit_a_walled_room():
    w = world("figure_eight", virtual=ROOM, length_m=30)
    for k in range(5):
        check_contract(generate_trial(w, 0, k), w)


# --- replay ---------------------------------------------------------------------------------------
def write_walk(path, rows):
    path.write_text("x,y,t\n" + "".join(f"{x},{y},{t}\n" for x, y, t in rows))
    return path


def test_replay_follows_speed_and_pauses(tmp_path):
    # 2 m east at 0.5 m/s (4 s), stand 1 s, 1 m north at 1 m/s (1 s), recorded at 10 Hz
    rows = [(0.05 * i, 0.0, 0.1 * i) for i in range(41)]
    rows += [(2.0, 0.0, 4.0 + 0.1 * i) for i in range(1, 11)]
    rows += [(2.0, 0.1 * i, 5.0 + 0.1 * i) for i in range(1, 11)]
    f = write_walk(tmp_path / "walk.csv", rows)
    w = world("replay", base_dir=tmp_path, file="walk.csv", placement="recorded")
    t = generate_trial(w, 0, 0)
    e = t.entries
    assert len(e) == 120  # 6 s at 0.05 s: one entry per frame
    assert t.virtual_start == Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)
    d = np.hypot(*np.diff(np.vstack([[0, 0], e[:, :2]]), axis=0).T)
    assert d[:80] == pytest.approx(np.full(80, 0.025))  # the recorded 0.5 m/s
    assert (d[80:100] == 0).all() and (e[80:100, 2] == 0).all()  # standing: no step, no turn
    assert d[100:] == pytest.approx(np.full(20, 0.05))
    assert e[100:, 2] == pytest.approx(np.full(20, math.pi / 2))  # heading = direction of motion
    assert e[-1, :2] == pytest.approx([2.0, 1.0]) and t.virtual_length_m == pytest.approx(3.0)
    assert np.array_equal(generate_trial(w, 0, 0).entries, e)
    # placement start (the default): the same walk from the trial's start pose, first step along
    # its heading
    w2 = world("replay", base_dir=tmp_path, file=str(f))
    t2 = generate_trial(w2, 0, 4)
    s = t2.virtual_start
    assert t2.entries[0, :2] == pytest.approx([s.x_m + 0.025 * math.cos(s.heading_rad),
                                               s.y_m + 0.025 * math.sin(s.heading_rad)])
    assert np.diff(t2.entries[:, 2]) == pytest.approx(np.diff(e[:, 2]))
    assert t2.virtual_length_m == pytest.approx(3.0)


def test_replay_unwraps_headings_and_skips_jitter():
    ang = np.linspace(0, 4 * math.pi, 401)  # two counter-clockwise laps of a 2 m circle
    xy = np.column_stack([2 * np.cos(ang), 2 * np.sin(ang)])
    t = np.linspace(0, 40, 401)
    e = replay_entries(xy, t, timestep_s=0.05, pause_speed_mps=0.1)
    assert len(e) == 800 and (np.diff(e[:, 2]) >= -1e-12).all() and e[-1, 2] > 4 * math.pi
    rng = np.random.default_rng(0)
    still = np.column_stack([rng.normal(0, 0.001, 101), rng.normal(0, 0.001, 101)])
    still = np.vstack([still, [[1.0, 0.0]]])
    e = replay_entries(still, np.r_[np.linspace(0, 10, 101), 11.0], timestep_s=0.05,
                       pause_speed_mps=0.1)
    assert (e[:-20, :2] == e[0, :2]).all()  # millimetre jitter while standing: standing entries


@pytest.mark.parametrize(("text", "match"), [
    ("x,y,t\n0,0,0\n1,0,1\n2,0,1\n", r"w.yaml:4 path.file: recorded walk 'walk.csv' row 4: time 1 s "
                                     r"does not increase"),
    ("0,0,0\n1,0\n", r"row 2: expected 'x,y,t' \(three finite numbers"),
    ("0,0,0\n", r"has 1 'x,y,t' row; expected at least two"),
    ("0,0,0\n0,0.001,10\n", r"never moves faster than pause_speed_mps = 0.1 m/s"),
])
def test_replay_file_errors(tmp_path, text, match):
    (tmp_path / "walk.csv").write_text(text)
    with pytest.raises(WorldError, match=match):
        world("replay", base_dir=tmp_path, file="walk.csv")


def test_replay_needs_a_file(tmp_path):
    with pytest.raises(WorldError, match=r"path: missing required key 'file' \(path model 'replay'"):
        world("replay", base_dir=tmp_path)
    with pytest.raises(WorldError, match=r"path.file: recorded walk 'nope.csv' \(.*\) cannot be read"):
        world("replay", base_dir=tmp_path, file="nope.csv")


def test_replay_recorded_must_lie_in_the_virtual_room(tmp_path):
    write_walk(tmp_path / "walk.csv", [(0, 0, 0), (600, 0, 600)])
    with pytest.raises(WorldError, match=r"row 3: point \(600, 0\) is not in the virtual free space"):
        world("replay", base_dir=tmp_path, file="walk.csv", placement="recorded")
    with pytest.raises(WorldError, match=r"virtual: the recorded walk is 600 m across and cannot fit"):
        world("replay", base_dir=tmp_path, file="walk.csv", virtual=OPEN.replace("500", "200"))
