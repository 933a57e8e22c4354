"""The random-waypoint path model and start poses (docs/model.md#paths)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import box, env, make_world

from walker.errors import SamplingError
from walker.geometry import clearance, is_legal
from walker.paths import (
    expand_waypoints,
    generate_trial,
    sample_point,
    trial_streams,
)
from walker.types import Pose


def _waypoints(entries: np.ndarray, start: Pose) -> np.ndarray:
    """Ends of the walking legs: the entries after which the heading changes or the path ends."""
    xy = entries[:, :2]
    moves = np.hypot(*np.diff(np.vstack([[start.x_m, start.y_m], xy]), axis=0).T) > 0
    turn_next = np.append(~moves[1:], True)
    return xy[moves & turn_next]


def test_trial_is_deterministic_and_seed_dependent(exp1_world):
    a = generate_trial(exp1_world, 7, 3)
    b = generate_trial(exp1_world, 7, 3)
    c = generate_trial(exp1_world, 8, 3)
    d = generate_trial(exp1_world, 7, 4)
    assert np.array_equal(a.entries, b.entries) and a.physical_start == b.physical_start
    assert not np.array_equal(a.entries[:10], c.entries[:10])
    assert a.virtual_start != d.virtual_start


def test_streams_are_independent():
    s = trial_streams(0, 0)
    v = s.virtual.random(3)
    s2 = trial_streams(0, 0)
    s2.physical.random(100)  # drawing from one stream does not shift another
    assert np.array_equal(s2.virtual.random(3), v)


@pytest.mark.parametrize("bad", [-1, 1.5, True, "0"])
def test_bad_seed(bad):
    with pytest.raises(ValueError, match="seed"):
        trial_streams(bad, 0)


def test_waypoint_path_properties(exp1_world):
    w = exp1_world
    venv = w.virtual
    free = venv.free_space
    trial = generate_trial(w, 0, 0)
    start = trial.virtual_start
    wps = _waypoints(trial.entries, start)
    assert len(wps) == 100
    legs = np.hypot(*np.diff(np.vstack([[start.x_m, start.y_m], wps]), axis=0).T)
    assert legs.min() >= 2.0 - 1e-9 and legs.max() <= 6.0 + 1e-9
    for x, y in wps:
        assert is_legal(x, y, venv.ring_xy, venv.ring_off, venv.n_rings)
        assert clearance(x, y, venv.segs, venv.n_segs) > 0.7
    # every walked point keeps the user's body (0.5 m) inside the virtual free space, as the
    # ±0.5 m corridor check intends (boxes are wider than the corridor)
    walked = shapely.LineString(np.vstack([[start.x_m, start.y_m], trial.entries[:, :2]]))
    assert free.buffer(1e-9).contains(walked)
    assert free.boundary.distance(walked) >= 0.5 - 1e-6
    # frames: 0.05 m per walking frame, 4.5° per turning frame
    steps = np.hypot(*np.diff(trial.entries[:, :2], axis=0).T)
    assert steps.max() <= 0.05 + 1e-9
    turns = np.abs(np.diff(trial.entries[:, 2]))
    assert turns.max() <= math.pi / 40 + 1e-12
    assert 300 < trial.virtual_length_m < 420  # paper §Experiment Design: roughly 350 m


def test_start_poses_have_clearance(exp2_world):
    for k in range(20):
        t = generate_trial(exp2_world, 1, k)
        for e, p in ((exp2_world.physical, t.physical_start), (exp2_world.virtual, t.virtual_start)):
            assert is_legal(p.x_m, p.y_m, e.ring_xy, e.ring_off, e.n_rings)
            assert clearance(p.x_m, p.y_m, e.segs, e.n_segs) > 0.7
            assert 0 <= p.heading_rad < 2 * math.pi


def test_expand_turn_then_walk():
    start = Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)
    e = expand_waypoints(start, np.array([[0.0, 1.0]]), step_m=0.05, turn_step_rad=math.pi / 40)
    turns = e[e[:, 1] == 0.0]
    assert len(turns) == 20  # 90° = 20 × 4.5°, no remainder entry
    assert turns[-1, 2] == pytest.approx(math.pi / 2)
    walk = e[len(turns):]
    assert len(walk) == 20 and walk[-1, :2].tolist() == [0.0, 1.0]


def test_expand_remainder_entries():
    start = Pose(x_m=0.0, y_m=0.0, heading_rad=0.0)
    e = expand_waypoints(start, np.array([[math.cos(0.1), math.sin(0.1)]]), step_m=0.3,
                         turn_step_rad=0.04)
    assert e[:3, 2] == pytest.approx([0.04, 0.08, 0.1])  # two full turns and the remainder
    assert e[-1, :2] == pytest.approx([math.cos(0.1), math.sin(0.1)])  # last entry at the waypoint
    assert len(e) == 3 + 4  # 1 m at 0.3 m per frame: 3 full steps + the final partial one


def test_sampler_gives_up_with_reason():
    tight = make_world(env(box(-0.8, -0.8, 0.8, 0.8).tolist()), env(box(-5, -5, 5, 5).tolist()))
    with pytest.raises(SamplingError, match=r"clearance > 0\.90 m found in 50"):
        sample_point(tight.physical, np.random.default_rng(0), clearance_m=0.9, max_tries=50)
