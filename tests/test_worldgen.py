"""walker.files.worldgen: every generated world is a valid world file, drawn deterministically."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import shapely
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from walker.files.worldfile import loads_world
from walker.files.worldgen import ROOM_KINDS, random_world, random_world_text
from walker.paths import generate_trial

SEEDS = (0, 1, 2)


def _rng(*key: int) -> np.random.Generator:
    return np.random.default_rng(list(key))


def _vertices(obstacle) -> np.ndarray:
    return np.array(obstacle["vertices"] if isinstance(obstacle, dict) else obstacle)


def _free(env: dict):
    room = Polygon(env["boundary"])
    obstacles = [Polygon(_vertices(o)) for o in env.get("obstacles", [])]
    return room.difference(shapely.union_all(obstacles)) if obstacles else room


def _bbox_centre(env: dict) -> np.ndarray:
    b = np.array(env["boundary"])
    return (b.min(axis=0) + b.max(axis=0)) / 2.0


@pytest.mark.parametrize("kind", ROOM_KINDS)
@pytest.mark.parametrize("seed", SEEDS)
def test_every_kind_loads(kind, seed):
    text = random_world_text(_rng(seed), kind=kind)
    world = loads_world(text, source=f"gen-{kind}-{seed}.yaml")
    assert world.name == f"random-{kind}"
    # the mapping itself is a world file too, dumped with plain yaml.safe_dump
    loads_world(yaml.safe_dump(random_world(_rng(seed), kind=kind)), source="dumped.yaml")


@pytest.mark.parametrize("kind", ROOM_KINDS)
def test_start_poses_and_paths_can_be_drawn(kind):
    world = loads_world(random_world_text(_rng(8), kind=kind, waypoints=15), source="paths.yaml")
    trial = generate_trial(world, 0, 3)
    assert len(trial.entries) > 0


@pytest.mark.parametrize("kind", ROOM_KINDS)
def test_crowded_rooms_load(kind):
    w = random_world(_rng(5), kind=kind, obstacles=12, pedestrians=2, center_obstacle=True,
                     waypoints=15)
    assert len(w["physical"]["obstacles"]) == 13  # 12 + the column
    assert len(w["physical"]["moving_obstacles"]) == 2
    loads_world(yaml.safe_dump(w), source="crowded.yaml")


def test_same_rng_state_gives_the_same_world():
    a, b = random_world(_rng(42)), random_world(_rng(42))
    assert a == b
    assert yaml.safe_load(random_world_text(_rng(42))) == a
    assert random_world(_rng(43)) != a


def test_offsets_and_rotations_happen():
    worlds = [random_world(_rng(9, i), kind="rectangle") for i in range(40)]
    centres = np.array([_bbox_centre(w["physical"]) for w in worlds])
    corners = np.array([np.array(w["physical"]["boundary"]).min(axis=0) for w in worlds])
    assert (np.hypot(*centres.T) > 10.0).sum() >= 5  # far from the origin
    assert (np.hypot(*corners.T) < 1e-6).sum() >= 3  # rooms from (0, 0) to (w, h)
    assert (np.hypot(*centres.T) < 1e-6).sum() >= 3  # rooms centred on the origin
    tilted = 0
    for w in worlds:
        edge = np.diff(np.array(w["physical"]["boundary"])[:2], axis=0)[0]
        angle_deg = math.degrees(math.atan2(edge[1], edge[0])) % 90.0
        tilted += 1e-6 < angle_deg < 90.0 - 1e-6
    assert tilted >= 5


def test_explicit_offset_and_rotation():
    w = random_world(_rng(3), kind="rectangle", offset=(30.0, -20.0), rotation=0.0)
    assert _bbox_centre(w["physical"]) == pytest.approx([30.0, -20.0], abs=1e-3)
    w = random_world(_rng(3), kind="rectangle", offset=(0.0, 0.0), rotation=math.pi / 6)
    b = np.array(w["physical"]["boundary"])
    d = np.diff(b[:2], axis=0)[0]
    assert math.degrees(math.atan2(d[1], d[0])) % 90.0 == pytest.approx(30.0)
    loads_world(yaml.safe_dump(w), source="rotated.yaml")


@pytest.mark.parametrize("kind", ROOM_KINDS)
def test_center_obstacle_covers_the_bbox_centre_or_the_centroid(kind):
    for seed in SEEDS:
        env = random_world(_rng(seed), kind=kind, center_obstacle=True)["physical"]
        (column,) = [o for o in env["obstacles"] if isinstance(o, dict) and o.get("name") == "column"]
        poly = Polygon(column["vertices"])
        centroid = Polygon(env["boundary"]).centroid
        assert poly.contains(Point(_bbox_centre(env))) or poly.contains(centroid)


def test_no_center_obstacle_when_not_asked():
    env = random_world(_rng(1), center_obstacle=False)["physical"]
    assert not any(isinstance(o, dict) for o in env.get("obstacles", []))


@pytest.mark.parametrize("kind", ROOM_KINDS)
def test_pedestrians_walk_in_the_free_space(kind):
    for seed in SEEDS:
        env = random_world(_rng(seed), kind=kind, pedestrians=2)["physical"]
        free = _free(env).buffer(1e-6)
        for person in env["moving_obstacles"]:
            r = person["radius_m"]
            pts = np.array(person["waypoints"])
            assert 0.25 <= r <= 0.35 and 0.5 <= person["speed_mps"] <= 1.2
            assert person["motion"] == "waypoints" and person["loop"] is True
            assert 2 <= len(pts) <= 4
            assert all(free.covers(Point(p).buffer(r)) for p in pts)
            legs = [LineString(leg) for leg in zip(pts[:-1], pts[1:], strict=True)]
            assert all(free.covers(leg.buffer(r)) for leg in legs)


def test_explicit_counts_and_path():
    w = random_world(_rng(4), kind="L", obstacles=5, pedestrians=0, center_obstacle=False,
                     waypoints=20)
    assert len(w["physical"]["obstacles"]) == 5
    assert "moving_obstacles" not in w["physical"]
    assert w["path"] == {"model": "waypoints", "waypoints": 20}
    assert "path" not in random_world(_rng(4))
    empty = random_world(_rng(4), obstacles=0, pedestrians=0, center_obstacle=False)["physical"]
    assert set(empty) == {"boundary"}


def test_narrow_rooms_are_narrow():
    for seed in range(6):
        room = Polygon(random_world(_rng(seed), kind="narrow")["physical"]["boundary"])
        assert not room.buffer(-0.89).is_empty  # at least 1.8 m wide
        # at most 2.6 m wide: a straight corridor holds no wider circle, an L-corridor's corner
        # at most one of 2.6 m × 2 / (1 + 1 / sqrt 2) = 3.05 m
        assert room.buffer(-1.53).is_empty


@pytest.mark.parametrize("bad", [{"kind": "hexagon"}, {"obstacles": 13}, {"pedestrians": -1},
                                 {"waypoints": 0}])
def test_bad_arguments_are_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        random_world(_rng(0), **bad)


def test_generation_takes_milliseconds():
    t0 = time.process_time()  # this process's CPU time: other load on the machine does not count
    for i in range(20):
        random_world(_rng(11, i))
    assert (time.process_time() - t0) / 20 < 1.0  # about 0.02 s each: a generous bound


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from((None, *ROOM_KINDS)))
def test_every_generated_world_loads(seed, kind):
    loads_world(random_world_text(np.random.default_rng(seed), kind=kind, waypoints=15),
                source="hypothesis.yaml")
